//! A small deterministic generator for the library's tests (xorshift64), so they need no seed
//! crate and give the same cases on every run.

pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [0, 1), 24 bits.
    pub(crate) fn unit(&mut self) -> f32 {
        (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Uniform in 0..n.
    pub(crate) fn below(&mut self, n: u32) -> u32 {
        ((self.next_u64() >> 32) % n as u64) as u32
    }

    /// A vector with coordinates uniform in [−s/2, s/2).
    pub(crate) fn vec(&mut self, s: f32) -> crate::math::Vec3 {
        crate::math::Vec3::new(self.unit() - 0.5, self.unit() - 0.5, self.unit() - 0.5) * s
    }
}
