//! Mesh generators: the demo scene's shapes, built in code with normals and texture coordinates.

use super::Mesh;
use crate::math::{Vec2, Vec3};
use std::f32::consts::{PI, TAU};

/// A UV sphere of `radius` around the origin, pole axis +Y, with `segments` divisions around
/// and `rings` from pole to pole. u runs once around (seam at u = 0 and u = 1, vertices
/// duplicated there), v from 0 at the south pole to 1 at the north pole.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    let segments = segments.max(3);
    let rings = rings.max(2);
    let mut m = Mesh {
        name: "sphere".into(),
        ..Default::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    for r in 0..=rings {
        let v = r as f32 / rings as f32;
        let theta = PI * (1.0 - v); // polar angle from +Y
        for s in 0..=segments {
            let u = s as f32 / segments as f32;
            // The seam column repeats column 0 exactly, and the poles are exact points, so that
            // duplicated vertices share their positions bit for bit.
            let phi = TAU * (s % segments) as f32 / segments as f32;
            // u grows counter-clockwise seen from +Y, so the outside is front-facing.
            let n = if r == 0 {
                -Vec3::Y
            } else if r == rings {
                Vec3::Y
            } else {
                Vec3::new(
                    theta.sin() * phi.sin(),
                    theta.cos(),
                    theta.sin() * phi.cos(),
                )
            };
            m.positions.push(n * radius);
            normals.push(n);
            uvs.push(Vec2::new(u, v));
        }
    }
    let row = segments + 1;
    for r in 0..rings {
        for s in 0..segments {
            let a = r * row + s;
            let b = a + 1;
            let c = a + row;
            let d = c + 1;
            if r != 0 {
                m.indices.push([a, b, d]);
            }
            if r != rings - 1 {
                m.indices.push([a, d, c]);
            }
        }
    }
    m.normals = Some(normals);
    m.uvs = vec![uvs];
    m
}

