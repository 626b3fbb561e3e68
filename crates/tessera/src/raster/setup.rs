//! Triangle setup: clip space → fixed-point sample coordinates, orientation, the top-left fill
//! rule and the per-triangle constants the rasterizer and the shader need.
//!
//! Edge functions are evaluated exactly in integers: positions are snapped to 1/4096 of a sample
//! ([`SUBPIXEL_BITS`]) and products are taken in i64, so two triangles sharing an edge agree on
//! every sample: with the top-left rule each sample on a shared edge belongs to exactly one.

use super::vertex::ClipVertex;
use crate::math::Vec4;

/// Bits of sub-sample precision of snapped vertex positions (GPUs commonly use 8; with i64
/// edge functions we can afford 12, which keeps grazing surfaces closer to exact).
pub const SUBPIXEL_BITS: u32 = 12;
/// One sample in fixed point.
pub const ONE: i64 = 1 << SUBPIXEL_BITS;
const HALF: i64 = ONE / 2;

/// A triangle ready for rasterization, oriented so that its doubled signed area is positive.
///
/// Kept small (96 bytes): a frame of a million triangles writes and reads back one of these
/// per triangle, so its size is memory traffic. Fixed-point positions inside the clip volume's
/// guard band fit an i32 (edge products are taken in i64); the barycentrics' steps are derived
/// when asked for ([`SetupTri::barycentric_steps`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SetupTri {
    /// 1 / area, the area being twice the triangle's in fixed point squared, > 0 (so that the
    /// screen-space barycentrics are E_k · inv_area).
    pub inv_area: f64,
    /// Indices of its vertices in the frame's vertex pool.
    pub v: [u32; 3],
    /// Fixed-point sample-space positions.
    pub x: [i32; 3],
    pub y: [i32; 3],
    /// Inclusive sample bounding box, clipped to the screen: x0, y0, x1, y1.
    pub bbox: [i32; 4],
    /// The depth test's key at each vertex (affine in screen space, smaller nearer; see
    /// [`DepthKey`]).
    pub z: [f32; 3],
    /// 1/w at each vertex (1 for screen-space interpolation).
    pub inv_w: [f32; 3],
    /// The instance the triangle belongs to.
    pub instance: u32,
    /// Per edge (edge k is opposite vertex k): 0 if it is a top or left edge, −1 otherwise, so
    /// that `E_k + bias_k ≥ 0` is the inclusion test.
    pub bias: [i8; 3],
    /// Seen from the front (counter-clockwise in the y-up image plane).
    pub front: bool,
}

const _: () = assert!(std::mem::size_of::<SetupTri>() == 96);

/// What the depth test compares, per sample: a quantity affine in screen space (so it can
/// be interpolated by the screen-space barycentrics) that grows with the distance from the
/// eye.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DepthKey {
    /// z/w, for orthographic views (w = 1): affine in the distance itself.
    ZOverW,
    /// −1/w, for perspective views (w is the distance along the view axis). z/w crowds toward
    /// 1 as 1 − znear/d, so an f32 resolves a distance d only to about d²·2⁻²⁴/znear: a few
    /// units at a thousand for a file's camera with znear = 0.05, and nearby surfaces fight.
    /// 1/w keeps the float's relative precision, d·2⁻²⁴, at any distance (the precision a
    /// reversed depth buffer gets on a GPU).
    Reciprocal,
}

impl DepthKey {
    /// The key of clip-space position `c`.
    #[inline]
    pub fn of(self, c: Vec4) -> f32 {
        match self {
            DepthKey::ZOverW => c.z / c.w,
            DepthKey::Reciprocal => -1.0 / c.w,
        }
    }

    /// The depth key for a view: reciprocal for perspective, z/w for orthographic.
    pub fn for_view(orthographic: bool) -> DepthKey {
        if orthographic {
            DepthKey::ZOverW
        } else {
            DepthKey::Reciprocal
        }
    }
}

