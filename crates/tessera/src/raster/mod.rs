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
pub mod tile;
pub mod vertex;

pub use setup::SetupTri;
pub use vertex::{ClipVertex, NV};

use std::fmt;
use std::str::FromStr;

/// How vertex attributes are interpolated across a triangle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interpolation {
    /// Perspective-correct (§11.2.4): interpolate a/w and 1/w linearly in screen space, divide.
    #[default]
    Perspective,
    /// Plain screen-space barycentric interpolation: wrong under perspective, kept to reproduce
    /// the right half of the text's Figure 11.15.
    Screen,
}

/// Which triangles are discarded before rasterization.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Cull {
    #[default]
    None,
    /// Discard triangles seen from behind (clockwise on screen; glTF's front faces are
    /// counter-clockwise).
    Back,
}

impl fmt::Display for Interpolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Interpolation::Perspective => "perspective",
            Interpolation::Screen => "screen",
        })
    }
}

impl FromStr for Interpolation {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "perspective" | "perspective-correct" => Ok(Interpolation::Perspective),
            "screen" | "affine" | "linear" => Ok(Interpolation::Screen),
            _ => Err(format!(
                "unknown interpolation '{s}' (expected perspective or screen)"
            )),
        }
    }
}

impl fmt::Display for Cull {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Cull::None => "none",
            Cull::Back => "back",
        })
    }
}

impl FromStr for Cull {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "none" | "off" => Ok(Cull::None),
            "back" => Ok(Cull::Back),
            _ => Err(format!("unknown cull mode '{s}' (expected none or back)")),
        }
    }
}
