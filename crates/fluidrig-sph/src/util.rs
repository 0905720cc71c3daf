//! Small helpers with no physics in them.

use rayon::prelude::*;

/// SplitMix64 (Steele, Lea and Flood 2014): a tiny, seedable, portable generator, so a
/// scene's seed gives the same numbers on every machine and build.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A generator started from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

/// FNV-1a over a stream of 32-bit words: a stable fingerprint of simulation state.
#[derive(Debug, Clone)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Fnv1a(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Mixes in `bytes`.
    pub fn write_bytes(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 ^= *b as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    /// Mixes in the bytes of `w`.
    pub fn write_u32(&mut self, w: u32) {
        self.write_bytes(&w.to_le_bytes());
    }
    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

/// Linear interpolation of samples `(t, v)` (times ascending) at `tq`; `None` outside
/// `[t[0], t[last]]` or with fewer than two samples.
pub fn interpolate(t: &[f64], v: &[f64], tq: f64) -> Option<f64> {
    let n = t.len().min(v.len());
    if n < 2 || !(tq >= t[0] && tq <= t[n - 1]) {
        return None;
    }
    let i = t[..n].partition_point(|&x| x <= tq).clamp(1, n - 1);
    let span = t[i] - t[i - 1];
    let w = if span > 0.0 { (tq - t[i - 1]) / span } else { 0.0 };
    Some(v[i - 1] * (1.0 - w) + v[i] * w)
}

/// Sums `f(i)` over `0..n` in fixed chunks so the result does not depend on the
/// thread count (floating-point addition is not associative).
pub fn deterministic_sum(n: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    const CHUNK: usize = 4096;
    let parts: Vec<f64> = (0..n.div_ceil(CHUNK))
        .into_par_iter()
        .map(|c| (c * CHUNK..((c + 1) * CHUNK).min(n)).map(&f).sum::<f64>())
        .collect();
    parts.iter().sum()
}
