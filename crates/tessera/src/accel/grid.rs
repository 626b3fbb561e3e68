//! A uniform grid (§12.3's uniform space subdivision): the scene's box cut into equal cells,
//! each listing the triangles whose boxes reach it, walked cell by cell along a ray in the
//! order the ray crosses them (the 3D DDA of Amanatides and Woo). The first cell holding a hit
//! that lies inside that cell ends the walk.
//!
//! The grid has about λ·N cells (λ = 2) shaped like the scene's box, at most 512 a side; when
//! the triangles' boxes would make more than [`MAX_REFS_PER_TRIANGLE`]·N + 2²⁰ references
//! (large triangles spanning many cells: the "teapot in a stadium"), the resolution halves
//! until they fit, so memory stays proportional to the scene.

use super::triangle::ShearedRay;
use super::{Hit, Ray, RayQuery};
use crate::math::{Aabb, Vec3};
use rayon::prelude::*;

/// Cells per triangle the grid aims at.
const DENSITY: f32 = 2.0;
/// Cells on a side at most.
const MAX_SIDE: u32 = 512;
/// References per triangle (beyond a fixed 2²⁰) past which the grid is made coarser.
pub const MAX_REFS_PER_TRIANGLE: u64 = 16;

pub struct Grid {
    bounds: Aabb,
    res: [u32; 3],
    cell: Vec3,
    inv_cell: Vec3,
    /// Cell k's triangles are items[offsets[k]..offsets[k + 1]].
    offsets: Vec<u32>,
    items: Vec<u32>,
    tris: Vec<[Vec3; 3]>,
}

impl Grid {
    /// Builds the grid over `triangles` (those with a non-finite corner are left out).
    pub fn build(triangles: &[[Vec3; 3]]) -> crate::Result<Grid> {
        if triangles.len() >= u32::MAX as usize {
            return Err(crate::Error::Parameter(format!(
                "{} triangles are more than a grid indexes",
                triangles.len()
            )));
        }
        let finite: Vec<u32> = (0..triangles.len() as u32)
            .into_par_iter()
            .filter(|&i| triangles[i as usize].iter().all(|p| p.is_finite()))
            .collect();
        let mut bounds = Aabb::EMPTY;
        for &i in &finite {
            for p in &triangles[i as usize] {
                bounds.grow(*p);
            }
        }
        let tris = triangles.to_vec();
        if finite.is_empty() {
            return Ok(Grid {
                bounds,
                res: [1; 3],
                cell: Vec3::ONE,
                inv_cell: Vec3::ONE,
                offsets: vec![0, 0],
                items: Vec::new(),
                tris,
            });
        }
        // Pad the box so that flat scenes have some depth and points on its faces fall inside.
        let pad = (bounds.max - bounds.min).max_element().max(1e-20) * 1e-4;
        bounds.min -= Vec3::splat(pad);
        bounds.max += Vec3::splat(pad);
        let extent = bounds.max - bounds.min;
        let n = finite.len() as f32;
        let per_unit = (DENSITY * n / (extent.x * extent.y * extent.z)).cbrt();
        let mut res = [0u32; 3];
        for a in 0..3 {
            res[a] = ((extent[a] * per_unit).round() as u32).clamp(1, MAX_SIDE);
        }
        let budget = MAX_REFS_PER_TRIANGLE * finite.len() as u64 + (1 << 20);
        loop {
            let cell = extent / Vec3::new(res[0] as f32, res[1] as f32, res[2] as f32);
            let inv_cell = Vec3::ONE / cell;
            let grid = Grid {
                bounds,
                res,
                cell,
                inv_cell,
                offsets: Vec::new(),
                items: Vec::new(),
                tris: Vec::new(),
            };
            let refs: u64 = finite
                .par_iter()
                .map(|&i| grid.span(&triangles[i as usize]).2)
                .sum();
            if refs > budget && res.iter().any(|&r| r > 1) {
                res = res.map(|r| (r / 2).max(1));
                continue;
            }
            return Ok(grid.fill(&finite, triangles, tris));
        }
    }

    /// The cells a triangle's box reaches: its low and high cell coordinates and their count.
    fn span(&self, t: &[Vec3; 3]) -> ([u32; 3], [u32; 3], u64) {
        let lo = t[0].min(t[1]).min(t[2]);
        let hi = t[0].max(t[1]).max(t[2]);
        let (a, b) = (self.cell_of(lo), self.cell_of(hi));
        let count = (0..3).map(|k| (b[k] - a[k] + 1) as u64).product();
        (a, b, count)
    }

