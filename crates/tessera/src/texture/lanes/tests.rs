//! The lane kernels against the scalar sampler, bit for bit.

use super::*;
use crate::texture::LodMetric;
use crate::texture::{DownsampleFilter, Layout};

/// A deterministic pseudo-random 8-bit texture.
fn noise_texture(w: u32, h: u32, seed: u32) -> Texture {
    let mut x = seed.wrapping_mul(2654435761).wrapping_add(1);
    let texels = (0..w * h)
        .map(|_| {
            let mut c = [0f32; 4];
            for v in &mut c {
                x ^= x << 13;
                x ^= x >> 17;
                x ^= x << 5;
                *v = (x % 256) as f32 / 255.0;
            }
            Vec4::from_array(c)
        })
        .collect();
    Texture::new(w, h, texels)
}

struct Rng(u64);
impl Rng {
    fn f(&mut self) -> f32 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 40) as f32) / (1u64 << 24) as f32
    }
    /// Roughly log-uniform magnitudes from 1e-5 to 10, either sign, with some zeros.
    fn deriv(&mut self) -> f32 {
        let r = self.f();
        if r < 0.05 {
            return 0.0;
        }
        let m = 10f32.powf(-5.0 + 6.0 * self.f());
        if self.f() < 0.5 {
            -m
        } else {
            m
        }
    }
}

