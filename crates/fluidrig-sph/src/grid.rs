//! Uniform grid over a fixed domain, with particles sorted by cell.
//!
//! Cells are h / `reach` wide and numbered x fastest, so the cells x-reach..=x+reach of a
//! row are one contiguous range of sorted particles: a query visits (2 reach + 1)^2
//! ranges. Cells of h/2 (reach 2) scan a (2.5 h)^3 box instead of the (3 h)^3 of cells
//! of h: 42 % fewer candidate pairs for 25 ranges instead of 9.
//! Positions outside the domain are clamped to its border cells; clamping is
//! 1-Lipschitz per axis, so two points closer than h are still at most `reach` cells
//! apart and no neighbour is lost.

use crate::Vec3;
use rayon::prelude::*;
use std::ops::Range;

/// Marks a particle that is to be dropped by [`Grid::sort`].
pub const DROP: u32 = u32::MAX;

/// A dense uniform grid and the cell ranges of the particles sorted into it.
#[derive(Debug, Clone)]
pub struct Grid {
    origin: Vec3,
    inv_cell: f32,
    reach: usize,
    dims: [usize; 3],
    /// `cell_start[c]..cell_start[c + 1]` are the sorted particles of cell c.
    cell_start: Vec<u32>,
    /// The cell key of each particle in the order [`Self::resort`] last gave (sorted):
    /// the particles whose key is still the one at their place need no sorting.
    sorted_keys: Vec<u32>,
}

/// A (cell key, index) pair as one number, so that pairs compare by key, then index.
#[inline(always)]
fn pair(key: u32, i: usize) -> u64 {
    ((key as u64) << 32) | i as u64
}

/// Particles per chunk of the parallel passes of the sorts.
const CHUNK: usize = 4096;

impl Grid {
    /// A grid covering `min..max` for neighbours closer than `h`, with cubic cells of
    /// side h / `reach`.
    pub fn new(min: Vec3, max: Vec3, h: f32, reach: usize) -> Grid {
        let reach = reach.max(1);
        let cell = h / reach as f32;
        let mut dims = [1usize; 3];
        for a in 0..3 {
            dims[a] = (((max[a] - min[a]) / cell).ceil() as usize).max(1);
        }
        let n = dims[0] * dims[1] * dims[2];
        Grid { origin: min, inv_cell: 1.0 / cell, reach, dims, cell_start: vec![0; n + 1], sorted_keys: Vec::new() }
    }

