//! Cubemaps (§11.2.1): six square textures on the faces of a cube, looked up by direction with
//! the OpenGL face convention (GL 4.6 Table 8.19, which is the table the text prints).
//!
//! The face is chosen by the direction's largest-magnitude coordinate; on it
//! (s, t) = ½ (1 + (s_c, t_c) / |m_a|) with
//!
//! | face | s_c | t_c |
//! |---|---|---|
//! | +x | −z | −y |
//! | −x | +z | −y |
//! | +y | +x | +z |
//! | −y | +x | −z |
//! | +z | +x | −y |
//! | −z | −x | −y |
//!
//! (The text says φ₋ₓ serves points on the face x = +1; its formulas are GL's, where the face
//! at x > 0 is +x, and that is what we implement.) As in every GL application, t runs *down* a
//! face image as image files store it (row 0 at the top), so the lookup reads our texture at
//! (u, v) = (s, 1 − t). Each face is filtered on its own, clamped at its edges.

use super::{DownsampleFilter, Footprint, MipMap, Sampler, TexelCounter, Texture, Wrap};
use crate::math::{Vec2, Vec3, Vec4};
use crate::mode::modes;

/// The faces in GL's order.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Face {
    PosX = 0,
    NegX = 1,
    PosY = 2,
    NegY = 3,
    PosZ = 4,
    NegZ = 5,
}

pub const FACES: [Face; 6] = [
    Face::PosX,
    Face::NegX,
    Face::PosY,
    Face::NegY,
    Face::PosZ,
    Face::NegZ,
];

modes! {
    /// How six faces are packed into one image.
    pub enum CubeLayout ("cube layout") {
        /// 4×3 faces: +y above, then −x +z +x −z, then −y below (+z's column).
        HorizontalCross = "horizontal-cross" | "hcross",
        /// 3×4 faces: +y, then −x +z +x, then −y, then −z upside down, all in the middle column.
        VerticalCross = "vertical-cross" | "vcross",
        /// 6×1 faces: +x −x +y −y +z −z.
        Strip = "strip" | "6x1",
    }
}

/// The face and the GL (s, t) on it for direction d (any length; zero gives +x's centre).
#[inline]
pub fn face_coords(d: Vec3) -> (Face, Vec2) {
    let a = d.abs();
    let (face, sc, tc, ma) = if a.x >= a.y && a.x >= a.z {
        if d.x >= 0.0 {
            (Face::PosX, -d.z, -d.y, a.x)
        } else {
            (Face::NegX, d.z, -d.y, a.x)
        }
    } else if a.y >= a.z {
        if d.y >= 0.0 {
            (Face::PosY, d.x, d.z, a.y)
        } else {
            (Face::NegY, d.x, -d.z, a.y)
        }
    } else if d.z >= 0.0 {
        (Face::PosZ, d.x, -d.y, a.z)
    } else {
        (Face::NegZ, -d.x, -d.y, a.z)
    };
    if !(ma > 0.0) || !ma.is_finite() {
        return (Face::PosX, Vec2::splat(0.5));
    }
    (
        face,
        Vec2::new(0.5 * (1.0 + sc / ma), 0.5 * (1.0 + tc / ma)),
    )
}

/// The derivative of (s, t) on `face` with respect to a change dd of the direction at d.
fn face_derivative(face: Face, d: Vec3, dd: Vec3) -> Vec2 {
    // (s_c, t_c, m_a) as linear functions of d; s = ½(1 + s_c/m_a) ⇒ ds = ½(ds_c m_a − s_c dm_a)/m_a².
    let pick = |v: Vec3| -> (f32, f32, f32) {
        match face {
            Face::PosX => (-v.z, -v.y, v.x),
            Face::NegX => (v.z, -v.y, -v.x),
            Face::PosY => (v.x, v.z, v.y),
            Face::NegY => (v.x, -v.z, -v.y),
            Face::PosZ => (v.x, -v.y, v.z),
            Face::NegZ => (-v.x, -v.y, -v.z),
        }
    };
    let (sc, tc, ma) = pick(d);
    let (dsc, dtc, dma) = pick(dd);
    if ma == 0.0 {
        return Vec2::ZERO;
    }
    let inv = 0.5 / (ma * ma);
    Vec2::new((dsc * ma - sc * dma) * inv, (dtc * ma - tc * dma) * inv)
}

/// Six square faces, each with its own mipmap.
#[derive(Clone, Debug)]
pub struct CubeMap {
    faces: Vec<MipMap>,
}

impl CubeMap {
    /// From six face textures in GL order (+x −x +y −y +z −z), each stored as our textures are
    /// (row 0 at the bottom of the picture). All must be square and the same size.
    pub fn from_faces(faces: Vec<Texture>, filter: DownsampleFilter) -> Result<CubeMap, String> {
        if faces.len() != 6 {
            return Err(format!("a cubemap needs 6 faces, got {}", faces.len()));
        }
        let n = faces[0].width();
        for (k, f) in faces.iter().enumerate() {
            if f.width() != n || f.height() != n {
                return Err(format!(
                    "face {k} is {}×{}, expected {n}×{n} like face 0",
                    f.width(),
                    f.height()
                ));
            }
        }
        Ok(CubeMap {
            faces: faces
                .into_iter()
                .map(|f| MipMap::new(f, filter, (Wrap::ClampToEdge, Wrap::ClampToEdge)))
                .collect(),
        })
    }

