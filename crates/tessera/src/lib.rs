//! tessera: a CPU renderer and graphics library.
//!
//! The modules follow the data through a frame (see the README's ARCHITECTURE section):
//! [`math`] → [`mesh`] → [`scene`] (graph, camera, lights, materials; [`io`] loads files into it)
//! → [`raster`] (vertex stage, clipping, setup, rasterization, depth) → [`texture`] and
//! [`shading`] (per sample) → [`render`] (the frame) → [`output`] (PNG / EXR, written atomically).
//!
//! Conventions, stated once: right-handed world, +Y up, cameras look down −Z (glTF 2.0).
//! Texture space: u to the right, v up, (0, 0) at the bottom-left of the image (the text's
//! Figure 11.4); glTF's top-left UV origin is converted on load. Depth: [near, far] maps to
//! [0, 1], smaller is nearer. Colours are linear inside; sRGB is decoded on input for colour
//! textures and encoded on output for 8-bit files.

pub mod demo;
pub mod error;
pub mod io;
pub mod math;
pub mod mesh;
pub mod output;
pub mod raster;
pub mod render;
pub mod scene;
pub mod shading;
pub mod texture;

pub use error::{Error, Result};
