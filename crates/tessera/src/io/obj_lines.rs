//! OBJ's line (`l`) and point (`p`) elements. They are not faces: a polyline through its
//! vertices and a set of points, drawn by the line renderer (a point as a dot), never
//! triangulated. tobj reads `l` as a face and drops `p`, so they are taken out of the text
//! before tobj sees it (each such line becomes a comment, so line numbers stay) and read here.

use crate::math::Vec3;

/// The `l` and `p` elements of a file: each polyline's vertices, and the points, with the
/// `usemtl` material name in effect at each (for its colour).
#[derive(Debug, Default)]
pub(crate) struct LinesAndPoints {
    pub(crate) polylines: Vec<(Vec<Vec3>, Option<String>)>,
    pub(crate) points: Vec<(Vec3, Option<String>)>,
    /// Every `v` of the file (for a file of vertices alone: a point cloud).
    pub(crate) vertices: Vec<Vec3>,
}

/// Takes the `l` and `p` elements out of `text` (commenting their lines out), resolving
/// their vertex references (1-based, or negative: relative to the vertices so far). Returns
/// the first bad line (1-based) and the problem.
pub(crate) fn take_lines_and_points(
    text: &mut String,
) -> std::result::Result<LinesAndPoints, (usize, String)> {
    let mut out = LinesAndPoints::default();
    let mut positions: Vec<Vec3> = Vec::new();
    let mut material: Option<String> = None;
    let mut ranges: Vec<usize> = Vec::new();
    let mut offset = 0;
    for (n, line) in text.split_inclusive('\n').enumerate() {
        let start = offset;
        offset += line.len();
        let body = line.split('#').next().unwrap_or("");
        let mut tokens = body.split_whitespace();
        let keyword = tokens.next();
        match keyword {
            Some("v") => {
                // Unreadable coordinates are tobj's to report; a placeholder keeps the count.
                let c: Vec<f32> = tokens.take(3).filter_map(|t| t.parse().ok()).collect();
                positions.push(match c[..] {
                    [x, y, z] => Vec3::new(x, y, z),
                    _ => Vec3::splat(f32::NAN),
                });
            }
            Some("usemtl") => {
                let name = body.trim_start()["usemtl".len()..].trim();
                material = (!name.is_empty()).then(|| name.to_string());
            }
            Some(k @ ("l" | "p")) => {
                let mut verts = Vec::new();
                for corner in tokens {
                    let index = corner.split('/').next().unwrap_or("");
                    let i: i64 = index.parse().map_err(|_| {
                        (
                            n + 1,
                            format!("'{k}' element: '{corner}' is not a vertex index"),
                        )
                    })?;
                    let count = positions.len() as i64;
                    let resolved = if i > 0 { i - 1 } else { count + i };
                    if i == 0 || resolved < 0 || resolved >= count {
                        return Err((
                            n + 1,
                            format!(
                                "'{k}' element: vertex {i} does not exist ({count} vertices so far)"
                            ),
                        ));
                    }
                    verts.push(positions[resolved as usize]);
                }
                if k == "l" {
                    if verts.len() < 2 {
                        return Err((n + 1, "'l' element with fewer than two vertices".into()));
                    }
                    out.polylines.push((verts, material.clone()));
                } else {
                    out.points
                        .extend(verts.into_iter().map(|p| (p, material.clone())));
                }
                ranges.push(start);
            }
            _ => {}
        }
    }
    // Comment the elements out, last first so the earlier offsets stay right.
    for &start in ranges.iter().rev() {
        text.insert(start, '#');
    }
    out.vertices = positions;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lines_and_points_are_taken_out_and_resolved() {
        let mut text =
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl red\nl 1 2 3\np -1 1\nf 1 2 3\nl 1/1 -2\n"
                .to_string();
        let got = take_lines_and_points(&mut text).unwrap();
        assert_eq!(
            text,
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nusemtl red\n#l 1 2 3\n#p -1 1\nf 1 2 3\n#l 1/1 -2\n"
        );
        assert_eq!(got.polylines.len(), 2);
        assert_eq!(
            got.polylines[0].0,
            vec![Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0)]
        );
        assert_eq!(got.polylines[0].1.as_deref(), Some("red"));
        assert_eq!(got.polylines[1].0, vec![Vec3::ZERO, Vec3::X]);
        let points: Vec<Vec3> = got.points.iter().map(|p| p.0).collect();
        assert_eq!(points, vec![Vec3::new(1.0, 1.0, 0.0), Vec3::ZERO]);
        for bad in [
            "v 0 0 0\nl 1 2\n",
            "v 0 0 0\np 0\n",
            "v 0 0 0\nl 1\n",
            "l x 1\n",
        ] {
            let mut t = bad.to_string();
            let (line, _) = take_lines_and_points(&mut t).unwrap_err();
            assert_eq!(line, 2.min(bad.lines().count()), "{bad:?}");
        }
    }
}
