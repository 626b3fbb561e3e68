//! A mesh's texture layout: the triangles drawn in texture space over the texture (the
//! visualisation of Figure 11.12), and a report of the layout's quality in the terms of §11.2:
//! injectivity (overlapping triangles), size distortion and shape distortion, and seams.

use super::Mesh;
use crate::math::{Vec2, Vec3};
use std::collections::HashMap;

/// The quality of a mesh's UV layout (set 0).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LayoutReport {
    pub triangles: usize,
    /// Triangles with zero area in texture space (or in 3D).
    pub degenerate: usize,
    /// Triangles whose orientation in texture space is opposite to the majority (folds).
    pub flipped: usize,
    /// Triangles whose interior overlaps another triangle's in texture space (not injective).
    pub overlapping: usize,
    /// Size distortion: per triangle, (uv area / total uv area) / (3D area / total 3D area);
    /// 1 everywhere for a map that preserves relative area. Percentiles 5, 50, 95.
    pub area_ratio_p5: f64,
    pub area_ratio_median: f64,
    pub area_ratio_p95: f64,
    /// Shape distortion: per triangle, the ratio σ₁/σ₂ ≥ 1 of the singular values of the linear
    /// map from the triangle in 3D to its image in texture space (1: angles preserved).
    pub stretch_median: f64,
    pub stretch_p95: f64,
    pub stretch_max: f64,
    /// Edges shared by two triangles in 3D (by position) whose texture coordinates differ on
    /// the two sides: seams.
    pub seam_edges: usize,
    /// The layout's extent in texture space (of its finite coordinates).
    pub uv_min: Vec2,
    pub uv_max: Vec2,
    /// The triangles counted in `overlapping` and in `flipped`, by index.
    pub overlapping_faces: Vec<u32>,
    pub flipped_faces: Vec<u32>,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Strict interior overlap of two triangles in 2D by separating axes (touching along an edge
/// or at a vertex does not count). In f64 the axes and projections of f32 coordinates are
/// exact (differences of f32 values, and sums of two products of them, fit in 53 bits), so two
/// triangles sharing an edge never count as overlapping, wherever in texture space they lie.
fn overlap(a: &[Vec2; 3], b: &[Vec2; 3]) -> bool {
    let (a, b) = (a.map(|q| q.as_dvec2()), b.map(|q| q.as_dvec2()));
    for tri in [&a, &b] {
        for k in 0..3 {
            let e = tri[(k + 1) % 3] - tri[k];
            let n = glam::DVec2::new(-e.y, e.x);
            let proj = |t: &[glam::DVec2; 3]| {
                let p = t.map(|q| n.dot(q));
                (
                    p.iter().cloned().fold(f64::MAX, f64::min),
                    p.iter().cloned().fold(f64::MIN, f64::max),
                )
            };
            let (a0, a1) = proj(&a);
            let (b0, b1) = proj(&b);
            if a1 <= b0 || b1 <= a0 {
                return false;
            }
        }
    }
    true
}

/// Measures the layout of UV set 0. None if the mesh has no texture coordinates.
pub fn report(mesh: &Mesh) -> Option<LayoutReport> {
    let uv = mesh.uvs.first()?;
    let mut r = LayoutReport {
        triangles: mesh.indices.len(),
        uv_min: Vec2::splat(f32::INFINITY),
        uv_max: Vec2::splat(f32::NEG_INFINITY),
        ..Default::default()
    };
    for &q in uv.iter().filter(|q| q.is_finite()) {
        r.uv_min = r.uv_min.min(q);
        r.uv_max = r.uv_max.max(q);
    }
    if !r.uv_min.is_finite() {
        (r.uv_min, r.uv_max) = (Vec2::ZERO, Vec2::ZERO);
    }
    let tris: Vec<([Vec3; 3], [Vec2; 3])> = mesh
        .indices
        .iter()
        .map(|t| {
            (
                t.map(|i| mesh.positions[i as usize]),
                t.map(|i| uv[i as usize]),
            )
        })
        .collect();
    let signed = |q: &[Vec2; 3]| ((q[1] - q[0]).perp_dot(q[2] - q[0]) as f64) * 0.5;
    let area3 = |p: &[Vec3; 3]| ((p[1] - p[0]).cross(p[2] - p[0]).length() as f64) * 0.5;
    let pos = tris.iter().filter(|(_, q)| signed(q) > 0.0).count();
    let majority = if pos * 2 >= tris.len() { 1.0 } else { -1.0 };
    let (total_uv, total_3d): (f64, f64) = tris.iter().fold((0.0, 0.0), |(a, b), (p, q)| {
        (a + signed(q).abs(), b + area3(p))
    });
    let mut ratios = Vec::new();
    let mut stretch = Vec::new();
    for (t, (p, q)) in tris.iter().enumerate() {
        let (au, a3) = (signed(q), area3(p));
        if au.abs() < 1e-20 || a3 < 1e-20 || !au.is_finite() {
            r.degenerate += 1;
            continue;
        }
        if au * majority < 0.0 {
            r.flipped += 1;
            r.flipped_faces.push(t as u32);
        }
        ratios.push((au.abs() / total_uv) / (a3 / total_3d));
        // The 3D triangle in its own orthonormal frame, then J = Q · P⁻¹ (2×2).
        let e1 = p[1] - p[0];
        let e2 = p[2] - p[0];
        let x = e1.normalize();
        let y = e1.cross(e2).cross(e1).normalize();
        let (p1, p2) = (Vec2::new(e1.dot(x), 0.0), Vec2::new(e2.dot(x), e2.dot(y)));
        let (q1, q2) = (q[1] - q[0], q[2] - q[0]);
        let pm = glam::DMat2::from_cols(p1.as_dvec2(), p2.as_dvec2());
        let qm = glam::DMat2::from_cols(q1.as_dvec2(), q2.as_dvec2());
        let j = qm * pm.inverse();
        // Singular values of a 2×2 from its Frobenius norm and determinant.
        let f2 = j.x_axis.length_squared() + j.y_axis.length_squared();
        let det = j.determinant().abs();
        let disc = (f2 * f2 - 4.0 * det * det).max(0.0).sqrt();
        let (s1, s2) = (
            ((f2 + disc) / 2.0).sqrt(),
            ((f2 - disc) / 2.0).max(0.0).sqrt(),
        );
        if s2 > 0.0 {
            stretch.push(s1 / s2);
        }
    }
    r.area_ratio_p5 = percentile(&mut ratios, 0.05);
    r.area_ratio_median = percentile(&mut ratios, 0.5);
    r.area_ratio_p95 = percentile(&mut ratios, 0.95);
    r.stretch_median = percentile(&mut stretch, 0.5);
    r.stretch_p95 = percentile(&mut stretch, 0.95);
    r.stretch_max = stretch.iter().cloned().fold(0.0, f64::max);

    // Overlaps: bin triangles' texture-space boxes into a grid, test pairs that share a cell.
    let n = tris.len();
    let cells = ((n as f64).sqrt().ceil() as usize).clamp(1, 1024);
    let ext = (r.uv_max - r.uv_min).max(Vec2::splat(1e-12));
    let cell_of = |q: Vec2| {
        let c = ((q - r.uv_min) / ext * cells as f32).floor();
        (
            c.x.clamp(0.0, cells as f32 - 1.0) as usize,
            c.y.clamp(0.0, cells as f32 - 1.0) as usize,
        )
    };
    let mut grid: HashMap<(usize, usize), Vec<u32>> = HashMap::new();
    for (t, (_, q)) in tris.iter().enumerate() {
        let lo = q[0].min(q[1]).min(q[2]);
        let hi = q[0].max(q[1]).max(q[2]);
        let (a, b) = (cell_of(lo), cell_of(hi));
        for cx in a.0..=b.0 {
            for cy in a.1..=b.1 {
                grid.entry((cx, cy)).or_default().push(t as u32);
            }
        }
    }
    let mut bad = vec![false; n];
    for list in grid.values() {
        if list.len() > 4096 {
            continue; // a degenerate layout piling everything in one cell: counted as flipped/degenerate instead
        }
        for (a_i, &a) in list.iter().enumerate() {
            for &b in &list[a_i + 1..] {
                if (bad[a as usize] && bad[b as usize])
                    || signed(&tris[a as usize].1).abs() < 1e-20
                    || signed(&tris[b as usize].1).abs() < 1e-20
                {
                    continue;
                }
                if overlap(&tris[a as usize].1, &tris[b as usize].1) {
                    bad[a as usize] = true;
                    bad[b as usize] = true;
                }
            }
        }
    }
    r.overlapping_faces = (0..n as u32).filter(|&t| bad[t as usize]).collect();
    r.overlapping = r.overlapping_faces.len();

    // Seams: edges by position, with the UVs each side gives them.
    let key = |p: Vec3| [p.x.to_bits(), p.y.to_bits(), p.z.to_bits()];
    type PositionEdge = ([u32; 3], [u32; 3]);
    let mut edges: HashMap<PositionEdge, Vec<(Vec2, Vec2)>> = HashMap::new();
    for (p, q) in &tris {
        for k in 0..3 {
            let (a, b) = (k, (k + 1) % 3);
            let (ka, kb) = (key(p[a]), key(p[b]));
            let (e, uvs) = if ka <= kb {
                ((ka, kb), (q[a], q[b]))
            } else {
                ((kb, ka), (q[b], q[a]))
            };
            edges.entry(e).or_default().push(uvs);
        }
    }
    r.seam_edges = edges
        .values()
        .filter(|sides| sides.len() == 2 && (sides[0].0 != sides[1].0 || sides[0].1 != sides[1].1))
        .count();
    Some(r)
}

/// An image of a window of texture space (v up): a square from `min` with sides `span`,
/// onto which layouts are drawn.
pub struct LayoutCanvas {
    pub size: u32,
    pub min: Vec2,
    pub span: f32,
    /// Rows top first, linear RGB.
    pub pixels: Vec<Vec3>,
}

impl LayoutCanvas {
    /// The square window showing [0, 1]² and the extent `lo`..`hi` (with a margin of 2 % when
    /// the extent leaves the unit square).
    pub fn window(lo: Vec2, hi: Vec2) -> (Vec2, f32) {
        let (lo, hi) = (lo.min(Vec2::ZERO), hi.max(Vec2::ONE));
        if lo == Vec2::ZERO && hi == Vec2::ONE {
            return (lo, 1.0);
        }
        let span = (hi - lo).max_element();
        let centre = (lo + hi) * 0.5;
        let span = span * 1.04;
        (centre - Vec2::splat(span * 0.5), span)
    }

    /// A canvas of `size`×`size` pixels over the window, each pixel `background(u, v)` at its
    /// centre.
    pub fn new(size: u32, (min, span): (Vec2, f32), background: &dyn Fn(Vec2) -> Vec3) -> Self {
        let s = size as f32;
        let pixels = (0..size * size)
            .map(|k| {
                let (x, y) = (k % size, k / size);
                background(min + Vec2::new(x as f32 + 0.5, s - (y as f32 + 0.5)) / s * span)
            })
            .collect();
        LayoutCanvas {
            size,
            min,
            span,
            pixels,
        }
    }

    /// Texture space → pixel coordinates (y down).
    fn to_pixel(&self, q: Vec2) -> Vec2 {
        let s = self.size as f32;
        let p = (q - self.min) / self.span * s;
        Vec2::new(p.x, s - p.y)
    }

    fn blend(&mut self, x: i64, y: i64, color: Vec3, a: f32) {
        if x >= 0 && y >= 0 && x < self.size as i64 && y < self.size as i64 {
            let p = &mut self.pixels[(y as u32 * self.size + x as u32) as usize];
            *p = *p * (1.0 - a) + color * a;
        }
    }

    /// Fills triangle `q` (texture space) with `color` at opacity `alpha`: the pixels whose
    /// centres it covers, either orientation.
    pub fn fill(&mut self, q: [Vec2; 3], color: Vec3, alpha: f32) {
        let p = q.map(|v| self.to_pixel(v));
        if !p.iter().all(|v| v.is_finite()) {
            return;
        }
        let s = self.size as f32;
        let lo = p[0].min(p[1]).min(p[2]).max(Vec2::ZERO).floor();
        let hi = p[0].max(p[1]).max(p[2]).min(Vec2::splat(s)).ceil();
        let area = (p[1] - p[0]).perp_dot(p[2] - p[0]);
        if area == 0.0 {
            return;
        }
        for y in lo.y as i64..hi.y as i64 {
            for x in lo.x as i64..hi.x as i64 {
                let c = Vec2::new(x as f32 + 0.5, y as f32 + 0.5);
                let w = [
                    (p[2] - p[1]).perp_dot(c - p[1]),
                    (p[0] - p[2]).perp_dot(c - p[2]),
                    (p[1] - p[0]).perp_dot(c - p[0]),
                ];
                if w.iter().all(|&w| w * area >= 0.0) {
                    self.blend(x, y, color, alpha);
                }
            }
        }
    }

    /// An antialiased line from `a` to `b` (texture space).
    pub fn line(&mut self, a: Vec2, b: Vec2, color: Vec3) {
        let (pa, pb) = (self.to_pixel(a), self.to_pixel(b));
        if !(pa.is_finite() && pb.is_finite()) {
            return;
        }
        let d = pb - pa;
        let steps = d
            .abs()
            .max_element()
            .ceil()
            .clamp(1.0, 4.0 * self.size as f32) as i64;
        for i in 0..=steps {
            let p = pa + d * (i as f32 / steps as f32) - Vec2::splat(0.5);
            // Splat each point bilinearly onto its four pixels.
            let (fx, fy) = (p.x.floor(), p.y.floor());
            let (ax, ay) = (p.x - fx, p.y - fy);
            let (x0, y0) = (fx as i64, fy as i64);
            self.blend(x0, y0, color, (1.0 - ax) * (1.0 - ay));
            self.blend(x0 + 1, y0, color, ax * (1.0 - ay));
            self.blend(x0, y0 + 1, color, (1.0 - ax) * ay);
            self.blend(x0 + 1, y0 + 1, color, ax * ay);
        }
    }

    /// The edges of every triangle of `mesh`'s UV set 0.
    pub fn edges(&mut self, mesh: &Mesh, color: Vec3) {
        let Some(uv) = mesh.uvs.first() else { return };
        for t in &mesh.indices {
            for k in 0..3 {
                self.line(uv[t[k] as usize], uv[t[(k + 1) % 3] as usize], color);
            }
        }
    }

    /// The triangles `faces` of `mesh`'s UV set 0, filled.
    pub fn fill_faces(&mut self, mesh: &Mesh, faces: &[u32], color: Vec3, alpha: f32) {
        let Some(uv) = mesh.uvs.first() else { return };
        for &f in faces {
            if let Some(t) = mesh.indices.get(f as usize) {
                self.fill(t.map(|i| uv[i as usize]), color, alpha);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    #[test]
    fn a_plane_is_a_perfect_layout() {
        let r = report(&generate::plane(2.0, 4, 1.0)).unwrap();
        assert_eq!(
            (r.overlapping, r.flipped, r.degenerate, r.seam_edges),
            (0, 0, 0, 0)
        );
        assert!((r.area_ratio_median - 1.0).abs() < 1e-9 && (r.stretch_max - 1.0).abs() < 1e-6);
    }

    #[test]
    fn overlaps_flips_and_stretch_are_found() {
        let mut m = generate::plane(2.0, 1, 1.0);
        // Squash u by 4: stretch 4 everywhere.
        for q in &mut m.uvs[0] {
            q.x *= 0.25;
        }
        let r = report(&m).unwrap();
        assert!((r.stretch_median - 4.0).abs() < 1e-5, "{r:?}");
        // Two copies of the same triangles: every triangle overlaps one.
        let mut d = generate::plane(2.0, 1, 1.0);
        let n = d.positions.len() as u32;
        d.positions
            .extend(d.positions.clone().iter().map(|p| *p + Vec3::Y));
        let uv = d.uvs[0].clone();
        d.uvs[0].extend(uv);
        let extra: Vec<[u32; 3]> = d.indices.iter().map(|t| t.map(|i| i + n)).collect();
        d.indices.extend(extra);
        let r = report(&d).unwrap();
        assert_eq!(r.overlapping, 4, "{r:?}");
    }

    #[test]
    fn cube_seams_are_counted() {
        // The generator's cube maps every face onto the whole square: all 12 cube edges are
        // seams, and the six faces overlap each other.
        let r = report(&generate::cube(1.0)).unwrap();
        assert_eq!(r.seam_edges, 12);
        assert_eq!(r.overlapping, 12);
        assert_eq!(r.overlapping_faces, (0..12).collect::<Vec<u32>>());
    }

    #[test]
    fn triangles_sharing_an_edge_far_from_the_origin_do_not_overlap() {
        // f32 projections onto the shared diagonal's normal round differently at u = 5..6.
        let y = 0.999_999_9_f32;
        let a = [Vec2::new(6.0, 0.0), Vec2::new(5.0, 0.0), Vec2::new(6.0, y)];
        let b = [Vec2::new(5.0, y), Vec2::new(6.0, y), Vec2::new(5.0, 0.0)];
        assert!(!overlap(&a, &b));
        let c = [
            Vec2::new(5.5, 0.2),
            Vec2::new(6.5, 0.2),
            Vec2::new(5.5, 0.9),
        ];
        assert!(overlap(&a, &c));
    }

    #[test]
    fn the_window_covers_the_unit_square_and_the_extent() {
        assert_eq!(
            LayoutCanvas::window(Vec2::splat(0.1), Vec2::splat(0.9)),
            (Vec2::ZERO, 1.0)
        );
        let (min, span) = LayoutCanvas::window(Vec2::new(-1.0, 0.0), Vec2::new(2.0, 1.0));
        assert!(min.x < -1.0 && min.x + span > 2.0 && min.y < 0.0 && min.y + span > 1.0);
        // A filled triangle covers half of a canvas it spans, and its edges hit the corners.
        let mut c = LayoutCanvas::new(64, (Vec2::ZERO, 1.0), &|_| Vec3::ZERO);
        c.fill([Vec2::ZERO, Vec2::X, Vec2::ONE], Vec3::ONE, 1.0);
        let lit = c.pixels.iter().filter(|p| p.x > 0.5).count();
        assert!((lit as i64 - 64 * 65 / 2).abs() <= 64, "{lit}");
        // Bottom right is inside (v up), top left is not.
        assert_eq!(c.pixels[(63 * 64 + 63) as usize], Vec3::ONE);
        assert_eq!(c.pixels[0], Vec3::ZERO);
    }
}
