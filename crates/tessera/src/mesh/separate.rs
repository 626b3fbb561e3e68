//! Separate-triangle storage (§12.1.2): every triangle holds its own three vertices, the
//! simplest layout and the largest. Conversions to and from the indexed (shared-vertex) mesh,
//! and the memory each uses, for the text's space comparison.

use super::Mesh;
use crate::math::{Vec2, Vec3, Vec4};
use std::collections::HashMap;

/// One vertex with all its attributes.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct SoupVertex {
    pub position: Vec3,
    pub normal: Option<Vec3>,
    pub uv: Option<Vec2>,
    pub color: Option<Vec4>,
}

/// Triangles as independent vertex triples.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct TriangleSoup {
    pub triangles: Vec<[SoupVertex; 3]>,
}

impl TriangleSoup {
    /// Expands an indexed mesh (its first UV set) into separate triangles.
    pub fn from_indexed(m: &Mesh) -> TriangleSoup {
        let vertex = |i: u32| {
            let i = i as usize;
            SoupVertex {
                position: m.positions[i],
                normal: m.normals.as_ref().map(|n| n[i]),
                uv: m.uvs.first().map(|u| u[i]),
                color: m.colors.as_ref().map(|c| c[i]),
            }
        };
        TriangleSoup {
            triangles: m.indices.iter().map(|t| t.map(vertex)).collect(),
        }
    }

    /// Shares vertices whose position and attributes are all exactly equal (−0 = +0).
    pub fn to_indexed(&self) -> Mesh {
        let bits = |v: &[f32]| -> Vec<u32> {
            v.iter()
                .map(|&x| (if x == 0.0 { 0.0f32 } else { x }).to_bits())
                .collect()
        };
        let mut map: HashMap<Vec<u32>, u32> = HashMap::new();
        let mut out = Mesh::default();
        let first = self.triangles.first().map(|t| t[0]);
        let (has_n, has_uv, has_c) = first
            .map(|v| (v.normal.is_some(), v.uv.is_some(), v.color.is_some()))
            .unwrap_or((false, false, false));
        let (mut normals, mut uvs, mut colors) = (Vec::new(), Vec::new(), Vec::new());
        for t in &self.triangles {
            let idx = t.map(|v| {
                let mut key = bits(&v.position.to_array());
                key.extend(bits(&v.normal.unwrap_or_default().to_array()));
                key.extend(bits(&v.uv.unwrap_or_default().to_array()));
                key.extend(bits(&v.color.unwrap_or_default().to_array()));
                *map.entry(key).or_insert_with(|| {
                    out.positions.push(v.position);
                    normals.push(v.normal.unwrap_or(Vec3::Z));
                    uvs.push(v.uv.unwrap_or_default());
                    colors.push(v.color.unwrap_or(Vec4::ONE));
                    out.positions.len() as u32 - 1
                })
            });
            out.indices.push(idx);
        }
        out.normals = has_n.then_some(normals);
        out.uvs = if has_uv { vec![uvs] } else { Vec::new() };
        out.colors = has_c.then_some(colors);
        out
    }

    /// Bytes used: per triangle three vertices of position (12) and whichever attributes exist
    /// (normal 12, UV 8, colour 16).
    pub fn memory_bytes(&self) -> usize {
        let per = self
            .triangles
            .first()
            .map(|t| {
                vertex_bytes(
                    t[0].normal.is_some(),
                    t[0].uv.is_some(),
                    t[0].color.is_some(),
                )
            })
            .unwrap_or(12);
        self.triangles.len() * 3 * per
    }
}

fn vertex_bytes(n: bool, uv: bool, c: bool) -> usize {
    12 + if n { 12 } else { 0 } + if uv { 8 } else { 0 } + if c { 16 } else { 0 }
}

impl Mesh {
    /// Bytes used by the indexed storage: each vertex once (position and attributes) and three
    /// 4-byte indices per triangle. (Compare [`TriangleSoup::memory_bytes`].)
    pub fn memory_bytes(&self) -> usize {
        let per = vertex_bytes(
            self.normals.is_some(),
            !self.uvs.is_empty(),
            self.colors.is_some(),
        ) + 8 * self.uvs.len().saturating_sub(1);
        self.positions.len() * per + self.indices.len() * 12
    }

    /// The bytes [`TriangleSoup::from_indexed`] of this mesh would use (counted, not built).
    pub fn separate_memory_bytes(&self) -> usize {
        let per = vertex_bytes(
            self.normals.is_some(),
            !self.uvs.is_empty(),
            self.colors.is_some(),
        );
        self.indices.len() * 3 * per
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    #[test]
    fn round_trip_and_space() {
        let m = generate::torus(1.0, 0.3, 32, 16);
        let soup = TriangleSoup::from_indexed(&m);
        assert_eq!(soup.triangles.len(), m.indices.len());
        let back = soup.to_indexed();
        assert_eq!(
            back.positions.len(),
            m.positions.len(),
            "every shared vertex recovered"
        );
        assert_eq!(back.indices.len(), m.indices.len());
        // Same triangles in space.
        for (a, b) in m.indices.iter().zip(&back.indices) {
            assert_eq!(
                a.map(|i| m.positions[i as usize]),
                b.map(|i| back.positions[i as usize])
            );
        }
        // The text's comparison: a closed mesh has about twice as many triangles as vertices, so
        // separate triangles take about 6 vertex records per vertex against 1 plus 6 indices.
        let (ix, sep) = (m.memory_bytes(), soup.memory_bytes());
        assert_eq!(m.separate_memory_bytes(), sep);
        assert_eq!(sep, m.indices.len() * 3 * (12 + 12 + 8));
        assert!(sep > 2 * ix, "indexed {ix} B vs separate {sep} B");
    }
}
