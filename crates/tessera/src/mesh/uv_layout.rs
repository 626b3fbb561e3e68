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
    /// The layout's extent in texture space.
    pub uv_min: Vec2,
    pub uv_max: Vec2,
}

fn percentile(v: &mut [f64], p: f64) -> f64 {
    if v.is_empty() {
        return 0.0;
    }
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * p).round() as usize]
}

/// Strict interior overlap of two triangles in 2D by separating axes (touching along an edge
/// or at a vertex does not count).
fn overlap(a: &[Vec2; 3], b: &[Vec2; 3]) -> bool {
    let eps = 1e-9;
    for tri in [a, b] {
        for k in 0..3 {
            let e = tri[(k + 1) % 3] - tri[k];
            let n = Vec2::new(-e.y, e.x);
            let proj = |t: &[Vec2; 3]| {
                let p = t.map(|q| n.dot(q) as f64);
                (
                    p.iter().cloned().fold(f64::MAX, f64::min),
                    p.iter().cloned().fold(f64::MIN, f64::max),
                )
            };
            let (a0, a1) = proj(a);
            let (b0, b1) = proj(b);
            let scale = (n.length() as f64).max(1e-30);
            if a1 <= b0 + eps * scale || b1 <= a0 + eps * scale {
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
    for &q in uv {
        r.uv_min = r.uv_min.min(q);
        r.uv_max = r.uv_max.max(q);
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
    for (p, q) in &tris {
        let (au, a3) = (signed(q), area3(p));
        if au.abs() < 1e-20 || a3 < 1e-20 {
            r.degenerate += 1;
            continue;
        }
        if au * majority < 0.0 {
            r.flipped += 1;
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
    r.overlapping = bad.iter().filter(|&&b| b).count();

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

/// Draws the layout's edges (antialiased lines of `color`) into an RGB image of `size`×`size`
/// pixels covering [0, 1]² of texture space (v up), over `background(u, v)`.
pub fn draw(
    mesh: &Mesh,
    size: u32,
    color: Vec3,
    background: &dyn Fn(Vec2) -> Vec3,
) -> Option<Vec<Vec3>> {
    let uv = mesh.uvs.first()?;
    let s = size as f32;
    let mut img: Vec<Vec3> = (0..size * size)
        .map(|k| {
            let (x, y) = (k % size, k / size);
            background(Vec2::new((x as f32 + 0.5) / s, 1.0 - (y as f32 + 0.5) / s))
        })
        .collect();
    let mut plot = |x: i64, y: i64, a: f32| {
        if x >= 0 && y >= 0 && x < size as i64 && y < size as i64 {
            let p = &mut img[(y as u32 * size + x as u32) as usize];
            *p = *p * (1.0 - a) + color * a;
        }
    };
    for t in &mesh.indices {
        for k in 0..3 {
            let (a, b) = (uv[t[k] as usize], uv[t[(k + 1) % 3] as usize]);
            // Texture space → pixels, v up.
            let pa = Vec2::new(a.x * s, (1.0 - a.y) * s);
            let pb = Vec2::new(b.x * s, (1.0 - b.y) * s);
            let d = pb - pa;
            let steps = d.abs().max_element().ceil().clamp(1.0, 4.0 * s) as i64;
            for i in 0..=steps {
                let p = pa + d * (i as f32 / steps as f32) - Vec2::splat(0.5);
                // Splat each point bilinearly onto its four pixels: an antialiased line.
                let (fx, fy) = (p.x.floor(), p.y.floor());
                let (ax, ay) = (p.x - fx, p.y - fy);
                let (x0, y0) = (fx as i64, fy as i64);
                plot(x0, y0, (1.0 - ax) * (1.0 - ay));
                plot(x0 + 1, y0, ax * (1.0 - ay));
                plot(x0, y0 + 1, (1.0 - ax) * ay);
                plot(x0 + 1, y0 + 1, ax * ay);
            }
        }
    }
    Some(img)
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
    }
}
