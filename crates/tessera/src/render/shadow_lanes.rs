//! Shadow-map lookups (§11.4.4) for eight points at a time: [`ShadowMap::visibility`]'s
//! projection, bias and box percentage-closer filter written lane by lane, the same float
//! operations in the same order, so each lane is bit for bit the scalar answer (a test checks
//! it). Cube maps (point lights) and the Poisson kernel take the scalar function per lane.

use super::shadow::{Pcf, ShadowFace, ShadowMap};
use crate::math::Vec3;
use crate::texture::lanes::LANES;
use wide::{f32x4, f32x8};

/// Eight points (or vectors) as x, y and z lanes.
pub(crate) type P8 = [f32x8; 3];

impl ShadowMap {
    /// [`ShadowMap::visibility`] of each lane's point `p` with its geometric normal `n` and
    /// the unit vector toward the light `l`.
    pub(crate) fn visibility_lanes(&self, p: &P8, n: &P8, l: &P8) -> f32x8 {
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
        // are not (lit anyway) are not read.
        let (cxi, cyi) = (sx.floor().trunc_int(), sy.floor().trunc_int());
        let reference = d - eps;
        let skip = lit_anyway.to_bitmask();
        let (cxa, cya, ra) = (cxi.to_array(), cyi.to_array(), reference.to_array());
        let mut count = [0f32; LANES];
        for i in 0..LANES {
            if skip & (1 << i) == 0 {
                let (x, y, r) = (cxa[i], cya[i], ra[i]);
                let fast = if k == 3 {
                    box3_count(face, x, y, r)
                } else {
                    None
                };
                count[i] = fast.unwrap_or_else(|| box_count(face, k, (x, y), r)) as f32;
            }
        }
        // A count of lit taps is a small integer, exact in f32: the same quotient as the
        // scalar sum of ones and zeros.
        lit_anyway.select(one, f32x8::from(count) / sp((k * k) as f32))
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

/// The 3 × 3 box's count of [`box_count`] where the kernel lies inside the map (else None):
/// each of its three rows one load of four depths, one compare against `reference` and the
/// three lanes' bits counted together.
#[inline(always)]
fn box3_count(face: &ShadowFace, cx: i32, cy: i32, reference: f32) -> Option<u32> {
    let res = face.resolution as i32;
    if cx < 1 || cy < 1 || cx > res - 2 || cy > res - 2 {
        return None;
    }
    let w = res as usize;
    let start = (cy - 1) as usize * w + (cx - 1) as usize;
    // The rows' fourth depths are read and not counted; the map's very last texel has none.
    let win = face.depth.get(start..start + 2 * w + 4)?;
    let r = f32x4::splat(reference);
    let lit_in = |o: usize| {
        let row = *win.get(o..)?.first_chunk::<4>()?;
        Some(r.simd_le(f32x4::from(row)).to_bitmask())
    };
    let bits = lit_in(0)? | lit_in(w)? << 4 | lit_in(2 * w)? << 8;
    Some((bits & 0x777).count_ones())
}

/// The box filter's count (§11.4.4's percentage-closer filtering, for [`ShadowMap::visibility`]
/// and the lanes alike): how many of the k × k taps around texel (cx, cy) are lit for the
/// depth `reference` (lit where `reference` ≤ the stored depth; an empty texel, +∞, is lit),
/// the taps clamped into the map, each row a slice where the kernel lies inside it.
#[inline(never)]
pub(super) fn box_count(face: &ShadowFace, k: u32, (cx, cy): (i32, i32), reference: f32) -> u32 {
    let res = face.resolution as i32;
    let h = (k / 2) as i32;
    let depth = &face.depth[..];
    let (w, x0) = (res as usize, cx - h);
    if x0 >= 0 && cy - h >= 0 && cx + h < res && cy + h < res {
        let mut lit = 0;
        for y in (cy - h) as usize..=(cy + h) as usize {
            let row = &depth[y * w + x0 as usize..=y * w + (cx + h) as usize];
            lit += row.iter().map(|&m| u32::from(reference <= m)).sum::<u32>();
        }
        return lit;
    }
    let last = res - 1;
    let mut lit = 0;
    for oy in -h..=h {
        let iy = (cy + oy).clamp(0, last) as usize;
        for ox in -h..=h {
            let ix = (cx + ox).clamp(0, last) as usize;
            lit += u32::from(reference <= depth[iy * w + ix]);
        }
    }
    lit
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

    /// The box count by rows and at the edges against the definition: each of the k × k taps
    /// clamped into the map and compared on its own, on a map with every texel different.
    #[test]
    fn box_counts_match_clamped_taps_everywhere() {
        let res = 13u32;
        let mut x = 0x2545f491u32;
        let depth: Vec<f32> = (0..res * res)
            .map(|_| {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                if x.is_multiple_of(11) {
                    f32::INFINITY
                } else {
                    (x % 1000) as f32
                }
            })
            .collect();
        let face = ShadowFace {
            view_proj: crate::math::Mat4::IDENTITY,
            view: crate::math::Mat4::IDENTITY,
            resolution: res,
            depth,
            texel: 1.0,
            perspective: false,
        };
        let last = res as i32 - 1;
        let (mut checked, mut fast_ones) = (0, 0);
        for k in [1u32, 3, 5, 7] {
            let h = (k / 2) as i32;
            for cy in 0..=res as i32 {
                for cx in 0..=res as i32 {
                    for reference in [-1.0, 250.0, 500.5, 999.0, 2000.0] {
                        let mut want = 0;
                        for oy in -h..=h {
                            for ox in -h..=h {
                                let (ix, iy) = ((cx + ox).clamp(0, last), (cy + oy).clamp(0, last));
                                let m = face.depth[(iy * res as i32 + ix) as usize];
                                want += u32::from(reference <= m);
                            }
                        }
                        let got = box_count(&face, k, (cx, cy), reference);
                        if k == 3 {
                            if let Some(fast) = box3_count(&face, cx, cy, reference) {
                                assert_eq!(fast, want, "3 × 3 at ({cx}, {cy}), {reference}");
                                fast_ones += 1;
                            }
                        }
                        assert_eq!(got, want, "k {k} at ({cx}, {cy}), reference {reference}");
                        checked += 1;
                    }
                }
            }
        }
        assert_eq!(checked, 4 * 14 * 14 * 5);
        // Every centre one texel or more inside the edges but the map's last: 11 × 11 − 1.
        assert_eq!(fast_ones, 120 * 5);
    }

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
