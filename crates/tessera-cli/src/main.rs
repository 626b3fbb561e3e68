//! `tessera`: the command-line front end. Thin: each subcommand is a few calls into the library.

use anyhow::Result;
use clap::{Args, Parser, Subcommand};
use std::path::Path;
use std::process::ExitCode;
use tessera::io::Limits;
use tessera::output::Clobber;

/// A clap value parser for one of tessera's modes (in scope in every subcommand's module,
/// which are declared below it): the canonical names listed in `--help`,
/// the aliases accepted too, and the words parsed by the library's own parser.
macro_rules! mode_parser {
    ($mode:ty) => {
        clap::builder::TypedValueParser::try_map(
            clap::builder::PossibleValuesParser::new(
                <$mode>::NAMES
                    .iter()
                    .zip(<$mode>::ALIASES)
                    .map(|(name, aliases)| {
                        clap::builder::PossibleValue::new(*name).aliases(aliases.iter().copied())
                    }),
            ),
            |word| word.parse::<$mode>(),
        )
    };
}

mod alloc;
mod args;
mod bench;
mod check;
mod figure;
mod overlay;
mod render;
mod render_out;
mod scene_args;
mod uv_layout;
mod view;

use bench::{bench, BenchArgs};
use check::{check, repair, CheckArgs, RepairArgs};
use figure::{figure, FigureArgs};
use render::{render, RenderArgs};
use uv_layout::{uv_layout, UvLayoutArgs};
use view::{view, ViewArgs};

#[global_allocator]
static ALLOCATOR: alloc::HugePages = alloc::HugePages;

#[derive(Parser)]
#[command(
    name = "tessera",
    version,
    about = "A CPU renderer: shading, texture mapping and mesh data structures",
    long_about = "A CPU renderer: shading, texture mapping and mesh data structures.\n\n\
        Reads glTF 2.0 (.gltf, .glb), OBJ/MTL, PLY, OFF and STL models, or a TOML scene file, \
        and writes PNG (8-bit sRGB) or OpenEXR (float) images.\n\n\
        Exit status: 0 on success, 1 when an input or output file is bad, 2 on a usage error."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    #[command(flatten)]
    global: GlobalArgs,
}

/// Safety options shared by every subcommand (limits and path rules for hostile input).
#[derive(Args)]
struct GlobalArgs {
    /// Let references inside model files (glTF uris, OBJ mtllib, MTL maps) be absolute paths,
    /// URIs or `..` paths that leave the model's folder. Off by default: a model from
    /// elsewhere cannot make tessera read files outside its own folder.
    #[arg(long, global = true)]
    allow_outside_paths: bool,
    /// Refuse to overwrite an existing output file (checked before any work is done, and again,
    /// atomically, when the file is put in place).
    #[arg(long, global = true)]
    no_clobber: bool,
    /// Largest image (texture) side a file may declare, in pixels [default: 16384].
    #[arg(long, global = true, value_name = "PIXELS")]
    max_image_side: Option<u32>,
    /// Largest decoded image, in bytes of float RGBA texels (16 per texel) [default: 1 GiB,
    /// 8192×8192].
    #[arg(long, global = true, value_name = "BYTES")]
    max_image_bytes: Option<u64>,
    /// Most vertices or triangles one mesh of a file may have [default: 2^28].
    #[arg(long, global = true, value_name = "N")]
    max_elements: Option<u64>,
    /// Most samples (width × height × spp) an output image may have [default: 2^28].
    #[arg(long, global = true, value_name = "N")]
    max_samples: Option<u64>,
    /// Memory budget for a frame's large buffers and for a model read as one mesh, in bytes
    /// or with a K, M or G suffix (powers of 1024); what would not fit is refused before it
    /// is allocated, with what it would need [default: 2G].
    #[arg(long, global = true, value_name = "BYTES", value_parser = args::memory)]
    max_memory: Option<u64>,
}

/// What every subcommand takes from [`GlobalArgs`].
pub(crate) struct Ctx {
    limits: Limits,
    clobber: Clobber,
    max_samples: u64,
    max_memory: u64,
}

impl GlobalArgs {
    fn ctx(&self) -> Ctx {
        let d = Limits::default();
        Ctx {
            limits: Limits {
                max_image_side: self.max_image_side.unwrap_or(d.max_image_side),
                max_image_bytes: self.max_image_bytes.unwrap_or(d.max_image_bytes),
                max_elements: self.max_elements.unwrap_or(d.max_elements),
                allow_outside_paths: self.allow_outside_paths,
                crease_angle_deg: d.crease_angle_deg,
                make_normals: d.make_normals,
                max_memory: self.max_memory.unwrap_or(d.max_memory),
            },
            clobber: if self.no_clobber {
                Clobber::Refuse
            } else {
                Clobber::Replace
            },
            max_samples: self.max_samples.unwrap_or(tessera::render::MAX_SAMPLES),
            max_memory: self.max_memory.unwrap_or(tessera::render::MAX_MEMORY),
        }
    }

