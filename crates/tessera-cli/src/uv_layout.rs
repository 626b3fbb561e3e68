//! `tessera uv-layout`: a mesh's triangles drawn in texture space, and the layout's quality.

use crate::Ctx;
use anyhow::{bail, Context, Result};
use clap::{Args, ValueEnum};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use tessera::math::{Vec2, Vec3};
use tessera::mesh::uv_layout::{LayoutCanvas, LayoutReport};
use tessera::mesh::Mesh;
use tessera::output::ColorSpace;
use tessera::scene::Material;

#[derive(Args)]
pub(crate) struct UvLayoutArgs {
    /// A model file (.gltf, .glb, .obj, .ply, .off, .stl).
    mesh: PathBuf,
    /// Output image (.png, .jpg or .exr). A model with several materials gets one image per
    /// material, named after this one and the material (layout-wood.png, …).
    #[arg(short, long, default_value = "layout.png", value_parser = crate::args::image_output)]
    pub(crate) output: PathBuf,
    /// Side of the image in pixels. It shows texture space [0, 1]² (outlined in blue), widened
    /// to the whole layout when that leaves the square (the texture repeats there as its wrap
    /// mode says).
    #[arg(long, default_value_t = 1024, value_parser = clap::value_parser!(u32).range(1..=8192))]
    size: u32,
    /// Replace the model's UVs by a coordinate function first: spherical or cylindrical
    /// (about the model's bounding-box centre, pole along +y), or planar (x, y).
    #[arg(long)]
    uv: Option<CoordFn>,
    /// With --uv: weld vertices closer than this first, so the seam is a real one.
    #[arg(long, value_parser = crate::args::non_negative)]
    weld: Option<f32>,
    /// With --uv: "fixed" duplicates vertices along the seam, "broken" does not.
    #[arg(long, default_value = "fixed")]
    seams: Seams,
    /// Print one JSON object (each material's report and the images written) instead of the
    /// table.
    #[arg(long)]
    json: bool,
}

