//! `tessera view`: a window that shows a model or scene with the renderer, turned with the
//! mouse, its settings changed with keys, refined while the camera rests.
//!
//! The window is minifb's: a framebuffer of 0RGB pixels and polled input is all a software
//! renderer needs, it builds with no X development packages (Xlib is loaded when the window
//! opens) and it runs under Xvfb. winit + softbuffer would add an event loop that owns the
//! program and two more crates to build for the same picture.

mod look;
mod orbit;
#[cfg(feature = "window")]
mod window;

use crate::scene_args::SceneArgs;
use crate::Ctx;
use anyhow::Result;
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args)]
pub(crate) struct ViewArgs {
    #[command(flatten)]
    pub(crate) scene: SceneArgs,
    /// Where `p` (or F12) saves the picture shown, without the text: OUT's stem with _000,
    /// _001, … (the first names not taken) before the extension (.png or .jpg).
    #[arg(short, long, default_value = "view.png", value_parser = crate::args::image_output)]
    output: PathBuf,
    /// Reload the input when its file changes (the view and the keys' settings are kept; a
    /// file that does not load is reported on screen and the last good scene stays).
    #[arg(long)]
    watch: bool,
}

/// The samples per pixel a view refines to while the camera rests, when `--spp` is not
/// given: 1, then 4, then 16.
const DEFAULT_SPP: u32 = 16;

/// The refinement ladder up to `spp`: 1, 4, 16, … (the perfect squares 4^k) and `spp`
/// itself.
fn ladder(spp: u32) -> Vec<u32> {
    let mut levels = vec![1];
    let mut n = 4;
    while n < spp {
        levels.push(n);
        n *= 4;
    }
    if spp > 1 {
        levels.push(spp);
    }
    levels
}

/// The first `STEM_NNN.EXT` beside `output` that does not exist yet.
fn free_name(output: &Path) -> PathBuf {
    let stem = output
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "view".into());
    let ext = output
        .extension()
        .map(|e| e.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    (0u32..)
        .map(|k| output.with_file_name(format!("{stem}_{k:03}.{ext}")))
        .find(|p| !p.exists())
        .unwrap_or_else(|| output.to_path_buf())
}

pub(crate) fn view(args: ViewArgs, ctx: &Ctx) -> Result<()> {
    #[cfg(feature = "window")]
    {
        window::run(args, ctx)
    }
    #[cfg(not(feature = "window"))]
    {
        let _ = (args, ctx);
        anyhow::bail!(
            "this tessera was built without its window (the `window` feature); `tessera render` writes images"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ladder_climbs_by_fours_to_the_target() {
        assert_eq!(ladder(1), vec![1]);
        assert_eq!(ladder(4), vec![1, 4]);
        assert_eq!(ladder(16), vec![1, 4, 16]);
        assert_eq!(ladder(9), vec![1, 4, 9]);
        assert_eq!(ladder(64), vec![1, 4, 16, 64]);
    }

    #[test]
    fn saved_pictures_take_the_first_free_number() {
        let dir = std::env::temp_dir().join(format!("tessera-view-names-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let out = dir.join("shot.png");
        assert_eq!(free_name(&out), dir.join("shot_000.png"));
        std::fs::write(dir.join("shot_000.png"), b"x").unwrap();
        assert_eq!(free_name(&out), dir.join("shot_001.png"));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
