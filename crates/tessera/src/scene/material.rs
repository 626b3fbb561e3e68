//! Materials: which shading model of §10.2 a surface uses and its parameters.

use crate::math::{Color, Mat3, Vec2, Vec3, Vec4};
use crate::mode::modes;
pub use crate::shading::model::{NormalMode, ShadingModel};
use crate::texture::procedural::ProceduralTexture;
use crate::texture::{CubeMap, Footprint, MipMap, Sampler, Space, TexCoordFn};
use std::sync::Arc;

/// The image data a binding reads.
#[derive(Clone, Debug)]
pub enum TextureImage {
    Flat(Arc<MipMap>),
    Cube(Arc<CubeMap>),
}

/// A texture as a material uses it: which image, how it is sampled, which UV set, and the
/// texture transform M_T (§11.2.3) applied to the coordinates before the lookup.
#[derive(Clone, Debug)]
pub struct TextureBinding {
    pub texture: TextureImage,
    pub sampler: Sampler,
    /// Which texture coordinates: a vertex UV set or a function of the surface point (§11.2).
    pub coords: TexCoordFn,
    /// The space a geometric coordinate function sees the point in.
    pub space: Space,
    /// Homogeneous 2D transform of (u, v, 1), in tessera's UV convention.
    pub transform: Mat3,
    /// The image file the texture was read from (None for embedded and generated images):
    /// what a written MTL refers to.
    pub source: Option<std::path::PathBuf>,
}

impl TextureBinding {
    /// A flat (2D) texture.
    pub fn new(texture: Arc<MipMap>, sampler: Sampler) -> Self {
        Self::with_image(TextureImage::Flat(texture), sampler)
    }

    /// A cubemap, looked up by the direction a [`TexCoordFn::Cube`] function gives.
    pub fn cube(cube: Arc<CubeMap>, sampler: Sampler, frame: crate::math::Mat4) -> Self {
        let mut b = Self::with_image(TextureImage::Cube(cube), sampler);
        b.coords = TexCoordFn::Cube(frame);
        b
    }

    /// The mipmap of a flat texture.
    pub fn flat(&self) -> Option<&MipMap> {
        match &self.texture {
            TextureImage::Flat(m) => Some(m),
            TextureImage::Cube(_) => None,
        }
    }

    fn with_image(texture: TextureImage, sampler: Sampler) -> Self {
        TextureBinding {
            texture,
            sampler,
            coords: TexCoordFn::Uv(0),
            space: Space::Object,
            transform: Mat3::IDENTITY,
            source: None,
        }
    }

    /// Texture coordinates after M_T (with the projective divide if M_T is projective).
    #[inline]
    pub fn transform_uv(&self, uv: Vec2) -> Vec2 {
        self.transform_footprint(uv, &Footprint::default()).0
    }

    /// Coordinates and footprint after M_T: the footprint's axes go through M_T's Jacobian
    /// at the point (its linear part when M_T is affine; the quotient rule when projective).
    #[inline]
    pub fn transform_footprint(&self, uv: Vec2, fp: &Footprint) -> (Vec2, Footprint) {
        if self.transform == Mat3::IDENTITY {
            return (uv, *fp);
        }
        let m = &self.transform;
        let h = *m * Vec3::new(uv.x, uv.y, 1.0);
        let hx = *m * Vec3::new(fp.dx.x, fp.dx.y, 0.0);
        let hy = *m * Vec3::new(fp.dy.x, fp.dy.y, 0.0);
        if h.z == 1.0 && hx.z == 0.0 && hy.z == 0.0 {
            return (
                h.truncate(),
                Footprint {
                    dx: hx.truncate(),
                    dy: hy.truncate(),
                },
            );
        }
        let inv = if h.z != 0.0 { 1.0 / h.z } else { 0.0 };
        let p = h.truncate() * inv;
        let d = |dh: Vec3| (dh.truncate() - p * dh.z) * inv;
        (
            p,
            Footprint {
                dx: d(hx),
                dy: d(hy),
            },
        )
    }
}

/// A procedural texture as a material uses it: evaluated at M·p for the surface point p in
/// `space` (solid, 3D), or at M·(u, v, 0) from the first UV set (2D).
#[derive(Clone, Debug)]
pub struct ProceduralBinding {
    pub texture: ProceduralTexture,
    pub solid: bool,
    pub space: Space,
    pub matrix: crate::math::Mat4,
}

/// Where a mapped parameter's value comes from.
#[derive(Clone, Debug)]
pub enum MapSource {
    Texture(TextureBinding),
    Procedural(ProceduralBinding),
}

