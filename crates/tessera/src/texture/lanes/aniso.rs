//! Anisotropic filtering in lanes (§11.3.5): the level from the footprint's minor axis and
//! trilinear probes along its major axis, two chunks' probes side by side — [`Sampler`]'s
//! anisotropic filter lane by lane.

use super::*;

impl<'a> LaneSampler<'a> {
    /// §11.3.5 anisotropic filtering ([`Sampler::anisotropic`]): each lane's probes along its
    /// major axis; lanes with fewer probes than the most add nothing for the rest.
    #[inline(always)]
    pub(super) fn anisotropic<const CH: usize, const RP: bool>(
        &self,
        pts: &Points8,
        u: f32x8,
        v: f32x8,
    ) -> (Rgba8, f32x8, i32x8) {
        let plan = self.aniso_plan(pts, u, v);
        Self::aniso_finish::<CH>(&plan, self.plan_probes::<CH, RP>(&plan))
    }

    /// The sum of a plan's probes: without per-probe checks where the plan is in range.
    #[inline(always)]
    pub(super) fn plan_probes<const CH: usize, const RP: bool>(
        &self,
        plan: &AnisoPlan,
    ) -> (Rgba8, f32x8) {
        if plan.in_range {
            self.probe_sum::<CH, RP, false>(&plan.levels, &plan.line)
        } else {
            self.probe_sum::<CH, RP, true>(&plan.levels, &plan.line)
        }
    }

    /// [`LaneSampler::anisotropic`] of two sets of eight points, their probes side by side
    /// (two independent chains of dependent steps in flight instead of one).
    #[inline(always)]
    pub(super) fn anisotropic_pair<const CH: usize, const RP: bool>(
        &self,
        (a, ua, va): (&Points8, f32x8, f32x8),
        (b, ub, vb): (&Points8, f32x8, f32x8),
    ) -> [(Rgba8, f32x8, i32x8); 2] {
        let (pa, pb) = (self.aniso_plan(a, ua, va), self.aniso_plan(b, ub, vb));
        let (sa, sb) = if pa.in_range && pb.in_range {
            self.probe_sum_pair::<CH, RP>((&pa.levels, &pa.line), (&pb.levels, &pb.line))
        } else {
            (
                self.plan_probes::<CH, RP>(&pa),
                self.plan_probes::<CH, RP>(&pb),
            )
        };
        [
            Self::aniso_finish::<CH>(&pa, sa),
            Self::aniso_finish::<CH>(&pb, sb),
        ]
    }

    /// Everything anisotropic filtering decides before its probes: their number, axis and
    /// level per lane.
    #[inline(always)]
    pub(super) fn aniso_plan(&self, pts: &Points8, u: f32x8, v: f32x8) -> AnisoPlan {
        let d = footprint_lanes(pts);
        let finite = d[0].is_finite() & d[1].is_finite() & d[2].is_finite() & d[3].is_finite();
        let [xx, xy, yx, yy] = self.in_texels(&d);
        let px = (xx * xx + xy * xy).sqrt();
        let py = (yx * yx + yy * yy).sqrt();
        let ok = finite & px.is_finite() & py.is_finite();
        let x_major = px.simd_ge(py);
        let major = x_major.select(px, py);
        let minor = x_major.select(py, px);
        let max_n = f32x8::splat(self.s.max_aniso.max(1.0));
        let one = f32x8::splat(1.0);
        let zero = f32x8::splat(0.0);
        let nl = minor
            .simd_gt(zero)
            .select((major / minor).ceil().clamp(one, max_n), max_n);
        let iso = !nl.is_finite() | nl.simd_le(one);
        let n = iso.select(one, nl);
        let probes = n.trunc_int();
        let aniso_k = self.clamp_lod(log2_lanes(major / nl) + f32x8::splat(self.s.lod_bias));
        // The isotropic level of detail only where some lane is isotropic (on a plane seen at
        // a slant, none is).
        let k = if iso.any() {
            iso.select(self.lod(pts).0, aniso_k)
        } else {
            aniso_k
        };
        let ax = iso.select(zero, x_major.select(d[0], d[2]));
        let ay = iso.select(zero, x_major.select(d[1], d[3]));
        let most = probes.reduce_max().max(1);
        // Every probe of a lane reads the same two levels: chosen once.
        let levels = self.trilinear_levels(k);
        // A lane's probes lie within half its axis of (u, v): when that keeps every lane's
        // level-0 texel coordinates (the largest) well inside ±2^30, no probe can leave the
        // range the kernels take, and the loop need not check each one.
        let lim = f32x8::splat(LIMIT * 0.25);
        let b0 = self.p.base();
        let (wf0, hf0) = (f32x8::splat(b0.wf), f32x8::splat(b0.hf));
        let in_range = (((u.abs() + ax.abs()) * wf0).simd_lt(lim)
            & ((v.abs() + ay.abs()) * hf0).simd_lt(lim))
        .all();
        AnisoPlan {
            levels,
            line: ProbeLine {
                u,
                v,
                ax,
                ay,
                n,
                probes,
                most,
            },
            ok,
            in_range,
        }
    }

