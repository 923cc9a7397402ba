//! The seeded generator of the synthetic test and benchmark inputs.

/// Marsaglia's xorshift (shifts 13, 7, 17) on 64 bits: no dependency, the same draws on
/// every machine for the same seed (also without `std`, for the on-target benchmark
/// inputs).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct XorShift(u64);

impl XorShift {
    /// A generator with state `seed` (must be non-zero: zero stays zero).
    pub const fn new(seed: u64) -> Self {
        Self(seed)
    }

    /// The next state.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// A value in the open interval (0, 1): the top 53 bits of the next state plus one
    /// half, over 2⁵³ (never 0, so `ln` of it is finite).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }

    /// A value in [−1, 1] on a grid of 1e-4: `(x mod 20001) / 10000 − 1`.
    pub fn symmetric(&mut self) -> f64 {
        (self.next_u64() % 20001) as f64 / 10000.0 - 1.0
    }
}

#[cfg(test)]
mod tests {
    use super::XorShift;

    /// The draws of the closure copies this replaced, for the seeds they used.
    #[test]
    fn same_draws_as_the_former_copies() {
        for seed in [0x2545_f491_u64, 0x9e37_79b9, 0x1234_5678] {
            let mut s = seed;
            let mut old = move || {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s % 20001) as f64 / 10000.0 - 1.0
            };
            let mut new = XorShift::new(seed);
            for _ in 0..1000 {
                assert_eq!(old().to_bits(), new.symmetric().to_bits());
            }
        }
    }
}
