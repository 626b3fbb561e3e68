//! The rasterization pipeline: vertex stage ([`vertex`]), homogeneous clipping ([`clip`]),
//! triangle setup in fixed point with the top-left rule ([`setup`]), and binned, tiled
//! visibility with a depth test ([`tile`]). Shading happens afterwards, once per visible sample
//! (a visibility buffer), in [`crate::render`].
//!
//! Screen space here is *sample* space: an image of W×H pixels rendered with an N×N sample grid
//! has (W·N)×(H·N) samples, sample (x, y) centred at (x + ½, y + ½), y growing downward (row 0 is
//! the top of the image, as in image files).

pub mod clip;
pub mod lines;
pub mod setup;
pub mod setup_lanes;
pub mod tile;
pub mod vertex;
pub mod vertex_pool;

pub use setup::SetupTri;
pub use vertex::{ClipVertex, NV};
pub use vertex_pool::{PoolVertex, VertexPool, Width};

use crate::mode::modes;

modes! {
    /// How vertex attributes are interpolated across a triangle.
    #[derive(Default)]
    pub enum Interpolation ("interpolation") {
        /// Perspective-correct (§11.2.4): interpolate a/w and 1/w linearly in screen space, divide.
        #[default]
        Perspective = "perspective" | "perspective-correct",
        /// Plain screen-space barycentric interpolation: wrong under perspective, kept to reproduce
        /// the right half of the text's Figure 11.15.
        Screen = "screen" | "affine" | "linear",
    }
}

modes! {
    /// Which triangles are discarded before rasterization.
    #[derive(Default)]
    pub enum Cull ("cull mode") {
        #[default]
        None = "none" | "off",
        /// Discard triangles seen from behind (clockwise on screen; glTF's front faces are
        /// counter-clockwise).
        Back = "back",
    }
}
