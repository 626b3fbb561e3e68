//! Indexed triangle meshes (§12.1.2): shared vertices with per-vertex attributes and a list of
//! index triples. Generators for the shapes used across the project live in [`generate`].

pub mod adjacency;
pub mod displace;
pub mod generate;
pub mod halfedge;
pub mod holes;
pub mod intersect;
pub mod normals;
mod radix;
pub mod repair;
pub mod separate;
pub mod tangents;
pub mod topology;
pub mod uv;
pub mod uv_layout;
pub mod weld;
pub mod workloads;

use crate::math::{Aabb, Mat4, Vec2, Vec3, Vec4};

/// An indexed (shared-vertex) triangle mesh. Attribute arrays, when present, have one entry per
/// position. Triangles are counter-clockwise seen from the front (glTF).
#[derive(Clone, Debug, Default)]
pub struct Mesh {
    pub name: String,
    pub positions: Vec<Vec3>,
    pub normals: Option<Vec<Vec3>>,
    /// Texture coordinate sets (TEXCOORD_0, TEXCOORD_1, …) in tessera's convention (v up).
    pub uvs: Vec<Vec<Vec2>>,
    /// Linear RGBA vertex colours.
    pub colors: Option<Vec<Vec4>>,
    /// Tangent frames for tangent-space normal maps: xyz along increasing u, w = ±1 the
    /// handedness, bitangent = w · (n × t) (glTF TANGENT; or [`tangents::generate`]).
    pub tangents: Option<Vec<Vec4>>,
    pub indices: Vec<[u32; 3]>,
}

/// A mesh's topology report ([`topology::report`]) and its self-intersections
/// ([`intersect::self_intersections`]), computed side by side: the report's serial steps (the
/// count of each vertex's corners, the union–finds) overlap the search's parallel ones. When
/// `weld` is set the positions' exact classes are found once, for both; without it the
/// report goes by vertex index and the search by index and then by position.
pub fn check(mesh: &Mesh, weld: bool) -> crate::Result<(topology::TopologyReport, Vec<[u32; 2]>)> {
    let (report, crossing) = if weld {
        let (class, first) = weld::position_classes(&mesh.positions, 0.0);
        rayon::join(
            || topology::report_by(mesh, Some((&class, first.len()))),
            || intersect::self_intersections_by(mesh, Some(&class)),
        )
    } else {
        rayon::join(
            || topology::report(mesh, false),
            || intersect::self_intersections(mesh),
        )
    };
    Ok((report, crossing?))
}

/// What [`Mesh::validate`] found wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum MeshProblem {
    IndexOutOfRange {
        triangle: usize,
        index: u32,
        vertices: usize,
    },
    AttributeCount {
        attribute: &'static str,
        count: usize,
        vertices: usize,
    },
    NonFinitePosition {
        vertex: usize,
    },
}

