//! Line drawing (§10.3.1): silhouettes, creases, boundaries and (optionally) every edge, drawn
//! over the shaded image with hidden lines removed by the depth buffer.
//!
//! An edge shared by triangles with normals n₀, n₁ is a *silhouette* when (e·n₀)(e·n₁) ≤ 0, e
//! the vector from the edge to the eye (for an orthographic camera, the direction toward it);
//! a *crease* when n₀·n₁ ≤ cos(crease angle); a *boundary* when it has one triangle. Lines are
//! depth-tested against the surfaces with a relative tolerance in view distance, so an edge
//! lying on a visible surface is drawn whole rather than stippled by depth rounding, while an
//! edge behind a surface is not drawn at all.

use super::clip::ClipVolume;
use super::vertex::ClipVertex;
use super::NV;
use crate::math::{Color, Mat4, Vec2, Vec3};
use crate::mesh::adjacency::EdgeFaces;
use crate::scene::Instance;

/// Which lines to draw, and how.
#[derive(Clone, Debug, PartialEq)]
pub struct LineSettings {
    pub silhouettes: bool,
    pub creases: bool,
    /// Edges whose triangles meet at more than this angle are creases.
    pub crease_angle_deg: f32,
    pub boundaries: bool,
    /// Every edge (a wireframe with hidden lines removed).
    pub wireframe: bool,
    /// Width in pixels; antialiased.
    pub width: f32,
    pub color: Color,
    /// A line is visible where its depth is within the surface's depth slope over the line's
    /// width of the surface's depth, or its view distance at most (1 + tolerance) times the
    /// surface's.
    pub depth_tolerance: f32,
}

impl Default for LineSettings {
    fn default() -> Self {
        LineSettings {
            silhouettes: false,
            creases: false,
            crease_angle_deg: 30.0,
            boundaries: false,
            wireframe: false,
            width: 1.5,
            color: Vec3::ZERO,
            depth_tolerance: 0.001,
        }
    }
}

impl LineSettings {
    /// Silhouettes, creases and boundaries: the line-drawing look.
    pub fn drawing() -> Self {
        LineSettings {
            silhouettes: true,
            creases: true,
            boundaries: true,
            ..Default::default()
        }
    }

    pub fn any(&self) -> bool {
        self.silhouettes || self.creases || self.boundaries || self.wireframe
    }
}

/// What kind of feature an edge is (for tests and statistics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EdgeKind {
    Silhouette,
    Crease,
    Boundary,
    Other,
}

/// Classifies an edge with face normals `normals` (unit, world space) seen from `e_of(point)`.
pub fn classify(normals: &[Vec3], point: Vec3, e: Vec3, cos_crease: f32) -> EdgeKind {
    if normals.len() == 1 {
        return EdgeKind::Boundary;
    }
    let _ = point;
    let mut crease = false;
    for i in 0..normals.len() {
        for j in i + 1..normals.len() {
            if e.dot(normals[i]) * e.dot(normals[j]) <= 0.0 {
                return EdgeKind::Silhouette;
            }
            if normals[i].dot(normals[j]) <= cos_crease {
                crease = true;
            }
        }
    }
    if crease {
        EdgeKind::Crease
    } else {
        EdgeKind::Other
    }
}

/// The text's equivalent plane form of the silhouette test: with fᵢ(p) = nᵢ·(p − qᵢ) the plane
/// of triangle i (qᵢ any of its points), the edge is a silhouette for an eye at `eye` when
/// f₀(eye) f₁(eye) ≤ 0.
pub fn silhouette_by_planes(n0: Vec3, q0: Vec3, n1: Vec3, q1: Vec3, eye: Vec3) -> bool {
    n0.dot(eye - q0) * n1.dot(eye - q1) <= 0.0
}

/// The world-space segments to draw for one instance, with their kinds.
pub fn feature_edges(
    inst: &Instance,
    adjacency: &EdgeFaces,
    eye: Vec3,
    toward_eye: Option<Vec3>,
    s: &LineSettings,
) -> Vec<(Vec3, Vec3, EdgeKind)> {
    let m = &inst.mesh;
    let world: Vec<Vec3> = m
        .positions
        .iter()
        .map(|&p| inst.model.transform_point3(p))
        .collect();
    let normals: Vec<Vec3> = m
        .indices
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| world[i as usize]);
            (b - a).cross(c - a).normalize_or_zero()
        })
        .collect();
    let cos_crease = s.crease_angle_deg.to_radians().cos();
    let mut out = Vec::new();
    let mut ns = Vec::with_capacity(3);
    for e in &adjacency.edges {
        let (a, b) = (world[e.a as usize], world[e.b as usize]);
        ns.clear();
        ns.extend(e.faces.iter().map(|&f| normals[f as usize]));
        let mid = (a + b) * 0.5;
        let dir = toward_eye.unwrap_or(eye - mid);
        let kind = classify(&ns, mid, dir, cos_crease);
        let draw = s.wireframe
            || match kind {
                EdgeKind::Silhouette => s.silhouettes,
                EdgeKind::Crease => s.creases,
                EdgeKind::Boundary => s.boundaries,
                EdgeKind::Other => false,
            };
        if draw {
            out.push((a, b, kind));
        }
    }
    out
}

/// A segment in sample space with its depth (z/w) at both ends.
#[derive(Clone, Copy, Debug)]
pub struct Segment {
    pub a: Vec2,
    pub b: Vec2,
    pub za: f32,
    pub zb: f32,
    pub color: Color,
}

