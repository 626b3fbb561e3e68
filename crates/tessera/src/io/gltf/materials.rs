//! glTF materials as tessera's: `pbrMetallicRoughness`, its textures and maps, samplers,
//! `KHR_texture_transform`; images decoded once each.

use super::buffers::{decode_data_uri, percent_decode};
use super::Ctx;
use crate::math::{Mat3, Vec3, Vec4};
use crate::scene::material::{
    Channel, MapSource, MetallicRoughness, NormalMap, NormalSpace, ParamMap,
};
use crate::scene::{Material, ShadingModel, TextureBinding};
use crate::texture::{DownsampleFilter, Filter, MipMap, Sampler, TexCoordFn, Wrap};
use crate::{Error, Result};
use std::path::PathBuf;
use std::sync::Arc;

pub(super) fn wrap(w: gltf::texture::WrappingMode) -> Wrap {
    match w {
        gltf::texture::WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        gltf::texture::WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
        gltf::texture::WrappingMode::Repeat => Wrap::Repeat,
    }
}

/// KHR_texture_transform's matrix T·R·S in glTF UV space, conjugated by the v flip F so that it
/// acts on our coordinates: M = F · (T R S) · F, F(u, v) = (u, 1 − v).
pub(super) fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Mat3 {
    let (s, c) = rotation.sin_cos();
    // Column-major: the spec's rotation matrix rows are (c, s, 0), (−s, c, 0).
    let t = Mat3::from_cols(Vec3::X, Vec3::Y, Vec3::new(offset[0], offset[1], 1.0));
    let r = Mat3::from_cols(Vec3::new(c, -s, 0.0), Vec3::new(s, c, 0.0), Vec3::Z);
    let sc = Mat3::from_diagonal(Vec3::new(scale[0], scale[1], 1.0));
    let f = Mat3::from_cols(Vec3::X, Vec3::new(0.0, -1.0, 0.0), Vec3::new(0.0, 1.0, 1.0));
    f * t * r * sc * f
}

