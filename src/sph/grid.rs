//! Uniform grid over a fixed domain, with particles sorted by cell.
//!
//! Cells are h / `reach` wide and numbered x fastest, so the cells x-reach..=x+reach of a
//! row are one contiguous range of sorted particles: a query visits (2 reach + 1)^2
//! ranges. Cells of h/2 (reach 2) scan a (2.5 h)^3 box instead of the (3 h)^3 of cells
//! of h: 42 % fewer candidate pairs for 25 ranges instead of 9.
//! Positions outside the domain are clamped to its border cells; clamping is
//! 1-Lipschitz per axis, so two points closer than h are still at most `reach` cells
//! apart and no neighbour is lost.

use super::Vec3;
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
}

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
        Grid { origin: min, inv_cell: 1.0 / cell, reach, dims, cell_start: vec![0; n + 1] }
    }

    /// Number of cells along each axis.
    pub fn dims(&self) -> [usize; 3] {
        self.dims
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
    /// that are nearly sorted already (particles move little between two sorts), then
    /// each block of cells finds its starts from the sorted keys. A counting sort
    /// would pass serially over every cell of the grid three times, and the grid has
    /// about ten cells per fluid particle (measured: the serial sort was the largest
    /// part of a step that one thread ran while the other waited).
    pub fn sort(&mut self, keys: &[u32], order: &mut Vec<u32>) {
        let mut pairs: Vec<u64> = keys.par_iter().enumerate().map(|(i, &k)| ((k as u64) << 32) | i as u64).collect();
        pairs.par_sort();
        let cell = |pair: u64| (pair >> 32) as usize;
        let kept = pairs.partition_point(|&q| cell(q) != DROP as usize);
        pairs.truncate(kept);
        const CELLS: usize = 16 * 1024;
        self.cell_start.par_chunks_mut(CELLS).enumerate().for_each(|(b, starts)| {
            let c0 = b * CELLS;
            let mut p = pairs.partition_point(|&q| cell(q) < c0);
            for (c, s) in (c0..).zip(starts.iter_mut()) {
                while p < kept && cell(pairs[p]) < c {
                    p += 1;
                }
                *s = p as u32;
            }
        });
        pairs.par_iter().map(|&p| p as u32).collect_into_vec(order);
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