impl Segment {
    /// Inclusive sample bounding box grown by `pad`.
    pub fn bbox(&self, pad: f32) -> [i32; 4] {
        let lo = self.a.min(self.b) - Vec2::splat(pad);
        let hi = self.a.max(self.b) + Vec2::splat(pad);
        [
            lo.x.floor() as i32,
            lo.y.floor() as i32,
            hi.x.ceil() as i32,
            hi.y.ceil() as i32,
        ]
    }
}

/// Projects and clips a world segment (homogeneous clipping against the same volume as
/// triangles) into sample space of a `w`×`h` sample grid.
pub fn project(
    a: Vec3,
    b: Vec3,
    view_proj: &Mat4,
    vol: &ClipVolume,
    vp: &super::setup::Viewport,
) -> Option<Segment> {
    let (w, h) = (vp.width, vp.height);
    let ca = *view_proj * a.extend(1.0);
    let cb = *view_proj * b.extend(1.0);
    if !(ca.is_finite() && cb.is_finite()) {
        return None;
    }
    let va = ClipVertex {
        clip: ca,
        var: [0.0; NV],
    };
    let vb = ClipVertex {
        clip: cb,
        var: [0.0; NV],
    };
    let (t0, t1) = vol.clip_segment(&va, &vb)?;
    let p0 = ca + (cb - ca) * t0;
    let p1 = ca + (cb - ca) * t1;
    let to_screen = |c: crate::math::Vec4| {
        (
            Vec2::new(
                (c.x / c.w + 1.0) * 0.5 * w as f32,
                (1.0 - c.y / c.w) * 0.5 * h as f32,
            ),
            vp.depth.of(c),
        )
    };
    let ((sa, za), (sb, zb)) = (to_screen(p0), to_screen(p1));
    Some(Segment {
        a: sa,
        b: sb,
        za,
        zb,
        color: Vec3::ZERO,
    })
}

/// Coverage of sample centre `p` by the segment drawn `half_width` samples wide (with a
/// one-sample antialiasing ramp), and the segment's depth there.
#[inline]
pub fn coverage(seg: &Segment, p: Vec2, half_width: f32) -> Option<(f32, f32)> {
    let d = seg.b - seg.a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((p - seg.a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let dist = (seg.a + d * t - p).length();
    let c = (half_width + 0.5 - dist).clamp(0.0, 1.0);
    (c > 0.0).then_some((c, seg.za + (seg.zb - seg.za) * t))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn silhouette_test_is_the_texts() {
        // Two faces of a cube edge along z, normals +x and +y.
        let ns = [Vec3::X, Vec3::Y];
        // Seen from (1, 1, 0) direction: both face the eye: not a silhouette, but a 90° crease.
        assert_eq!(
            classify(&ns, Vec3::ZERO, Vec3::new(1.0, 1.0, 0.0), 0.5),
            EdgeKind::Crease
        );
        // Seen from (1, −1, 0): one faces away: silhouette.
        assert_eq!(
            classify(&ns, Vec3::ZERO, Vec3::new(1.0, -1.0, 0.0), 0.5),
            EdgeKind::Silhouette
        );
        // Grazing one face exactly (e·n = 0) counts (≤ 0).
        assert_eq!(
            classify(&ns, Vec3::ZERO, Vec3::new(1.0, 0.0, 0.0), 0.5),
            EdgeKind::Silhouette
        );
        // Nearly flat: neither.
        let flat = [Vec3::Y, Vec3::new(0.05, 1.0, 0.0).normalize()];
        assert_eq!(classify(&flat, Vec3::ZERO, Vec3::Y, 0.5), EdgeKind::Other);
        assert_eq!(
            classify(&[Vec3::Y], Vec3::ZERO, Vec3::Y, 0.5),
            EdgeKind::Boundary
        );
    }

    #[test]
    fn plane_form_agrees_with_the_vector_form() {
        // Random-ish pairs of triangles sharing the edge from a to b, random eyes.
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f32 / (1u64 << 31) as f32) * 2.0 - 1.0
        };
        for _ in 0..2000 {
            let (a, b) = (
                Vec3::new(rnd(), rnd(), rnd()),
                Vec3::new(rnd(), rnd(), rnd()),
            );
            let (c0, c1) = (
                Vec3::new(rnd(), rnd(), rnd()),
                Vec3::new(rnd(), rnd(), rnd()),
            );
            let n0 = (b - a).cross(c0 - a).normalize();
            let n1 = (c1 - a).cross(b - a).normalize();
            let eye = Vec3::new(rnd(), rnd(), rnd()) * 5.0;
            let mid = (a + b) * 0.5;
            let vector = classify(&[n0, n1], mid, eye - mid, -2.0) == EdgeKind::Silhouette;
            // Both planes contain the edge, so any point of it (or of either triangle) works.
            assert_eq!(vector, silhouette_by_planes(n0, c0, n1, c1, eye));
        }
    }

    #[test]
    fn coverage_is_antialiased() {
        let s = Segment {
            a: Vec2::new(0.0, 5.0),
            b: Vec2::new(10.0, 5.0),
            za: 0.2,
            zb: 0.4,
            color: Vec3::ZERO,
        };
        let (c, z) = coverage(&s, Vec2::new(5.0, 5.0), 1.0).unwrap();
        assert_eq!(c, 1.0);
        assert!((z - 0.3).abs() < 1e-6);
        let (c, _) = coverage(&s, Vec2::new(5.0, 6.25), 1.0).unwrap();
        assert!((c - 0.25).abs() < 1e-6);
        assert!(coverage(&s, Vec2::new(5.0, 7.0), 1.0).is_none());
    }
}
