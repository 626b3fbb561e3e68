//! A texture filtering comparison (§11.3): one checkerboard (squares 8 texels wide) read at
//! a point through a pixel footprint one texel wide and more and more texels long, as the
//! floor of Figure 11.3 stretches toward the horizon, with each filter. Nearest and bilinear
//! read level 0 only, so however long the footprint they return the square under its centre;
//! trilinear, anisotropic and EWA filtering average what the footprint covers and reach the
//! checker's mean, 0.5, once it spans a pair of squares. (How sharp each stays across the
//! footprint's short axis is the grazing-plane study's subject: `tessera figure
//! grazing-plane`, docs/filters.md.)
//!
//! `cargo run --release -p tessera --example filter_comparison`

use tessera::math::{Vec2, Vec4};
use tessera::texture::{DownsampleFilter, Filter, Footprint, MipMap, Sampler, Wrap};

fn main() {
    let checker = tessera::texture::test_image::checkerboard(512, 64, Vec4::ONE, Vec4::ZERO);
    let mip = MipMap::new(checker, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat));
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Anisotropic,
        Filter::Ewa,
    ];
    print!("{:>22}", "footprint (texels)");
    for f in filters {
        print!("{:>10}", f.name());
    }
    println!();
    // A footprint 1 texel across and `stretch` texels along v, at a point inside a square.
    for stretch in [1.0f32, 4.0, 16.0, 64.0, 256.0] {
        let fp = Footprint {
            dx: Vec2::new(1.0 / 512.0, 0.0),
            dy: Vec2::new(0.0, stretch / 512.0),
        };
        print!("{:>22}", format!("1 × {stretch}"));
        for f in filters {
            let mut s = Sampler::new(f, Wrap::Repeat);
            s.max_aniso = 16.0;
            let v = s.sample(&mip, Vec2::new(0.3017, 0.4561), &fp).x;
            print!("{v:>10.3}");
        }
        println!();
    }
    println!("(the checker's mean is 0.5; a footprint of one texel sees one square's value)");
}
