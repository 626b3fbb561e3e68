//! The words the scene file uses for kinds of things whose values carry parameters (a light's
//! cone, a texture function's matrix): each a mode, so every such word is parsed by the one
//! parser of [`crate::mode`], and a misspelling is answered with the valid names.

use crate::mode::modes;

modes! {
    /// `[[light]] type`.
    pub(super) enum LightType ("light type") {
        Directional = "directional" | "sun",
        Point = "point",
        Spot = "spot",
    }
}

modes! {
    /// `[camera] projection`.
    pub(super) enum ProjectionKind ("projection") {
        Perspective = "perspective",
        Orthographic = "orthographic",
    }
}

modes! {
    /// A texture's `coords`: its coordinate function (§11.2).
    pub(super) enum Coords ("coords") {
        Uv = "uv",
        Planar = "planar",
        Projective = "projective",
        Spherical = "spherical",
        Cylindrical = "cylindrical",
        Cube = "cube",
    }
}

modes! {
    /// A texture's `builtin` image.
    pub(super) enum Builtin ("builtin") {
        /// The text's numbered test image (Figure 11.4's orientation check).
        TestImage = "test-image",
        Checker = "checker" | "checkerboard",
        Tiles = "tiles",
        Sky = "sky",
        /// A known height field and its exact normals (the normal and bump map tests).
        BumpsHeight = "bumps-height",
        BumpsNormal = "bumps-normal",
        /// The six-coloured test cube (cube textures only).
        TestCube = "test-cube",
    }
}

modes! {
    /// A procedural texture's `type` (§11.5).
    pub(super) enum ProceduralKind ("procedural type") {
        StripesSine = "stripes-sine",
        Stripes = "stripes",
        StripesSmooth = "stripes-smooth",
        Noise = "noise",
        Turbulence = "turbulence",
        Marble = "marble",
    }
}

modes! {
    /// A procedural texture's `noise`.
    pub(super) enum NoiseKind ("noise") {
        /// Perlin's 2002 improved noise.
        Improved = "improved" | "perlin",
        /// The text's solid noise (random unit gradients, §11.5.3).
        Solid = "solid" | "text",
    }
}

modes! {
    /// How `type = "noise"` maps a noise value to a colour weight.
    pub(super) enum MappingKind ("noise mapping") {
        Abs = "abs",
        Scaled = "scaled",
    }
}

modes! {
    /// A procedural texture's `dimension`: evaluated at the 3D point or at (u, v).
    pub(super) enum Dimension ("dimension") {
        Solid = "3d" | "solid",
        Flat = "2d" | "uv",
    }
}

modes! {
    /// A shadow's `fit`.
    pub(super) enum FitKind ("shadow fit") {
        Scene = "scene",
        View = "view",
        Explicit = "explicit",
    }
}
