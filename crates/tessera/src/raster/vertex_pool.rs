//! A frame's vertex pool: each vertex the vertex stage made, as its clip-space position and
//! as many of its attributes ([`ClipVertex::var`], in their order) as the frame's shaders
//! read. A surface without textures needs six attributes of the twenty-four (world position
//! and normal), 40 bytes a vertex instead of 112; a shadow map none, 16 bytes. The pool is
//! written once a frame and read by setup (clipping) and shading, so its size is memory
//! traffic and, in a process that renders once, fresh pages the kernel must clear.

use super::vertex::{var, ClipVertex, NV};
use crate::math::{Vec3, Vec4};

/// How many of [`ClipVertex::var`] a pool keeps: always a prefix of the attributes, so
/// [`var`]'s offsets hold in every width.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Width {
    /// None: the clip-space position alone (shadow maps).
    Clip,
    /// World position and normal.
    Normal,
    /// Those and both UV sets.
    Surface,
    /// Those and the vertex colour.
    Colored,
    /// Those and Gouraud's light terms.
    Lit,
    /// Every attribute, tangent included.
    All,
}

impl Width {
    /// The number of attributes kept.
    pub const fn attributes(self) -> usize {
        match self {
            Width::Clip => 0,
            Width::Normal => var::NORMAL + 3,
            Width::Surface => var::UV1 + 2,
            Width::Colored => var::COLOR + 4,
            Width::Lit => var::SPECULAR + 3,
            Width::All => NV,
        }
    }

    /// Bytes a vertex takes at this width.
    pub const fn bytes_per_vertex(self) -> usize {
        4 * (4 + self.attributes())
    }

    /// The width a surface reads: what the general fragment path and the run shaders read of
    /// a mesh with (or without) colours and tangents, shaded with (or without) light terms at
    /// the vertices, its material reading a UV set (or none). The vertex stage writes the
    /// tangent and colour slots of such a mesh and the light terms under Gouraud shading;
    /// every shader reads them only then, and the UV sets only for a material that reads
    /// one.
    pub fn of_surface(colors: bool, vertex_light: bool, tangents: bool, uvs: bool) -> Width {
        if tangents {
            Width::All
        } else if vertex_light {
            Width::Lit
        } else if colors {
            Width::Colored
        } else if uvs {
            Width::Surface
        } else {
            Width::Normal
        }
    }
}

/// One stored vertex: its clip-space position and its first `N` attributes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Row<const N: usize> {
    pub clip: [f32; 4],
    pub var: [f32; N],
}

impl<const N: usize> Row<N> {
    /// The stored part of `v`.
    #[inline(always)]
    pub fn of(v: &ClipVertex) -> Row<N> {
        let mut var = [0.0; N];
        var.copy_from_slice(&v.var[..N]);
        Row {
            clip: v.clip.to_array(),
            var,
        }
    }

    /// The stored part of [`ClipVertex::UNUSED`].
    pub const UNUSED: Row<N> = Row {
        clip: [f32::NAN; 4],
        var: [0.0; N],
    };
}

/// The rows of a pool at each width.
#[derive(Clone, Debug)]
pub(crate) enum Rows {
    W0(Vec<Row<0>>),
    W6(Vec<Row<{ Width::Normal.attributes() }>>),
    W10(Vec<Row<{ Width::Surface.attributes() }>>),
    W14(Vec<Row<{ Width::Colored.attributes() }>>),
    W20(Vec<Row<{ Width::Lit.attributes() }>>),
    W24(Vec<Row<NV>>),
}

/// `$body` with `$rows` bound to the pool's `Vec<Row<N>>` of whatever width it has (by
/// reference, as `$pool` is given).
macro_rules! each_width {
    ($pool:expr, $rows:ident => $body:expr) => {
        match $pool {
            $crate::raster::vertex_pool::Rows::W0($rows) => $body,
            $crate::raster::vertex_pool::Rows::W6($rows) => $body,
            $crate::raster::vertex_pool::Rows::W10($rows) => $body,
            $crate::raster::vertex_pool::Rows::W14($rows) => $body,
            $crate::raster::vertex_pool::Rows::W20($rows) => $body,
            $crate::raster::vertex_pool::Rows::W24($rows) => $body,
        }
    };
}
pub(crate) use each_width;

