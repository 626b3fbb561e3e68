//! Figure files: `scenes/figures/*.toml`, each a scene (or a reference to one) with a
//! `[figure]` table saying which of the text's figures it reproduces and how it is laid out.
//!
//! ```toml
//! [figure]
//! number = "11.15"                 # the text's figure (or "§11.4.2" for a section's idea)
//! title = "perspective-correct and screen-space interpolation"
//! caption = "What it shows, and the equation it exercises."
//! scene = "../perspective.toml"    # optional: render that scene (else this file is the scene)
//! width = 960                      # the whole figure's size (default: the scene's)
//! height = 480
//! columns = 2                      # panels per row (default: all in one row)
//! [[figure.panel]]
//! label = "perspective"
//! set = { "render.interpolation" = "perspective" }   # scene keys changed for this panel
//! [[figure.panel]]
//! label = "screen space"
//! set = { "render.interpolation" = "screen" }
//! # A panel may instead draw a model as `check = "m.obj"` (the check's picture of its
//! # topology) or `uv_layout = "m.obj"` (its triangles in texture space).
//! ```
//!
//! A `set` key is a path through the scene file: tables by name, arrays of tables
//! (`material`, `object`, `light`) by index or by the element's `name`
//! (`"material.marble.procedural.octaves" = 3`).

use anyhow::{anyhow, bail, Context, Result};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct FigureTable {
    number: String,
    title: String,
    caption: String,
    scene: Option<PathBuf>,
    width: Option<u32>,
    height: Option<u32>,
    columns: Option<usize>,
    #[serde(default)]
    panel: Vec<PanelTable>,
}

#[derive(Deserialize, Debug, Clone)]
#[serde(deny_unknown_fields)]
struct PanelTable {
    label: Option<String>,
    #[serde(default)]
    set: toml::Table,
    check: Option<PathBuf>,
    uv_layout: Option<PathBuf>,
}

/// What one panel shows.
#[derive(Debug, Clone)]
pub(crate) enum PanelKind {
    /// The scene with these keys changed.
    Scene(toml::Table),
    /// `check --render`'s picture of a model.
    Check(PathBuf),
    /// `uv-layout`'s picture of a model.
    UvLayout(PathBuf),
}

#[derive(Debug, Clone)]
pub(crate) struct Panel {
    pub label: Option<String>,
    pub kind: PanelKind,
}

/// A figure, read from its file.
#[derive(Debug, Clone)]
pub(crate) struct Figure {
    /// The text's figure number ("11.17", "11.23c") or a section ("§11.4.2").
    pub number: String,
    pub title: String,
    pub caption: String,
    /// The figure file's stem (`11.17-globe-seam`).
    pub stem: String,
    pub file: PathBuf,
    /// The scene's text (without the `[figure]` table), its name in messages and the folder
    /// its relative paths start from.
    pub scene: toml::Table,
    pub scene_file: PathBuf,
    pub width: Option<u32>,
    pub height: Option<u32>,
    pub columns: usize,
    pub panels: Vec<Panel>,
}

impl Figure {
    pub fn read(file: &Path) -> Result<Figure> {
        let text = std::fs::read_to_string(file)
            .with_context(|| format!("cannot read {}", file.display()))?;
        let mut table: toml::Table =
            toml::from_str(&text).with_context(|| format!("{}: not TOML", file.display()))?;
        let fig = table
            .remove("figure")
            .ok_or_else(|| anyhow!("{}: has no [figure] table", file.display()))?;
        let fig: FigureTable = fig
            .try_into()
            .with_context(|| format!("{}: [figure]", file.display()))?;
        let dir = file.parent().unwrap_or(Path::new("."));
        let (scene, scene_file) = match &fig.scene {
            Some(s) => {
                if !table.is_empty() {
                    bail!(
                        "{}: names a scene and has scene keys of its own",
                        file.display()
                    );
                }
                let path = dir.join(s);
                let text = std::fs::read_to_string(&path).with_context(|| {
                    format!(
                        "{}: cannot read its scene {}",
                        file.display(),
                        path.display()
                    )
                })?;
                let t: toml::Table = toml::from_str(&text)
                    .with_context(|| format!("{}: not TOML", path.display()))?;
                (t, path)
            }
            None => (table, file.to_path_buf()),
        };
        let mut panels = Vec::new();
        for (i, p) in fig.panel.iter().enumerate() {
            let kind = match (&p.check, &p.uv_layout, p.set.is_empty()) {
                (None, None, _) => PanelKind::Scene(p.set.clone()),
                (Some(m), None, true) => PanelKind::Check(dir.join(m)),
                (None, Some(m), true) => PanelKind::UvLayout(dir.join(m)),
                _ => bail!(
                    "{}: figure.panel[{i}] takes one of 'set', 'check' or 'uv_layout'",
                    file.display()
                ),
            };
            panels.push(Panel {
                label: p.label.clone(),
                kind,
            });
        }
        if panels.is_empty() {
            panels.push(Panel {
                label: None,
                kind: PanelKind::Scene(toml::Table::new()),
            });
        }
        let columns = fig.columns.unwrap_or(panels.len()).clamp(1, panels.len());
        Ok(Figure {
            number: fig.number,
            title: fig.title,
            caption: fig.caption.split_whitespace().collect::<Vec<_>>().join(" "),
            stem: file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            file: file.to_path_buf(),
            scene,
            scene_file,
            width: fig.width,
            height: fig.height,
            columns,
            panels,
        })
    }