    /// Number of cells along each axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
    }

    /// `cell_starts()[c]..cell_starts()[c + 1]` are the sorted particles of cell c.
    pub fn cell_starts(&self) -> &[u32] {
        &self.cell_start
    }

    /// Cell coordinates of `p`, clamped to the grid (NaN goes to cell 0).
    #[inline(always)]
    pub fn cell_coords(&self, p: &Vec3) -> [usize; 3] {
        let mut c = [0usize; 3];
        for a in 0..3 {
            // `as usize` truncates toward zero and saturates (negative and NaN give 0),
            // which for a non-negative value is its floor and for a negative one is 0,
            // as the clamped floor would be: no call to `floorf` (not an instruction on
            // baseline x86-64).
            let f = (p[a] - self.origin[a]) * self.inv_cell;
            c[a] = (f as usize).min(self.dims[a] - 1);
        }
        c
    }

    #[inline(always)]
    fn linear(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.dims[0] * (y + self.dims[1] * z)
    }

    /// Linear cell index of `p`.
    #[inline(always)]
    pub fn cell_of(&self, p: &Vec3) -> u32 {
        let c = self.cell_coords(p);
        self.linear(c[0], c[1], c[2]) as u32
    }

    /// Sorts particles by cell key (`keys[i]`, or [`DROP`]): writes into `order` the old
    /// index of each particle in sorted order (stable, so deterministic and the same
    /// for any thread count), leaving dropped particles out, and records the cell
    /// ranges of the sorted particles.
    ///
    /// In parallel: a merge sort of (key, index) pairs, which is near linear on keys
    /// that are nearly sorted already, then the cell starts from the sorted keys. A
    /// counting sort would pass serially over every cell of the grid three times, and
    /// the grid has about ten cells per fluid particle (measured: the serial sort was
    /// the largest part of a step that one thread ran while the other waited).
    pub fn sort(&mut self, keys: &[u32], order: &mut Vec<u32>) {
        self.sort_pairs(keys, order);
    }

    /// [`Self::sort`], returning the sorted (key, index) pairs, dropped ones left out.
    fn sort_pairs(&mut self, keys: &[u32], order: &mut Vec<u32>) -> Vec<u64> {
        let mut pairs: Vec<u64> = keys.par_iter().enumerate().map(|(i, &k)| pair(k, i)).collect();
        pairs.par_sort();
        let kept = pairs.partition_point(|&q| (q >> 32) as u32 != DROP);
        pairs.truncate(kept);
        pairs.par_iter().map(|&p| p as u32).collect_into_vec(order);
        let cells = 0..self.cell_start.len();
        Self::set_starts(&mut self.cell_start, cells, &pairs, |&p| (p >> 32) as usize);
        pairs
    }

    /// [`Self::sort`] for particles whose `keys` are in the order this method last gave
    /// (the fluid, sorted every step): the same `order`, found faster. Between two
    /// steps most particles keep their cell, and those that keep the key they were
    /// sorted by are still in order; only the others (the movers) are sorted, then
    /// merged into them by (key, index), which is the order a full sort gives; and only
    /// the cell starts between the lowest and the highest cell a mover left or entered
    /// change. Any sorted `sorted_keys` of the same length gives the right order (a
    /// wrong one only makes more movers); another length, or more movers than a
    /// quarter of the particles, takes the full sort. Returns false when no particle
    /// changed cell: the order is the identity, and `order` is left as it was.
    pub fn resort(&mut self, keys: &[u32], order: &mut Vec<u32>) -> bool {
        let n = keys.len();
        // Per chunk: its movers' (new key, index) pairs, and the lowest and highest
        // cell they left or entered.
        let moved: Option<Vec<(Vec<u64>, u32, u32)>> = (self.sorted_keys.len() == n).then(|| {
            keys.par_chunks(CHUNK)
                .zip(self.sorted_keys.par_chunks(CHUNK))
                .enumerate()
                .map(|(c, (k, s))| {
                    let (mut movers, mut lo, mut hi) = (Vec::new(), u32::MAX, 0);
                    for (j, (&k, &s)) in k.iter().zip(s).enumerate().filter(|(_, (k, s))| k != s) {
                        movers.push(pair(k, c * CHUNK + j));
                        (lo, hi) = (lo.min(k.min(s)), hi.max(k.max(s)));
                    }
                    (movers, lo, hi)
                })
                .collect()
        });
        let Some(moved) = moved.filter(|m| m.iter().map(|m| m.0.len()).sum::<usize>() <= n / 4) else {
            let pairs = self.sort_pairs(keys, order);
            pairs.par_iter().map(|&p| (p >> 32) as u32).collect_into_vec(&mut self.sorted_keys);
            return true;
        };
        let lo = moved.iter().map(|m| m.1).min().unwrap_or(u32::MAX);
        let hi = moved.iter().map(|m| m.2).max().unwrap_or(0);
        if lo > hi {
            return false;
        }
        let mut movers: Vec<u64> = moved.iter().flat_map(|m| &m.0).copied().collect();
        movers.par_sort_unstable();
        // Chunk c's particles that stay (the stayers) are, with the movers between
        // bound(c) and bound(c + 1), the chunk's stretch of the merged order: a stayer
        // j of chunk c (from index a) has j >= a and key sorted_keys[j] >=
        // sorted_keys[a], those of earlier chunks j < a and a key <= sorted_keys[a], so
        // the pair (sorted_keys[a], a) parts them (no mover has that pair: its key is not
        // the one at its place).
        let s_keys = &self.sorted_keys;
        let bound = |c: usize| if c == 0 { 0 } else { pair(s_keys[c * CHUNK], c * CHUNK) };
        let chunks = n.div_ceil(CHUNK);
        let mut parts = Vec::with_capacity(chunks);
        order.resize(n, 0);
        let mut rest = &mut order[..];
        let mut first = 0;
        for (c, m) in moved.iter().enumerate() {
            let a = c * CHUNK;
            let last = if c + 1 == chunks { movers.len() } else { movers.partition_point(|&q| q < bound(c + 1)) };
            let stayers = (a + CHUNK).min(n) - a - m.0.len();
            let (out, r) = rest.split_at_mut(stayers + last - first);
            parts.push((a, &movers[first..last], out));
            rest = r;
            first = last;
        }
        parts.into_par_iter().for_each(|(a, movers, out)| {
            let b = (a + CHUNK).min(n);
            let (mut j, mut m) = (a, movers.iter().peekable());
            for o in out.iter_mut() {
                while j < b && keys[j] != s_keys[j] {
                    j += 1;
                }
                *o = match m.peek() {
                    Some(&&q) if j == b || q < pair(keys[j], j) => {
                        m.next();
                        q as u32
                    }
                    _ => {
                        j += 1;
                        (j - 1) as u32
                    }
                };
            }
        });
        self.sorted_keys.par_iter_mut().zip(order.par_iter()).for_each(|(s, &i)| *s = keys[i as usize]);
        let kept = self.sorted_keys.partition_point(|&k| k != DROP);
        self.sorted_keys.truncate(kept);
        order.truncate(kept);
        // cell_start[c] counts the particles below cell c: a mover from cell k to k'
        // changes it for c in min(k, k') + 1 ..= max(k, k') only (a dropped one, gone
        // to DROP, for every cell above the one it left).
        let cells = lo as usize + 1..(hi as usize).min(self.cell_start.len() - 1) + 1;
        Self::set_starts(&mut self.cell_start, cells, &self.sorted_keys, |&k| k as usize);
        true
    }

    /// Frees the keys [`Self::resort`] keeps (the next resort then sorts in full).
    pub fn forget_order(&mut self) {
        self.sorted_keys = Vec::new();
    }

    /// Sets `cell_start[c]`, for c in `cells`, to the number of the `sorted` particles
    /// whose cell (`key`, ascending) is below c. In parallel over blocks of cells (the
    /// grid has tens of cells per fluid particle, most of them empty, so blocks of
    /// particles would leave the empty ones above the fluid to one thread); a block
    /// writes its cells as runs.
    fn set_starts<T: Sync>(
        cell_start: &mut [u32],
        cells: Range<usize>,
        sorted: &[T],
        key: impl Fn(&T) -> usize + Sync,
    ) {
        const CELLS: usize = 16 * 1024;
        cell_start[cells.clone()].par_chunks_mut(CELLS).enumerate().for_each(|(b, starts)| {
            let c0 = cells.start + b * CELLS;
            let first = |c: usize| sorted.partition_point(|t| key(t) < c);
            let (p0, p1) = (first(c0), first(c0 + starts.len()));
            let mut next = c0;
            for (i, t) in (p0..p1).zip(&sorted[p0..p1]) {
                let k = key(t);
                if k >= next {
                    starts[next - c0..=k - c0].fill(i as u32);
                    next = k + 1;
                }
            }
            starts[next - c0..].fill(p1 as u32);
        });
    }

    /// Calls `f` with each contiguous range of sorted particles in the cells within
    /// `reach` of `p`'s cell: every particle closer than h to `p` is in one of them.
    #[inline(always)]
    pub fn for_each_range(&self, p: &Vec3, mut f: impl FnMut(Range<usize>)) {
        let c = self.cell_coords(p);
        let r = self.reach;
        let x0 = c[0].saturating_sub(r);
        let x1 = (c[0] + r).min(self.dims[0] - 1);
        for z in c[2].saturating_sub(r)..=(c[2] + r).min(self.dims[2] - 1) {
            for y in c[1].saturating_sub(r)..=(c[1] + r).min(self.dims[1] - 1) {
                let s = self.cell_start[self.linear(x0, y, z)] as usize;
                let e = self.cell_start[self.linear(x1, y, z) + 1] as usize;
                if e > s {
                    f(s..e);
                }
            }
        }
    }

    /// Cells along each axis of the coarse grid whose cells are `reach` cells (h) wide.
    pub fn coarse_dims(&self) -> [usize; 3] {
        self.dims.map(|d| d.div_ceil(self.reach))
    }

    /// Linear index of `p`'s coarse cell (h wide, x fastest).
    #[inline(always)]
    pub fn coarse_of(&self, p: &Vec3) -> usize {
        let c = self.cell_coords(p).map(|c| c / self.reach);
        let cd = self.coarse_dims();
        c[0] + cd[0] * (c[1] + cd[1] * c[2])
    }

    /// The smallest of `values` (one per sorted particle) in each coarse cell, infinity
    /// where a cell is empty.
    pub fn coarse_min(&self, values: &[f32], out: &mut Vec<f32>) {
        let cd = self.coarse_dims();
        let r = self.reach;
        out.resize(cd[0] * cd[1] * cd[2], f32::INFINITY);
        out.par_chunks_mut(cd[0]).enumerate().for_each(|(row, out)| {
            let (cy, cz) = (row % cd[1], row / cd[1]);
            for (cx, o) in out.iter_mut().enumerate() {
                let (x0, x1) = (cx * r, ((cx + 1) * r).min(self.dims[0]) - 1);
                let mut m = f32::INFINITY;
                for z in cz * r..((cz + 1) * r).min(self.dims[2]) {
                    for y in cy * r..((cy + 1) * r).min(self.dims[1]) {
                        let s = self.cell_start[self.linear(x0, y, z)] as usize;
                        let e = self.cell_start[self.linear(x1, y, z) + 1] as usize;
                        m = values[s..e].iter().fold(m, |m, &v| m.min(v));
                    }
                }
                *o = m;
            }
        });
    }

    /// Replaces each coarse cell's value by the smallest in its 3 x 3 x 3 block of
    /// coarse cells (separable: three passes through `tmp`). Every particle closer than
    /// h to a point lies in that block around the point's coarse cell.
    pub fn coarse_dilate_min(&self, field: &mut Vec<f32>, tmp: &mut Vec<f32>) {
        let cd = self.coarse_dims();
        let strides = [1, cd[0], cd[0] * cd[1]];
        for a in 0..3 {
            tmp.resize(field.len(), 0.0);
            let (src, n, stride) = (&*field, cd[a], strides[a]);
            tmp.par_iter_mut().enumerate().for_each(|(c, t)| {
                let k = (c / stride) % n;
                let mut m = src[c];
                if k > 0 {
                    m = m.min(src[c - stride]);
                }
                if k + 1 < n {
                    m = m.min(src[c + stride]);
                }
                *t = m;
            });
            std::mem::swap(field, tmp);
        }
    }

    /// Calls `f` with the ranges of every cell within `reach` cells of `(x, y)`
    /// horizontally, over the whole height of the grid.
    pub fn for_each_column_range(&self, p: &Vec3, mut f: impl FnMut(Range<usize>)) {
        let c = self.cell_coords(p);
        let r = self.reach;
        let x0 = c[0].saturating_sub(r);
        let x1 = (c[0] + r).min(self.dims[0] - 1);
        for z in 0..self.dims[2] {
            for y in c[1].saturating_sub(r)..=(c[1] + r).min(self.dims[1] - 1) {
                let s = self.cell_start[self.linear(x0, y, z)] as usize;
                let e = self.cell_start[self.linear(x1, y, z) + 1] as usize;
                if e > s {
                    f(s..e);
                }
            }
        }
    }
}