/// A vertex of a pool as shaders read it: the clip-space position and the attributes kept.
#[derive(Clone, Copy, Debug)]
pub struct PoolVertex<'a> {
    pub clip: Vec4,
    pub var: &'a [f32],
}

/// The attributes every width but [`Width::Clip`] keeps: world position and normal.
pub const POS_NORMAL: usize = Width::Normal.attributes();

impl<'a> PoolVertex<'a> {
    #[inline(always)]
    pub fn get3(&self, at: usize) -> Vec3 {
        let a: &[f32] = &self.var[at..at + 3];
        Vec3::new(a[0], a[1], a[2])
    }

    /// The world position and normal ([`POS_NORMAL`]) as one array, read without further
    /// bounds checks; zero in a pool of [`Width::Clip`], which no shader reads.
    #[inline(always)]
    pub fn pos_normal(&self) -> &'a [f32; POS_NORMAL] {
        self.var.first_chunk().unwrap_or(&[0.0; POS_NORMAL])
    }

    /// UV set 0 (a pool of [`Width::Surface`] or wider).
    #[inline(always)]
    pub fn uv0(&self) -> [f32; 2] {
        let a: &[f32] = &self.var[var::UV0..var::UV0 + 2];
        [a[0], a[1]]
    }
}

impl ClipVertex {
    /// The vertex as a pool's reader sees it, every attribute kept.
    pub fn as_pooled(&self) -> PoolVertex<'_> {
        PoolVertex {
            clip: self.clip,
            var: &self.var,
        }
    }
}

/// A frame's vertices at one [`Width`].
#[derive(Clone, Debug)]
pub struct VertexPool {
    pub(crate) rows: Rows,
}

impl Default for VertexPool {
    fn default() -> Self {
        VertexPool::new(Width::All)
    }
}

impl VertexPool {
    /// An empty pool of `width`.
    pub fn new(width: Width) -> VertexPool {
        let rows = match width {
            Width::Clip => Rows::W0(Vec::new()),
            Width::Normal => Rows::W6(Vec::new()),
            Width::Surface => Rows::W10(Vec::new()),
            Width::Colored => Rows::W14(Vec::new()),
            Width::Lit => Rows::W20(Vec::new()),
            Width::All => Rows::W24(Vec::new()),
        };
        VertexPool { rows }
    }

    /// The pool emptied and at `width`: its memory is kept when the width is the one it had
    /// (a frame like the last reuses the last one's pool).
    pub fn reset(&mut self, width: Width) {
        if self.width() == width {
            each_width!(&mut self.rows, r => r.clear());
        } else {
            *self = VertexPool::new(width);
        }
    }

    pub fn width(&self) -> Width {
        match self.rows {
            Rows::W0(_) => Width::Clip,
            Rows::W6(_) => Width::Normal,
            Rows::W10(_) => Width::Surface,
            Rows::W14(_) => Width::Colored,
            Rows::W20(_) => Width::Lit,
            Rows::W24(_) => Width::All,
        }
    }

    pub fn len(&self) -> usize {
        each_width!(&self.rows, r => r.len())
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Vertex `i`.
    #[inline(always)]
    pub fn get(&self, i: usize) -> PoolVertex<'_> {
        each_width!(&self.rows, r => {
            let r = &r[i];
            PoolVertex {
                clip: Vec4::from_array(r.clip),
                var: &r.var,
            }
        })
    }

