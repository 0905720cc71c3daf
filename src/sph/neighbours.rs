//! Flat neighbour lists (CSR), built from the grid once per step and read by the
//! density and force passes.
//!
//! Lists are kept per block of [`BLOCK`] consecutive (cell-sorted) particles, so the
//! build runs in parallel without a global prefix sum, and the passes that read them
//! split the particle arrays into the same blocks.

use super::grid::Grid;
use super::kernel::CubicSpline;
use super::Vec3;
use rayon::prelude::*;

/// What a list build also sums while it has each pair's distance at hand: the
/// densities rho_i = m W(0) + sum_j m W_ij + sum_k Psi_k W_ik of the listed particles,
/// in list order (so exactly as a separate pass over the lists would).
pub struct DensitySum<'a> {
    pub kernel: CubicSpline,
    pub mass: f32,
    pub psi: &'a [f32],
    pub rho: &'a mut [f32],
}

/// The least a list grows by: more candidates than one particle's query has (about
/// 125 at rest density with h = 2 spacings), so a list grows about once per particle
/// at most while it starts up.
const HEADROOM: usize = 256;

/// Makes room for `need` more entries, growing by an eighth at a time and by at least
/// [`HEADROOM`] (`Vec::reserve` would double).
#[inline(always)]
fn grow(list: &mut Vec<u32>, need: usize) {
    if list.capacity() - list.len() < need {
        list.reserve_exact(need.max(HEADROOM).max(list.len() / 8));
    }
}

/// Appends to `list` the candidates of `range` for which `keep` holds, without a
/// branch on `keep` (true for about one candidate in four, in no predictable pattern):
/// every candidate is written, and the end of the list advances only past kept ones.
#[inline(always)]
fn keep_within(list: &mut Vec<u32>, range: std::ops::Range<usize>, keep: impl Fn(usize) -> bool) {
    grow(list, range.len());
    let base = list.len();
    let spare = list.spare_capacity_mut();
    let mut n = 0;
    for j in range {
        spare[n].write(j as u32);
        n += keep(j) as usize;
    }
    // SAFETY: the n slots after `base` were written above (each kept candidate's
    // slot is written before n passes it), and `grow` made room for them.
    unsafe { list.set_len(base + n) };
}

/// Particles per block of neighbour lists (also the rayon work unit of the passes).
pub const BLOCK: usize = 256;

/// `data` (one value per particle) cut into the blocks of [`BLOCK`] particles, one
/// entry per block of `n` particles; all `None` without data. Lets an optional
/// per-particle output ride along a parallel pass over the blocks.
pub fn block_chunks(data: Option<&mut [f32]>, n: usize) -> Vec<Option<&mut [f32]>> {
    let mut chunks: Vec<Option<&mut [f32]>> = match data {
        Some(d) => d.chunks_mut(BLOCK).map(Some).collect(),
        None => Vec::new(),
    };
    chunks.resize_with(n.div_ceil(BLOCK), || None);
    chunks
}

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
    /// when `None`); the others get empty lists. With `density`, also sums the listed
    /// particles' densities.
    ///
    /// Each block's lists keep their capacity from build to build and grow in steps of
    /// an eighth (see [`grow`]) instead of doubling, which would leave up to half of the
    /// largest arrays unused.
    #[allow(clippy::too_many_arguments)]
    pub fn build(
        &mut self,
        x: &[Vec3],
        grid: &Grid,
        bx: &[Vec3],
        bgrid: &Grid,
        h: f32,
        active: Option<&[bool]>,
        density: Option<DensitySum>,
    ) {
        let h2 = h * h;
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, NeighbourBlock::default);
        let (kernel, mass, psi) = match &density {
            Some(d) => (Some(d.kernel), d.mass, d.psi),
            None => (None, 0.0, &[][..]),
        };
        let rho_chunks = block_chunks(density.map(|d| d.rho), x.len());
        self.blocks.par_iter_mut().zip(rho_chunks.into_par_iter()).enumerate().for_each(|(b, (blk, mut rho))| {
            let start = b * BLOCK;
            let end = (start + BLOCK).min(x.len());
            for list in [&mut blk.fluid, &mut blk.bnd] {
                // A block whose particles now have far fewer neighbours gives memory back.
                if list.capacity() > 2 * list.len() + 4 * HEADROOM {
                    *list = Vec::with_capacity(list.len() + list.len() / 8 + HEADROOM);
                }
                list.clear();
            }
            blk.fluid_off.clear();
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
                let f0 = blk.fluid.len();
                grid.for_each_range(&xi, |r| {
                    keep_within(&mut blk.fluid, r, |j| j != i && (xi - x[j]).norm_squared() < h2)
                });
                blk.fluid_off.push(blk.fluid.len() as u32);
                let b0 = blk.bnd.len();
                if !bx.is_empty() {
                    bgrid.for_each_range(&xi, |r| keep_within(&mut blk.bnd, r, |k| (xi - bx[k]).norm_squared() < h2));
                }
                blk.bnd_off.push(blk.bnd.len() as u32);
                if let (Some(k), Some(rho)) = (&kernel, rho.as_deref_mut()) {
                    let sf: f32 = blk.fluid[f0..].iter().map(|&j| k.w((xi - x[j as usize]).norm())).sum();
                    let sb: f32 =
                        blk.bnd[b0..].iter().map(|&kk| psi[kk as usize] * k.w((xi - bx[kk as usize]).norm())).sum();
                    rho[i - start] = mass * k.w_zero() + mass * sf + sb;
                }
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