/// Clip space → sample space for a target of `width`×`height` samples, and the depth key.
#[derive(Clone, Copy, Debug)]
pub struct Viewport {
    pub width: u32,
    pub height: u32,
    pub depth: DepthKey,
}

impl Viewport {
    /// Homogeneous divide and viewport transform: x_s = (x/w + 1)/2 · W, y_s = (1 − y/w)/2 · H
    /// (y down), snapped to fixed point.
    #[inline]
    pub fn to_fixed(&self, c: Vec4) -> (i64, i64) {
        let xs = (c.x / c.w + 1.0) * 0.5 * self.width as f32;
        let ys = (1.0 - c.y / c.w) * 0.5 * self.height as f32;
        (
            (xs as f64 * ONE as f64).round() as i64,
            (ys as f64 * ONE as f64).round() as i64,
        )
    }
}

/// The edge function of the directed edge a→b at p: twice the signed area of (a, b, p);
/// positive on the inside of a positively oriented triangle.
#[inline]
pub fn edge(ax: i64, ay: i64, bx: i64, by: i64, px: i64, py: i64) -> i64 {
    (bx - ax) * (py - ay) - (by - ay) * (px - ax)
}

/// Whether a→b is a top edge (horizontal, interior below it in y-down space) or a left edge
/// (interior to its right) of a positively oriented triangle.
#[inline]
fn is_top_left(ax: i64, ay: i64, bx: i64, by: i64) -> bool {
    let (dx, dy) = (bx - ax, by - ay);
    (dy == 0 && dx > 0) || dy < 0
}

/// The centre of sample index `i` in fixed point.
#[inline]
pub fn sample_center(i: i32) -> i64 {
    i as i64 * ONE + HALF
}

/// A vertex after the homogeneous divide and the viewport transform, as triangle setup reads
/// it: computed once per vertex of the frame's pool (a vertex is shared by about six triangles
/// of a closed mesh) into a compact array, so that setup reads 20 bytes a corner instead of a
/// whole [`ClipVertex`] and does not repeat the divide and the snap.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenVertex {
    /// Fixed-point sample-space position ([`Viewport::to_fixed`]); meaningful only when
    /// `code` is 0: inside the clip volume a coordinate lies within 4096 samples of a side of
    /// at most 32768 samples, so |x| < (32768 + 4096) · 4096 < 2^31.
    pub x: i32,
    pub y: i32,
    /// The depth key ([`DepthKey::of`]).
    pub z: f32,
    /// 1/w.
    pub inv_w: f32,
    /// The clip volume's outcode (bit k: outside plane k), or [`ScreenVertex::NON_FINITE`].
    pub code: u8,
}

impl ScreenVertex {
    /// The code of a vertex with a coordinate that is not finite.
    pub const NON_FINITE: u8 = 0x80;

    /// The screen vertex of [`ClipVertex::UNUSED`] (not finite).
    pub const UNUSED: ScreenVertex = ScreenVertex {
        x: 0,
        y: 0,
        z: 0.0,
        inv_w: 0.0,
        code: Self::NON_FINITE,
    };

    /// The screen vertex of `v`, with its outcode against `vol`.
    #[inline]
    pub fn new(vp: &Viewport, vol: &super::clip::ClipVolume, v: &ClipVertex) -> ScreenVertex {
        let c = v.clip;
        if !c.is_finite() {
            return Self::UNUSED;
        }
        let code = vol.outcode(v);
        let (x, y) = if code == 0 { vp.to_fixed(c) } else { (0, 0) };
        ScreenVertex {
            x: x as i32,
            y: y as i32,
            z: vp.depth.of(c),
            inv_w: 1.0 / c.w,
            code,
        }
    }
}

