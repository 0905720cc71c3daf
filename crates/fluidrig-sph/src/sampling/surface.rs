//! What the samplers need of a surface: projection onto it and its normal. A level
//! set gives both; the paper's 2D experiment uses a flat square.

use super::level_set::{LevelSet, P3};
use rayon::prelude::*;
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

/// A surface the samplers can project onto.
pub trait Surface: Sync {
    /// The nearest surface point to `p`, or `None` where projection fails.
    fn project(&self, p: P3) -> Option<P3>;
    /// Unit normal at a surface point.
    fn normal(&self, p: &P3) -> P3;
}

/// The part of a level set's zero set where `keep` holds, projected to within `tol`
/// (a tank without its lid is a box's surface without the top face).
pub struct LevelSetSurface<'a> {
    pub(crate) level_set: &'a dyn LevelSet,
    pub(crate) tol: f64,
    pub(crate) keep: &'a (dyn Fn(&P3) -> bool + Sync),
}

impl Surface for LevelSetSurface<'_> {
    fn project(&self, p: P3) -> Option<P3> {
        self.level_set.project(p, self.tol).filter(|q| (self.keep)(q))
    }
    fn normal(&self, p: &P3) -> P3 {
        let g = self.level_set.grad(p);
        let n = g.norm();
        if n > 0.0 {
            g / n
        } else {
            P3::z()
        }
    }
}

/// The square [0, side]^2 in the plane z = 0 (the paper's 2D test).
pub struct Square2d {
    pub(crate) side: f64,
}

impl Surface for Square2d {
    fn project(&self, p: P3) -> Option<P3> {
        Some(P3::new(p.x.clamp(0.0, self.side), p.y.clamp(0.0, self.side), 0.0))
    }
    fn normal(&self, _: &P3) -> P3 {
        P3::z()
    }
}

/// Two unit tangents orthogonal to unit normal `n`.
pub fn tangent_frame(n: &P3) -> (P3, P3) {
    let a = if n.x.abs() < 0.9 { P3::x() } else { P3::y() };
    let t1 = n.cross(&a).normalize();
    let t2 = n.cross(&t1);
    (t1, t2)
}

/// Multiplicative hash for packed cell keys (std's SipHash is needlessly slow here).
#[derive(Default)]
pub struct CellHasher(u64);

impl Hasher for CellHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0.rotate_left(5) ^ *b as u64).wrapping_mul(0x51_7c_c1_b7_27_22_0a_95);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    }
}

/// Samples with a hashed grid of cell size 2.1 r: every sample closer than 2.1 r to a
/// point (the relaxation kernel's 2 r, and a ring of 1.05 r plus the Poisson r) lies in
/// the 27 cells around it. Cells chain their samples through `next`.
pub struct SampleSet {
    pub points: Vec<P3>,
    radius: f64,
    inv_cell: f64,
    head: HashMap<u64, u32, BuildHasherDefault<CellHasher>>,
    next: Vec<u32>,
}

const NONE: u32 = u32::MAX;

/// Work items below which a parallel loop stays on one thread.
const MIN_PAR: usize = 512;

/// Cell size of [`SampleSet`] in units of r.
pub const CELL_REACH: f64 = 2.1;

impl SampleSet {
    /// An empty set for Poisson radius `radius`.
    pub fn new(radius: f64) -> Self {
        SampleSet {
            points: Vec::new(),
            radius,
            inv_cell: 1.0 / (CELL_REACH * radius),
            head: HashMap::default(),
            next: Vec::new(),
        }
    }

