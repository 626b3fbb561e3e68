//! What the viewer's keys change (the shading model, the texture filter, normals, lines,
//! shadows, the environment, the guides, the backend) and the lines of text that show them.
//! Kept apart from the window so that the key bindings are tested without a display.

use tessera::render::{Backend, NormalMode, RenderSettings};
use tessera::scene::ShadingModel;
use tessera::texture::Filter;

/// Where the environment comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum EnvChoice {
    /// The scene's own (its file's, or `--environment`'s).
    Own,
    /// The built-in sky.
    Sky,
    Off,
}

/// The settings the keys change, on top of the scene's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Look {
    /// `None`: each material's own model.
    pub shading: Option<ShadingModel>,
    /// `None`: each texture's own filter.
    pub filter: Option<Filter>,
    pub normals: NormalMode,
    pub wireframe: bool,
    /// Silhouettes, creases and boundaries (§10.3.1).
    pub lines: bool,
    pub shadows: bool,
    pub env: EnvChoice,
    /// Whether the scene has an environment of its own (else `Own` is skipped).
    pub has_own_env: bool,
    pub grid: bool,
    pub axes: bool,
    pub backend: Backend,
    pub help: bool,
}

/// What a key asks of the window besides a change of look.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Action {
    /// Nothing (an unbound key).
    None,
    /// The look changed: render again.
    Redraw,
    /// Only the text changed (the key list shown or hidden).
    Overlay,
    /// Back to the first view.
    Reset,
    /// Write the picture as shown (without the text) to a PNG.
    Save,
    /// Print the view as `tessera render` options.
    Print,
    Quit,
}

/// The key list shown by F1, one line each.
pub(crate) const HELP: &[&str] = &[
    "drag: turn   right/middle drag or shift+drag: pan   wheel: zoom",
    "s / S   next / previous shading model      f / F  texture filter",
    "n       normals (phong, gouraud, flat)     w      wireframe",
    "l       silhouettes, creases, boundaries   d      shadows",
    "e       environment (own, sky, off)        b      backend (raster, raytrace)",
    "g       ground grid    a  axes             r      reset the view",
    "c       print the view as render options   p, F12 save a PNG",
    "F1, h   this list                          q, Esc quit",
];

impl Look {
    /// The look a prepared scene starts with.
    pub fn of(settings: &RenderSettings, has_own_env: bool, grid: bool, axes: bool) -> Look {
        let l = &settings.lines;
        Look {
            shading: settings.shading_override,
            filter: settings.filter_override,
            normals: settings.normals,
            wireframe: l.wireframe,
            lines: l.silhouettes || l.creases || l.boundaries,
            shadows: settings.shadows.is_some(),
            env: if has_own_env {
                EnvChoice::Own
            } else {
                EnvChoice::Off
            },
            has_own_env,
            grid,
            axes,
            backend: settings.backend,
            help: false,
        }
    }

    /// Applies a key (a character as typed; `F1`, `F12` and Escape come as '\u{f1}', '\u{f12}'
    /// and '\u{1b}') and says what the window must do.
    pub fn key(&mut self, key: char) -> Action {
        match key {
            's' => self.shading = step(self.shading, ShadingModel::ALL, 1),
            'S' => self.shading = step(self.shading, ShadingModel::ALL, -1),
            'f' => self.filter = step(self.filter, Filter::ALL, 1),
            'F' => self.filter = step(self.filter, Filter::ALL, -1),
            'n' | 'N' => {
                let all = NormalMode::ALL;
                let i = all.iter().position(|&m| m == self.normals).unwrap_or(0);
                self.normals = all[(i + 1) % all.len()];
            }
            'w' | 'W' => self.wireframe = !self.wireframe,
            'l' | 'L' => self.lines = !self.lines,
            'd' | 'D' => self.shadows = !self.shadows,
            'e' | 'E' => {
                self.env = match self.env {
                    EnvChoice::Own => EnvChoice::Sky,
                    EnvChoice::Sky => EnvChoice::Off,
                    EnvChoice::Off if self.has_own_env => EnvChoice::Own,
                    EnvChoice::Off => EnvChoice::Sky,
                }
            }
            'b' | 'B' => {
                self.backend = match self.backend {
                    Backend::Raster => Backend::Raytrace,
                    Backend::Raytrace => Backend::Raster,
                }
            }
            'g' | 'G' => self.grid = !self.grid,
            'a' | 'A' => self.axes = !self.axes,
            'h' | 'H' | '\u{f1}' => {
                self.help = !self.help;
                return Action::Overlay;
            }
            'r' | 'R' => return Action::Reset,
            'p' | 'P' | '\u{f12}' => return Action::Save,
            'c' | 'C' => return Action::Print,
            'q' | 'Q' | '\u{1b}' => return Action::Quit,
            _ => return Action::None,
        }
        Action::Redraw
    }