    /// The mean of the probes, the `ok` mask and the texels read.
    #[inline(always)]
    pub(super) fn aniso_finish<const CH: usize>(
        plan: &AnisoPlan,
        (acc, probes_ok): (Rgba8, f32x8),
    ) -> (Rgba8, f32x8, i32x8) {
        let n = plan.line.n;
        (
            each_channel::<CH>(|c| acc[c as usize] / n),
            plan.ok & probes_ok,
            // Each lane reads the same texels in each of its probes.
            plan.line.probes * plan.levels.texels,
        )
    }

    /// [`LaneSampler::probe_sum`] (without checks) of two sets of lanes, the two lookups of
    /// each probe index side by side: each one's reads, then each one's sums.
    #[inline(always)]
    pub(super) fn probe_sum_pair<const CH: usize, const RP: bool>(
        &self,
        (la, pa): (&TrilinearLevels, &ProbeLine),
        (lb, pb): (&TrilinearLevels, &ProbeLine),
    ) -> ((Rgba8, f32x8), (Rgba8, f32x8)) {
        let zero = f32x8::splat(0.0);
        let all = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
        let (mut acc_a, mut acc_b) = ([zero; 4], [zero; 4]);
        let (mut cur_a, mut cur_b) = (pa.at(0), pb.at(0));
        let add = |acc: &mut Rgba8, p: &ProbeLine, i: i32, c: Rgba8| {
            let on = f32x8::from_bits(i32x8::splat(i).simd_lt(p.probes).cast_unsigned());
            for ch in 0..CH {
                acc[ch] += on.select(c[ch], zero);
            }
        };
        let both = pa.most.min(pb.most);
        for i in 0..both {
            let (next_a, next_b) = (pa.at(i + 1), pb.at(i + 1));
            let fa = self.trilinear_fetch::<RP>(la, cur_a.0, cur_a.1);
            let fb = self.trilinear_fetch::<RP>(lb, cur_b.0, cur_b.1);
            let (ca, _) = Self::trilinear_sum::<CH>(la, &fa);
            let (cb, _) = Self::trilinear_sum::<CH>(lb, &fb);
            add(&mut acc_a, pa, i, ca);
            add(&mut acc_b, pb, i, cb);
            (cur_a, cur_b) = (next_a, next_b);
        }
        // The rest of the one with more probes. (Written out rather than through
        // `probe_sum` from probe `both`: that restarts the position pipeline and was 2–4%
        // slower in alternating runs.)
        let (l, p, acc, mut cur) = if pa.most > both {
            (la, pa, &mut acc_a, cur_a)
        } else {
            (lb, pb, &mut acc_b, cur_b)
        };
        for i in both..p.most {
            let next = p.at(i + 1);
            let (c, _) = self.trilinear_at::<CH, RP>(l, cur.0, cur.1);
            add(acc, p, i, c);
            cur = next;
        }
        ((acc_a, all), (acc_b, all))
    }

    /// The sum of each lane's trilinear probes along its line (in order, probe 0 first), and
    /// with `CHECK` the mask of the lanes whose every probe the kernels took (all set without).
    ///
    /// Each pass computes the next probe's position before it reads the current probe, so
    /// that the position's division and multiply-adds are not at the head of the chain of
    /// dependent steps every probe is (position, indices, row window, loads, sums). The
    /// values are the same: only independent work moved.
    #[inline(always)]
    pub(super) fn probe_sum<const CH: usize, const RP: bool, const CHECK: bool>(
        &self,
        levels: &TrilinearLevels,
        p: &ProbeLine,
    ) -> (Rgba8, f32x8) {
        let zero = f32x8::splat(0.0);
        let mut acc = [zero; 4];
        let mut ok = f32x8::from_bits(i32x8::splat(-1).cast_unsigned());
        let mut cur = p.at(0);
        for i in 0..p.most {
            // One position past the last probe is computed and not read.
            let next = p.at(i + 1);
            let (c, probe_ok) = self.trilinear_at::<CH, RP>(levels, cur.0, cur.1);
            let on = f32x8::from_bits(i32x8::splat(i).simd_lt(p.probes).cast_unsigned());
            if CHECK {
                ok &= !on | probe_ok;
            }
            for ch in 0..CH {
                acc[ch] += on.select(c[ch], zero);
            }
            cur = next;
        }
        (acc, ok)
    }
}

impl ProbeLine {
    /// Each lane's probe i: (u, v) + ((i + ½)/n − ½)·(ax, ay).
    #[inline(always)]
    pub(super) fn at(&self, i: i32) -> (f32x8, f32x8) {
        let half = f32x8::splat(0.5);
        let t = (f32x8::splat(i as f32) + half) / self.n - half;
        (self.u + self.ax * t, self.v + self.ay * t)
    }
}

/// What [`LaneSampler::aniso_plan`] decides for eight lanes.
pub(super) struct AnisoPlan {
    pub(super) levels: TrilinearLevels,
    pub(super) line: ProbeLine,
    /// The lanes whose footprint the kernels take (the probes may still fail).
    pub(super) ok: f32x8,
    /// No probe can leave the kernels' range.
    pub(super) in_range: bool,
}

/// The probes of eight anisotropic lookups: lane l's probe i at (u, v) + ((i + ½)/n − ½)·(ax,
/// ay) for i < probes (n as a float), `most` the largest count.
pub(super) struct ProbeLine {
    pub(super) u: f32x8,
    pub(super) v: f32x8,
    pub(super) ax: f32x8,
    pub(super) ay: f32x8,
    pub(super) n: f32x8,
    pub(super) probes: i32x8,
    pub(super) most: i32,
}