impl<'a> Ctx<'a> {
    pub(super) fn material(&mut self, m: &gltf::Material) -> Result<Material> {
        let pbr = m.pbr_metallic_roughness();
        let mut mat = Material::from_metallic_roughness(
            Vec4::from_array(pbr.base_color_factor()),
            pbr.metallic_factor(),
            pbr.roughness_factor(),
        );
        mat.name = m.name().unwrap_or("").to_string();
        if m.unlit() {
            mat.model = ShadingModel::Unlit;
            mat.metallic_roughness = None;
        }
        if let Some(info) = pbr.base_color_texture() {
            let b = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                true,
            )?;
            mat.base_color_texture = Some(b);
        }
        // §11.4.1–11.4.2 maps as glTF defines them: metalness (B) and roughness (G) per
        // sample, the normal map in the tangent frame with its scale, occlusion (R) with its
        // strength on the ambient term, emission = factor × texture.
        if let Some(info) = pbr.metallic_roughness_texture() {
            let texture = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                false,
            )?;
            if !m.unlit() {
                mat.metallic_roughness = Some(MetallicRoughness {
                    metallic: pbr.metallic_factor(),
                    roughness: pbr.roughness_factor(),
                    texture: Some(texture),
                });
            }
        }
        if let Some(nt) = m.normal_texture() {
            let texture = self.binding(&nt.texture(), nt.tex_coord(), None, false)?;
            mat.normal_map = Some(NormalMap {
                texture,
                space: NormalSpace::Tangent,
                scale: nt.scale(),
            });
        }
        if let Some(ot) = m.occlusion_texture() {
            let texture = self.binding(&ot.texture(), ot.tex_coord(), None, false)?;
            mat.occlusion_map = Some((
                ParamMap {
                    source: MapSource::Texture(texture),
                    channel: Channel::R,
                    invert: false,
                },
                ot.strength(),
            ));
        }
        // KHR_materials_emissive_strength scales the emissive factor past 1.
        mat.emission =
            Vec3::from_array(m.emissive_factor()) * m.emissive_strength().unwrap_or(1.0).max(0.0);
        if let Some(info) = m.emissive_texture() {
            let texture = self.binding(
                &info.texture(),
                info.tex_coord(),
                info.texture_transform(),
                true,
            )?;
            mat.emission_map = Some(ParamMap {
                source: MapSource::Texture(texture),
                channel: Channel::Rgb,
                invert: false,
            });
        }
        Ok(mat)
    }

    /// A binding of texture `tex` through UV set `tex_coord` (KHR_texture_transform applied),
    /// decoded from sRGB for colour data.
    pub(super) fn binding(
        &mut self,
        tex: &gltf::Texture,
        tex_coord: u32,
        transform: Option<gltf::texture::TextureTransform>,
        srgb: bool,
    ) -> Result<TextureBinding> {
        let texture = self.image(tex.source().index(), srgb)?;
        let s = tex.sampler();
        // glTF's minification filter picks ours (its magnification filter is then the level-0
        // lookup of the same family).
        use gltf::texture::{MagFilter, MinFilter};
        let filter = match (s.min_filter(), s.mag_filter()) {
            (Some(MinFilter::Nearest), _) => Filter::Nearest,
            (Some(MinFilter::Linear), _) => Filter::Bilinear,
            (Some(MinFilter::NearestMipmapNearest | MinFilter::LinearMipmapNearest), _) => {
                Filter::NearestLevel
            }
            (None, Some(MagFilter::Nearest)) => Filter::Nearest,
            _ => Filter::Trilinear,
        };
        let mut b = TextureBinding::new(
            texture,
            Sampler {
                filter,
                wrap_u: wrap(s.wrap_s()),
                wrap_v: wrap(s.wrap_t()),
                ..Default::default()
            },
        );
        b.coords = TexCoordFn::Uv(tex_coord as usize);
        if let gltf::image::Source::Uri { uri, .. } = tex.source().source() {
            if !uri.starts_with("data:") {
                b.source = self.path.parent().map(|d| d.join(percent_decode(uri)));
            }
        }
        if let Some(tt) = transform {
            b.transform = texture_transform(tt.offset(), tt.rotation(), tt.scale());
            if let Some(set) = tt.tex_coord() {
                b.coords = TexCoordFn::Uv(set as usize);
            }
        }
        Ok(b)
    }

    /// Decodes image `index`, once per source and colour space: images that name the same
    /// buffer view or URI share one decode (a small file can list one large image many times).
    pub(super) fn image(&mut self, index: usize, srgb: bool) -> Result<Arc<MipMap>> {
        let element = format!("image {index}");
        let doc_img = self.doc_image(index)?;
        let key = match doc_img.source() {
            gltf::image::Source::View { view, .. } => super::ImageSource::View(view.index()),
            gltf::image::Source::Uri { uri, .. } => {
                use std::hash::{Hash, Hasher};
                let mut h = std::collections::hash_map::DefaultHasher::new();
                uri.hash(&mut h);
                super::ImageSource::Uri(uri.len(), h.finish())
            }
        };
        if let Some(t) = self.textures.get(&(key, srgb)) {
            return Ok(t.clone());
        }
        let (bytes, name): (Vec<u8>, PathBuf) = match doc_img.source() {
            gltf::image::Source::View { view, .. } => {
                let data = self.view_bytes(&view, &element)?;
                (data.to_vec(), self.path.to_path_buf())
            }
            gltf::image::Source::Uri { uri, .. } => {
                if uri.starts_with("data:") {
                    (
                        decode_data_uri(uri, self.path, &element, self.limits.max_image_bytes)?,
                        self.path.to_path_buf(),
                    )
                } else {
                    let file = crate::io::refs::resolve(
                        self.path,
                        &element,
                        &percent_decode(uri),
                        self.limits,
                    )?;
                    let bytes = crate::io::read_file(&file, self.limits.max_image_bytes)
                        .map_err(|e| Error::invalid(self.path, &element, e.to_string()))?;
                    (bytes, file)
                }
            }
        };
        let t =
            crate::io::image::decode_texture(&bytes, &name, srgb, self.limits, &mut self.warnings)?;
        let t = Arc::new(
            MipMap::new(t, DownsampleFilter::Box, (Wrap::Repeat, Wrap::Repeat)).compact8_if_exact(),
        );
        self.textures.insert((key, srgb), t.clone());
        Ok(t)
    }

    pub(super) fn doc_image(&self, index: usize) -> Result<gltf::Image<'a>> {
        self.doc
            .images()
            .nth(index)
            .ok_or_else(|| Error::invalid(self.path, format!("image {index}"), "no such image"))
    }
}
