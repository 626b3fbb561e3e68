//! Homogeneous clipping (Sutherland–Hodgman in clip space, before the perspective divide).
//!
//! Triangles are clipped against the near plane z = 0 and the far plane z = w exactly, and
//! against a guard band |x|, |y| ≤ g·w on the sides: a triangle that only pokes out of the
//! viewport is rasterized whole (its out-of-screen samples are simply never visited), and only
//! one reaching far beyond it is cut, which keeps fixed-point screen coordinates bounded. All
//! attributes are linear in clip space, so the new vertices' attributes are exact.

use super::vertex::ClipVertex;

/// The clip volume: near z ≥ 0, far z ≤ w, and the guard band |x| ≤ gx·w, |y| ≤ gy·w.
#[derive(Clone, Copy, Debug)]
pub struct ClipVolume {
    pub gx: f32,
    pub gy: f32,
}

const PLANES: usize = 6;

impl ClipVolume {
    /// Signed distances to the six planes; inside when every one is ≥ 0.
    #[inline]
    fn distances(&self, v: &ClipVertex) -> [f32; PLANES] {
        let c = v.clip;
        [
            c.z,                 // near
            c.w - c.z,           // far
            c.x + self.gx * c.w, // left
            self.gx * c.w - c.x, // right
            c.y + self.gy * c.w, // bottom
            self.gy * c.w - c.y, // top
        ]
    }

    /// Bit k set when the vertex is outside plane k.
    #[inline]
    pub fn outcode(&self, v: &ClipVertex) -> u8 {
        let d = self.distances(v);
        let mut code = 0;
        for (k, &dk) in d.iter().enumerate() {
            // NaN counts as outside, so non-finite vertices are rejected by the callers' checks.
            if dk.is_nan() || dk < 0.0 {
                code |= 1 << k;
            }
        }
        code
    }

    /// Clips the segment a→b: the parameter range [t0, t1] ⊆ [0, 1] inside the volume, or None.
    pub fn clip_segment(&self, a: &ClipVertex, b: &ClipVertex) -> Option<(f32, f32)> {
        let (da, db) = (self.distances(a), self.distances(b));
        let (mut t0, mut t1) = (0.0f32, 1.0f32);
        for k in 0..PLANES {
            let (p, q) = (da[k], db[k]);
            if p.is_nan() || q.is_nan() || (p < 0.0 && q < 0.0) {
                return None;
            }
            if p < 0.0 {
                t0 = t0.max(p / (p - q));
            } else if q < 0.0 {
                t1 = t1.min(p / (p - q));
            }
        }
        (t0 <= t1).then_some((t0, t1))
    }

    /// Clips the triangle into a convex polygon written to `out` (cleared first). An empty
    /// result means the triangle is entirely outside.
    pub fn clip_triangle(&self, tri: &[ClipVertex; 3], out: &mut Vec<ClipVertex>) {
        out.clear();
        out.extend_from_slice(tri);
        let mut tmp: Vec<ClipVertex> = Vec::with_capacity(9);
        for plane in 0..PLANES {
            if out.is_empty() {
                return;
            }
            let d: Vec<f32> = out.iter().map(|v| self.distances(v)[plane]).collect();
            if d.iter().all(|&x| x >= 0.0) {
                continue;
            }
            tmp.clear();
            for i in 0..out.len() {
                let j = (i + 1) % out.len();
                let (di, dj) = (d[i], d[j]);
                if di >= 0.0 {
                    tmp.push(out[i]);
                }
                if (di >= 0.0) != (dj >= 0.0) {
                    let t = di / (di - dj);
                    tmp.push(ClipVertex::lerp(&out[i], &out[j], t));
                }
            }
            std::mem::swap(out, &mut tmp);
        }
        if out.len() < 3 {
            out.clear();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec4;
    use crate::raster::NV;

    fn v(x: f32, y: f32, z: f32, w: f32, attr: f32) -> ClipVertex {
        let mut var = [0.0; NV];
        var[0] = attr;
        ClipVertex {
            clip: Vec4::new(x, y, z, w),
            var,
        }
    }

    #[test]
    fn triangle_crossing_the_near_plane_is_cut_not_dropped() {
        let vol = ClipVolume { gx: 2.0, gy: 2.0 };
        // One vertex behind the near plane (z < 0), two in front.
        let tri = [
            v(0.0, 0.0, -1.0, 1.0, 0.0),
            v(1.0, 0.0, 1.0, 2.0, 1.0),
            v(0.0, 1.0, 1.0, 2.0, 1.0),
        ];
        let mut out = Vec::new();
        vol.clip_triangle(&tri, &mut out);
        assert_eq!(out.len(), 4, "a quad remains");
        for p in &out {
            assert!(p.clip.z >= -1e-6, "{:?}", p.clip);
        }
        // The new vertices lie on z = 0, halfway along the edges (z goes −1 → 1), so their
        // attribute is 0.5 and their w is 1.5.
        let on_plane: Vec<_> = out.iter().filter(|p| p.clip.z.abs() < 1e-6).collect();
        assert_eq!(on_plane.len(), 2);
        for p in on_plane {
            assert!((p.var[0] - 0.5).abs() < 1e-6 && (p.clip.w - 1.5).abs() < 1e-6);
        }
    }

    #[test]
    fn inside_unchanged_outside_gone() {
        let vol = ClipVolume { gx: 1.0, gy: 1.0 };
        let inside = [
            v(0.0, 0.0, 0.5, 1.0, 0.0),
            v(0.5, 0.0, 0.5, 1.0, 0.0),
            v(0.0, 0.5, 0.5, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        vol.clip_triangle(&inside, &mut out);
        assert_eq!(out, inside.to_vec());
        let behind = [
            v(0.0, 0.0, -0.5, 1.0, 0.0),
            v(0.5, 0.0, -0.5, 1.0, 0.0),
            v(0.0, 0.5, -0.1, 1.0, 0.0),
        ];
        vol.clip_triangle(&behind, &mut out);
        assert!(out.is_empty());
    }

    #[test]
    fn huge_triangle_is_bounded_by_the_guard_band() {
        let vol = ClipVolume { gx: 3.0, gy: 3.0 };
        let tri = [
            v(-1e6, -1e6, 0.5, 1.0, 0.0),
            v(1e6, -1e6, 0.5, 1.0, 0.0),
            v(0.0, 1e6, 0.5, 1.0, 0.0),
        ];
        let mut out = Vec::new();
        vol.clip_triangle(&tri, &mut out);
        assert!(out.len() >= 3);
        for p in &out {
            assert!(
                p.clip.x.abs() <= 3.0 + 1e-3 && p.clip.y.abs() <= 3.0 + 1e-3,
                "{:?}",
                p.clip
            );
        }
    }
}
