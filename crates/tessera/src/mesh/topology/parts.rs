//! The pieces the topology report, the problem finder, repair and the half-edge build share:
//! union–find, compressed adjacency lists, triangle sides sorted by edge, orientation flips
//! propagated over edges, and the fans around a vertex.

/// Union–find with path halving.
pub(crate) struct Dsu(Vec<u32>);

impl Dsu {
    pub(crate) fn new(n: usize) -> Dsu {
        Dsu((0..n as u32).collect())
    }
    pub(crate) fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            let p = self.0[self.0[x as usize] as usize];
            self.0[x as usize] = p;
            x = p;
        }
        x
    }
    pub(crate) fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a as usize] = b;
        }
    }
}

/// Union–find in which every element carries a parity relative to its class's root, for
/// two-colouring under constraints "a and b differ" or "a and b agree" (orientation flips over
/// shared edges): a constraint against the colouring found so far is a contradiction.
pub(crate) struct ParityDsu {
    /// Each element's parent, with the element's parity relative to it in the top bit
    /// ([`PARITY`]): one array, so a step up a path is one memory access.
    link: Vec<u32>,
    /// An upper bound on the height of each root's tree (union by rank keeps paths short).
    rank: Vec<u8>,
}

/// The parity bit of a [`ParityDsu`] link.
const PARITY: u32 = 1 << 31;

impl ParityDsu {
    /// Elements 0..n, each its own class; n is at most 2³¹ (a triangle count).
    pub(crate) fn new(n: usize) -> ParityDsu {
        assert!(n as u64 <= PARITY as u64, "{n} elements");
        ParityDsu {
            link: (0..n as u32).collect(),
            rank: vec![0; n],
        }
    }

    /// The root of `x` and the parity of `x` relative to it; the path is halved on the way
    /// (each element passed points at its grandparent, its parity made relative to it).
    pub(crate) fn find(&mut self, mut x: u32) -> (u32, bool) {
        let mut acc = 0;
        loop {
            let e = self.link[x as usize];
            let p = e & !PARITY;
            if p == x {
                return (x, acc != 0);
            }
            let pe = self.link[p as usize];
            let g = pe & !PARITY;
            if g == p {
                return (p, (acc ^ e) & PARITY != 0);
            }
            let par = (e ^ pe) & PARITY;
            self.link[x as usize] = g | par;
            acc ^= par;
            x = g;
        }
    }

    /// Records that `a` and `b` differ (`differ`) or agree; false if that contradicts what
    /// was recorded before.
    pub(crate) fn union(&mut self, a: u32, b: u32, differ: bool) -> bool {
        let ((ra, pa), (rb, pb)) = (self.find(a), self.find(b));
        if ra == rb {
            return pa ^ pb == differ;
        }
        // colour(a) = colour(ra) ⊕ pa, likewise for b: linking one root under the other with
        // parity q gives colour(a) ⊕ colour(b) = q ⊕ pa ⊕ pb, which must be `differ`.
        let q = if pa ^ pb ^ differ { PARITY } else { 0 };
        let (low, high) = if self.rank[ra as usize] < self.rank[rb as usize] {
            (ra, rb)
        } else {
            (rb, ra)
        };
        self.link[low as usize] = high | q;
        if self.rank[low as usize] == self.rank[high as usize] {
            self.rank[high as usize] += 1;
        }
        true
    }
}

/// Compressed adjacency lists: the neighbours of item i are `items[start[i]..start[i + 1]]`.
pub(crate) struct Csr<T> {
    start: Vec<u32>,
    items: Vec<T>,
}

