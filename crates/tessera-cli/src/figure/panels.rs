//! A figure's picture: its panels rendered at their share of the size, laid out in rows with
//! thin gaps, each labelled at its foot.

use super::spec::{Figure, PanelKind};
use crate::overlay::{draw_lines_bottom, pack, WHITE};
use crate::Ctx;
use anyhow::{Context, Result};
use tessera::output::{ColorSpace, Rgb8Frame};

/// Pixels between panels.
const GAP: u32 = 4;
/// The gaps' colour (0RGB).
const GAP_COLOR: u32 = 0x0020_2020;

/// The figure at `width` × `height` (the whole picture), as 8-bit sRGB.
pub(crate) fn render(fig: &Figure, width: u32, height: u32, ctx: &Ctx) -> Result<Rgb8Frame> {
    let n = fig.panels.len() as u32;
    let cols = fig.columns as u32;
    let rows = n.div_ceil(cols);
    let pw = (width.saturating_sub(GAP * (cols - 1)) / cols).max(1);
    let ph = (height.saturating_sub(GAP * (rows - 1)) / rows).max(1);
    let mut canvas = vec![GAP_COLOR; (width * height) as usize];
    for (k, panel) in fig.panels.iter().enumerate() {
        let rgb = render_panel(fig, &panel.kind, pw, ph, ctx)
            .with_context(|| format!("figure {} ({}), panel {k}", fig.number, fig.stem))?;
        let mut px = Vec::new();
        pack(&rgb.rgb, &mut px);
        if let Some(label) = &panel.label {
            draw_lines_bottom(&mut px, rgb.width as usize, &[(label.clone(), WHITE)]);
        }
        // Centred in its cell (a square layout in a wide cell, say).
        let (c, r) = (k as u32 % cols, k as u32 / cols);
        let x0 = c * (pw + GAP) + pw.saturating_sub(rgb.width) / 2;
        let y0 = r * (ph + GAP) + ph.saturating_sub(rgb.height) / 2;
        if rgb.width < pw || rgb.height < ph {
            for y in r * (ph + GAP)..(r * (ph + GAP) + ph).min(height) {
                for x in c * (pw + GAP)..(c * (pw + GAP) + pw).min(width) {
                    canvas[(y * width + x) as usize] = 0;
                }
            }
        }
        for y in 0..rgb.height.min(height.saturating_sub(y0)) {
            for x in 0..rgb.width.min(width.saturating_sub(x0)) {
                canvas[((y0 + y) * width + x0 + x) as usize] = px[(y * rgb.width + x) as usize];
            }
        }
    }
    let mut rgb = Vec::with_capacity(canvas.len() * 3);
    for p in canvas {
        rgb.extend_from_slice(&[(p >> 16) as u8, (p >> 8) as u8, p as u8]);
    }
    Ok(Rgb8Frame {
        width,
        height,
        color_space: ColorSpace::Srgb,
        rgb,
    })
}

fn render_panel(
    fig: &Figure,
    kind: &PanelKind,
    width: u32,
    height: u32,
    ctx: &Ctx,
) -> Result<Rgb8Frame> {
    let frame = match kind {
        PanelKind::Scene(set) => {
            let text = fig.scene_text(set, width, height)?;
            let base = fig.scene_file.parent().unwrap_or(std::path::Path::new("."));
            let scene = tessera::io::scene::parse_scene(&text, &fig.scene_file, base, &ctx.limits)?;
            let mut s = scene.settings.clone();
            s.max_samples = ctx.max_samples;
            s.max_memory = ctx.max_memory;
            let mut out = Rgb8Frame::default();
            tessera::render::render_rgb8_into(
                &scene.draw,
                &scene.camera,
                &s,
                scene.color_space,
                None,
                &mut out,
            )?;
            return Ok(out);
        }
        PanelKind::Check(model) => crate::check::problems_picture(model, ctx, width, height)?,
        PanelKind::UvLayout(model) => {
            crate::uv_layout::layout_picture(model, ctx, width.min(height))?
        }
    };
    Ok(Rgb8Frame {
        width: frame.width,
        height: frame.height,
        color_space: ColorSpace::Srgb,
        rgb: tessera::output::to_rgb8(&frame, ColorSpace::Srgb),
    })
}