    /// The Poisson radius.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn cell(&self, p: &P3) -> [i64; 3] {
        [
            (p.x * self.inv_cell).floor() as i64,
            (p.y * self.inv_cell).floor() as i64,
            (p.z * self.inv_cell).floor() as i64,
        ]
    }

    fn key(c: [i64; 3]) -> u64 {
        let m = (1u64 << 21) - 1;
        ((c[0] as u64) & m) | (((c[1] as u64) & m) << 21) | (((c[2] as u64) & m) << 42)
    }

    /// Adds a sample and returns its index.
    pub fn insert(&mut self, p: P3) -> u32 {
        let i = self.points.len() as u32;
        let k = Self::key(self.cell(&p));
        let h = self.head.entry(k).or_insert(NONE);
        self.next.push(*h);
        *h = i;
        self.points.push(p);
        i
    }

    fn unlink(&mut self, i: u32) {
        let k = Self::key(self.cell(&self.points[i as usize]));
        let h = self.head.get_mut(&k).expect("sample is in its cell");
        if *h == i {
            *h = self.next[i as usize];
            return;
        }
        let mut j = *h;
        while self.next[j as usize] != i {
            j = self.next[j as usize];
        }
        self.next[j as usize] = self.next[i as usize];
    }

    /// Moves sample `i` to `p`.
    pub fn relocate(&mut self, i: u32, p: P3) {
        if self.cell(&p) == self.cell(&self.points[i as usize]) {
            self.points[i as usize] = p;
            return;
        }
        self.unlink(i);
        self.points[i as usize] = p;
        let k = Self::key(self.cell(&p));
        let h = self.head.entry(k).or_insert(NONE);
        self.next[i as usize] = *h;
        *h = i;
    }

    /// Calls `f(j, distance^2)` for every sample j != `skip` closer than `reach` (at most
    /// the radius) to `p`.
    #[inline]
    pub fn for_each_near(&self, p: &P3, reach: f64, skip: u32, mut f: impl FnMut(u32, f64)) {
        let c = self.cell(p);
        let span = (reach * self.inv_cell).ceil() as i64;
        let r2 = reach * reach;
        for dz in -span..=span {
            for dy in -span..=span {
                for dx in -span..=span {
                    if let Some(&h) = self.head.get(&Self::key([c[0] + dx, c[1] + dy, c[2] + dz])) {
                        let mut j = h;
                        while j != NONE {
                            if j != skip {
                                let d2 = (self.points[j as usize] - p).norm_squared();
                                if d2 < r2 {
                                    f(j, d2);
                                }
                            }
                            j = self.next[j as usize];
                        }
                    }
                }
            }
        }
    }

    /// Reorders the samples by grid cell (ties by old index, so deterministically) and
    /// rebuilds the cell chains as contiguous runs. Returns the sorted cell keys.
    /// Sample indices change.
    pub fn sort_by_cell(&mut self) -> Vec<u64> {
        let n = self.points.len();
        let mut keyed: Vec<(u64, u32)> = (0..n)
            .into_par_iter()
            .with_min_len(MIN_PAR)
            .map(|i| (Self::key(self.cell(&self.points[i])), i as u32))
            .collect();
        keyed.par_sort_unstable();
        self.points = keyed.iter().map(|&(_, i)| self.points[i as usize]).collect();
        self.head.clear();
        self.next = vec![NONE; n];
        for k in 0..n {
            if k + 1 < n && keyed[k + 1].0 == keyed[k].0 {
                self.next[k] = (k + 1) as u32;
            }
            if k == 0 || keyed[k - 1].0 != keyed[k].0 {
                self.head.insert(keyed[k].0, k as u32);
            }
        }
        keyed.into_iter().map(|(k, _)| k).collect()
    }

    /// Flat neighbour lists of a set sorted by [`Self::sort_by_cell`] (`keys` is what it
    /// returned): the others closer than `reach` (at most the cell size) to sample i are
    /// `idx[off[i]..off[i + 1]]`. Each occupied cell looks up its 27 neighbours once and
    /// reads their samples as contiguous runs.
    pub fn neighbour_csr(&self, keys: &[u64], reach: f64) -> (Vec<u32>, Vec<u32>) {
        assert!(reach <= CELL_REACH * self.radius * (1.0 + 1e-12), "reach within one cell");
        let n = self.points.len();
        let mut runs: Vec<usize> = (0..n).filter(|&k| k == 0 || keys[k - 1] != keys[k]).collect();
        runs.push(n);
        let run_end = |start: usize| -> usize {
            let mut e = start + 1;
            while e < n && keys[e] == keys[start] {
                e += 1;
            }
            e
        };
        let r2 = reach * reach;
        let pts = &self.points;
        let parts: Vec<(Vec<u32>, Vec<u32>)> = runs[..runs.len() - 1]
            .par_chunks(64)
            .map(|chunk| {
                let (mut idx, mut counts) = (Vec::new(), Vec::new());
                let mut around: Vec<(usize, usize)> = Vec::with_capacity(27);
                for &start in chunk {
                    let c3 = self.cell(&pts[start]);
                    around.clear();
                    for dz in -1..=1 {
                        for dy in -1..=1 {
                            for dx in -1..=1 {
                                if let Some(&s) = self.head.get(&Self::key([c3[0] + dx, c3[1] + dy, c3[2] + dz])) {
                                    around.push((s as usize, run_end(s as usize)));
                                }
                            }
                        }
                    }
                    for a in start..run_end(start) {
                        let x = pts[a];
                        let before = idx.len();
                        for &(s, e) in &around {
                            for (b, p) in pts[s..e].iter().enumerate() {
                                if s + b != a && (p - x).norm_squared() < r2 {
                                    idx.push((s + b) as u32);
                                }
                            }
                        }
                        counts.push((idx.len() - before) as u32);
                    }
                }
                (idx, counts)
            })
            .collect();
        let mut off = Vec::with_capacity(n + 1);
        off.push(0u32);
        let mut idx = Vec::with_capacity(parts.iter().map(|p| p.0.len()).sum());
        for (i, c) in parts {
            idx.extend_from_slice(&i);
            for k in c {
                off.push(off[off.len() - 1] + k);
            }
        }
        (off, idx)
    }

    /// Indices of the samples other than `skip` closer than `reach` to `p`.
    pub fn near(&self, p: &P3, reach: f64, skip: u32) -> Vec<u32> {
        let mut v = Vec::new();
        self.for_each_near(p, reach, skip, |j, _| v.push(j));
        v
    }

    /// Number of the samples in `among` closer than the radius to `p`.
    #[inline]
    pub fn conflicts_among(&self, p: &P3, among: &[u32]) -> usize {
        let r2 = self.radius * self.radius;
        among.iter().filter(|&&j| (self.points[j as usize] - p).norm_squared() < r2).count()
    }

    /// Number of samples other than `skip` closer than the radius to `p`.
    pub fn conflicts(&self, p: &P3, skip: u32) -> usize {
        let mut n = 0;
        self.for_each_near(p, self.radius, skip, |_, _| n += 1);
        n
    }

    /// Whether `p` keeps the Poisson-disk criterion (no sample closer than the radius).
    pub fn accepts(&self, p: &P3) -> bool {
        self.conflicts(p, NONE) == 0
    }

    /// Number of samples that have another closer than the radius.
    pub fn violations(&self) -> usize {
        (0..self.points.len() as u32).filter(|&i| self.conflicts(&self.points[i as usize], i) > 0).count()
    }
}