/// Sets up the triangle with vertices `verts` (indices `v` into the pool). Returns None for
/// degenerate (zero-area) triangles, triangles culled as back faces, and ones covering no sample.
pub fn setup_triangle(
    vp: &Viewport,
    v: [u32; 3],
    verts: [&ClipVertex; 3],
    perspective: bool,
    cull_back: bool,
    instance: u32,
) -> Option<SetupTri> {
    let mut x = [0i64; 3];
    let mut y = [0i64; 3];
    let mut z = [0f32; 3];
    let mut inv_w = [1f32; 3];
    for k in 0..3 {
        let c = verts[k].clip;
        (x[k], y[k]) = vp.to_fixed(c);
        z[k] = vp.depth.of(c);
        if perspective {
            inv_w[k] = 1.0 / c.w;
        }
    }
    // Clipped triangles stay inside the guard band; anything else is not drawn.
    let fits = |c: &i64| i32::try_from(*c).is_ok();
    if !(x.iter().all(fits) && y.iter().all(fits)) {
        return None;
    }
    setup_snapped(vp, v, (x, y, z, inv_w), cull_back, instance)
}

/// [`setup_triangle`] of three [`ScreenVertex`]es inside the clip volume (the same triangle,
/// bit for bit).
#[inline]
pub fn setup_screen(
    vp: &Viewport,
    v: [u32; 3],
    s: [&ScreenVertex; 3],
    perspective: bool,
    cull_back: bool,
    instance: u32,
) -> Option<SetupTri> {
    let x = s.map(|s| i64::from(s.x));
    let y = s.map(|s| i64::from(s.y));
    let z = s.map(|s| s.z);
    let inv_w = if perspective {
        s.map(|s| s.inv_w)
    } else {
        [1.0; 3]
    };
    setup_snapped(vp, v, (x, y, z, inv_w), cull_back, instance)
}

/// Setup from the corners' fixed-point positions, depth keys and 1/w.
#[inline]
fn setup_snapped(
    vp: &Viewport,
    v: [u32; 3],
    (mut x, mut y, mut z, mut inv_w): ([i64; 3], [i64; 3], [f32; 3], [f32; 3]),
    cull_back: bool,
    instance: u32,
) -> Option<SetupTri> {
    let mut v = v;
    let mut area = edge(x[0], y[0], x[1], y[1], x[2], y[2]);
    if area == 0 {
        return None;
    }
    // Counter-clockwise in the y-up image plane is negative here (y points down).
    let front = area < 0;
    if cull_back && !front {
        return None;
    }
    if area < 0 {
        x.swap(1, 2);
        y.swap(1, 2);
        z.swap(1, 2);
        inv_w.swap(1, 2);
        v.swap(1, 2);
        area = -area;
    }
    let bias: [i8; 3] = std::array::from_fn(|k| {
        let (a, b) = ((k + 1) % 3, (k + 2) % 3);
        if is_top_left(x[a], y[a], x[b], y[b]) {
            0
        } else {
            -1
        }
    });
    let (minx, maxx) = (x.iter().min()?, x.iter().max()?);
    let (miny, maxy) = (y.iter().min()?, y.iter().max()?);
    // Samples whose centres lie in [min, max]: i·ONE + HALF ≥ min  ⇔  i ≥ ⌈(min − HALF)/ONE⌉.
    let x0 = (minx - HALF).div_euclid(ONE) + i64::from((minx - HALF).rem_euclid(ONE) != 0);
    let y0 = (miny - HALF).div_euclid(ONE) + i64::from((miny - HALF).rem_euclid(ONE) != 0);
    let x1 = (maxx - HALF).div_euclid(ONE);
    let y1 = (maxy - HALF).div_euclid(ONE);
    let x0 = x0.max(0);
    let y0 = y0.max(0);
    let x1 = x1.min(vp.width as i64 - 1);
    let y1 = y1.min(vp.height as i64 - 1);
    if x0 > x1 || y0 > y1 {
        return None;
    }
    let t = SetupTri {
        inv_area: 1.0 / area as f64,
        v,
        x: x.map(|c| c as i32),
        y: y.map(|c| c as i32),
        bbox: [x0 as i32, y0 as i32, x1 as i32, y1 as i32],
        z,
        inv_w,
        instance,
        bias,
        front,
    };
    // A small triangle (a box of at most 2×2 sample centres, as most of a dense mesh's are in
    // a small image) that covers none of them draws nothing: drop it here rather than keep,
    // bin and rasterize it.
    let (bw, bh) = (x1 - x0 + 1, y1 - y0 + 1);
    if bw * bh <= 4 && !t.covers_any_small(bw as usize, (bw * bh) as usize) {
        return None;
    }
    Some(t)
}