modes! {
    /// Which part of a map's RGBA value a parameter reads.
    #[derive(Default)]
    pub enum Channel ("channel") {
        /// The colour (for colour parameters; a scalar parameter reads its mean).
        #[default]
        Rgb = "rgb",
        R = "r" | "red",
        G = "g" | "green",
        B = "b" | "blue",
        A = "a" | "alpha",
        /// Rec. 709 luminance 0.2126 R + 0.7152 G + 0.0722 B.
        Luminance = "luminance" | "l" | "y",
    }
}

/// A material parameter read from a texture or a procedural texture instead of a constant
/// (§11.4.1): the selected channel, optionally inverted (1 − x), as the text's mug takes its
/// roughness from an inverted copy of its diffuse texture.
#[derive(Clone, Debug)]
pub struct ParamMap {
    pub source: MapSource,
    pub channel: Channel,
    pub invert: bool,
}

impl ParamMap {
    /// The selected channel of a raw RGBA value (splatted to all four for a single channel),
    /// inverted if asked.
    #[inline]
    pub fn apply(&self, c: Vec4) -> Vec4 {
        let c = match self.channel {
            Channel::Rgb => c,
            Channel::R => Vec4::splat(c.x),
            Channel::G => Vec4::splat(c.y),
            Channel::B => Vec4::splat(c.z),
            Channel::A => Vec4::splat(c.w),
            Channel::Luminance => Vec4::splat(0.2126 * c.x + 0.7152 * c.y + 0.0722 * c.z),
        };
        if self.invert {
            Vec4::ONE - c
        } else {
            c
        }
    }

    /// A scalar from an applied value: the channel when one was selected (all four equal), the
    /// mean of RGB for a colour.
    #[inline]
    pub fn scalar(c: Vec4) -> f32 {
        (c.x + c.y + c.z) / 3.0
    }
}

/// How a scalar map value v ∈ [0, 1] becomes the Phong exponent p.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum ShininessMapping {
    /// Geometric interpolation p = lo · (hi/lo)^v: equal steps of v are equal ratios of p,
    /// which is how highlight size changes look even.
    Range { lo: f32, hi: f32 },
    /// v is a roughness r (scaled by `factor`), turned into p as
    /// [`Material::from_metallic_roughness`] does (glTF's roughness channel).
    Roughness { factor: f32 },
}

/// glTF's `pbrMetallicRoughness` parameters: metalness and roughness factors, times the blue
/// and green channels of `texture` where there is one, per sample. A material that has them
/// keeps glTF's base colour as its `base_color`; the [`ShadingModel::Pbr`] model reads them as
/// they are, and the other models through [`metallic_roughness_to_phong`].
#[derive(Clone, Debug)]
pub struct MetallicRoughness {
    pub metallic: f32,
    pub roughness: f32,
    pub texture: Option<TextureBinding>,
}

modes! {
    /// Which space a normal map's normals are written in (§11.4.2).
    #[derive(Default)]
    pub enum NormalSpace ("normal space") {
        /// The surface's tangent frame (t, b, n): (0, 0, 1) is the unperturbed normal.
        #[default]
        Tangent = "tangent",
        /// The object's own coordinates, transformed to world space like vertex normals.
        Object = "object",
    }
}

/// A normal map: texel (r, g, b) ∈ [0, 1]³ holds the normal 2·(r, g, b) − 1; `scale` multiplies
/// its x and y before renormalising (glTF `normalTexture.scale`).
#[derive(Clone, Debug)]
pub struct NormalMap {
    pub texture: TextureBinding,
    pub space: NormalSpace,
    pub scale: f32,
}

/// A bump map (§11.4.2): a height field h (a scalar map) over the surface, displacing it by
/// `strength`·h along the normal for shading only: the normal is that of the displaced surface.
#[derive(Clone, Debug)]
pub struct BumpMap {
    pub height: ParamMap,
    /// World (texture maps: per unit of h) displacement of h = 1.
    pub strength: f32,
}

