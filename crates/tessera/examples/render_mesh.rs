//! Renders a generated mesh: a Blinn-Phong torus under one light, framed automatically,
//! written as a PNG.
//!
//! `cargo run --release -p tessera --example render_mesh -- torus.png`

use std::sync::Arc;
use tessera::math::{Mat4, Vec3, Vec4};
use tessera::scene::{DrawList, Instance, Light, Material, ShadingModel};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "torus.png".into());
    let mesh = tessera::mesh::generate::torus(1.0, 0.35, 96, 48);
    let material = Material {
        model: ShadingModel::BlinnPhong,
        base_color: Vec4::new(0.8, 0.35, 0.2, 1.0),
        specular: Vec3::splat(0.5),
        shininess: 60.0,
        ..Default::default()
    };
    let mut draw = DrawList::default();
    draw.instances.push(Instance::new(
        Arc::new(mesh),
        Arc::new(material),
        Mat4::IDENTITY,
    ));
    draw.lights.push(Light::directional(
        Vec3::new(-0.5, -1.0, -0.6),
        Vec3::ONE,
        1.0,
    ));
    let settings = tessera::render::RenderSettings {
        width: 640,
        height: 400,
        spp: 4,
        ..Default::default()
    };
    let camera = tessera::io::scene::auto_camera(&draw, 640.0 / 400.0);
    let (frame, stats) = tessera::render::render(&draw, &camera, &settings, None)?;
    tessera::output::write_frame(&frame, out.as_ref(), tessera::output::ColorSpace::Srgb)?;
    println!(
        "wrote {out}: {} triangles, {} samples shaded",
        stats.triangles, stats.samples_shaded
    );
    Ok(())
}