#[test]
fn lanes_match_the_scalar_sampler_bit_for_bit() {
    let wraps = [Wrap::Repeat, Wrap::ClampToEdge, Wrap::MirroredRepeat];
    let filters = [
        Filter::Nearest,
        Filter::Bilinear,
        Filter::Trilinear,
        Filter::Anisotropic,
    ];
    let mut rng = Rng(7);
    // Power-of-two, odd and non-square sizes (the repeat by mask and by remainder).
    for (w, h) in [(64, 64), (37, 20), (1, 16)] {
        let mip = MipMap::new(
            noise_texture(w, h, w * 31 + h),
            DownsampleFilter::Box,
            (Wrap::Repeat, Wrap::Repeat),
        )
        .compact8_if_exact();
        assert!(mip.packed8().is_some());
        for filter in filters {
            for (wu, wv) in [
                (wraps[0], wraps[0]),
                (wraps[1], wraps[2]),
                (wraps[2], wraps[0]),
            ] {
                for metric in [LodMetric::ColumnNorm, LodMetric::ComponentMax] {
                    let s = Sampler {
                        filter,
                        wrap_u: wu,
                        wrap_v: wv,
                        lod_metric: metric,
                        lod_bias: if rng.f() < 0.5 { 0.0 } else { 0.3 },
                        max_aniso: if rng.f() < 0.5 { 16.0 } else { 4.5 },
                        ..Default::default()
                    };
                    let base = LaneSampler::new(s, &mip).unwrap();
                    assert_eq!(
                        base.rp,
                        w.is_power_of_two()
                            && h.is_power_of_two()
                            && (wu, wv) == (Wrap::Repeat, Wrap::Repeat)
                    );
                    for it in 0..40 {
                        // Texels read by the gather instruction and by scalar loads;
                        // repeat on power-of-two sides by the kernels compiled for it and
                        // by the general ones.
                        let lanes = LaneSampler {
                            hw_gather: it % 2 == 0,
                            rp: base.rp && it % 4 < 2,
                            ..base
                        };
                        let mut pts = Points8::default();
                        for l in 0..LANES {
                            pts.u[l] = (rng.f() - 0.5) * 6.0;
                            pts.v[l] = (rng.f() - 0.5) * 6.0;
                            pts.dudx[l] = rng.deriv();
                            pts.dvdx[l] = rng.deriv();
                            pts.dudy[l] = rng.deriv();
                            pts.dvdy[l] = rng.deriv();
                        }
                        // Half the time a run of neighbouring samples, as a screen row
                        // gives: one footprint and v, u a small step apart (the texels are
                        // then read through row windows).
                        if rng.f() < 0.5 {
                            let du = (rng.f() - 0.5) * 3.0 / w as f32;
                            for l in 1..LANES {
                                pts.u[l] = pts.u[0] + l as f32 * du;
                                pts.v[l] = pts.v[0];
                                pts.dudx[l] = pts.dudx[0];
                                pts.dvdx[l] = pts.dvdx[0];
                                pts.dudy[l] = pts.dudy[0];
                                pts.dvdy[l] = pts.dvdy[0];
                            }
                        }
                        // Some lanes outside what the kernels take: huge and NaN.
                        if rng.f() < 0.2 {
                            pts.u[3] = 3e9;
                            pts.v[5] = f32::NAN;
                            pts.dudx[6] = f32::INFINITY;
                        }
                        let n = 1 + (rng.f() * LANES as f32) as usize % LANES;
                        let mut out = [[0f32; LANES]; 4];
                        let mut counted = 0u64;
                        lanes.sample(&pts, n, &mut out, &mut counted);
                        // Red, green and blue alone: the same values.
                        let mut rgb = [[0f32; LANES]; 4];
                        lanes.sample_channels::<3, _>(&pts, n, &mut rgb, &mut 0u64);
                        assert_eq!(
                            rgb[..3]
                                .iter()
                                .map(|c| c[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                                .collect::<Vec<_>>(),
                            out[..3]
                                .iter()
                                .map(|c| c[..n].iter().map(|x| x.to_bits()).collect::<Vec<_>>())
                                .collect::<Vec<_>>(),
                            "{filter:?} rgb only"
                        );
                        let mut expected_count = 0u64;
                        for l in 0..n {
                            let want = s.sample_counted(
                                &mip,
                                pts.uv(l),
                                &pts.footprint(l),
                                &mut expected_count,
                            );
                            let got = lane(&out, l);
                            assert_eq!(
                                got.to_array().map(f32::to_bits),
                                want.to_array().map(f32::to_bits),
                                "{filter:?} {wu:?}/{wv:?} {metric:?} {w}×{h} lane {l}: \
                                 uv {:?} fp {:?}: {got} vs {want}",
                                pts.uv(l),
                                pts.footprint(l)
                            );
                        }
                        assert_eq!(counted, expected_count, "{filter:?} texel count");
                        // Two full sets side by side: each set's values and the sum of the
                        // counts, as one set at a time gives them.
                        let mut other = pts;
                        other.u.reverse();
                        other.dvdy.reverse();
                        let (mut oa, mut ob) = ([[0f32; LANES]; 4], [[0f32; LANES]; 4]);
                        let mut c2 = 0u64;
                        lanes.sample_channels_pair::<3, _>(&pts, &other, &mut oa, &mut ob, &mut c2);
                        let (mut ea, mut eb) = ([[0f32; LANES]; 4], [[0f32; LANES]; 4]);
                        let mut c1 = 0u64;
                        lanes.sample_channels::<3, _>(&pts, LANES, &mut ea, &mut c1);
                        lanes.sample_channels::<3, _>(&other, LANES, &mut eb, &mut c1);
                        let bits = |o: &[F8; 4]| [o[0], o[1], o[2]].map(|c| c.map(f32::to_bits));
                        assert_eq!(bits(&oa), bits(&ea), "{filter:?} pair, first");
                        assert_eq!(bits(&ob), bits(&eb), "{filter:?} pair, second");
                        assert_eq!(c2, c1, "{filter:?} pair texel count");
                    }
                }
            }
        }
    }
}

#[test]
fn only_8bit_row_major_textures_with_lane_filters_are_taken() {
    let t = noise_texture(8, 8, 1);
    let box_ = DownsampleFilter::Box;
    let rr = (Wrap::Repeat, Wrap::Repeat);
    let float = MipMap::new(Texture::new(2, 2, vec![Vec4::splat(0.1234); 4]), box_, rr);
    let s = Sampler::new(Filter::Trilinear, Wrap::Repeat);
    assert!(LaneSampler::new(s, &float).is_none(), "float texels");
    let tiled = MipMap::new(t.clone(), box_, rr)
        .compact8_if_exact()
        .with_layout(Layout::Tiled);
    assert!(LaneSampler::new(s, &tiled).is_none(), "tiled layout");
    let m8 = MipMap::new(t, box_, rr).compact8_if_exact();
    assert!(LaneSampler::new(s, &m8).is_some());
    let border = Sampler::new(Filter::Trilinear, Wrap::ClampToBorder);
    assert!(LaneSampler::new(border, &m8).is_none(), "border colour");
    let ewa = Sampler::new(Filter::Ewa, Wrap::Repeat);
    assert!(LaneSampler::new(ewa, &m8).is_none(), "EWA");
}