#[derive(Clone, Debug)]
pub struct Material {
    pub name: String,
    pub model: ShadingModel,
    /// Diffuse colour c_r (linear RGB) and alpha; multiplied by the texture and vertex colours.
    pub base_color: Vec4,
    pub base_color_texture: Option<TextureBinding>,
    /// A procedural texture multiplying the diffuse colour (§11.5).
    pub base_color_procedural: Option<ProceduralBinding>,
    /// Specular colour c_p of Eq. 10.9.
    pub specular: Color,
    /// Phong exponent p.
    pub shininess: f32,
    /// Metal: the highlight takes the surface colour (c_p = c_r), as Eq. 10.9's note says.
    pub metal: bool,
    /// Which normal this material is shaded with; None: the frame's setting.
    pub normals: Option<NormalMode>,
    /// Whether the frame's lines (silhouettes, creases, …) are drawn on surfaces of this
    /// material (default true).
    pub lines: bool,
    /// Gooch shading's cool and warm colours c_c and c_w (linear; by default the text's
    /// (0.4, 0.4, 0.7) and (0.8, 0.6, 0.6) as displayed, i.e. sRGB-decoded) and how much of the surface colour c_r joins each:
    /// c_c + α c_r and c_w + β c_r (Gooch et al. 1998; 0 and 0 give the text's plain blend).
    pub cool: Color,
    pub warm: Color,
    pub gooch_alpha: f32,
    pub gooch_beta: f32,
    /// Toon shading's number of diffuse bands (≥ 2).
    pub bands: u32,
    /// Multiplies the highlight colour c_p (§11.4.1).
    pub specular_map: Option<ParamMap>,
    /// Sets the Phong exponent p per sample (§11.4.1).
    pub shininess_map: Option<(ParamMap, ShininessMapping)>,
    /// glTF's metalness and roughness (the base colour is then glTF's, unscaled).
    pub metallic_roughness: Option<MetallicRoughness>,
    /// Ambient occlusion: the ambient term is scaled by 1 + strength·(v − 1).
    pub occlusion_map: Option<(ParamMap, f32)>,
    /// Emitted colour added to the shaded colour, times the emission map if any.
    pub emission: Color,
    pub emission_map: Option<ParamMap>,
    pub normal_map: Option<NormalMap>,
    pub bump_map: Option<BumpMap>,
    /// Mirror reflection of the environment (§11.4.5): c += k_m · env(r), with r the view
    /// vector reflected about the shading normal.
    pub reflectivity: Color,
    /// Glossy environment reflection: the environment prefiltered to this material's exponent
    /// instead of a sharp mirror image (needs an environment).
    pub glossy_reflection: bool,
}

impl Default for Material {
    fn default() -> Self {
        Material {
            name: "default".into(),
            model: ShadingModel::BlinnPhong,
            base_color: Vec4::new(0.8, 0.8, 0.8, 1.0),
            base_color_texture: None,
            base_color_procedural: None,
            specular: Vec3::splat(0.25),
            shininess: 32.0,
            metal: false,
            normals: None,
            lines: true,
            // The text's display colours, decoded to our linear space so that the output
            // (sRGB-encoded) shows them as printed.
            cool: Vec3::new(0.4, 0.4, 0.7).map(crate::math::srgb_to_linear),
            warm: Vec3::new(0.8, 0.6, 0.6).map(crate::math::srgb_to_linear),
            gooch_alpha: 0.0,
            gooch_beta: 0.0,
            bands: 3,
            specular_map: None,
            shininess_map: None,
            metallic_roughness: None,
            occlusion_map: None,
            emission: Color::ZERO,
            emission_map: None,
            normal_map: None,
            bump_map: None,
            reflectivity: Color::ZERO,
            glossy_reflection: false,
        }
    }
}

impl Material {
    /// A glTF `pbrMetallicRoughness` material, shaded with glTF's own BRDF
    /// ([`ShadingModel::Pbr`]). Under the other models it reads as
    /// [`metallic_roughness_to_phong`] maps it; `specular` and `shininess` hold that mapping of
    /// the factors (what a format without metalness, such as MTL, is given).
    pub fn from_metallic_roughness(base: Vec4, metallic: f32, roughness: f32) -> Self {
        let (_, c_p, p) = metallic_roughness_to_phong(base.truncate(), metallic, roughness);
        Material {
            model: ShadingModel::Pbr,
            base_color: base,
            specular: c_p,
            shininess: p,
            metal: metallic >= 0.5,
            metallic_roughness: Some(MetallicRoughness {
                metallic,
                roughness,
                texture: None,
            }),
            ..Default::default()
        }
    }

    /// The diffuse colour the Phong models see for the constant parameters: the base colour,
    /// times 1 − metalness for a metallic-roughness material.
    pub fn diffuse_color(&self) -> Vec4 {
        match &self.metallic_roughness {
            Some(mr) => (self.base_color.truncate() * (1.0 - mr.metallic.clamp(0.0, 1.0)))
                .extend(self.base_color.w),
            None => self.base_color,
        }
    }

