//! The shading models and the normal modes as the scene file and the command line name them.

use crate::mode::modes;

modes! {
    /// The shading models (§10.2, and the Lambertian model it builds on).
    #[derive(Default)]
    pub enum ShadingModel ("shading model") {
        /// The surface colour as it is, no lighting.
        Unlit = "unlit",
        /// Diffuse only: c = c_r (c_a + Σ c_l max(0, n·l)).
        Lambert = "lambert" | "diffuse",
        /// Lambert plus the Phong highlight with the reflected vector r (Eqs. 10.5–10.6).
        Phong = "phong",
        /// Lambert plus the Blinn-Phong highlight with the half vector h (Eqs. 10.7–10.9).
        #[default]
        BlinnPhong = "blinn-phong" | "blinnphong" | "blinn",
        /// Cool-to-warm (Gooch) shading (§10.3.2): k_w = (1 + n·l)/2, c = k_w c_w + (1 − k_w) c_c.
        Gooch = "gooch" | "cool-to-warm",
        /// Cel (toon) shading: the diffuse factor n·l quantised to `bands` levels and a hard-edged
        /// Blinn-Phong highlight.
        Toon = "toon" | "cel",
        /// glTF 2.0's metallic-roughness BRDF (its Appendix B; [`crate::shading::pbr`]): a
        /// Lambertian and a GGX lobe mixed by Schlick's Fresnel and by metalness, lit by the
        /// lights, the ambient term and the environment (split-sum image-based light).
        Pbr = "pbr" | "metallic-roughness" | "gltf",
    }
}

modes! {
    /// Which normal the shading models see (§10.2.2).
    #[derive(Default)]
    pub enum NormalMode ("normal mode") {
        /// Phong normal interpolation: Eq. 10.11's interpolated vertex normal, renormalised, and
        /// the lighting evaluated per sample.
        #[default]
        Phong = "phong" | "smooth" | "per-pixel",
        /// Gouraud: lighting evaluated at the vertices and its terms interpolated.
        Gouraud = "gouraud" | "per-vertex",
        /// The triangle's own plane normal: faceted.
        Flat = "flat" | "faceted",
    }
}
