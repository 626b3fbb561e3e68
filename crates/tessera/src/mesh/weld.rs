//! Welding: merging vertices whose positions are equal within a tolerance, so a mesh's
//! triangles share them (§12.1.2's shared-vertex storage).

use super::Mesh;
use crate::math::Vec3;
use rayon::prelude::*;
use std::collections::HashMap;

/// The mesh keeping vertices `kept` (with all their attributes), triangles remapped by `remap`,
/// and how many vertices went.
fn rebuild(mesh: &Mesh, kept: &[u32], remap: &[u32]) -> (Mesh, usize) {
    fn pick<T: Copy>(v: &[T], kept: &[u32]) -> Vec<T> {
        kept.iter().map(|&i| v[i as usize]).collect()
    }
    let out = Mesh {
        name: mesh.name.clone(),
        positions: pick(&mesh.positions, kept),
        normals: mesh.normals.as_ref().map(|v| pick(v, kept)),
        uvs: mesh.uvs.iter().map(|v| pick(v, kept)).collect(),
        colors: mesh.colors.as_ref().map(|v| pick(v, kept)),
        tangents: mesh.tangents.as_ref().map(|v| pick(v, kept)),
        indices: mesh
            .indices
            .iter()
            .map(|t| t.map(|i| remap[i as usize]))
            .collect(),
    };
    let merged = mesh.positions.len() - out.positions.len();
    (out, merged)
}

/// The mesh without the vertices no triangle uses (their attributes with them), and how many
/// went.
pub fn drop_unused_vertices(mesh: &Mesh) -> (Mesh, usize) {
    let n = mesh.positions.len();
    let mut used = vec![false; n];
    for &i in mesh.indices.iter().flatten() {
        if let Some(u) = used.get_mut(i as usize) {
            *u = true;
        }
    }
    let kept: Vec<u32> = (0..n as u32).filter(|&i| used[i as usize]).collect();
    let mut remap = vec![u32::MAX; n];
    for (new, &old) in kept.iter().enumerate() {
        remap[old as usize] = new as u32;
    }
    rebuild(mesh, &kept, &remap)
}

/// Merges vertices whose positions lie within `eps` of one another (all attributes of the
/// first one kept), drops attributes' later copies, and remaps the triangles. Returns the
/// number of vertices merged away. With `eps` = 0 only identical positions merge (−0 = +0).
///
/// # Example
///
/// Two triangles that share an edge but not its vertices (as an STL file stores them) become
/// one connected piece:
///
/// ```
/// use tessera::math::Vec3;
/// use tessera::mesh::{weld, Mesh};
///
/// let m = Mesh {
///     positions: vec![Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y],
///     indices: vec![[0, 1, 2], [3, 4, 5]],
///     ..Default::default()
/// };
/// let (welded, merged) = weld::weld_positions(&m, 1e-6);
/// assert_eq!((merged, welded.positions.len()), (2, 4));
/// assert_eq!(tessera::mesh::topology::report(&welded, false).components, 1);
/// ```
pub fn weld_positions(mesh: &Mesh, eps: f32) -> (Mesh, usize) {
    let (remap, kept) = position_classes(&mesh.positions, eps);
    rebuild(mesh, &kept, &remap)
}

/// The classes [`weld_positions`] merges: for each position, the index of its class, and for
/// each class, its first position (the one whose attributes a weld keeps).
pub fn position_classes(positions: &[Vec3], eps: f32) -> (Vec<u32>, Vec<u32>) {
    if eps <= 0.0 {
        return exact_classes(positions);
    }
    let cell = if eps > 0.0 { eps * 2.0 } else { 1.0 };
    let key = |p: Vec3| -> [i64; 3] {
        if eps > 0.0 {
            [
                (p.x / cell).floor() as i64,
                (p.y / cell).floor() as i64,
                (p.z / cell).floor() as i64,
            ]
        } else {
            // Exact: the bits of the position, with −0 folded onto +0.
            let b = |x: f32| (if x == 0.0 { 0.0f32 } else { x }).to_bits() as i64;
            [b(p.x), b(p.y), b(p.z)]
        }
    };
    let mut grid: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
    let mut remap = vec![0u32; positions.len()];
    let mut kept: Vec<u32> = Vec::new();
    for (i, &p) in positions.iter().enumerate() {
        let k = key(p);
        let mut found = None;
        if eps > 0.0 {
            'search: for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(list) = grid.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                            for &j in list {
                                if (positions[kept[j as usize] as usize] - p).length() <= eps {
                                    found = Some(j);
                                    break 'search;
                                }
                            }
                        }
                    }
                }
            }
        } else if let Some(list) = grid.get(&k) {
            found = list.first().copied();
        }
        let id = match found {
            Some(j) => j,
            None => {
                let j = kept.len() as u32;
                kept.push(i as u32);
                grid.entry(k).or_default().push(j);
                j
            }
        };
        remap[i] = id;
    }
    (remap, kept)
}