/// The samples of a box at most four samples large, as offsets from its first sample, by
/// the box's width (1–4): row by row.
const SMALL_BOX: [[(i64, i64); 4]; 5] = [
    [(0, 0); 4],
    [(0, 0), (0, 1), (0, 2), (0, 3)],
    [(0, 0), (1, 0), (0, 1), (1, 1)],
    [(0, 0), (1, 0), (2, 0), (0, 0)],
    [(0, 0), (1, 0), (2, 0), (3, 0)],
];

impl SetupTri {
    /// Whether the triangle covers any of the `count` (≤ 4) samples of its bounding box,
    /// `width` samples wide: the four candidates tested without branches (a dense mesh's
    /// triangles mostly have such boxes, and a third of them cover no sample centre).
    #[inline]
    fn covers_any_small(&self, width: usize, count: usize) -> bool {
        let (dx, dy) = self.edge_steps();
        let first = self.edges_at(self.bbox[0], self.bbox[1]);
        let b = self.bias.map(i64::from);
        let mut any = false;
        for (m, &(i, j)) in SMALL_BOX[width.min(4)].iter().enumerate() {
            let at = |k: usize| first[k] + b[k] + i * dx[k] + j * dy[k];
            any |= (m < count) & (at(0) >= 0) & (at(1) >= 0) & (at(2) >= 0);
        }
        any
    }

    /// The three edge functions at the centre of sample (sx, sy); E_k is opposite vertex k.
    #[inline]
    pub fn edges_at(&self, sx: i32, sy: i32) -> [i64; 3] {
        let (px, py) = (sample_center(sx), sample_center(sy));
        let (x, y) = (self.x.map(i64::from), self.y.map(i64::from));
        [
            edge(x[1], y[1], x[2], y[2], px, py),
            edge(x[2], y[2], x[0], y[0], px, py),
            edge(x[0], y[0], x[1], y[1], px, py),
        ]
    }

    /// Change of each edge function per sample step in x and in y.
    #[inline]
    pub fn edge_steps(&self) -> ([i64; 3], [i64; 3]) {
        let (x, y) = (self.x.map(i64::from), self.y.map(i64::from));
        let mut dx = [0; 3];
        let mut dy = [0; 3];
        for k in 0..3 {
            let (a, b) = ((k + 1) % 3, (k + 2) % 3);
            dx[k] = -(y[b] - y[a]) * ONE;
            dy[k] = (x[b] - x[a]) * ONE;
        }
        (dx, dy)
    }

    /// Whether the sample with edge values `e` is covered (top-left rule).
    #[inline]
    pub fn covers(&self, e: &[i64; 3]) -> bool {
        let b = self.bias.map(i64::from);
        (e[0] + b[0]) >= 0 && (e[1] + b[1]) >= 0 && (e[2] + b[2]) >= 0
    }

    /// Screen-space barycentric coordinates λ_k = E_k / area.
    #[inline]
    pub fn barycentrics(&self, e: &[i64; 3]) -> [f32; 3] {
        let inv = self.inv_area;
        [
            (e[0] as f64 * inv) as f32,
            (e[1] as f64 * inv) as f32,
            (e[2] as f64 * inv) as f32,
        ]
    }

    /// Derivatives of the screen-space barycentrics per sample step: (dλ/dx, dλ/dy), constant
    /// over the triangle.
    #[inline]
    pub fn barycentric_steps(&self) -> ([f32; 3], [f32; 3]) {
        let (dx, dy) = self.edge_steps();
        let inv = self.inv_area;
        (
            dx.map(|d| (d as f64 * inv) as f32),
            dy.map(|d| (d as f64 * inv) as f32),
        )
    }
}
