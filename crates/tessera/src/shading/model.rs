//! The shading models and the normal modes as the scene file and the command line name them.

use std::fmt;
use std::str::FromStr;

/// The shading models (§10.2, and the Lambertian model it builds on).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ShadingModel {
    /// The surface colour as it is, no lighting.
    Unlit,
    /// Diffuse only: c = c_r (c_a + Σ c_l max(0, n·l)).
    Lambert,
    /// Lambert plus the Phong highlight with the reflected vector r (Eqs. 10.5–10.6).
    Phong,
    /// Lambert plus the Blinn-Phong highlight with the half vector h (Eqs. 10.7–10.9).
    #[default]
    BlinnPhong,
    /// Cool-to-warm (Gooch) shading (§10.3.2): k_w = (1 + n·l)/2, c = k_w c_w + (1 − k_w) c_c.
    Gooch,
    /// Cel (toon) shading: the diffuse factor n·l quantised to `bands` levels and a hard-edged
    /// Blinn-Phong highlight.
    Toon,
}

impl fmt::Display for ShadingModel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            ShadingModel::Unlit => "unlit",
            ShadingModel::Lambert => "lambert",
            ShadingModel::Phong => "phong",
            ShadingModel::BlinnPhong => "blinn-phong",
            ShadingModel::Gooch => "gooch",
            ShadingModel::Toon => "toon",
        })
    }
}

impl FromStr for ShadingModel {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().replace('_', "-").as_str() {
            "unlit" => Ok(ShadingModel::Unlit),
            "lambert" | "diffuse" => Ok(ShadingModel::Lambert),
            "phong" => Ok(ShadingModel::Phong),
            "blinn-phong" | "blinnphong" | "blinn" => Ok(ShadingModel::BlinnPhong),
            "gooch" | "cool-to-warm" => Ok(ShadingModel::Gooch),
            "toon" | "cel" => Ok(ShadingModel::Toon),
            _ => Err(format!(
                "unknown shading model '{s}' (expected unlit, lambert, phong, blinn-phong, gooch or toon)"
            )),
        }
    }
}

/// Which normal the shading models see (§10.2.2).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum NormalMode {
    /// Phong normal interpolation: Eq. 10.11's interpolated vertex normal, renormalised, and
    /// the lighting evaluated per sample.
    #[default]
    Phong,
    /// Gouraud: lighting evaluated at the vertices and its terms interpolated.
    Gouraud,
    /// The triangle's own plane normal: faceted.
    Flat,
}

impl fmt::Display for NormalMode {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            NormalMode::Phong => "phong",
            NormalMode::Gouraud => "gouraud",
            NormalMode::Flat => "flat",
        })
    }
}

impl FromStr for NormalMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "phong" | "smooth" | "per-pixel" => Ok(NormalMode::Phong),
            "gouraud" | "per-vertex" => Ok(NormalMode::Gouraud),
            "flat" | "faceted" => Ok(NormalMode::Flat),
            _ => Err(format!(
                "unknown normal mode '{s}' (expected phong, gouraud or flat)"
            )),
        }
    }
}