/// A torus around the +Y axis: `major` radius to the tube's centre, `minor` tube radius.
/// u goes around the main ring, v around the tube.
pub fn torus(major: f32, minor: f32, segments: u32, sides: u32) -> Mesh {
    let segments = segments.max(3);
    let sides = sides.max(3);
    let mut m = Mesh {
        name: "torus".into(),
        ..Default::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    for i in 0..=segments {
        let u = i as f32 / segments as f32;
        // Seam rows and columns repeat the first ones exactly (positions shared bit for bit).
        let phi = TAU * (i % segments) as f32 / segments as f32;
        let dir = Vec3::new(phi.sin(), 0.0, phi.cos());
        for j in 0..=sides {
            let v = j as f32 / sides as f32;
            let psi = TAU * (j % sides) as f32 / sides as f32;
            let n = dir * psi.cos() + Vec3::Y * psi.sin();
            m.positions.push(dir * major + n * minor);
            normals.push(n);
            uvs.push(Vec2::new(u, v));
        }
    }
    let row = sides + 1;
    for i in 0..segments {
        for j in 0..sides {
            let a = i * row + j;
            let b = a + row;
            let c = a + 1;
            let d = b + 1;
            m.indices.push([a, b, d]);
            m.indices.push([a, d, c]);
        }
    }
    m.normals = Some(normals);
    m.uvs = vec![uvs];
    m
}

/// A square in the plane y = 0, side `size`, centred on the origin, facing +Y, split into
/// `divisions`² quads. u runs along +x and v along −z, each from 0 to `uv_scale`, so that an
/// image seen from above (+Y, with −z at the top) is upright.
pub fn plane(size: f32, divisions: u32, uv_scale: f32) -> Mesh {
    let n = divisions.max(1);
    let mut m = Mesh {
        name: "plane".into(),
        ..Default::default()
    };
    let mut uvs = Vec::new();
    for j in 0..=n {
        for i in 0..=n {
            let s = i as f32 / n as f32;
            let t = j as f32 / n as f32;
            m.positions
                .push(Vec3::new((s - 0.5) * size, 0.0, (0.5 - t) * size));
            uvs.push(Vec2::new(s * uv_scale, t * uv_scale));
        }
    }
    let row = n + 1;
    for j in 0..n {
        for i in 0..n {
            let a = j * row + i;
            let b = a + 1;
            let c = a + row;
            let d = c + 1;
            // Counter-clockwise seen from +Y: a (−x,+z), b (+x,+z), d (+x,−z).
            m.indices.push([a, b, d]);
            m.indices.push([a, d, c]);
        }
    }
    m.normals = Some(vec![Vec3::Y; m.positions.len()]);
    m.uvs = vec![uvs];
    m
}

/// An axis-aligned cube of side `size` centred on the origin, 24 vertices (flat faces), each face
/// mapped to the whole unit square.
pub fn cube(size: f32) -> Mesh {
    let h = size * 0.5;
    let mut m = Mesh {
        name: "cube".into(),
        ..Default::default()
    };
    let (mut normals, mut uvs) = (Vec::new(), Vec::new());
    // (normal, u axis, v axis): u × v = normal, so the quads are counter-clockwise from outside.
    let faces = [
        (Vec3::X, Vec3::NEG_Z, Vec3::Y),
        (Vec3::NEG_X, Vec3::Z, Vec3::Y),
        (Vec3::Y, Vec3::X, Vec3::NEG_Z),
        (Vec3::NEG_Y, Vec3::X, Vec3::Z),
        (Vec3::Z, Vec3::X, Vec3::Y),
        (Vec3::NEG_Z, Vec3::NEG_X, Vec3::Y),
    ];
    for (n, du, dv) in faces {
        let base = m.positions.len() as u32;
        for (s, t) in [(0.0, 0.0), (1.0, 0.0), (1.0, 1.0), (0.0, 1.0)] {
            m.positions
                .push((n + du * (2.0 * s - 1.0) + dv * (2.0 * t - 1.0)) * h);
            normals.push(n);
            uvs.push(Vec2::new(s, t));
        }
        m.indices.push([base, base + 1, base + 2]);
        m.indices.push([base, base + 2, base + 3]);
    }
    m.normals = Some(normals);
    m.uvs = vec![uvs];
    m
}

/// An icosphere: the icosahedron subdivided `level` times (each triangle into four), vertices
/// pushed onto the sphere of `radius`. Shared vertices throughout (no seams), so it is a closed
/// manifold of genus 0: V − E + F = 2. No texture coordinates.
pub fn icosphere(radius: f32, level: u32) -> Mesh {
    let t = (1.0 + 5f32.sqrt()) / 2.0;
    let mut pos: Vec<Vec3> = [
        (-1.0, t, 0.0),
        (1.0, t, 0.0),
        (-1.0, -t, 0.0),
        (1.0, -t, 0.0),
        (0.0, -1.0, t),
        (0.0, 1.0, t),
        (0.0, -1.0, -t),
        (0.0, 1.0, -t),
        (t, 0.0, -1.0),
        (t, 0.0, 1.0),
        (-t, 0.0, -1.0),
        (-t, 0.0, 1.0),
    ]
    .iter()
    .map(|&(x, y, z)| Vec3::new(x, y, z).normalize())
    .collect();
    let mut tris: Vec<[u32; 3]> = vec![
        [0, 11, 5],
        [0, 5, 1],
        [0, 1, 7],
        [0, 7, 10],
        [0, 10, 11],
        [1, 5, 9],
        [5, 11, 4],
        [11, 10, 2],
        [10, 7, 6],
        [7, 1, 8],
        [3, 9, 4],
        [3, 4, 2],
        [3, 2, 6],
        [3, 6, 8],
        [3, 8, 9],
        [4, 9, 5],
        [2, 4, 11],
        [6, 2, 10],
        [8, 6, 7],
        [9, 8, 1],
    ];
    for _ in 0..level.min(8) {
        let mut mid: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
        let mut midpoint = |a: u32, b: u32, pos: &mut Vec<Vec3>| -> u32 {
            *mid.entry((a.min(b), a.max(b))).or_insert_with(|| {
                pos.push(((pos[a as usize] + pos[b as usize]) * 0.5).normalize());
                pos.len() as u32 - 1
            })
        };
        let mut next = Vec::with_capacity(tris.len() * 4);
        for [a, b, c] in tris {
            let (ab, bc, ca) = (
                midpoint(a, b, &mut pos),
                midpoint(b, c, &mut pos),
                midpoint(c, a, &mut pos),
            );
            next.extend_from_slice(&[[a, ab, ca], [b, bc, ab], [c, ca, bc], [ab, bc, ca]]);
        }
        tris = next;
    }
    Mesh {
        name: "icosphere".into(),
        normals: Some(pos.clone()),
        positions: pos.iter().map(|&p| p * radius).collect(),
        indices: tris,
        ..Default::default()
    }
}

/// The frame turning +Y into the pole (z) of the text's spherical and cylindrical maps.
fn y_pole() -> crate::math::Mat4 {
    crate::math::Mat4::from_cols_array_2d(&[
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ])
}

/// [`icosphere`] with spherical texture coordinates (pole +Y), vertices duplicated along the
/// seam and at the poles so the texture does not wrap across triangles.
pub fn icosphere_textured(radius: f32, level: u32) -> Mesh {
    let mut m = icosphere(radius, level);
    super::uv::assign_uvs(
        &mut m,
        &crate::texture::TexCoordFn::Spherical(y_pole()),
        true,
    );
    m
}

/// [`cylinder`] with cylindrical texture coordinates (u around +Y, v up the side), the seam
/// duplicated; the caps take the same map (their centres at the poles).
pub fn cylinder_textured(radius: f32, height: f32, segments: u32, caps: bool) -> Mesh {
    let mut m = cylinder(radius, height, segments, caps);
    // Map y ∈ [0, height] onto the map's z ∈ [−1, 1].
    let frame = y_pole()
        * crate::math::Mat4::from_translation(Vec3::new(0.0, -1.0, 0.0))
        * crate::math::Mat4::from_scale(Vec3::new(1.0, 2.0 / height.max(1e-9), 1.0));
    super::uv::assign_uvs(
        &mut m,
        &crate::texture::TexCoordFn::Cylindrical(frame),
        true,
    );
    m
}

/// [`mobius`] with texture coordinates: u along the band, v across it. At the join the band
/// meets itself flipped, so the last quad uses copies of the first two vertices with u = 1 and v
/// swapped (the texture continues across the join instead of wrapping back).
pub fn mobius_textured(radius: f32, width: f32, segments: u32) -> Mesh {
    let mut m = mobius(radius, width, segments);
    let n = segments.max(3);
    let mut uv: Vec<Vec2> = (0..2 * n)
        .map(|k| Vec2::new((k / 2) as f32 / n as f32, (k % 2) as f32))
        .collect();
    let (c0, c1) = (m.positions.len() as u32, m.positions.len() as u32 + 1);
    for (src, v) in [(1usize, 0.0), (0usize, 1.0)] {
        m.positions.push(m.positions[src]);
        if let Some(nr) = &mut m.normals {
            nr.push(nr[src]);
        }
        uv.push(Vec2::new(1.0, v));
    }
    let last = m.indices.len() - 2;
    for t in &mut m.indices[last..] {
        for i in t.iter_mut() {
            *i = match *i {
                1 => c0,
                0 => c1,
                other => other,
            };
        }
    }
    m.uvs = vec![uv];
    m
}

/// A cylinder about +Y from y = 0 to y = `height`, `segments` around, open at both ends (two
/// boundary loops) or with `caps` (fan caps around centre vertices: closed). Shared vertices
/// around the seam, so no texture coordinates.
pub fn cylinder(radius: f32, height: f32, segments: u32, caps: bool) -> Mesh {
    let n = segments.max(3);
    let mut m = Mesh {
        name: "cylinder".into(),
        ..Default::default()
    };
    for i in 0..n {
        let a = TAU * i as f32 / n as f32;
        let (x, z) = (a.sin() * radius, a.cos() * radius);
        m.positions.push(Vec3::new(x, 0.0, z));
        m.positions.push(Vec3::new(x, height, z));
    }
    for i in 0..n {
        let (a, b) = (2 * i, 2 * ((i + 1) % n));
        m.indices.push([a, b, b + 1]);
        m.indices.push([a, b + 1, a + 1]);
    }
    if caps {
        let (bottom, top) = (m.positions.len() as u32, m.positions.len() as u32 + 1);
        m.positions.push(Vec3::ZERO);
        m.positions.push(Vec3::new(0.0, height, 0.0));
        for i in 0..n {
            let (a, b) = (2 * i, 2 * ((i + 1) % n));
            m.indices.push([bottom, b, a]);
            m.indices.push([top, a + 1, b + 1]);
        }
    }
    m.ensure_normals();
    m
}

/// A Möbius band: a strip of `segments` quads around a circle of `radius`, `width` wide,
/// turning half a turn, its ends joined with the twist. One boundary curve; not orientable.
pub fn mobius(radius: f32, width: f32, segments: u32) -> Mesh {
    let n = segments.max(3);
    let mut m = Mesh {
        name: "mobius".into(),
        ..Default::default()
    };
    for i in 0..n {
        let a = TAU * i as f32 / n as f32;
        let t = a / 2.0;
        let c = Vec3::new(a.cos(), 0.0, a.sin()) * radius;
        let d = Vec3::new(a.cos() * t.cos(), t.sin(), a.sin() * t.cos()) * (width / 2.0);
        m.positions.push(c - d);
        m.positions.push(c + d);
    }
    for i in 0..n {
        let (a0, a1) = (2 * i, 2 * i + 1);
        let (b0, b1) = if i + 1 == n {
            (1, 0)
        } else {
            (2 * i + 2, 2 * i + 3)
        };
        m.indices.push([a0, b0, b1]);
        m.indices.push([a0, b1, a1]);
    }
    m.ensure_normals();
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Each triangle's winding agrees with the stored normals (front faces outward).
    fn assert_outward(m: &Mesh) {
        let normals = m.normals.as_ref().unwrap();
        for tri in &m.indices {
            let [a, b, c] = tri.map(|i| m.positions[i as usize]);
            let g = (b - a).cross(c - a);
            let avg: Vec3 = tri.iter().map(|&i| normals[i as usize]).sum();
            assert!(g.dot(avg) > 0.0, "{} triangle {tri:?} winds inward", m.name);
        }
    }

    #[test]
    fn generators_are_valid_and_outward() {
        for m in [
            uv_sphere(1.0, 24, 12),
            torus(1.0, 0.3, 24, 12),
            plane(2.0, 3, 1.0),
            cube(2.0),
        ] {
            m.validate().unwrap();
            assert_outward(&m);
        }
    }

    #[test]
    fn textured_variants_have_uvs_and_no_seam_wrap() {
        for m in [
            icosphere_textured(1.0, 2),
            cylinder_textured(1.0, 2.0, 16, false),
        ] {
            m.validate().unwrap();
            let uv = &m.uvs[0];
            for t in &m.indices {
                let us = t.map(|i| uv[i as usize].x);
                let span = us.iter().cloned().fold(f32::MIN, f32::max)
                    - us.iter().cloned().fold(f32::MAX, f32::min);
                assert!(span <= 0.5, "{} triangle wraps: {us:?}", m.name);
            }
        }
        let mb = mobius_textured(1.0, 0.4, 12);
        mb.validate().unwrap();
        for t in &mb.indices {
            let us = t.map(|i| mb.uvs[0][i as usize].x);
            assert!(
                us.iter().cloned().fold(f32::MIN, f32::max)
                    - us.iter().cloned().fold(f32::MAX, f32::min)
                    <= 0.2
            );
        }
        let c = cylinder_textured(1.0, 2.0, 16, false);
        let vs: Vec<f32> = c.uvs[0].iter().map(|q| q.y).collect();
        assert!(vs.iter().any(|&v| v.abs() < 1e-5) && vs.iter().any(|&v| (v - 1.0).abs() < 1e-5));
    }

    #[test]
    fn more_generators_have_the_expected_topology() {
        use crate::mesh::topology::report;
        let r = report(&icosphere(1.0, 2), false);
        assert_eq!(
            (r.faces, r.euler_characteristic, r.genus),
            (320, 2, Some(0))
        );
        assert!(r.is_manifold && r.is_consistently_oriented);
        let open = report(&cylinder(1.0, 2.0, 12, false), false);
        assert_eq!(
            (open.boundary_loops, open.euler_characteristic, open.genus),
            (Some(2), 0, Some(0))
        );
        let closed = report(&cylinder(1.0, 2.0, 12, true), false);
        assert!(closed.is_manifold && closed.is_consistently_oriented);
        assert_eq!(closed.genus, Some(0));
        let mb = report(&mobius(1.0, 0.4, 16), false);
        assert!(!mb.is_orientable && mb.is_manifold_with_boundary);
        assert_eq!(mb.boundary_loops, Some(1));
        for m in [icosphere(1.0, 1), cylinder(1.0, 1.0, 8, true)] {
            m.validate().unwrap();
        }
    }

    #[test]
    fn sphere_counts_and_radius() {
        let m = uv_sphere(2.0, 16, 8);
        // Two triangles per quad except one at each pole row.
        assert_eq!(m.indices.len(), (16 * 8 * 2 - 2 * 16) as usize);
        for p in &m.positions {
            assert!((p.length() - 2.0).abs() < 1e-5);
        }
    }

    #[test]
    fn cube_euler_characteristic_after_welding_positions() {
        // V − E + F = 2 for a closed genus-0 surface, counted on distinct positions.
        let m = cube(1.0);
        let mut verts: Vec<[i32; 3]> = m
            .positions
            .iter()
            .map(|p| [(p.x * 2.0) as i32, (p.y * 2.0) as i32, (p.z * 2.0) as i32])
            .collect();
        let key = verts.clone();
        verts.sort();
        verts.dedup();
        let mut edges = std::collections::HashSet::new();
        for t in &m.indices {
            for k in 0..3 {
                let a = key[t[k] as usize];
                let b = key[t[(k + 1) % 3] as usize];
                edges.insert(if a < b { (a, b) } else { (b, a) });
            }
        }
        let chi = verts.len() as i64 - edges.len() as i64 + m.indices.len() as i64;
        assert_eq!(chi, 2);
    }
}