impl UvLayoutArgs {
    /// The model's own UVs, drawn `size` pixels square.
    fn for_figure(mesh: &Path, size: u32) -> UvLayoutArgs {
        UvLayoutArgs {
            mesh: mesh.to_path_buf(),
            output: PathBuf::from("layout.png"),
            size,
            uv: None,
            weld: None,
            seams: Seams::Fixed,
            json: false,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum CoordFn {
    Spherical,
    Cylindrical,
    Planar,
}

#[derive(Clone, Copy, ValueEnum)]
enum Seams {
    Fixed,
    Broken,
}

/// Edges, and the fills of problem triangles.
const EDGE: Vec3 = Vec3::new(0.9, 0.1, 0.1);
const OVERLAP: Vec3 = Vec3::new(1.0, 0.55, 0.0);
const FLIPPED: Vec3 = Vec3::new(0.85, 0.0, 0.85);
const UNIT_SQUARE: Vec3 = Vec3::new(0.1, 0.3, 1.0);

/// The model's meshes, with UVs assigned by `--uv` if asked.
fn meshes(args: &UvLayoutArgs, ctx: &Ctx) -> Result<Vec<(Mesh, Arc<Material>)>> {
    use tessera::math::Mat4;
    use tessera::mesh::{uv, weld};
    use tessera::texture::TexCoordFn;
    let loaded = tessera::io::load_model(&args.mesh, &ctx.limits)?;
    let dl = loaded.scene.flatten()?;
    let bounds = dl.bounds();
    let mut out = Vec::new();
    for inst in &dl.instances {
        let mut m = (*inst.mesh).clone();
        if let Some(kind) = args.uv {
            if let Some(eps) = args.weld {
                m = weld::weld_positions(&m, eps).0;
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
            let f = match kind {
                CoordFn::Spherical => TexCoordFn::Spherical(frame),
                CoordFn::Cylindrical => TexCoordFn::Cylindrical(frame),
                CoordFn::Planar => TexCoordFn::Planar(
                    Mat4::from_translation(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(0.5))
                        * Mat4::from_scale(Vec3::splat(1.0 / r))
                        * Mat4::from_translation(-c),
                ),
            };
            uv::assign_uvs(&mut m, &f, matches!(args.seams, Seams::Fixed));
        }
        out.push((m, inst.material.clone()));
    }
    if out.iter().all(|(m, _)| m.uvs.is_empty()) {
        bail!(
            "{}: has no texture coordinates (use --uv to assign some)",
            args.mesh.display()
        );
    }
    Ok(out)
}

/// One material's part of the model: its meshes with UVs, and their reports.
struct Part<'a> {
    material: &'a Arc<Material>,
    meshes: Vec<(usize, &'a Mesh, LayoutReport)>,
}

/// The image path for part `k` of `n` named `name`: the output itself when there is one part.
fn image_path(out: &Path, name: &str, n: usize, taken: &mut Vec<PathBuf>) -> PathBuf {
    if n == 1 {
        return out.to_path_buf();
    }
    let stem = out
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "layout".into());
    let ext = out
        .extension()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "png".into());
    let clean: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let clean = if clean.is_empty() {
        "material".into()
    } else {
        clean
    };
    let mut p = out.with_file_name(format!("{stem}-{clean}.{ext}"));
    let mut k = 2;
    while taken.contains(&p) {
        p = out.with_file_name(format!("{stem}-{clean}-{k}.{ext}"));
        k += 1;
    }
    taken.push(p.clone());
    p
}

/// Draws one part: its texture (or a grid) under the window, dimmed outside [0, 1]², the
/// unit square's outline, overlapping and flipped triangles filled, and every edge.
fn draw(part: &Part, size: u32) -> LayoutCanvas {
    let (lo, hi) = part.meshes.iter().fold(
        (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
        |(lo, hi), (_, _, r)| (lo.min(r.uv_min), hi.max(r.uv_max)),
    );
    let window = if lo.is_finite() {
        LayoutCanvas::window(lo, hi)
    } else {
        (Vec2::ZERO, 1.0)
    };
    let tex = part
        .material
        .base_color_texture
        .as_ref()
        .and_then(|b| b.flat().map(|m| (m.base().clone(), b.sampler)));
    let background = move |q: Vec2| -> Vec3 {
        let c = match &tex {
            Some((t, s)) => s.bilinear(t, q, &mut ()).truncate() * 0.6 + Vec3::splat(0.2),
            None => {
                let g = ((q * 10.0).fract() - Vec2::splat(0.5)).abs().max_element() > 0.48;
                Vec3::splat(if g { 0.55 } else { 0.8 })
            }
        };
        let inside = q.cmpge(Vec2::ZERO).all() && q.cmple(Vec2::ONE).all();
        if inside {
            c
        } else {
            c * 0.6
        }
    };
    let mut canvas = LayoutCanvas::new(size, window, &background);
    for (_, m, r) in &part.meshes {
        canvas.fill_faces(m, &r.overlapping_faces, OVERLAP, 0.45);
        canvas.fill_faces(m, &r.flipped_faces, FLIPPED, 0.6);
    }
    for (_, m, _) in &part.meshes {
        canvas.edges(m, EDGE);
    }
    // The unit square on top, so that edges along it do not hide it.
    if window != (Vec2::ZERO, 1.0) {
        for (a, b) in [
            (Vec2::ZERO, Vec2::X),
            (Vec2::X, Vec2::ONE),
            (Vec2::ONE, Vec2::Y),
            (Vec2::Y, Vec2::ZERO),
        ] {
            canvas.line(a, b, UNIT_SQUARE);
        }
    }
    canvas
}

/// `uv-layout`'s picture of a model's first material part, `size` pixels square, for
/// figures.
pub(crate) fn layout_picture(path: &Path, ctx: &Ctx, size: u32) -> Result<tessera::render::Frame> {
    let args = UvLayoutArgs::for_figure(path, size);
    let meshes = meshes(&args, ctx)?;
    let Some((m, mat)) = meshes.iter().find(|(m, _)| !m.uvs.is_empty()) else {
        bail!("{}: has no texture coordinates", path.display());
    };
    let Some(r) = tessera::mesh::uv_layout::report(m) else {
        bail!(
            "{}: has no triangles with texture coordinates",
            path.display()
        );
    };
    let part = Part {
        material: mat,
        meshes: vec![(0, m, r)],
    };
    let canvas = draw(&part, size);
    Ok(tessera::render::Frame {
        width: canvas.size,
        height: canvas.size,
        pixels: canvas.pixels,
    })
}

pub(crate) fn uv_layout(args: UvLayoutArgs, ctx: &Ctx) -> Result<()> {
    let meshes = meshes(&args, ctx)?;
    // Parts by material (the same material, by identity), in the file's order.
    let mut parts: Vec<Part> = Vec::new();
    for (k, (m, mat)) in meshes.iter().enumerate() {
        let Some(r) = tessera::mesh::uv_layout::report(m) else {
            continue;
        };
        match parts.iter_mut().find(|p| Arc::ptr_eq(p.material, mat)) {
            Some(p) => p.meshes.push((k, m, r)),
            None => parts.push(Part {
                material: mat,
                meshes: vec![(k, m, r)],
            }),
        }
    }
    let mut taken = Vec::new();
    let paths: Vec<PathBuf> = parts
        .iter()
        .map(|p| image_path(&args.output, &p.material.name, parts.len(), &mut taken))
        .collect();
    if ctx.clobber == tessera::output::Clobber::Refuse {
        for p in &paths {
            tessera::output::refuse_existing(p)?;
        }
    }
    for (part, path) in parts.iter().zip(&paths) {
        let canvas = draw(part, args.size);
        let frame = tessera::render::Frame {
            width: canvas.size,
            height: canvas.size,
            pixels: canvas.pixels,
        };
        tessera::output::write_frame_with(&frame, path, ColorSpace::Srgb, ctx.clobber)
            .context("cannot write")?;
    }
    let name = |k: usize, m: &Mesh| {
        if m.name.is_empty() {
            format!("#{k}")
        } else {
            m.name.clone()
        }
    };
    if args.json {
        let mut list = Vec::new();
        for (part, path) in parts.iter().zip(&paths) {
            for (k, m, r) in &part.meshes {
                list.push(serde_json::json!({
                    "mesh": name(*k, m),
                    "material": part.material.name,
                    "image": path.display().to_string(),
                    "triangles": r.triangles,
                    "overlapping": r.overlapping,
                    "flipped": r.flipped,
                    "degenerate": r.degenerate,
                    "area_ratio": {"p5": r.area_ratio_p5, "median": r.area_ratio_median, "p95": r.area_ratio_p95},
                    "stretch": {"median": r.stretch_median, "p95": r.stretch_p95, "max": r.stretch_max},
                    "seam_edges": r.seam_edges,
                    "uv_min": [r.uv_min.x, r.uv_min.y],
                    "uv_max": [r.uv_max.x, r.uv_max.y],
                }));
            }
        }
        let j = serde_json::json!({
            "path": args.mesh.display().to_string(),
            "meshes": list,
            "images": paths.iter().map(|p| p.display().to_string()).collect::<Vec<_>>(),
        });
        println!("{}", serde_json::to_string_pretty(&j)?);
    } else {
        println!("| mesh | material | triangles | overlapping | flipped | degenerate | area ratio p5/median/p95 | stretch median/p95/max | seam edges | uv extent |");
        println!("|---|---|---|---|---|---|---|---|---|---|");
        for part in &parts {
            for (k, m, r) in &part.meshes {
                println!(
                    "| {} | {} | {} | {} | {} | {} | {:.2} / {:.2} / {:.2} | {:.2} / {:.2} / {:.2} | {} | [{:.2}, {:.2}]×[{:.2}, {:.2}] |",
                    name(*k, m), part.material.name,
                    r.triangles, r.overlapping, r.flipped, r.degenerate,
                    r.area_ratio_p5, r.area_ratio_median, r.area_ratio_p95,
                    r.stretch_median, r.stretch_p95, r.stretch_max,
                    r.seam_edges, r.uv_min.x, r.uv_max.x, r.uv_min.y, r.uv_max.y
                );
            }
        }
    }
    for p in &paths {
        eprintln!(
            "wrote {} (edges red, overlapping triangles orange, flipped magenta)",
            p.display()
        );
    }
    Ok(())
}
