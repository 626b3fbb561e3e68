//! `tessera figure`: the text's figures, regenerated from the figure files in
//! `scenes/figures/` (see [`spec`]), and the grazing-plane study that measures the filters.

mod panels;
mod spec;
mod study;

use crate::{display, Ctx};
use anyhow::{Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct FigureArgs {
    /// `list` (the figures, one a line: number and title), a figure's number (`11.17`) or
    /// file name, `all` (every figure into the -o folder), or `grazing-plane` (Figures 11.3
    /// and 11.21 measured: every filter against the exact per-pixel average, with PSNR,
    /// texels read per pixel and frame times, and each image, the reference and a contact
    /// sheet written).
    id: String,
    /// The picture (.png or .jpg; figure-NUMBER.png when not given); for `all` and
    /// `grazing-plane`, a folder (figures when not given).
    #[arg(short, long)]
    output: Option<PathBuf>,
    /// The whole picture's width in pixels (its panels share it) [default: the figure's].
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=16384))]
    width: Option<u32>,
    /// The whole picture's height in pixels [default: the figure's].
    #[arg(long, value_parser = clap::value_parser!(u32).range(16..=16384))]
    height: Option<u32>,
    /// Scale the figure's own size by this factor (0.1 to 4), for a smaller or larger
    /// picture of the same shape; --width and --height are taken as given.
    #[arg(long, default_value_t = 1.0, value_parser = scale)]
    scale: f32,
    /// The folder of figure files [default: scenes/figures, here or in the source tree].
    #[arg(long, value_name = "DIR")]
    dir: Option<PathBuf>,
    /// With `all`: also write this Markdown page, every figure with its caption, the images
    /// linked relative to it.
    #[arg(long, value_name = "FILE")]
    markdown: Option<PathBuf>,
    /// grazing-plane: timed frames per filter (after one warm-up frame).
    #[arg(long, default_value_t = 5)]
    frames: usize,
    /// grazing-plane: maximum anisotropy of the aniso and EWA filters.
    #[arg(long, default_value_t = 16.0)]
    max_aniso: f32,
    /// grazing-plane: raster or raytrace (footprints from ray differentials) [default: raster].
    #[arg(long, ignore_case = true, value_parser = mode_parser!(tessera::render::Backend))]
    backend: Option<tessera::render::Backend>,
    /// grazing-plane: also time trilinear and aniso with tiled texel storage against the
    /// row-major default.
    #[arg(long)]
    layouts: bool,
    /// grazing-plane: also score these images (8-bit PNGs of the same scene from another
    /// renderer, e.g. the llvmpipe peer's) against the exact reference.
    #[arg(long, value_name = "PNG")]
    compare: Vec<PathBuf>,
}

fn scale(s: &str) -> Result<f32, String> {
    let x: f32 = s.parse().map_err(|_| format!("'{s}' is not a number"))?;
    if (0.1..=4.0).contains(&x) {
        Ok(x)
    } else {
        Err(format!("{x} is outside 0.1 to 4"))
    }
}

/// The size a figure is drawn at: the options', else the figure's (or its scene's) scaled.
fn size(fig: &spec::Figure, args: &FigureArgs) -> (u32, u32) {
    let scene = |key: &str, default: u32| {
        fig.scene
            .get("render")
            .and_then(|r| r.get(key))
            .and_then(|v| v.as_integer())
            .map_or(default, |v| v.clamp(16, 16384) as u32)
    };
    let scaled = |v: u32| ((v as f32 * args.scale).round() as u32).clamp(16, 16384);
    let w = args
        .width
        .unwrap_or_else(|| scaled(fig.width.unwrap_or_else(|| scene("width", 960))));
    let h = args
        .height
        .unwrap_or_else(|| scaled(fig.height.unwrap_or_else(|| scene("height", 540))));
    (w, h)
}