impl std::fmt::Display for MeshProblem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            MeshProblem::IndexOutOfRange {
                triangle,
                index,
                vertices,
            } => write!(
                f,
                "triangle {triangle} uses vertex index {index}, but there are only {vertices} vertices"
            ),
            MeshProblem::AttributeCount {
                attribute,
                count,
                vertices,
            } => write!(
                f,
                "{attribute} has {count} entries but there are {vertices} positions"
            ),
            MeshProblem::NonFinitePosition { vertex } => {
                write!(f, "vertex {vertex} has a non-finite position (NaN or infinity)")
            }
        }
    }
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }

    pub fn triangle_count(&self) -> usize {
        self.indices.len()
    }

    /// The sum of the triangles' areas |(b − a) × (c − a)| / 2, in double precision: fixed runs
    /// of triangles summed in parallel, then the runs' sums in order (the same number for any
    /// thread count). An index out of range counts as an area of 0.
    pub fn surface_area(&self) -> f64 {
        use rayon::prelude::*;
        let at = |i: u32| self.positions.get(i as usize).map(|p| p.as_dvec3());
        let runs: Vec<f64> = self
            .indices
            .par_chunks(1 << 16)
            .map(|run| {
                run.iter()
                    .map(|t| match t.map(at) {
                        [Some(a), Some(b), Some(c)] => (b - a).cross(c - a).length() / 2.0,
                        _ => 0.0,
                    })
                    .sum::<f64>()
            })
            .collect();
        runs.iter().sum()
    }

    /// Checks what the rasterizer relies on: every index in range, every attribute array as
    /// long as the positions, every position finite.
    pub fn validate(&self) -> Result<(), MeshProblem> {
        let n = self.positions.len();
        let check = |attribute: &'static str, count: usize| {
            if count != n {
                Err(MeshProblem::AttributeCount {
                    attribute,
                    count,
                    vertices: n,
                })
            } else {
                Ok(())
            }
        };
        if let Some(nr) = &self.normals {
            check("NORMAL", nr.len())?;
        }
        for uv in &self.uvs {
            check("TEXCOORD", uv.len())?;
        }
        if let Some(c) = &self.colors {
            check("COLOR", c.len())?;
        }
        if let Some(t) = &self.tangents {
            check("TANGENT", t.len())?;
        }
        if let Some(vertex) = self.positions.iter().position(|p| !p.is_finite()) {
            return Err(MeshProblem::NonFinitePosition { vertex });
        }
        for (t, tri) in self.indices.iter().enumerate() {
            for &i in tri {
                if i as usize >= n {
                    return Err(MeshProblem::IndexOutOfRange {
                        triangle: t,
                        index: i,
                        vertices: n,
                    });
                }
            }
        }
        Ok(())
    }

    /// Appends a copy of vertex `v` (position and every attribute) and returns its index.
    pub fn duplicate_vertex(&mut self, v: u32) -> u32 {
        let v = v as usize;
        self.positions.push(self.positions[v]);
        if let Some(n) = &mut self.normals {
            n.push(n[v]);
        }
        for set in &mut self.uvs {
            set.push(set[v]);
        }
        if let Some(c) = &mut self.colors {
            c.push(c[v]);
        }
        if let Some(t) = &mut self.tangents {
            t.push(t[v]);
        }
        self.positions.len() as u32 - 1
    }

    pub fn bounds(&self) -> Aabb {
        let mut b = Aabb::EMPTY;
        for &p in &self.positions {
            b.grow(p);
        }
        b
    }

    /// Bounds of the mesh after the affine transform `m`.
    pub fn bounds_transformed(&self, m: &Mat4) -> Aabb {
        let mut b = Aabb::EMPTY;
        for &p in &self.positions {
            b.grow(m.transform_point3(p));
        }
        b
    }

    /// Gives every triangle its own three vertices, each with the triangle's plane normal
    /// (a faceted surface; glTF's rule for a primitive without NORMAL). The other attributes
    /// are copied with their vertices; a degenerate triangle gets +Z.
    pub fn make_flat_normals(&mut self) {
        let corners: Vec<u32> = self.indices.iter().flatten().copied().collect();
        let pick = |v: &[Vec3]| corners.iter().map(|&i| v[i as usize]).collect::<Vec<_>>();
        let positions = pick(&self.positions);
        let normals = positions
            .chunks_exact(3)
            .flat_map(|t| {
                let n = (t[1] - t[0])
                    .cross(t[2] - t[0])
                    .try_normalize()
                    .unwrap_or(Vec3::Z);
                [n, n, n]
            })
            .collect();
        self.uvs = self
            .uvs
            .iter()
            .map(|set| corners.iter().map(|&i| set[i as usize]).collect())
            .collect();
        let pick4 = |v: &Option<Vec<Vec4>>| {
            v.as_ref()
                .map(|v| corners.iter().map(|&i| v[i as usize]).collect::<Vec<_>>())
        };
        self.colors = pick4(&self.colors);
        self.tangents = pick4(&self.tangents);
        self.indices = (0..self.indices.len() as u32)
            .map(|t| [3 * t, 3 * t + 1, 3 * t + 2])
            .collect();
        self.positions = positions;
        self.normals = Some(normals);
    }

    /// Fills in per-vertex normals when the mesh has none: the area-weighted average of the
    /// normals of the triangles around each vertex (a cross product's length is twice the
    /// area), smooth everywhere (for generated surfaces; files without normals get
    /// [`Mesh::ensure_creased_normals`]). Vertices that belong to no triangle, or only to
    /// degenerate ones, get +Z.
    pub fn ensure_normals(&mut self) {
        if self.normals.is_some() {
            return;
        }
        let mut acc = vec![Vec3::ZERO; self.positions.len()];
        for tri in &self.indices {
            let [a, b, c] = tri.map(|i| self.positions[i as usize]);
            let n = (b - a).cross(c - a);
            for &i in tri {
                acc[i as usize] += n;
            }
        }
        for n in &mut acc {
            *n = n.try_normalize().unwrap_or(Vec3::Z);
        }
        self.normals = Some(acc);
    }
}

#[cfg(test)]
mod tests {
    use super::generate;

    #[test]
    fn surface_area_is_the_sum_of_the_triangles_areas() {
        // A cube of side 2: 24. A plane of 400 × 400 quads (320,000 triangles, several runs
        // of the parallel sum) of side 3: 9. A sphere approaches 4πr² from below.
        assert!((generate::cube(2.0).surface_area() - 24.0).abs() < 1e-9);
        let plane = generate::plane(3.0, 400, 1.0);
        assert_eq!(plane.indices.len(), 320_000);
        assert!(
            (plane.surface_area() - 9.0).abs() < 1e-6,
            "{}",
            plane.surface_area()
        );
        let a = generate::uv_sphere(1.0, 256, 128).surface_area();
        let want = 4.0 * std::f64::consts::PI;
        assert!(a < want && a > want * 0.999, "{a}");
    }
}