    /// Whether `id` names this figure: its number (with or without `§`) or its file's stem.
    pub fn is(&self, id: &str) -> bool {
        let plain = |s: &str| s.trim_start_matches('§').to_ascii_lowercase();
        plain(id) == plain(&self.number) || id == self.stem
    }

    /// The scene's text with a panel's keys and the panel's size set.
    pub fn scene_text(&self, set: &toml::Table, width: u32, height: u32) -> Result<String> {
        let mut t = self.scene.clone();
        for (path, value) in set {
            assign(&mut t, path, value.clone())
                .with_context(|| format!("{}: set \"{path}\"", self.file.display()))?;
        }
        assign(&mut t, "render.width", toml::Value::Integer(width.into()))?;
        assign(&mut t, "render.height", toml::Value::Integer(height.into()))?;
        Ok(toml::to_string(&t)?)
    }
}

/// Sets the value at a dotted path, making tables on the way; an array of tables is entered
/// by index or by the `name` of one of its elements.
fn assign(table: &mut toml::Table, path: &str, value: toml::Value) -> Result<()> {
    let parts: Vec<&str> = path.split('.').collect();
    let Some((last, inner)) = parts.split_last() else {
        bail!("an empty key");
    };
    let mut here = table;
    let mut k = 0;
    while k < inner.len() {
        let key = inner[k];
        let entry = here
            .entry(key.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        here = match entry {
            toml::Value::Table(t) => t,
            toml::Value::Array(items) => {
                k += 1;
                let Some(pick) = inner.get(k) else {
                    bail!("'{key}' is a list: say which element (an index or a name)");
                };
                let found = match pick.parse::<usize>() {
                    Ok(i) => items.get_mut(i),
                    Err(_) => items
                        .iter_mut()
                        .find(|v| v.get("name").and_then(|n| n.as_str()) == Some(*pick)),
                };
                match found {
                    Some(toml::Value::Table(t)) => t,
                    _ => bail!("'{key}' has no element '{pick}'"),
                }
            }
            _ => bail!("'{key}' is not a table"),
        };
        k += 1;
    }
    here.insert(last.to_string(), value);
    Ok(())
}

/// The figures folder: `dir` if given, else `scenes/figures` under the working directory or
/// under the source tree this program was built from.
pub(crate) fn folder(dir: Option<&Path>) -> Result<PathBuf> {
    if let Some(d) = dir {
        return Ok(d.to_path_buf());
    }
    let here = PathBuf::from("scenes/figures");
    if here.is_dir() {
        return Ok(here);
    }
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/figures");
    if built.is_dir() {
        return Ok(built.canonicalize().unwrap_or(built));
    }
    bail!("no scenes/figures folder here or in the source tree: give --dir")
}

/// Every figure in the folder, in the text's order: by the number that starts each file's
/// name (`11.21-…` after `11.3-…`; a section's idea is named after the figure it follows,
/// `11.23d-normal-map.toml` for §11.4.2).
pub(crate) fn all(dir: &Path) -> Result<Vec<Figure>> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    let mut figures = files
        .iter()
        .map(|f| Figure::read(f))
        .collect::<Result<Vec<_>>>()?;
    figures.sort_by_key(|f| order(f.stem.split('-').next().unwrap_or_default()));
    Ok(figures)
}

/// A figure number's sort key: its numbers, then its letter ("11.23c" after "11.23", "11.21"
/// after "11.3").
fn order(number: &str) -> (Vec<u32>, String) {
    let plain = number.trim_start_matches('§');
    let mut nums = Vec::new();
    let mut tail = String::new();
    for part in plain.split('.') {
        let digits: String = part.chars().take_while(char::is_ascii_digit).collect();
        nums.push(digits.parse().unwrap_or(0));
        tail = part[digits.len()..].to_string();
    }
    (nums, tail)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn set_paths_reach_tables_and_named_elements() {
        let mut t: toml::Table = toml::from_str(
            "[render]\nwidth = 1\n[[material]]\nname = \"a\"\n[[material]]\nname = \"b\"\n[material.procedural]\noctaves = 1\n",
        )
        .unwrap();
        assign(&mut t, "render.filter", "nearest".into()).unwrap();
        assign(&mut t, "material.b.procedural.octaves", 5.into()).unwrap();
        assign(&mut t, "material.0.model", "phong".into()).unwrap();
        assign(&mut t, "camera.yfov_deg", 30.into()).unwrap();
        assert_eq!(t["render"]["filter"].as_str(), Some("nearest"));
        assert_eq!(
            t["material"][1]["procedural"]["octaves"].as_integer(),
            Some(5)
        );
        assert_eq!(t["material"][0]["model"].as_str(), Some("phong"));
        assert_eq!(t["camera"]["yfov_deg"].as_integer(), Some(30));
        assert!(assign(&mut t, "material.c.model", "x".into()).is_err());
        assert!(
            assign(&mut t, "material", 1.into()).is_ok(),
            "a whole key may be replaced"
        );
        assert!(assign(&mut t, "render.width.x", 1.into()).is_err());
    }

    #[test]
    fn figures_sort_in_the_texts_order() {
        let mut v = vec!["11.23c", "11.3", "10.9", "11.23", "12.1", "11.21", "11.23d"];
        v.sort_by_key(|n| order(n));
        assert_eq!(
            v,
            vec!["10.9", "11.3", "11.21", "11.23", "11.23c", "11.23d", "12.1"]
        );
    }
}