/// [`position_classes`] for equal bits (−0 as +0): each position's index keyed by a 32-bit
/// hash of its bits, the keys radix-sorted (on a big mesh a hash table's inserts are each a
/// cache miss; the sort's passes are not), so equal positions come together with their indices
/// in order; a run of equal hashes is split by the bits themselves where hashes collide. Then
/// the classes are numbered in the order their first positions come.
fn exact_classes(positions: &[Vec3]) -> (Vec<u32>, Vec<u32>) {
    classes_by_hash(positions, hash_bits)
}

/// The bits of a position, −0 folded onto +0.
fn bits(p: Vec3) -> [u32; 3] {
    (p + Vec3::ZERO).to_array().map(f32::to_bits)
}

/// A 32-bit hash of a position's bits (multiply–xorshift mixing).
fn hash_bits(b: [u32; 3]) -> u32 {
    let mut h = (b[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (b[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (b[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    h ^= h >> 29;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    (h >> 32) as u32
}

/// For each position, the smallest index whose position has the same bits (−0 as +0), and
/// whether any position repeats: the classes of exact welding, each named by its first
/// position rather than numbered (numbering takes one more pass, a serial one), in the same
/// order (class k's lead is `kept[k]` of [`position_classes`], and leads increase with k).
pub(crate) fn position_leads(positions: &[Vec3]) -> (Vec<u32>, bool) {
    leads_by_hash(positions, hash_bits)
}

/// [`exact_classes`] with the hash given (tests give a poor one, to make every run collide).
fn classes_by_hash(
    positions: &[Vec3],
    hash: impl Fn([u32; 3]) -> u32 + Sync,
) -> (Vec<u32>, Vec<u32>) {
    let (mut lead, _) = leads_by_hash(positions, hash);
    // A position's lead comes no later than it, so its class is numbered by then.
    let mut kept: Vec<u32> = Vec::new();
    for i in 0..lead.len() {
        lead[i] = if lead[i] as usize == i {
            kept.push(i as u32);
            kept.len() as u32 - 1
        } else {
            lead[lead[i] as usize]
        };
    }
    (lead, kept)
}

/// [`position_leads`] with the hash given.
fn leads_by_hash(positions: &[Vec3], hash: impl Fn([u32; 3]) -> u32 + Sync) -> (Vec<u32>, bool) {
    let mut keys: Vec<u64> = positions
        .par_iter()
        .enumerate()
        .map(|(i, &p)| (hash(bits(p)) as u64) << 32 | i as u64)
        .collect();
    super::radix::sort_by_high32(&mut keys);
    // Runs of equal hashes, each from where it starts (in parallel: a run belongs to the
    // chunk it starts in, and is read on past the chunk's end). Most positions have a run of
    // their own, which needs nothing more; a longer run gives each of its positions, other
    // than the smallest index with its bits, that index as its lead.
    let hash_at = |a: usize| keys[a] >> 32;
    let chunk = 1 << 14;
    let repeats: Vec<(u32, u32)> = (0..keys.len().div_ceil(chunk))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut found = Vec::new();
            let mut run: Vec<([u32; 3], u32)> = Vec::new();
            let end = ((c + 1) * chunk).min(keys.len());
            let mut a = c * chunk;
            while a > 0 && a < end && hash_at(a - 1) == hash_at(a) {
                a += 1; // that run started in an earlier chunk
            }
            while a < end {
                let h = hash_at(a);
                let mut b = a + 1;
                while b < keys.len() && hash_at(b) == h {
                    b += 1;
                }
                if b > a + 1 {
                    // Grouped by bits (colliding hashes split), each group led by its
                    // smallest index; the keys come in index order within the run.
                    run.clear();
                    run.extend(
                        keys[a..b]
                            .iter()
                            .map(|&k| (bits(positions[k as u32 as usize]), k as u32)),
                    );
                    run.sort_unstable();
                    let mut g = 0;
                    for m in 0..run.len() {
                        if run[m].0 != run[g].0 {
                            g = m;
                        }
                        if m != g {
                            found.push((run[m].1, run[g].1));
                        }
                    }
                }
                a = b;
            }
            found
        })
        .collect();
    // lead[i]: the smallest index with position i's bits.
    let mut lead: Vec<u32> = (0..positions.len() as u32).into_par_iter().collect();
    for &(i, l) in &repeats {
        lead[i as usize] = l;
    }
    (lead, !repeats.is_empty())
}

/// Like [`weld_positions`], but a vertex merges only with one whose normal, texture
/// coordinates and colour are also equal (within `eps`), so UV seams and hard edges stay split.
pub fn weld_with_attributes(mesh: &Mesh, eps: f32) -> (Mesh, usize) {
    // Weld positions first, then keep apart the vertices of one position whose attributes differ.
    let mut key_of: HashMap<Vec<i64>, u32> = HashMap::new();
    let q = |x: f32| {
        if eps > 0.0 {
            (x / (eps * 2.0)).round() as i64
        } else {
            (if x == 0.0 { 0.0f32 } else { x }).to_bits() as i64
        }
    };
    let mut remap = vec![0u32; mesh.positions.len()];
    let mut kept: Vec<u32> = Vec::new();
    for i in 0..mesh.positions.len() {
        let mut k: Vec<i64> = mesh.positions[i].to_array().iter().map(|&x| q(x)).collect();
        if let Some(n) = &mesh.normals {
            k.extend(n[i].to_array().iter().map(|&x| q(x)));
        }
        for set in &mesh.uvs {
            k.extend(set[i].to_array().iter().map(|&x| q(x)));
        }
        if let Some(c) = &mesh.colors {
            k.extend(c[i].to_array().iter().map(|&x| q(x)));
        }
        let id = *key_of.entry(k).or_insert_with(|| {
            kept.push(i as u32);
            kept.len() as u32 - 1
        });
        remap[i] = id;
    }
    rebuild(mesh, &kept, &remap)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::generate;

    #[test]
    fn exact_classes_are_equal_bits_numbered_by_first_position() {
        // Positions from a few values (so many repeat), −0 beside +0; the larger set has runs
        // of equal hashes across the chunks the runs are read in.
        let vals = [0.0f32, -0.0, 1.0, 2.5, -3.0];
        let mut r = crate::test_rng::Rng(0x1234_5678_9ABC_DEF1);
        for n in [3000, 40_000] {
            let positions: Vec<Vec3> = (0..n)
                .map(|_| {
                    let mut v = [0.0f32; 3];
                    for x in &mut v {
                        *x = vals[(r.next_u64() % 5) as usize];
                    }
                    Vec3::from_array(v)
                })
                .collect();
            let mut map: HashMap<[u32; 3], u32> = HashMap::new();
            let mut kept = Vec::new();
            let want: Vec<u32> = positions
                .iter()
                .enumerate()
                .map(|(i, &p)| {
                    *map.entry(bits(p)).or_insert_with(|| {
                        kept.push(i as u32);
                        kept.len() as u32 - 1
                    })
                })
                .collect();
            assert_eq!(kept.len(), 4 * 4 * 4);
            // The real hash, one that makes every position collide, and one with two values.
            assert_eq!(exact_classes(&positions), (want.clone(), kept.clone()));
            assert_eq!(
                classes_by_hash(&positions, |_| 7),
                (want.clone(), kept.clone())
            );
            let leads: Vec<u32> = want.iter().map(|&c| kept[c as usize]).collect();
            assert_eq!(position_leads(&positions), (leads.clone(), true));
            assert_eq!(leads_by_hash(&positions, |_| 7), (leads, true));
            assert_eq!(classes_by_hash(&positions, |b| b[0] & 1), (want, kept));
        }
        // Distinct positions: each its own class.
        let line: Vec<Vec3> = (0..50_000)
            .map(|i| Vec3::new(i as f32, 0.5, -1.0))
            .collect();
        let ids: Vec<u32> = (0..50_000).collect();
        assert_eq!(exact_classes(&line), (ids.clone(), ids.clone()));
        assert_eq!(position_leads(&line), (ids, false));
    }

    #[test]
    fn welding_a_cube_leaves_eight_corners() {
        let (m, merged) = weld_positions(&generate::cube(1.0), 0.0);
        assert_eq!(m.positions.len(), 8);
        assert_eq!(merged, 16);
        m.validate().unwrap();
    }

    #[test]
    fn attribute_welding_keeps_seams_and_hard_edges() {
        // The cube's 24 vertices differ in normal per face: nothing merges.
        assert_eq!(weld_with_attributes(&generate::cube(1.0), 0.0).1, 0);
        // The sphere's seam column has different u: it stays split, but its poles repeat
        // (same position, normal and v, different u): nothing merges there either.
        let s = generate::uv_sphere(1.0, 8, 4);
        let (m, merged) = weld_with_attributes(&s, 0.0);
        assert_eq!(merged, 0);
        m.validate().unwrap();
        // Without attributes, every duplicate merges.
        let mut plain = s.clone();
        plain.normals = None;
        plain.uvs.clear();
        assert!(weld_with_attributes(&plain, 0.0).1 > 0);
    }

    #[test]
    fn tolerance_merges_the_sphere_seam() {
        let s = generate::uv_sphere(1.0, 16, 8);
        let (m, _) = weld_positions(&s, 1e-5);
        // 16 columns (the seam column merged), 7 inner rings, and the two poles.
        assert_eq!(m.positions.len(), 16 * 7 + 2);
        m.validate().unwrap();
    }
}