    /// The scene's settings with this look applied (shadow settings of the scene's own kept
    /// when shadows are on; the defaults when it had none).
    pub fn apply(&self, base: &RenderSettings) -> RenderSettings {
        let mut s = base.clone();
        s.shading_override = self.shading;
        s.filter_override = self.filter;
        s.normals = self.normals;
        s.lines.wireframe = self.wireframe;
        (s.lines.silhouettes, s.lines.creases, s.lines.boundaries) =
            (self.lines, self.lines, self.lines);
        s.shadows = match (self.shadows, base.shadows) {
            (false, _) => None,
            (true, Some(own)) => Some(own),
            (true, None) => Some(Default::default()),
        };
        s.backend = self.backend;
        s
    }

    /// The status: a line with the frame time, size, samples and backend, and a line with
    /// every other setting the keys change.
    pub fn status(&self, ms: f64, width: u32, height: u32, spp: u32) -> [String; 2] {
        let on = |b: bool| if b { "on" } else { "off" };
        [
            format!(
                "{ms:.1} ms · {width}×{height} · {spp} spp · {} · h: keys",
                self.backend
            ),
            format!(
                "{} · {} · {} normals · lines {} · wire {} · shadows {} · env {}",
                self.shading.map_or("own shading", |m| m.name()),
                self.filter.map_or("own filters", |f| f.name()),
                self.normals,
                on(self.lines),
                on(self.wireframe),
                on(self.shadows),
                match self.env {
                    EnvChoice::Own => "own",
                    EnvChoice::Sky => "sky",
                    EnvChoice::Off => "off",
                },
            ),
        ]
    }
}

/// The next (or previous) of `None` followed by every value: `None` means the scene's own.
fn step<T: Copy + PartialEq>(current: Option<T>, all: &[T], dir: isize) -> Option<T> {
    let n = all.len() as isize + 1;
    let i = current
        .and_then(|c| all.iter().position(|&v| v == c))
        .map_or(0, |i| i as isize + 1);
    let j = (i + dir).rem_euclid(n);
    (j > 0).then(|| all[(j - 1) as usize])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn look() -> Look {
        Look::of(&RenderSettings::default(), false, false, false)
    }

    #[test]
    fn keys_cycle_through_every_value_and_back_to_the_scenes_own() {
        let mut l = look();
        let mut seen = Vec::new();
        for _ in 0..=ShadingModel::ALL.len() {
            assert_eq!(l.key('s'), Action::Redraw);
            seen.push(l.shading);
        }
        assert_eq!(
            seen.last(),
            Some(&None),
            "after the last model, the materials' own"
        );
        assert!(ShadingModel::ALL.iter().all(|m| seen.contains(&Some(*m))));
        l.key('S');
        assert_eq!(l.shading, ShadingModel::ALL.last().copied());
        for _ in 0..=Filter::ALL.len() {
            l.key('f');
        }
        assert_eq!(l.filter, None);
        l.key('F');
        assert_eq!(l.filter, Filter::ALL.last().copied());
    }

    #[test]
    fn toggles_reach_the_render_settings() {
        let mut l = look();
        let base = RenderSettings::default();
        assert!(!l.apply(&base).lines.wireframe);
        for k in ['w', 'l', 'd', 'b', 'n'] {
            assert_eq!(l.key(k), Action::Redraw);
        }
        let s = l.apply(&base);
        assert!(s.lines.wireframe && s.lines.silhouettes && s.lines.creases && s.lines.boundaries);
        assert!(s.shadows.is_some());
        assert_eq!(s.backend, Backend::Raytrace);
        assert_ne!(s.normals, base.normals);
        // Without an environment of its own the cycle is sky, off.
        assert_eq!(l.env, EnvChoice::Off);
        l.key('e');
        assert_eq!(l.env, EnvChoice::Sky);
        l.key('e');
        assert_eq!(l.env, EnvChoice::Off);
        let mut own = Look::of(&base, true, false, false);
        assert_eq!(own.env, EnvChoice::Own);
        for _ in 0..3 {
            own.key('e');
        }
        assert_eq!(own.env, EnvChoice::Own);
    }

    #[test]
    fn other_keys_are_actions_and_the_status_names_the_settings() {
        let mut l = look();
        assert_eq!(l.key('p'), Action::Save);
        assert_eq!(l.key('\u{f12}'), Action::Save);
        assert_eq!(l.key('q'), Action::Quit);
        assert_eq!(l.key('\u{1b}'), Action::Quit);
        assert_eq!(l.key('r'), Action::Reset);
        assert_eq!(l.key('h'), Action::Overlay);
        assert!(l.help);
        assert_eq!(l.key('z'), Action::None);
        l.key('s');
        let [first, second] = l.status(12.34, 320, 240, 4);
        assert_eq!(first, "12.3 ms · 320×240 · 4 spp · raster · h: keys");
        assert!(second.starts_with(ShadingModel::ALL[0].name()), "{second}");
        assert!(
            second.contains("shadows off") && second.contains("env off"),
            "{second}"
        );
    }
}
