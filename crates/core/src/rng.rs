//! The one seeded random stream of the workspace (splitmix64): small, fast and the same on
//! every platform for a seed, so a simulation, a training run or a fuzz campaign is
//! reproducible from its seed. Never used by a proof.

/// splitmix64, with uniform, integer and Gaussian (Box–Muller) samples.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in (0, 1).
    pub fn uniform(&mut self) -> f64 {
        ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }
    pub fn normal(&mut self) -> f64 {
        let (a, b) = (self.uniform(), self.uniform());
        (-2.0 * crate::float::ln(a)).sqrt() * crate::float::cos(std::f64::consts::TAU * b)
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    /// The stream is splitmix64's: its published first output for seed 0.
    #[test]
    fn the_stream_is_splitmix64() {
        assert_eq!(Rng::new(0).next_u64(), 0xE220_A839_7B1D_CDAF);
        let mut r = Rng::new(5);
        for _ in 0..1000 {
            let u = r.uniform();
            assert!(u > 0.0 && u < 1.0);
            assert!(r.below(7) < 7);
        }
    }
}
