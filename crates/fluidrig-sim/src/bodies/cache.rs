//! Sampled surfaces cached on disk by a hash of everything that determines them (the
//! shape, its scale, the sampling parameters and the sampler's version), so a scene
//! samples a shape once per machine.
//!
//! The folder is `$FLUIDRIG_CACHE_DIR`, else `$XDG_CACHE_HOME/fluidrig/samples`, else
//! `~/.cache/fluidrig/samples`. A cache that cannot be read or written is skipped: the
//! samples are then computed, never wrong.

use fluidrig_sph::sampling::level_set::P3;
use std::path::PathBuf;

/// Bump when the sampler's output for the same inputs changes.
const SAMPLER_VERSION: u32 = 1;
const MAGIC: &[u8; 8] = b"FRSAMP01";

fn folder() -> Option<PathBuf> {
    if let Some(d) = std::env::var_os("FLUIDRIG_CACHE_DIR") {
        return Some(PathBuf::from(d));
    }
    let base = std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))?;
    Some(base.join("fluidrig").join("samples"))
}

/// FNV-1a of `key` with the sampler version.
pub fn key_hash(key: &str) -> u64 {
    let mut h = fluidrig_sph::util::Fnv1a::default();
    h.write_bytes(format!("v{SAMPLER_VERSION}|{key}").as_bytes());
    h.finish()
}

fn read(path: &std::path::Path) -> Option<Vec<P3>> {
    let bytes = std::fs::read(path).ok()?;
    if bytes.len() < 16 || &bytes[..8] != MAGIC {
        return None;
    }
    let n = u64::from_le_bytes(bytes[8..16].try_into().ok()?) as usize;
    if bytes.len() != 16 + n * 24 {
        return None;
    }
    let f = |i: usize| f64::from_le_bytes(bytes[16 + 8 * i..24 + 8 * i].try_into().unwrap_or([0; 8]));
    Some((0..n).map(|k| P3::new(f(3 * k), f(3 * k + 1), f(3 * k + 2))).collect())
}

fn write(path: &std::path::Path, pts: &[P3]) -> std::io::Result<()> {
    let mut bytes = Vec::with_capacity(16 + 24 * pts.len());
    bytes.extend_from_slice(MAGIC);
    bytes.extend_from_slice(&(pts.len() as u64).to_le_bytes());
    for p in pts {
        for c in p.iter() {
            bytes.extend_from_slice(&c.to_le_bytes());
        }
    }
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d)?;
    }
    // Write then rename: a reader never sees half a file.
    let tmp = path.with_extension(format!("tmp{}", std::process::id()));
    std::fs::write(&tmp, bytes)?;
    std::fs::rename(tmp, path)
}

/// The samples for `key`: from the cache if there, else computed by `make` and stored.
/// Returns the points and whether they came from the cache.
pub fn cached(key: &str, make: impl FnOnce() -> Vec<P3>) -> (Vec<P3>, bool) {
    let path = folder().map(|d| d.join(format!("{:016x}.bin", key_hash(key))));
    if let Some(p) = &path {
        if let Some(pts) = read(p) {
            return (pts, true);
        }
    }
    let pts = make();
    if let Some(p) = &path {
        let _ = write(p, &pts);
    }
    (pts, false)
}
