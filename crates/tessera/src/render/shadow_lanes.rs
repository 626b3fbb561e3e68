//! Shadow-map lookups (§11.4.4) for eight points at a time: [`ShadowMap::visibility`]'s
//! projection, bias and box percentage-closer filter written lane by lane, the same float
//! operations in the same order, so each lane is bit for bit the scalar answer (a test checks
//! it). Cube maps (point lights) and the Poisson kernel take the scalar function per lane.

use super::shadow::{Pcf, ShadowMap};
use crate::math::Vec3;
use crate::texture::lanes::{gather_u32, hardware_gather, LANES};
use wide::{f32x8, i32x8};

/// Eight points (or vectors) as x, y and z lanes.
pub(crate) type P8 = [f32x8; 3];

impl ShadowMap {
    /// [`ShadowMap::visibility`] of each lane's point `p` with its geometric normal `n` and
    /// the unit vector toward the light `l`.
    pub(crate) fn visibility_lanes(&self, p: &P8, n: &P8, l: &P8) -> f32x8 {
        self.visibility_lanes_with(p, n, l, hardware_gather())
    }

    /// [`ShadowMap::visibility_lanes`], the depths read with the gather instruction or not.
    fn visibility_lanes_with(&self, p: &P8, n: &P8, l: &P8, hw: bool) -> f32x8 {
        let st = &self.settings;
        let (face, k) = match (self.cube_center, self.faces.first(), st.pcf) {
            (None, Some(face), Pcf::Box(k)) => (face, k),
            _ => return self.visibility_each(p, n, l),
        };
        let sp = f32x8::splat;
        let (one, zero) = (sp(1.0), sp(0.0));
        // Glam's Mat4 × Vec4 with w = 1: ((x·a + y·b) + z·c) + d per row (d·1 is d).
        let m = &face.view_proj;
        let row = |c: usize| {
            let (a, b, cz, d) = (m.x_axis[c], m.y_axis[c], m.z_axis[c], m.w_axis[c]);
            p[0] * sp(a) + p[1] * sp(b) + p[2] * sp(cz) + sp(d)
        };
        let (cx, cy, cz, cw) = (row(0), row(1), row(2), row(3));
        let (nx, ny, nz) = (cx / cw, cy / cw, cz / cw);
        // Behind the light, outside the map or beyond its far plane: lit.
        let inside = nx.simd_ge(sp(-1.0))
            & nx.simd_le(one)
            & ny.simd_ge(sp(-1.0))
            & ny.simd_le(one)
            & nz.simd_le(one);
        let lit_anyway = cw.simd_le(zero) | !inside;
        let v = &face.view;
        let d = -(p[0] * sp(v.x_axis.z)
            + p[1] * sp(v.y_axis.z)
            + p[2] * sp(v.z_axis.z)
            + sp(v.w_axis.z));
        let texel = if face.perspective {
            sp(face.texel) * d
        } else {
            sp(face.texel)
        };
        let reach = (k / 2) as f32;
        let eps = if st.slope_bias == 0.0 {
            // The scalar's tan θ is 0: the slope term adds (s·t·0)·(1 + r), an exact zero.
            let base = match st.bias {
                Some(b) => sp(b),
                None => texel,
            };
            base + sp(st.slope_bias) * texel * zero * sp(1.0 + reach)
        } else {
            let (t, la, na) = (
                texel.to_array(),
                l.map(|c| c.to_array()),
                n.map(|c| c.to_array()),
            );
            let mut e = [0f32; LANES];
            for i in 0..LANES {
                let li = Vec3::new(la[0][i], la[1][i], la[2][i]);
                let ni = Vec3::new(na[0][i], na[1][i], na[2][i]);
                let cos_t = ni.dot(li).abs().clamp(1e-4, 1.0);
                let tan_t = ((1.0 - cos_t * cos_t).sqrt() / cos_t).min(10.0);
                e[i] = st.bias.unwrap_or(t[i]) + st.slope_bias * t[i] * tan_t * (1.0 + reach);
            }
            f32x8::from(e)
        };
        let res = face.resolution as f32;
        let sx = (nx + one) * sp(0.5) * sp(res);
        let sy = (one - ny) * sp(0.5) * sp(res);
        // Inside the map the sample coordinates are finite and within [0, res]; lanes that
        // are not (lit anyway) still read clamped, in-bounds texels.
        let last = i32x8::splat(face.resolution as i32 - 1);
        let izero = i32x8::splat(0);
        let (cxi, cyi) = (sx.floor().trunc_int(), sy.floor().trunc_int());
        let h = (k / 2) as i32;
        let reference = d - eps;
        let res_i = i32x8::splat(face.resolution as i32);
        // The depths as bits, read by the texture lanes' gather (indices in range: clamped).
        let depth: &[u32] = bytemuck::cast_slice(&face.depth);
        let mut lit = zero;
        for oy in -h..=h {
            let iy = (cyi + i32x8::splat(oy)).max(izero).min(last);
            let row_start = iy * res_i;
            for ox in -h..=h {
                let ix = (cxi + i32x8::splat(ox)).max(izero).min(last);
                let bits = gather_u32(depth, row_start + ix, hw);
                let stored = f32x8::from_bits(bits.cast_unsigned());
                // Lit where d − ε ≤ the stored depth (an empty texel, +∞, is lit).
                lit += reference.simd_le(stored).select(one, zero);
            }
        }
        lit_anyway.select(one, lit / sp((k * k) as f32))
    }

