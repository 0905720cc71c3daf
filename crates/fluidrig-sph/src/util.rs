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

/// IEEE 754 half precision (binary16) bits of `x`, rounded to nearest, ties to even
/// (F16C's `vcvtps2ph` with its default rounding): what DFSPH keeps of each pair's
/// kernel gradient.
pub fn to_half(x: f32) -> u16 {
    let b = x.to_bits();
    let sign = ((b >> 16) & 0x8000) as u16;
    let exp = ((b >> 23) & 0xff) as i32;
    let man = b & 0x7f_ffff;
    if exp == 0xff {
        return sign | 0x7c00 | if man != 0 { 0x200 } else { 0 };
    }
    let e = exp - 127 + 15;
    if e >= 0x1f {
        return sign | 0x7c00;
    }
    // Keep `keep` = 24 - shift bits of the 24-bit significand, rounding the rest.
    let (m, shift, base) = if e <= 0 {
        if e < -10 {
            return sign;
        }
        (man | 0x80_0000, (14 - e) as u32, 0u32)
    } else {
        (man, 13, (e as u32) << 10)
    };
    let kept = m >> shift;
    let rest = m & ((1 << shift) - 1);
    let halfway = 1 << (shift - 1);
    let up = rest > halfway || (rest == halfway && kept & 1 == 1);
    // A carry out of the significand rightly moves into the exponent.
    sign | (base + kept + up as u32) as u16
}

/// The f32 of half precision bits (exact).
pub fn from_half(h: u16) -> f32 {
    let sign = ((h & 0x8000) as u32) << 16;
    let exp = ((h >> 10) & 0x1f) as u32;
    let man = (h & 0x3ff) as u32;
    let bits = match exp {
        0 => (man as f32 * (1.0 / 16_777_216.0)).to_bits(),
        0x1f => 0x7f80_0000 | (man << 13),
        _ => ((exp + 112) << 23) | (man << 13),
    };
    f32::from_bits(sign | bits)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn halves_round_trip_and_round_to_nearest_even() {
        for h in 0..=u16::MAX {
            let x = from_half(h);
            if x.is_nan() {
                assert!(from_half(to_half(x)).is_nan());
                continue;
            }
            assert_eq!(to_half(x), h, "{h:#06x} -> {x}");
        }
        // Odd: -x rounds to the negated half, so a pair's two G stay opposite.
        let mut rng = SplitMix64::new(3);
        for _ in 0..200_000 {
            let x = f32::from_bits(rng.next_u64() as u32);
            if !x.is_nan() {
                assert_eq!(to_half(-x), to_half(x) ^ 0x8000, "{x:e}");
            }
        }
        // Halfway between 1 and the next half (1 + 2^-10) goes to the even one, 1; just
        // above it goes up; so do the subnormal and overflowing ends.
        assert_eq!(to_half(1.0 + 2f32.powi(-11)), 0x3c00);
        assert_eq!(to_half(1.0 + 2f32.powi(-11) + 2f32.powi(-20)), 0x3c01);
        assert_eq!(to_half(3.0 * 2f32.powi(-25)), 0x0002);
        assert_eq!(to_half(2f32.powi(-25)), 0x0000);
        assert_eq!(to_half(70_000.0), 0x7c00);
        assert_eq!(to_half(-65_504.0), 0xfbff);
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn halves_match_f16c() {
        if !std::arch::is_x86_feature_detected!("f16c") {
            eprintln!("halves_match_f16c: not run, this CPU lacks F16C (DFSPH's scalar path serves it)");
            return;
        }
        let mut rng = SplitMix64::new(7);
        for _ in 0..200_000 {
            let x = f32::from_bits(rng.next_u64() as u32);
            // SAFETY: the CPU has F16C (checked above).
            let (h, back) = unsafe {
                use std::arch::x86_64::*;
                let h = _mm_cvtps_ph::<_MM_FROUND_TO_NEAREST_INT>(_mm_set1_ps(x));
                (_mm_extract_epi16::<0>(h) as u16, _mm_cvtss_f32(_mm_cvtph_ps(h)))
            };
            if x.is_nan() {
                continue;
            }
            assert_eq!(to_half(x), h, "{x:e}");
            assert_eq!(from_half(h).to_bits(), back.to_bits());
        }
    }
}
