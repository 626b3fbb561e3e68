//! `tessera uv-layout`: a mesh's triangles drawn in texture space, and the layout's quality.

use crate::Ctx;
use anyhow::{bail, Context, Result};
use clap::Args;
use std::path::PathBuf;
use tessera::output::ColorSpace;

#[derive(Args)]
pub(crate) struct UvLayoutArgs {
    /// A model file (.gltf, .glb, .obj, .ply, .off, .stl).
    mesh: PathBuf,
    /// Output image (.png or .exr).
    #[arg(short, long, default_value = "layout.png", value_parser = crate::args::image_output)]
    pub(crate) output: PathBuf,
    /// Side of the image in pixels; it shows texture space [0, 1]².
    #[arg(long, default_value_t = 1024)]
    size: u32,
    /// Replace the model's UVs by a coordinate function first: spherical or cylindrical
    /// (about the model's bounding-box centre, pole along +y), or planar (x, y).
    #[arg(long)]
    uv: Option<String>,
    /// With --uv: weld vertices closer than this first, so the seam is a real one.
    #[arg(long)]
    weld: Option<f32>,
    /// With --uv: "fixed" duplicates vertices along the seam, "broken" does not.
    #[arg(long, default_value = "fixed")]
    seams: String,
}

pub(crate) fn uv_layout(args: UvLayoutArgs, ctx: &Ctx) -> Result<()> {
    use tessera::math::{Mat4, Vec2, Vec3};
    use tessera::mesh::{uv, uv_layout, weld};
    use tessera::texture::TexCoordFn;
    tessera::output::Format::from_path(&args.output)?;
    if args.size == 0 || args.size > 8192 {
        bail!("--size must be between 1 and 8192, got {}", args.size);
    }
    let loaded = tessera::io::load_model(&args.mesh, &ctx.limits)?;
    let dl = loaded.scene.flatten()?;
    let bounds = dl.bounds();
    let mut meshes = Vec::new();
    for inst in &dl.instances {
        let mut m = (*inst.mesh).clone();
        if let Some(kind) = &args.uv {
            if let Some(eps) = args.weld {
                m = weld::weld_positions(&m, eps.max(0.0)).0;
            }
            // Object space → a frame centred on the bounds with the pole along +y.
            let c = if bounds.is_empty() {
                Vec3::ZERO
            } else {
                inst.model.inverse().transform_point3(bounds.center())
            };
            let r = bounds.radius().max(1e-9);
            let frame = Mat4::from_cols_array_2d(&[
                [1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, -1.0, 0.0, 0.0],
                [0.0, 0.0, 0.0, 1.0],
            ]) * Mat4::from_scale(Vec3::splat(1.0 / r))
                * Mat4::from_translation(-c);
            let f = match kind.as_str() {
                "spherical" => TexCoordFn::Spherical(frame),
                "cylindrical" => TexCoordFn::Cylindrical(frame),
                "planar" => TexCoordFn::Planar(
                    Mat4::from_translation(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(1.0 / r))
                        * Mat4::from_translation(-c),
                ),
                other => {
                    bail!("unknown --uv '{other}' (expected spherical, cylindrical or planar)")
                }
            };
            let fix = match args.seams.as_str() {
                "fixed" => true,
                "broken" => false,
                other => bail!("unknown --seams '{other}' (expected fixed or broken)"),
            };
            uv::assign_uvs(&mut m, &f, fix);
        }
        meshes.push((m, inst.material.clone()));
    }
    if meshes.iter().all(|(m, _)| m.uvs.is_empty()) {
        bail!(
            "{}: has no texture coordinates (use --uv to assign some)",
            args.mesh.display()
        );
    }
    // Background: the first flat base-colour texture, else a light grid.
    let tex = meshes.iter().find_map(|(_, mat)| {
        mat.base_color_texture
            .as_ref()
            .and_then(|b| b.flat().map(|m| (m.base().clone(), b.sampler)))
    });
    let background = move |q: Vec2| -> Vec3 {
        match &tex {
            Some((t, s)) => s.bilinear(t, q, &mut ()).truncate() * 0.6 + Vec3::splat(0.2),
            None => {
                let g = ((q * 10.0).fract() - Vec2::splat(0.5)).abs().max_element() > 0.48;
                Vec3::splat(if g { 0.55 } else { 0.8 })
            }
        }
    };
    let mut img: Option<Vec<Vec3>> = None;
    println!("| mesh | triangles | overlapping | flipped | degenerate | area ratio p5/median/p95 | stretch median/p95/max | seam edges | uv extent |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (k, (m, _)) in meshes.iter().enumerate() {
        let Some(r) = uv_layout::report(m) else {
            continue;
        };
        println!(
            "| {} | {} | {} | {} | {} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {} | [{:.2}, {:.2}]×[{:.2}, {:.2}] |",
            if m.name.is_empty() { format!("#{k}") } else { m.name.clone() },
            r.triangles, r.overlapping, r.flipped, r.degenerate,
            r.area_ratio_p5, r.area_ratio_median, r.area_ratio_p95,
            r.stretch_median, r.stretch_p95, r.stretch_max,
            r.seam_edges, r.uv_min.x, r.uv_max.x, r.uv_min.y, r.uv_max.y
        );
        let bg: &dyn Fn(Vec2) -> Vec3 = &background;
        let layer = match &img {
            None => uv_layout::draw(m, args.size, Vec3::new(0.9, 0.1, 0.1), bg),
            Some(prev) => {
                let prev = prev.clone();
                let size = args.size;
                uv_layout::draw(m, args.size, Vec3::new(0.9, 0.1, 0.1), &move |q: Vec2| {
                    let x = ((q.x * size as f32) as u32).min(size - 1);
                    let y = (((1.0 - q.y) * size as f32) as u32).min(size - 1);
                    prev[(y * size + x) as usize]
                })
            }
        };
        if layer.is_some() {
            img = layer;
        }
    }
    let pixels = img.unwrap_or_default();
    let frame = tessera::render::Frame {
        width: args.size,
        height: args.size,
        pixels,
    };
    tessera::output::write_frame_with(&frame, &args.output, ColorSpace::Srgb, ctx.clobber)
        .with_context(|| format!("cannot write {}", args.output.display()))?;
    eprintln!("wrote {}", args.output.display());
    Ok(())
}