    /// The scalar lookup lane by lane.
    fn visibility_each(&self, p: &P8, n: &P8, l: &P8) -> f32x8 {
        let lane = |v: &P8, i: usize| {
            Vec3::new(v[0].as_array()[i], v[1].as_array()[i], v[2].as_array()[i])
        };
        f32x8::from(std::array::from_fn::<f32, LANES, _>(|i| {
            self.visibility(lane(p, i), lane(n, i), lane(l, i))
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Shadow maps of every kind over a small scene: an orthographic sun with a slope bias,
    /// a perspective spot light with box 5 and a constant bias, a point light (cube), and a
    /// sun with the Poisson kernel.
    const SCENE: &str = r#"
[[light]]
type = "directional"
direction = [0.4, -1.0, -0.35]
shadow = { resolution = 128, pcf = 3, fit = "scene" }

[[light]]
type = "spot"
position = [2.0, 4.0, 2.0]
direction = [-0.4, -1.0, -0.4]
outer_cone_deg = 40
shadow = { resolution = 96, bias = 0.02, slope_bias = 0.0, pcf = 5 }

[[light]]
type = "point"
position = [-1.5, 3.0, 1.0]
shadow = { resolution = 64 }

[[light]]
type = "directional"
direction = [-0.3, -1.0, 0.2]
shadow = { resolution = 128, pcf = "poisson" }

[[material]]
name = "m"
model = "lambert"

[[object]]
shape = "bumpy_sphere"
slices = 32
stacks = 16
translate = [0, 1.2, 0]
material = "m"

[[object]]
shape = "quad"
half = 4.0
material = "m"
"#;

    #[test]
    fn lanes_match_the_scalar_lookup_bit_for_bit() {
        let d = crate::io::scene::parse_scene(
            SCENE,
            std::path::Path::new("shadows.toml"),
            std::path::Path::new("."),
            &Default::default(),
        )
        .unwrap();
        let maps = super::super::shadow::render_shadow_maps(&d.draw, None, None).unwrap();
        assert_eq!(maps.iter().flatten().count(), 4);
        let mut x = 0x9e3779b9u32;
        let mut rnd = move || {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            x as f32 / u32::MAX as f32
        };
        let (mut shadowed, mut partial) = (0, 0);
        for (k, map) in maps.iter().enumerate() {
            let map = map.as_ref().unwrap();
            for _ in 0..300 {
                let mut p = [[0f32; LANES]; 3];
                let mut l = [[0f32; LANES]; 3];
                let mut nv = [[0f32; LANES]; 3];
                for i in 0..LANES {
                    // Points on and around the ground and the sphere, some far outside.
                    let spread = if rnd() < 0.1 { 40.0 } else { 5.0 };
                    p[0][i] = (rnd() - 0.5) * spread;
                    p[1][i] = rnd() * 2.5 * (spread / 5.0);
                    p[2][i] = (rnd() - 0.5) * spread;
                    let li = Vec3::new(rnd() - 0.5, 1.0, rnd() - 0.5).normalize();
                    (l[0][i], l[1][i], l[2][i]) = (li.x, li.y, li.z);
                    let ni = Vec3::new(rnd() - 0.5, 1.0, rnd() - 0.5).normalize();
                    (nv[0][i], nv[1][i], nv[2][i]) = (ni.x, ni.y, ni.z);
                }
                let (pl, ll, nl) = (p.map(f32x8::from), l.map(f32x8::from), nv.map(f32x8::from));
                let got = map.visibility_lanes(&pl, &nl, &ll).to_array();
                let other = map
                    .visibility_lanes_with(&pl, &nl, &ll, !hardware_gather())
                    .to_array();
                assert_eq!(
                    got.map(f32::to_bits),
                    other.map(f32::to_bits),
                    "gathered or not"
                );
                for i in 0..LANES {
                    let want = map.visibility(
                        Vec3::new(p[0][i], p[1][i], p[2][i]),
                        Vec3::new(nv[0][i], nv[1][i], nv[2][i]),
                        Vec3::new(l[0][i], l[1][i], l[2][i]),
                    );
                    assert_eq!(got[i].to_bits(), want.to_bits(), "light {k} lane {i}");
                    shadowed += usize::from(want == 0.0);
                    partial += usize::from(want > 0.0 && want < 1.0);
                }
            }
        }
        // The points reach into shadows and onto their filtered edges.
        assert!(
            shadowed > 100 && partial > 20,
            "{shadowed} shadowed, {partial} partial"
        );
    }
}