    /// Calls `f` on every texture binding the material reads (colour, parameter, normal and
    /// bump maps), as a frame applies its sampler overrides.
    pub fn for_each_binding_mut(&mut self, mut f: impl FnMut(&mut TextureBinding)) {
        let maps = [
            self.specular_map.as_mut(),
            self.shininess_map.as_mut().map(|m| &mut m.0),
            self.occlusion_map.as_mut().map(|m| &mut m.0),
            self.emission_map.as_mut(),
            self.bump_map.as_mut().map(|b| &mut b.height),
        ];
        let from_maps = maps
            .into_iter()
            .flatten()
            .filter_map(|pm| match &mut pm.source {
                MapSource::Texture(tb) => Some(tb),
                MapSource::Procedural(_) => None,
            });
        let direct = [
            self.base_color_texture.as_mut(),
            self.metallic_roughness
                .as_mut()
                .and_then(|m| m.texture.as_mut()),
            self.normal_map.as_mut().map(|m| &mut m.texture),
        ];
        direct
            .into_iter()
            .flatten()
            .chain(from_maps)
            .for_each(&mut f);
    }

    /// The texture bindings read directly (base colour, metallic-roughness, normal map).
    fn direct_bindings(&self) -> [Option<&TextureBinding>; 3] {
        [
            self.base_color_texture.as_ref(),
            self.metallic_roughness
                .as_ref()
                .and_then(|m| m.texture.as_ref()),
            self.normal_map.as_ref().map(|m| &m.texture),
        ]
    }

    /// The parameter maps (specular, shininess, occlusion, emission, bump height).
    fn param_maps(&self) -> [Option<&ParamMap>; 5] {
        [
            self.specular_map.as_ref(),
            self.shininess_map.as_ref().map(|m| &m.0),
            self.occlusion_map.as_ref().map(|m| &m.0),
            self.emission_map.as_ref(),
            self.bump_map.as_ref().map(|b| &b.height),
        ]
    }

    /// Whether shading reads a texture image through a footprint, or bumps the normal: what
    /// needs the screen derivatives of the surface point (procedural textures are evaluated
    /// at the point alone).
    pub fn reads_footprints(&self) -> bool {
        self.direct_bindings().iter().any(Option::is_some)
            || self.bump_map.is_some()
            || self
                .param_maps()
                .into_iter()
                .flatten()
                .any(|pm| matches!(pm.source, MapSource::Texture(_)))
    }

    /// Whether shading reads the vertex texture coordinates of UV set `set` (0 or 1; a
    /// binding's sets past 1 read set 0): through a texture binding, or a 2D procedural.
    pub fn reads_uv_set(&self, set: usize) -> bool {
        let wanted = usize::from(set == 1);
        let binding = |tb: &TextureBinding| matches!(tb.coords, TexCoordFn::Uv(s) if usize::from(s == 1) == wanted);
        let procedural = |pb: &ProceduralBinding| !pb.solid && wanted == 0;
        self.direct_bindings().into_iter().flatten().any(binding)
            || self.base_color_procedural.as_ref().is_some_and(procedural)
            || self
                .param_maps()
                .into_iter()
                .flatten()
                .any(|pm| match &pm.source {
                    MapSource::Texture(tb) => binding(tb),
                    MapSource::Procedural(pb) => procedural(pb),
                })
    }

    /// Whether shading needs the surface's tangent frame (normal or bump maps).
    pub fn needs_tangent_frame(&self) -> bool {
        self.normal_map.is_some() || self.bump_map.is_some()
    }
}

/// The mapping of [`Material::from_metallic_roughness`]: (c_r, c_p, p) from the base colour,
/// metalness and roughness.
#[inline]
pub fn metallic_roughness_to_phong(
    base: Color,
    metallic: f32,
    roughness: f32,
) -> (Color, Color, f32) {
    let m = metallic.clamp(0.0, 1.0);
    (
        base * (1.0 - m),
        Vec3::splat(0.04).lerp(base, m),
        roughness_to_exponent(roughness),
    )
}

/// Roughness r → Phong exponent: α = r², p = 2/α² − 2, clamped to [1, 4096].
#[inline]
pub fn roughness_to_exponent(roughness: f32) -> f32 {
    let alpha = roughness.clamp(0.03, 1.0).powi(2);
    (2.0 / (alpha * alpha) - 2.0).clamp(1.0, 4096.0)
}