    /// Cuts the six faces out of one image laid out as `layout`.
    pub fn from_layout(
        img: &Texture,
        layout: CubeLayout,
        filter: DownsampleFilter,
    ) -> Result<CubeMap, String> {
        let (cols, rows) = match layout {
            CubeLayout::HorizontalCross => (4, 3),
            CubeLayout::VerticalCross => (3, 4),
            CubeLayout::Strip => (6, 1),
        };
        let (w, h) = (img.width(), img.height());
        if w % cols != 0 || h % rows != 0 || w / cols != h / rows {
            return Err(format!(
                "a {layout} cubemap image must be {cols}n×{rows}n pixels, got {w}×{h}"
            ));
        }
        let n = w / cols;
        // (column, row from the top of the picture, rotated 180°) per face in GL order.
        let cells: [(u32, u32, bool); 6] = match layout {
            CubeLayout::HorizontalCross => [
                (2, 1, false),
                (0, 1, false),
                (1, 0, false),
                (1, 2, false),
                (1, 1, false),
                (3, 1, false),
            ],
            CubeLayout::VerticalCross => [
                (2, 1, false),
                (0, 1, false),
                (1, 0, false),
                (1, 2, false),
                (1, 1, false),
                (1, 3, true),
            ],
            CubeLayout::Strip => [
                (0, 0, false),
                (1, 0, false),
                (2, 0, false),
                (3, 0, false),
                (4, 0, false),
                (5, 0, false),
            ],
        };
        let faces = cells
            .iter()
            .map(|&(c, r, rot)| {
                let mut texels = Vec::with_capacity((n * n) as usize);
                // Our rows count from the bottom: the cell's bottom row is picture row (r+1)n−1.
                let j_bottom = h - (r + 1) * n;
                for j in 0..n {
                    for i in 0..n {
                        let (si, sj) = if rot { (n - 1 - i, n - 1 - j) } else { (i, j) };
                        texels.push(img.texel(c * n + si, j_bottom + sj));
                    }
                }
                Texture::new(n, n, texels)
            })
            .collect();
        CubeMap::from_faces(faces, filter)
    }

    pub fn face(&self, f: Face) -> &MipMap {
        &self.faces[f as usize]
    }

    /// Reads the cubemap in direction `d`; `dd_dx`, `dd_dy` are the direction's screen
    /// derivatives (for the footprint on the face).
    pub fn sample<C: TexelCounter>(
        &self,
        sampler: &Sampler,
        d: Vec3,
        dd_dx: Vec3,
        dd_dy: Vec3,
        count: &mut C,
    ) -> Vec4 {
        let (face, st) = face_coords(d);
        let ds_dx = face_derivative(face, d, dd_dx);
        let ds_dy = face_derivative(face, d, dd_dy);
        // (u, v) = (s, 1 − t).
        let uv = Vec2::new(st.x, 1.0 - st.y);
        let fp = Footprint {
            dx: Vec2::new(ds_dx.x, -ds_dx.y),
            dy: Vec2::new(ds_dy.x, -ds_dy.y),
        };
        let mut s = *sampler;
        s.wrap_u = Wrap::ClampToEdge;
        s.wrap_v = Wrap::ClampToEdge;
        s.sample_counted(self.face(face), uv, &fp, count)
    }
}

