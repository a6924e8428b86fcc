//! Seeded randomness and deterministic hashing for the twin.
//!
//! What it does: derives independent random streams by name from the world seed,
//! draws Gaussian samples from them, provides a seeded spatially correlated field
//! (for RF shadowing), and an FNV-1a hasher over raw bits for `state_hash`.
//!
//! What it must not know: which sensor or perturbation uses a stream. Streams are
//! identified only by their name string.
//!
//! Invariants: the same (seed, name) always gives the same stream; nothing here
//! reads a clock, the OS entropy pool or std's randomised `Hasher`; the spatial
//! field is a pure function of (seed, position).

use super::detmath as dm;
use rand_xoshiro::Xoshiro256PlusPlus;
use rand_xoshiro::rand_core::{Rng, SeedableRng};

/// FNV-1a 64-bit, used for hashing state bits and for deriving stream seeds.
///
/// Chosen because it is tiny, has no platform dependence and is trivially
/// reproducible in other tools (a replay checker in Python can recompute it).
#[derive(Debug, Clone, Copy)]
pub struct Fnv1a64(u64);

impl Default for Fnv1a64 {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a64 {
    /// Feeds raw bytes.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Feeds the bit pattern of an `f32` (so -0.0 and 0.0 differ, as they should
    /// for a bit-exact replay check).
    pub fn f32(&mut self, v: f32) {
        self.bytes(&v.to_bits().to_le_bytes());
    }
    /// Feeds a `u64`.
    pub fn u64(&mut self, v: u64) {
        self.bytes(&v.to_le_bytes());
    }
    /// Feeds a `bool`.
    pub fn bool(&mut self, v: bool) {
        self.bytes(&[u8::from(v)]);
    }
    /// The digest so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Lets `derive(Hash)` types (the station controller) feed the same digest.
/// Host-side only: the digest of a `usize` differs between 32- and 64-bit
/// targets, which is fine for a replay check run on one host.
impl core::hash::Hasher for Fnv1a64 {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        self.bytes(bytes);
    }
}

/// The SplitMix64 finaliser: mixes a 64-bit value so nearby inputs give
/// unrelated outputs. Shared by every seed derivation in the workspace.
pub fn splitmix64_finalise(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// The seed of the twin's own noise stream `name` (a sensor's noise, the RF
/// shadowing field) under the world seed: FNV-1a-64 over the seed's
/// little-endian bytes then the name, finalised by SplitMix64.
///
/// Not the rig's `scenario_stream_seed`, which derives the world seed itself
/// from the scenario's and mixes differently; each is fixed because recorded
/// runs and golden hashes depend on it, so neither may become the other.
pub fn twin_stream_seed(world_seed: u64, name: &str) -> u64 {
    let mut h = Fnv1a64::default();
    h.u64(world_seed);
    h.bytes(name.as_bytes());
    splitmix64_finalise(h.finish())
}

/// One named random stream.
#[derive(Debug, Clone)]
pub struct NoiseStream {
    rng: Xoshiro256PlusPlus,
}

impl NoiseStream {
    /// The stream called `name` under `world_seed`.
    pub fn named(world_seed: u64, name: &str) -> Self {
        Self {
            rng: Xoshiro256PlusPlus::seed_from_u64(twin_stream_seed(world_seed, name)),
        }
    }

    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f32 {
        // 24 random mantissa bits: exact in f32, never 1.0.
        (self.rng.next_u64() >> 40) as f32 / (1u64 << 24) as f32
    }

    /// Standard normal sample (Box-Muller; one of the pair is discarded so the
    /// stream position depends only on the number of calls).
    pub fn gaussian(&mut self) -> f32 {
        let u1 = self.uniform().max(1.0e-7);
        let u2 = self.uniform();
        (-2.0 * dm::ln(u1)).sqrt() * dm::cos(core::f32::consts::TAU * u2)
    }

    /// Normal sample with standard deviation `sigma`.
    pub fn normal(&mut self, sigma: f32) -> f32 {
        if sigma == 0.0 {
            0.0
        } else {
            sigma * self.gaussian()
        }
    }

    /// Feeds the generator state into a hash (state is read, not advanced).
    pub fn hash_into(&self, h: &mut Fnv1a64) {
        h.bytes(&self.rng.state());
    }
}

/// A seeded, spatially correlated Gaussian field over the floor plane, unit variance.
///
/// Value noise: independent normal values on a square lattice with spacing equal
/// to the correlation length, smoothly interpolated. It models log-normal RF
/// shadowing: nearby points see similar excess loss, points a few correlation
/// lengths apart are independent. Pure function of (seed, x, y): no state.
#[derive(Debug, Clone, Copy)]
pub struct CorrelatedField {
    seed: u64,
    spacing_m: f32,
}

impl CorrelatedField {
    /// A field with the given correlation length (metres, > 0).
    pub fn new(seed: u64, correlation_length_m: f32) -> Self {
        Self {
            seed,
            spacing_m: correlation_length_m.max(1.0e-3),
        }
    }

    fn lattice(&self, ix: i64, iy: i64) -> f32 {
        let mut h = Fnv1a64::default();
        h.u64(self.seed);
        h.u64(ix as u64);
        h.u64(iy as u64);
        let a = splitmix64_finalise(h.finish());
        let b = splitmix64_finalise(a ^ 0x9e37_79b9_7f4a_7c15);
        let u1 = ((a >> 40) as f32 / (1u64 << 24) as f32).max(1.0e-7);
        let u2 = (b >> 40) as f32 / (1u64 << 24) as f32;
        (-2.0 * dm::ln(u1)).sqrt() * dm::cos(core::f32::consts::TAU * u2)
    }

    /// Field value at a floor position.
    pub fn at(&self, x_m: f32, y_m: f32) -> f32 {
        let gx = x_m / self.spacing_m;
        let gy = y_m / self.spacing_m;
        let x0 = gx.floor();
        let y0 = gy.floor();
        let (ix, iy) = (x0 as i64, y0 as i64);
        // Smoothstep weights keep the field's gradient continuous.
        let s = |t: f32| t * t * (3.0 - 2.0 * t);
        let (tx, ty) = (s(gx - x0), s(gy - y0));
        let v00 = self.lattice(ix, iy);
        let v10 = self.lattice(ix + 1, iy);
        let v01 = self.lattice(ix, iy + 1);
        let v11 = self.lattice(ix + 1, iy + 1);
        let a = v00 + (v10 - v00) * tx;
        let b = v01 + (v11 - v01) * tx;
        let v = a + (b - a) * ty;
        // Bilinear blending of unit-variance values shrinks variance (down to 1/4
        // at cell centres); a fixed gain restores it to roughly one on average.
        v * 1.6
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_streams_are_reproducible_and_distinct() {
        let mut a = NoiseStream::named(7, "tof");
        let mut b = NoiseStream::named(7, "tof");
        let mut c = NoiseStream::named(7, "imu");
        let xa: Vec<f32> = (0..8).map(|_| a.uniform()).collect();
        let xb: Vec<f32> = (0..8).map(|_| b.uniform()).collect();
        let xc: Vec<f32> = (0..8).map(|_| c.uniform()).collect();
        assert_eq!(xa, xb);
        assert_ne!(xa, xc);
    }

    #[test]
    fn gaussian_samples_have_roughly_unit_variance() {
        let mut s = NoiseStream::named(1, "g");
        let n = 20_000;
        let xs: Vec<f32> = (0..n).map(|_| s.gaussian()).collect();
        let mean = xs.iter().sum::<f32>() / n as f32;
        let var = xs.iter().map(|x| (x - mean) * (x - mean)).sum::<f32>() / n as f32;
        assert!(mean.abs() < 0.05, "mean {mean}");
        assert!((var - 1.0).abs() < 0.08, "var {var}");
    }

    #[test]
    fn correlated_field_is_smooth_at_short_range_and_seed_dependent() {
        let f = CorrelatedField::new(3, 0.5);
        let g = CorrelatedField::new(4, 0.5);
        let d_near = (f.at(1.0, 1.0) - f.at(1.01, 1.0)).abs();
        assert!(d_near < 0.2, "near difference {d_near}");
        assert_ne!(f.at(1.0, 1.0).to_bits(), g.at(1.0, 1.0).to_bits());
    }
}