/// Where each of `n` vertices' corners start in a list of the corners grouped by vertex
/// (n + 1 offsets, the last the corner count): the counts' prefix sums, a counting sort's
/// first half.
pub(crate) fn corner_starts(n: usize, tris: &[[u32; 3]]) -> Vec<u32> {
    let mut start = vec![0u32; n + 1];
    for t in tris {
        for &v in t {
            start[v as usize + 1] += 1;
        }
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    start
}

impl Csr<u32> {
    /// Each of `n` vertices' triangles (indices into `tris`, in order), by counting.
    pub(crate) fn incidence(n: usize, tris: &[[u32; 3]]) -> Csr<u32> {
        let start = corner_starts(n, tris);
        let mut fill = start.clone();
        let mut items = vec![0u32; tris.len() * 3];
        for (ti, t) in tris.iter().enumerate() {
            for &v in t {
                items[fill[v as usize] as usize] = ti as u32;
                fill[v as usize] += 1;
            }
        }
        Csr { start, items }
    }
}

impl<T: Copy + Default> Csr<T> {
    /// From (owner, item) pairs for `n` owners.
    pub(crate) fn new(n: usize, pairs: &[(u32, T)]) -> Csr<T> {
        let mut start = vec![0u32; n + 1];
        for &(o, _) in pairs {
            start[o as usize + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut items = vec![T::default(); pairs.len()];
        for &(o, it) in pairs {
            items[fill[o as usize] as usize] = it;
            fill[o as usize] += 1;
        }
        Csr { start, items }
    }

    pub(crate) fn of(&self, i: u32) -> &[T] {
        &self.items[self.start[i as usize] as usize..self.start[i as usize + 1] as usize]
    }
}

/// One triangle side: (smaller vertex, larger vertex, triangle, traversed smaller → larger).
type Side = (u32, u32, u32, bool);

/// All sides of `tris` sorted by edge, and the start of each edge's run (plus the end).
pub(crate) fn sorted_sides(tris: &[[u32; 3]]) -> (Vec<Side>, Vec<u32>) {
    let mut sides: Vec<Side> = Vec::with_capacity(tris.len() * 3);
    for (ti, t) in tris.iter().enumerate() {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            sides.push((a.min(b), a.max(b), ti as u32, a < b));
        }
    }
    sides.sort_unstable_by_key(|s| ((s.0 as u64) << 32) | s.1 as u64);
    let mut runs = Vec::with_capacity(sides.len() / 2 + 1);
    for i in 0..sides.len() {
        if i == 0 || (sides[i].0, sides[i].1) != (sides[i - 1].0, sides[i - 1].1) {
            runs.push(i as u32);
        }
    }
    runs.push(sides.len() as u32);
    (sides, runs)
}

/// Over valence-2 edges, each triangle's neighbours and whether the two must differ in flip
/// (they traverse their shared edge the same way).
pub(crate) fn flip_constraints(f: usize, sides: &[Side], runs: &[u32]) -> Csr<(u32, bool)> {
    let mut pairs = Vec::new();
    for w in runs.windows(2) {
        if w[1] - w[0] == 2 {
            let (a, b) = (sides[w[0] as usize], sides[w[0] as usize + 1]);
            let differ = a.3 == b.3;
            pairs.push((a.2, (b.2, differ)));
            pairs.push((b.2, (a.2, differ)));
        }
    }
    Csr::new(f, &pairs)
}

/// Propagates orientation flips from triangle `start` over the constraints, setting `flip` for
/// every triangle reached. Returns the triangles reached and whether the constraints were all
/// satisfiable (orientable).
pub(crate) fn propagate_flips(
    nbrs: &Csr<(u32, bool)>,
    flip: &mut [Option<bool>],
    start: u32,
) -> (Vec<u32>, bool) {
    flip[start as usize] = Some(false);
    let mut stack = vec![start];
    let mut piece = vec![start];
    let mut ok = true;
    while let Some(t) = stack.pop() {
        let Some(ft) = flip[t as usize] else {
            continue; // set before pushing, always
        };
        for &(o, differ) in nbrs.of(t) {
            let want = ft ^ differ;
            match flip[o as usize] {
                None => {
                    flip[o as usize] = Some(want);
                    stack.push(o);
                    piece.push(o);
                }
                Some(x) if x != want => ok = false,
                _ => {}
            }
        }
    }
    (piece, ok)
}

/// The fans of vertex `vert` whose triangles are `list` (indices into `tris`): for each
/// triangle of `list`, a label shared by the triangles of the same fan (linked through shared
/// edges at the vertex), and the number of fans. `buf` is scratch space.
pub(crate) fn fans(
    vert: u32,
    list: &[u32],
    tris: &[[u32; 3]],
    buf: &mut Vec<(u32, u32)>,
) -> (Vec<u32>, usize) {
    buf.clear();
    for (li, &t) in list.iter().enumerate() {
        for &w in &tris[t as usize] {
            if w != vert {
                buf.push((w, li as u32));
            }
        }
    }
    buf.sort_unstable();
    let mut d = Dsu::new(list.len());
    for p in buf.windows(2) {
        if p[0].0 == p[1].0 {
            d.union(p[0].1, p[1].1);
        }
    }
    let labels: Vec<u32> = (0..list.len() as u32).map(|k| d.find(k)).collect();
    let count = labels
        .iter()
        .enumerate()
        .filter(|&(k, &l)| l == k as u32)
        .count();
    (labels, count)
}