/// A built-in cube for tests and demos: each face the numbered test image tinted by its face
/// (+x red, −x cyan, +y green, −y magenta, +z blue, −z yellow).
pub fn test_cube(size: u32) -> Result<CubeMap, String> {
    let tints = [
        Vec4::new(1.0, 0.35, 0.35, 1.0),
        Vec4::new(0.35, 1.0, 1.0, 1.0),
        Vec4::new(0.35, 1.0, 0.35, 1.0),
        Vec4::new(1.0, 0.35, 1.0, 1.0),
        Vec4::new(0.35, 0.35, 1.0, 1.0),
        Vec4::new(1.0, 1.0, 0.35, 1.0),
    ];
    let base = super::test_image::numbered_test_image(size, 4);
    let faces = tints
        .iter()
        .map(|&t| {
            Texture::new(
                base.width(),
                base.height(),
                base.texels().into_iter().map(|c| c * t).collect(),
            )
        })
        .collect();
    CubeMap::from_faces(faces, DownsampleFilter::Box)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faces_follow_the_gl_table() {
        // Face centres.
        for (d, f) in [
            (Vec3::X, Face::PosX),
            (-Vec3::X, Face::NegX),
            (Vec3::Y, Face::PosY),
            (-Vec3::Y, Face::NegY),
            (Vec3::Z, Face::PosZ),
            (-Vec3::Z, Face::NegZ),
        ] {
            let (face, st) = face_coords(d * 3.0);
            assert_eq!(face, f);
            assert!((st - Vec2::splat(0.5)).length() < 1e-6);
        }
        // Off-centre points, one per face, checked against the table by hand.
        let (f, st) = face_coords(Vec3::new(1.0, 0.5, 0.25)); // +x: s = ½(1 − z/x), t = ½(1 − y/x)
        assert_eq!(f, Face::PosX);
        assert!((st - Vec2::new(0.375, 0.25)).length() < 1e-6);
        let (f, st) = face_coords(Vec3::new(-1.0, 0.5, 0.25)); // −x: s = ½(1 + z/|x|), t = ½(1 − y/|x|)
        assert_eq!(f, Face::NegX);
        assert!((st - Vec2::new(0.625, 0.25)).length() < 1e-6);
        let (f, st) = face_coords(Vec3::new(0.5, 1.0, 0.25)); // +y: (½(1 + x/y), ½(1 + z/y))
        assert_eq!(f, Face::PosY);
        assert!((st - Vec2::new(0.75, 0.625)).length() < 1e-6);
        let (f, st) = face_coords(Vec3::new(0.5, -1.0, 0.25)); // −y: (½(1 + x/|y|), ½(1 − z/|y|))
        assert_eq!(f, Face::NegY);
        assert!((st - Vec2::new(0.75, 0.375)).length() < 1e-6);
        let (f, st) = face_coords(Vec3::new(0.5, 0.25, 1.0)); // +z: (½(1 + x/z), ½(1 − y/z))
        assert_eq!(f, Face::PosZ);
        assert!((st - Vec2::new(0.75, 0.375)).length() < 1e-6);
        let (f, st) = face_coords(Vec3::new(0.5, 0.25, -1.0)); // −z: (½(1 − x/|z|), ½(1 − y/|z|))
        assert_eq!(f, Face::NegZ);
        assert!((st - Vec2::new(0.25, 0.375)).length() < 1e-6);
    }

    #[test]
    fn neighbouring_faces_meet_along_shared_edges() {
        // Just either side of the +x/+z edge (x = z), the two faces give the same t and the
        // s coordinates at their touching edges (+x's s = 0 meets +z's s = 1).
        let (fa, a) = face_coords(Vec3::new(1.0, 0.3, 0.9999));
        let (fb, b) = face_coords(Vec3::new(0.9999, 0.3, 1.0));
        assert_eq!((fa, fb), (Face::PosX, Face::PosZ));
        assert!(a.x < 1e-3 && b.x > 1.0 - 1e-3);
        assert!((a.y - b.y).abs() < 1e-3);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let d = Vec3::new(0.8, 0.3, -0.4);
        let dd = Vec3::new(0.01, -0.02, 0.015);
        let (face, st) = face_coords(d);
        let (_, st2) = face_coords(d + dd * 1e-2);
        let fd = (st2 - st) / 1e-2;
        let an = face_derivative(face, d, dd);
        assert!((fd - an).length() < 1e-4, "{fd} vs {an}");
    }

    #[test]
    fn layouts_cut_the_same_faces() {
        // Build a horizontal cross whose faces are constant colours k/10, k = face index.
        let n = 4;
        let mut cross = vec![Vec4::ZERO; (16 * n * n * 3) as usize / 4 * 4];
        let (w, h) = (4 * n, 3 * n);
        cross.resize((w * h) as usize, Vec4::ZERO);
        let cells = [(2, 1), (0, 1), (1, 0), (1, 2), (1, 1), (3, 1)];
        for (k, &(c, r)) in cells.iter().enumerate() {
            for y in 0..n {
                for x in 0..n {
                    let j = h - 1 - (r * n + y); // picture row → our row
                    cross[(j * w + c * n + x) as usize] = Vec4::splat(k as f32 / 10.0);
                }
            }
        }
        let cube = CubeMap::from_layout(
            &Texture::new(w, h, cross),
            CubeLayout::HorizontalCross,
            DownsampleFilter::Box,
        )
        .unwrap();
        for (k, f) in FACES.iter().enumerate() {
            assert!(
                (cube.face(*f).base().texel(1, 2).x - k as f32 / 10.0).abs() < 1e-6,
                "face {k}"
            );
        }
        assert!(CubeMap::from_layout(
            &Texture::new(10, 3, vec![Vec4::ZERO; 30]),
            CubeLayout::Strip,
            DownsampleFilter::Box
        )
        .is_err());
    }

    #[test]
    fn lookup_reads_the_right_face() {
        let cube = test_cube(64).unwrap();
        let s = Sampler::new(super::super::Filter::Bilinear, Wrap::ClampToEdge);
        let c = cube.sample(
            &s,
            Vec3::new(0.0, 0.0, -5.0),
            Vec3::ZERO,
            Vec3::ZERO,
            &mut (),
        );
        // −z is tinted yellow: red and green high, blue low.
        assert!(c.x > 2.0 * c.z && c.y > 2.0 * c.z, "{c}");
    }
}