    #[inline]
    fn cell_of(&self, p: Vec3) -> [u32; 3] {
        let c = (p - self.bounds.min) * self.inv_cell;
        [0, 1, 2].map(|a| (c[a].max(0.0) as u32).min(self.res[a] - 1))
    }

    #[inline]
    fn index(&self, c: [u32; 3]) -> usize {
        (c[2] as usize * self.res[1] as usize + c[1] as usize) * self.res[0] as usize
            + c[0] as usize
    }

    /// Lists every triangle in the cells its box reaches (counted, then placed).
    fn fill(mut self, finite: &[u32], triangles: &[[Vec3; 3]], tris: Vec<[Vec3; 3]>) -> Grid {
        let cells = self.res.iter().map(|&r| r as usize).product::<usize>();
        let mut offsets = vec![0u32; cells + 1];
        for &i in finite {
            let (a, b, _) = self.span(&triangles[i as usize]);
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        offsets[self.index([x, y, z]) + 1] += 1;
                    }
                }
            }
        }
        for k in 0..cells {
            offsets[k + 1] += offsets[k];
        }
        let mut next = offsets.clone();
        let mut items = vec![0u32; offsets[cells] as usize];
        for &i in finite {
            let (a, b, _) = self.span(&triangles[i as usize]);
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        let k = self.index([x, y, z]);
                        items[next[k] as usize] = i;
                        next[k] += 1;
                    }
                }
            }
        }
        self.offsets = offsets;
        self.items = items;
        self.tris = tris;
        self
    }

    /// Cells on each side.
    pub fn resolution(&self) -> [u32; 3] {
        self.res
    }

    /// Walks the cells the ray crosses within (tmin, tmax), calling `visit(cell, t_exit)`
    /// in order until it returns true.
    #[inline]
    fn walk(&self, ray: &Ray, mut visit: impl FnMut(usize, f32) -> bool) {
        // The ray's stretch inside the grid's box.
        let Some((t0, t1)) = super::span_in(ray, &self.bounds, 1.0) else {
            return;
        };
        let start = ray.at(t0);
        let mut c = self.cell_of(start);
        let mut step = [0i32; 3];
        let mut t_next = [f32::INFINITY; 3];
        let mut t_delta = [f32::INFINITY; 3];
        for a in 0..3 {
            let d = ray.dir[a];
            if d > 0.0 {
                step[a] = 1;
                let edge = self.bounds.min[a] + (c[a] + 1) as f32 * self.cell[a];
                t_next[a] = t0 + (edge - start[a]) / d;
                t_delta[a] = self.cell[a] / d;
            } else if d < 0.0 {
                step[a] = -1;
                let edge = self.bounds.min[a] + c[a] as f32 * self.cell[a];
                t_next[a] = t0 + (edge - start[a]) / d;
                t_delta[a] = -self.cell[a] / d;
            }
        }
        loop {
            let a = if t_next[0] < t_next[1] {
                if t_next[0] < t_next[2] {
                    0
                } else {
                    2
                }
            } else if t_next[1] < t_next[2] {
                1
            } else {
                2
            };
            let exit = t_next[a].min(t1);
            if visit(self.index(c), exit) || t_next[a] > t1 {
                return;
            }
            let next = c[a] as i64 + step[a] as i64;
            if next < 0 || next >= self.res[a] as i64 {
                return;
            }
            c[a] = next as u32;
            t_next[a] += t_delta[a];
        }
    }

    #[inline]
    fn cell_items(&self, k: usize) -> &[u32] {
        &self.items[self.offsets[k] as usize..self.offsets[k + 1] as usize]
    }
}

impl RayQuery for Grid {
    fn closest(&self, ray: &Ray) -> Option<Hit> {
        let s = ShearedRay::new(ray.origin, ray.dir);
        let mut best: Option<Hit> = None;
        // A cell's exit is widened by a few ulps so that a hit on the face between two cells
        // ends the walk in the first.
        self.walk(ray, |k, exit| {
            super::closest_among(&s, &self.tris, self.cell_items(k), ray, &mut best);
            best.is_some_and(|h| h.t <= exit * (1.0 + 4.0 * f32::EPSILON) + 1e-30)
        });
        best
    }

    fn occluded(&self, ray: &Ray) -> bool {
        let s = ShearedRay::new(ray.origin, ray.dir);
        let mut hit = false;
        self.walk(ray, |k, _| {
            hit = super::any_among(&s, &self.tris, self.cell_items(k), ray);
            hit
        });
        hit
    }

    fn memory_bytes(&self) -> usize {
        self.offsets.len() * 4 + self.items.len() * 4 + self.tris.len() * 36
    }

    fn bounds(&self) -> Aabb {
        self.bounds
    }
}
