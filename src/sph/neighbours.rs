//! Flat neighbour lists (CSR), built from the grid once per step and read by the
//! density and force passes.
//!
//! Lists are kept per block of [`BLOCK`] consecutive (cell-sorted) particles, so the
//! build runs in parallel without a global prefix sum, and the passes that read them
//! split the particle arrays into the same blocks.

use super::grid::Grid;
use super::Vec3;
use rayon::prelude::*;

/// Particles per block of neighbour lists (also the rayon work unit of the passes).
pub const BLOCK: usize = 256;

/// Neighbour lists of one block of particles.
#[derive(Debug, Default, Clone)]
pub struct NeighbourBlock {
    /// `fluid[fluid_off[l]..fluid_off[l + 1]]` are the fluid neighbours of local particle l.
    pub fluid_off: Vec<u32>,
    pub fluid: Vec<u32>,
    /// Likewise for boundary particles.
    pub bnd_off: Vec<u32>,
    pub bnd: Vec<u32>,
}

impl NeighbourBlock {
    /// Fluid neighbours (self excluded) of local particle `l`.
    #[inline(always)]
    pub fn fluid_of(&self, l: usize) -> &[u32] {
        &self.fluid[self.fluid_off[l] as usize..self.fluid_off[l + 1] as usize]
    }
    /// Boundary neighbours of local particle `l`.
    #[inline(always)]
    pub fn bnd_of(&self, l: usize) -> &[u32] {
        &self.bnd[self.bnd_off[l] as usize..self.bnd_off[l + 1] as usize]
    }
}

/// Neighbour lists of all fluid particles.
#[derive(Debug, Default, Clone)]
pub struct NeighbourLists {
    pub blocks: Vec<NeighbourBlock>,
}

impl NeighbourLists {
    /// Rebuilds the lists: every fluid particle closer than `h` (other than itself) and
    /// every boundary particle closer than `h`, for the particles `active` marks (all
    /// when `None`); the others get empty lists.
    pub fn build(&mut self, x: &[Vec3], grid: &Grid, bx: &[Vec3], bgrid: &Grid, h: f32, active: Option<&[bool]>) {
        let h2 = h * h;
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, NeighbourBlock::default);
        self.blocks.par_iter_mut().enumerate().for_each(|(b, blk)| {
            let start = b * BLOCK;
            let end = (start + BLOCK).min(x.len());
            blk.fluid.clear();
            blk.fluid_off.clear();
            blk.bnd.clear();
            blk.bnd_off.clear();
            blk.fluid_off.push(0);
            blk.bnd_off.push(0);
            for i in start..end {
                if active.is_some_and(|a| !a[i]) {
                    blk.fluid_off.push(blk.fluid.len() as u32);
                    blk.bnd_off.push(blk.bnd.len() as u32);
                    continue;
                }
                let xi = x[i];
                grid.for_each_range(&xi, |r| {
                    for j in r {
                        if j != i && (xi - x[j]).norm_squared() < h2 {
                            blk.fluid.push(j as u32);
                        }
                    }
                });
                blk.fluid_off.push(blk.fluid.len() as u32);
                if !bx.is_empty() {
                    bgrid.for_each_range(&xi, |r| {
                        for k in r {
                            if (xi - bx[k]).norm_squared() < h2 {
                                blk.bnd.push(k as u32);
                            }
                        }
                    });
                }
                blk.bnd_off.push(blk.bnd.len() as u32);
            }
        });
    }

    /// Fluid neighbours of particle `i`.
    pub fn fluid_of(&self, i: usize) -> &[u32] {
        self.blocks[i / BLOCK].fluid_of(i % BLOCK)
    }

    /// Total number of fluid-fluid pairs stored (each pair twice).
    pub fn fluid_pairs(&self) -> usize {
        self.blocks.iter().map(|b| b.fluid.len()).sum()
    }
}
