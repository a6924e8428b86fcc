//! The organism's random stream: xoshiro128++, seeded once, part of the
//! organism state and of its life-state blob.
//!
//! Written out here rather than taken from `rand_xoshiro` because the
//! organism must be const-constructible (it lives in a `static` on the MCU,
//! never on the stack) and its state must serialise as four plain words.
//!
//! Invariant: the stream depends only on the seed and the number of draws.

use crate::fixed_point::Fx;
use serde::{Deserialize, Serialize};

/// xoshiro128++ (Blackman and Vigna), 32-bit native: cheap on RV32.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u32; 4],
}

impl Rng {
    /// A stream from a 64-bit seed, expanded with splitmix64 so that no seed
    /// gives the all-zero state.
    pub const fn from_seed(seed: u64) -> Self {
        let mut z = seed;
        let mut s = [0u32; 4];
        let mut i = 0;
        while i < 2 {
            z = z.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            x ^= x >> 31;
            s[2 * i] = x as u32;
            s[2 * i + 1] = (x >> 32) as u32;
            i += 1;
        }
        if s[0] | s[1] | s[2] | s[3] == 0 {
            s[0] = 1;
        }
        Self { s }
    }

    /// The next 32 random bits.
    pub fn next_u32(&mut self) -> u32 {
        let s = &mut self.s;
        let result = s[0].wrapping_add(s[3]).rotate_left(7).wrapping_add(s[0]);
        let t = s[1] << 9;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(11);
        result
    }

    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> Fx {
        Fx::from_bits((self.next_u32() >> 16) as i32)
    }

    /// Approximately standard normal: the sum of four uniforms (Irwin–Hall),
    /// centred and scaled to unit variance. Bounded to ±2√3.
    pub fn gaussian(&mut self) -> Fx {
        let sum: i32 = (0..4).map(|_| (self.next_u32() >> 16) as i32).sum();
        let centred = Fx::from_bits(sum - 2 * 65536);
        centred * Fx::SQRT_3
    }

    /// The raw state words.
    pub const fn state(&self) -> [u32; 4] {
        self.s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_stream_and_different_seeds_differ() {
        let (mut a, mut b, mut c) = (Rng::from_seed(7), Rng::from_seed(7), Rng::from_seed(8));
        let xs: [u32; 8] = core::array::from_fn(|_| a.next_u32());
        let ys: [u32; 8] = core::array::from_fn(|_| b.next_u32());
        let zs: [u32; 8] = core::array::from_fn(|_| c.next_u32());
        assert_eq!(xs, ys);
        assert_ne!(xs, zs);
    }

    #[test]
    fn gaussian_has_zero_mean_and_unit_variance() {
        let mut r = Rng::from_seed(1);
        let n = 20_000;
        let (mut sum, mut sq) = (0.0f64, 0.0f64);
        for _ in 0..n {
            let x = r.gaussian().to_num::<f64>();
            sum += x;
            sq += x * x;
        }
        let mean = sum / f64::from(n);
        let var = sq / f64::from(n) - mean * mean;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
