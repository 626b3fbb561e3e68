//! tessera: a CPU renderer and graphics library.
//!
//! The modules follow the data through a frame (see docs/ARCHITECTURE.md):
//! [`math`] → [`mesh`] → [`scene`] (graph, camera, lights, materials; [`io`] loads files into it)
//! → [`raster`] (vertex stage, clipping, setup, rasterization, depth) → [`texture`] and
//! [`shading`] (per sample) → [`render`] (the frame) → [`output`] (PNG / EXR, written atomically).
//!
//! Conventions, stated once: right-handed world, +Y up, cameras look down −Z (glTF 2.0).
//! Texture space: u to the right, v up, (0, 0) at the bottom-left of the image (the text's
//! Figure 11.4); glTF's top-left UV origin is converted on load. Depth: [near, far] maps to
//! [0, 1], smaller is nearer. Colours are linear inside; sRGB is decoded on input for colour
//! textures and encoded on output for 8-bit files.
//!
//! # Example
//!
//! Render the built-in demo scene small and look at a pixel:
//!
//! ```
//! let mut scene = tessera::demo::demo_scene()?;
//! scene.settings.width = 96;
//! scene.settings.height = 54;
//! let (frame, stats) = tessera::render::render(&scene.draw, &scene.camera, &scene.settings, None)?;
//! assert_eq!(frame.pixels.len(), 96 * 54);
//! assert!(stats.triangles > 0 && stats.samples_shaded > 0);
//! // The top-left corner sees the sky: the scene's background colour.
//! assert_eq!(frame.pixel(0, 0), scene.settings.background);
//! // tessera::output::write_frame(&frame, "demo.png".as_ref(), scene.color_space)?;
//! # Ok::<(), tessera::Error>(())
//! ```

// No unwrap, expect or panic outside tests: input reaches almost everything here, and bad
// input must come back as an `Error`. `cargo clippy` enforces it.
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::todo,
        clippy::unimplemented
    )
)]
// `!(x > 0.0)` is how this code says "x is positive, and not NaN": the negated comparison is
// the point, not a readability slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod accel;
pub mod demo;
pub mod error;
pub mod figures;
pub mod io;
pub mod isa;
pub mod lanes;
pub mod math;
pub mod mesh;
pub mod mode;
pub mod output;
pub mod raster;
pub mod raytrace;
pub mod render;
pub mod scene;
pub mod shading;
#[cfg(test)]
mod test_rng;
pub mod texture;

pub use error::{Error, Result};

/// The README's library example, compiled and run with the doctests so that it stays true.
#[cfg(doctest)]
#[doc = include_str!("../../../README.md")]
pub struct ReadmeDoctests;