    /// The vertices of a triangle (its corners' indices `v`), written out rather than mapped:
    /// an array `map` over this lookup compiles to a call per corner.
    #[inline(always)]
    pub fn corners(&self, v: [u32; 3]) -> [PoolVertex<'_>; 3] {
        [
            self.get(v[0] as usize),
            self.get(v[1] as usize),
            self.get(v[2] as usize),
        ]
    }

    /// The world position of vertex `i`.
    #[inline]
    pub fn position(&self, i: usize) -> Vec3 {
        self.get(i).get3(var::POS)
    }

    /// Vertex `i` whole: the attributes the pool does not keep as the vertex stage leaves
    /// them for a mesh without them (zero, the colour white).
    pub fn vertex(&self, i: usize) -> ClipVertex {
        let v = self.get(i);
        let mut var = [0.0; NV];
        var[var::COLOR..var::COLOR + 4].fill(1.0);
        var[..v.var.len()].copy_from_slice(v.var);
        ClipVertex { clip: v.clip, var }
    }

    /// Appends the stored part of `v`.
    pub fn push(&mut self, v: &ClipVertex) {
        each_width!(&mut self.rows, r => r.push(Row::of(v)));
    }

    /// Appends vertices 0..n that `stage` makes, in parallel.
    pub fn par_extend(&mut self, n: usize, stage: impl Fn(usize) -> ClipVertex + Sync) {
        use rayon::prelude::*;
        each_width!(&mut self.rows, r => {
            r.par_extend((0..n).into_par_iter().map(|i| Row::of(&stage(i))))
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vertex(k: f32) -> ClipVertex {
        let mut var = [0.0; NV];
        for (i, v) in var.iter_mut().enumerate() {
            *v = k + i as f32;
        }
        ClipVertex {
            clip: Vec4::new(k, k + 0.5, 0.25, 1.0),
            var,
        }
    }

    #[test]
    fn a_pool_keeps_the_prefix_of_its_width_and_fills_the_rest_as_the_stage_does() {
        for width in [
            Width::Clip,
            Width::Normal,
            Width::Surface,
            Width::Colored,
            Width::Lit,
            Width::All,
        ] {
            let mut pool = VertexPool::new(Width::All);
            pool.reset(width);
            assert_eq!(pool.width(), width);
            pool.push(&vertex(3.0));
            pool.push(&ClipVertex::UNUSED);
            pool.push(&ClipVertex::UNUSED);
            assert_eq!(pool.len(), 3);
            let n = width.attributes();
            let v = pool.get(0);
            assert_eq!(v.var.len(), n);
            assert_eq!(v.clip, Vec4::new(3.0, 3.5, 0.25, 1.0));
            let whole = pool.vertex(0);
            for i in 0..NV {
                let want = if i < n {
                    3.0 + i as f32
                } else if (var::COLOR..var::COLOR + 4).contains(&i) {
                    1.0
                } else {
                    0.0
                };
                assert_eq!(whole.var[i], want, "{width:?} attribute {i}");
            }
            assert!(pool.get(2).clip.is_nan());
            assert_eq!(width.bytes_per_vertex(), 16 + 4 * n);
        }
    }

    #[test]
    fn a_surface_reads_the_widths_its_attributes_need() {
        assert_eq!(Width::of_surface(false, false, false, false), Width::Normal);
        assert_eq!(Width::of_surface(false, false, false, true), Width::Surface);
        assert_eq!(Width::of_surface(true, false, false, false), Width::Colored);
        assert_eq!(Width::of_surface(true, true, false, false), Width::Lit);
        assert_eq!(Width::of_surface(false, false, true, false), Width::All);
        // Each width holds the attributes the ones below it hold.
        assert!(Width::Normal.attributes() > var::NORMAL + 2);
        assert!(Width::Surface.attributes() > var::UV1 + 1);
        assert!(Width::Colored.attributes() > var::COLOR + 3);
        assert!(Width::Lit.attributes() > var::SPECULAR + 2);
        assert_eq!(Width::All.attributes(), NV);
    }
}