fn write(fig: &spec::Figure, args: &FigureArgs, out: &Path, ctx: &Ctx) -> Result<()> {
    let (w, h) = size(fig, args);
    let picture = panels::render(fig, w, h, ctx)?;
    tessera::output::write_rgb8_quality(&picture, out, ctx.clobber, tessera::output::JPEG_QUALITY)
        .with_context(|| format!("cannot write {}", display(out)))?;
    eprintln!(
        "wrote {} ({w}×{h}): {} {}",
        display(out),
        fig.number,
        fig.title
    );
    Ok(())
}

pub(crate) fn figure(args: FigureArgs, ctx: &Ctx) -> Result<()> {
    if args.id == "grazing-plane" {
        return study::grazing_plane(&args, ctx);
    }
    let dir = spec::folder(args.dir.as_deref())?;
    let figures = spec::all(&dir)?;
    match args.id.as_str() {
        "list" => {
            let wide = figures
                .iter()
                .map(|f| f.number.chars().count())
                .max()
                .unwrap_or(0);
            for f in &figures {
                println!("{:<wide$}  {}", f.number, f.title);
            }
            println!(
                "{:<wide$}  grazing-plane: the filters measured against the exact average (tessera figure grazing-plane)",
                "11.21"
            );
            Ok(())
        }
        "all" => {
            let folder = args
                .output
                .clone()
                .unwrap_or_else(|| PathBuf::from("figures"));
            std::fs::create_dir_all(&folder)
                .with_context(|| format!("cannot create {}", display(&folder)))?;
            let mut page = String::from(
                "# The text's figures, regenerated\n\n\
                 Each picture is `tessera figure NUMBER` on a figure file of `scenes/figures/`; \
                 `tessera figure list` lists them. The captions say what each shows and which \
                 section or equation of *Fundamentals of Computer Graphics* it exercises. This \
                 page and its pictures are written by `tessera figure all --scale 0.75 -o \
                 docs/figures/gallery --markdown docs/figures.md`.\n",
            );
            for f in &figures {
                let out = folder.join(format!("{}.png", f.stem));
                write(f, &args, &out, ctx)?;
                let link = match &args.markdown {
                    Some(md) => relative(&out, md.parent().unwrap_or(Path::new("."))),
                    None => out.display().to_string(),
                };
                page.push_str(&format!(
                    "\n## {} — {}\n\n![{}]({link})\n\n{}\n\n`tessera figure {}` ({})\n",
                    f.number,
                    f.title,
                    f.title,
                    f.caption,
                    f.number.trim_start_matches('§'),
                    f.file
                        .file_name()
                        .map(|n| format!("scenes/figures/{}", n.to_string_lossy()))
                        .unwrap_or_default()
                ));
            }
            if let Some(md) = &args.markdown {
                tessera::output::write_file(md, ctx.clobber, |tmp| {
                    std::fs::write(tmp, page.as_bytes()).map_err(|e| tessera::Error::io(tmp, e))
                })
                .with_context(|| format!("cannot write {}", display(md)))?;
                eprintln!("wrote {}", display(md));
            }
            Ok(())
        }
        id => {
            let Some(fig) = figures.iter().find(|f| f.is(id)) else {
                clap::Error::raw(
                    clap::error::ErrorKind::InvalidValue,
                    format!(
                        "no figure '{id}' in {} (`tessera figure list` lists them)\n",
                        display(&dir)
                    ),
                )
                .exit();
            };
            let out = args.output.clone().unwrap_or_else(|| {
                PathBuf::from(format!("figure-{}.png", fig.number.trim_start_matches('§')))
            });
            write(fig, &args, &out, ctx)?;
            eprintln!("{}", fig.caption);
            Ok(())
        }
    }
}

/// `path` relative to the folder `from` (both as given, or made absolute from here).
fn relative(path: &Path, from: &Path) -> String {
    let abs = |p: &Path| std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let (p, f) = (abs(path), abs(from));
    let pc: Vec<_> = p.components().collect();
    let fc: Vec<_> = f.components().collect();
    let common = pc.iter().zip(&fc).take_while(|(a, b)| a == b).count();
    let mut r = PathBuf::new();
    for _ in common..fc.len() {
        r.push("..");
    }
    for c in &pc[common..] {
        r.push(c);
    }
    r.display().to_string()
}