    /// With --no-clobber, refuses an existing output (if there is one) before any work is done.
    fn check_output(&self, path: Option<&Path>) -> Result<()> {
        match path {
            Some(p) if self.no_clobber => Ok(tessera::output::refuse_existing(p)?),
            _ => Ok(()),
        }
    }
}

#[derive(Subcommand)]
enum Command {
    /// Render a scene file or a model to an image (with no input: the built-in demo scene).
    #[command(allow_negative_numbers = true)]
    Render(Box<RenderArgs>),
    /// Show a scene file or a model (with no input: the built-in demo) in a window: drag to
    /// turn, right-drag to pan, wheel to zoom, keys for the settings (h lists them), p to
    /// save a PNG. While the camera rests the picture is refined to --spp samples [default:
    /// 16].
    #[command(allow_negative_numbers = true)]
    View(Box<ViewArgs>),
    /// Reproduce one of the text's figures and measure it.
    #[command(allow_negative_numbers = true)]
    Figure(FigureArgs),
    /// Draw a model's texture layout (its triangles in texture space over its texture) and
    /// report the layout's quality: overlaps, flips, area and shape distortion, seams.
    #[command(allow_negative_numbers = true)]
    UvLayout(UvLayoutArgs),
    /// Report a mesh's topology (§12.1.1): counts, manifoldness, orientation, components,
    /// boundary loops, Euler characteristic and genus, with the definitions in the docs.
    #[command(allow_negative_numbers = true)]
    Check(CheckArgs),
    /// Repair a mesh (remove degenerate and duplicate triangles, orient consistently and
    /// outward, optionally split non-manifold vertices and close holes) and write it as OBJ
    /// (with its materials) or PLY, keeping its texture coordinates, normals and colours.
    #[command(allow_negative_numbers = true)]
    Repair(RepairArgs),
    /// Time a scene's frames: loading, texture decoding and mipmaps once (reported as setup),
    /// then warm-up frames, then timed frames, each a whole frame (shadow maps, vertices,
    /// rasterization, shading, resolve); prints min / median / max milliseconds.
    #[command(allow_negative_numbers = true)]
    Bench(BenchArgs),
}

/// Built for x86-64-v3 (the workspace default, .cargo/config.toml) but run on a CPU without
/// AVX2 or FMA: say so and how to rebuild, rather than die of an illegal instruction later.
fn cpu_supports_build() -> bool {
    #[cfg(all(target_arch = "x86_64", target_feature = "avx2"))]
    {
        if !(std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma"))
        {
            eprintln!(
                "tessera: this build needs a CPU with AVX2 and FMA (x86-64-v3); rebuild with \
                 RUSTFLAGS=\"-C target-cpu=x86-64-v2\" cargo build --release"
            );
            return false;
        }
    }
    true
}

fn main() -> ExitCode {
    alloc::restart_with_huge_heap();
    if !cpu_supports_build() {
        return ExitCode::from(2);
    }
    // The hot loops' instruction set (`tessera::isa`): a word it does not know, or a set this
    // CPU cannot run, is a usage error here rather than quietly the default.
    match tessera::isa::from_env() {
        // `from_env` checked that this CPU runs it, which is all `choose` checks.
        Ok(Some(isa)) => {
            let _ = tessera::isa::choose(isa);
        }
        Ok(None) => {}
        Err(e) => {
            eprintln!("tessera: {e}");
            return ExitCode::from(2);
        }
    }
    let cli = Cli::parse();
    // Past a file-size limit (`ulimit -f`) the kernel sends SIGXFSZ, whose default kills the
    // process mid-write and leaves the temporary file. With a handler installed the write
    // fails with EFBIG instead: the error path removes the temporary file and says why.
    #[cfg(unix)]
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    std::panic::set_hook(Box::new(|info| {
        // A reader that stops reading (`tessera check … | head`) makes printing fail: that is
        // no bug, and the shell's convention is to end quietly as SIGPIPE would (128 + 13).
        let message = info
            .payload()
            .downcast_ref::<String>()
            .map(String::as_str)
            .unwrap_or_default();
        if message.starts_with("failed printing to stdout") && message.contains("Broken pipe") {
            std::process::exit(141);
        }
        eprintln!("tessera: internal error (a bug; please report it): {info}");
    }));
    let g = &cli.global;
    let ctx = g.ctx();
    let result = std::panic::catch_unwind(|| match cli.command {
        Command::Render(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| render(*args, &ctx)),
        Command::View(args) => view(*args, &ctx),
        Command::Figure(args) => figure(args, &ctx),
        Command::UvLayout(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| uv_layout(args, &ctx)),
        Command::Check(args) => g
            .check_output(args.render.as_deref())
            .and_then(|()| check(args, &ctx)),
        Command::Repair(args) => g
            .check_output(Some(&args.output))
            .and_then(|()| repair(args, &ctx)),
        Command::Bench(args) => g
            .check_output(args.output.as_deref())
            .and_then(|()| bench(args, &ctx)),
    });
    match result {
        Ok(Ok(())) => ExitCode::SUCCESS,
        Ok(Err(e)) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
        Err(_) => ExitCode::from(1),
    }
}

pub(crate) fn display(p: &Path) -> String {
    p.display().to_string()
}
