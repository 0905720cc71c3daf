//! Flat neighbour lists (CSR), built from the grid once per step and read by the
//! density and force passes.
//!
//! Lists are kept per block of [`BLOCK`] consecutive (cell-sorted) particles, so the
//! build runs in parallel without a global prefix sum, and the passes that read them
//! split the particle arrays into the same blocks.

use crate::grid::Grid;
use crate::kernel::CubicSpline;
use crate::Vec3;
use rayon::prelude::*;

/// What a list build also sums while it has each pair's distance at hand: the
/// densities rho_i = m W(0) + sum_j m W_ij + sum_k Psi_k W_ik of the listed particles,
/// in list order (so exactly as a separate pass over the lists would).
pub struct DensitySum<'a> {
    pub(crate) kernel: CubicSpline,
    pub(crate) mass: f32,
    pub(crate) psi: &'a [f32],
    pub(crate) rho: &'a mut [f32],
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
    pub(crate) fluid_off: Vec<u32>,
    pub(crate) fluid: Vec<u32>,
    /// Likewise for boundary particles.
    pub(crate) bnd_off: Vec<u32>,
    pub(crate) bnd: Vec<u32>,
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

/// Entries after the last particle of a [`Lanes`] (one 8-wide load past a range's end).
const PAD: usize = 8;
/// Where padding entries lie: so far that their squared distance to any particle is
/// infinite (never < h^2, never NaN).
const FAR: f32 = 1e30;

/// Particle positions (and, for boundary particles, volumes) as separate arrays, with
/// [`PAD`] far-away entries after the last particle: what 8-wide loads read.
#[derive(Debug, Default, Clone)]
struct Lanes {
    x: Vec<f32>,
    y: Vec<f32>,
    z: Vec<f32>,
    w: Vec<f32>,
}

impl Lanes {
    fn fill(&mut self, p: &[Vec3], w: &[f32]) {
        for (axis, out) in [&mut self.x, &mut self.y, &mut self.z].into_iter().enumerate() {
            out.clear();
            // Room for the padding first, so that adding it does not reallocate.
            out.reserve(p.len() + PAD);
            p.par_iter().map(|v| v[axis]).collect_into_vec(out);
            out.extend([FAR; PAD]);
        }
        self.w.clear();
        self.w.extend_from_slice(w);
        self.w.resize(w.len() + PAD, 0.0);
    }
}

/// How the list build and the force pass over the lists run: 8 particles at a time
/// with AVX2 where the CPU has it (found at run time; no build flag needed), one at a
/// time otherwise or when asked. Both keep the same neighbours in the same order; the
/// sums they take differ only in the order of the additions.
#[derive(Debug, Default, Clone, Copy, PartialEq, Eq)]
pub enum SimdPath {
    #[default]
    Auto,
    Scalar,
}

impl SimdPath {
    /// Whether this path runs 8-wide on this CPU.
    pub fn wide(self) -> bool {
        self == SimdPath::Auto && has_avx2()
    }
}

/// Neighbour lists of all fluid particles.
#[derive(Debug, Default, Clone)]
pub struct NeighbourLists {
    pub blocks: Vec<NeighbourBlock>,
    pub path: SimdPath,
    fluid_lanes: Lanes,
    bnd_lanes: Lanes,
}

/// What one particle's list build reads.
struct Inputs<'a> {
    x: &'a [Vec3],
    grid: &'a Grid,
    bx: &'a [Vec3],
    bgrid: &'a Grid,
    h2: f32,
    kernel: Option<CubicSpline>,
    psi: &'a [f32],
    fluid_lanes: &'a Lanes,
    bnd_lanes: &'a Lanes,
}

impl Inputs<'_> {
    /// Appends particle `i`'s fluid and boundary neighbours to the block's lists, one
    /// candidate at a time; returns (sum_j W_ij, sum_k Psi_k W_ik) with a kernel, zeros
    /// without.
    fn particle_scalar(&self, blk: &mut NeighbourBlock, i: usize) -> (f32, f32) {
        let (x, bx, h2) = (self.x, self.bx, self.h2);
        let xi = x[i];
        let f0 = blk.fluid.len();
        self.grid
            .for_each_range(&xi, |r| keep_within(&mut blk.fluid, r, |j| j != i && (xi - x[j]).norm_squared() < h2));
        let b0 = blk.bnd.len();
        if !bx.is_empty() {
            self.bgrid.for_each_range(&xi, |r| keep_within(&mut blk.bnd, r, |k| (xi - bx[k]).norm_squared() < h2));
        }
        let Some(k) = &self.kernel else { return (0.0, 0.0) };
        let sf: f32 = blk.fluid[f0..].iter().map(|&j| k.w((xi - x[j as usize]).norm())).sum();
        let sb: f32 = blk.bnd[b0..].iter().map(|&kk| self.psi[kk as usize] * k.w((xi - bx[kk as usize]).norm())).sum();
        (sf, sb)
    }

    /// [`Self::particle_scalar`] with the AVX2 path where the CPU has it.
    #[inline(always)]
    fn particle(&self, blk: &mut NeighbourBlock, i: usize, wide: bool) -> (f32, f32) {
        #[cfg(target_arch = "x86_64")]
        if wide {
            // SAFETY: `wide` is true only where the CPU reported AVX2 (see `build`).
            return unsafe { avx2::particle(self, blk, i) };
        }
        let _ = wide;
        self.particle_scalar(blk, i)
    }
}

/// Whether this CPU runs the 8-wide path: AVX2, and F16C for DFSPH's half-precision
/// loads (every AVX2 CPU has it; checked all the same).
fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("f16c")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// The 8-wide list build: each range's candidates are tested 8 at a time (squared
/// distances computed exactly as the scalar path does, so the same lists), the kept
/// indices packed to the front of the 8 lanes with a table of permutations and
/// written at the list's end, and the kernel sums taken in the same registers.
#[cfg(target_arch = "x86_64")]
mod avx2 {
    use super::super::kernel::avx2::{hsum, KernelLanes};
    use super::{grow, Inputs, Lanes, NeighbourBlock};
    use std::arch::x86_64::*;

    /// For each 8-bit mask of kept lanes, the kept lanes' numbers in order, 4 bits each.
    static PACK: [u32; 256] = pack_table();

    const fn pack_table() -> [u32; 256] {
        let mut t = [0u32; 256];
        let mut m = 0;
        while m < 256 {
            let (mut packed, mut k, mut lane) = (0u32, 0, 0);
            while lane < 8 {
                if m & (1 << lane) != 0 {
                    packed |= (lane as u32) << (4 * k);
                    k += 1;
                }
                lane += 1;
            }
            t[m] = packed;
            m += 1;
        }
        t
    }

    /// Appends the candidates of `start..end` in `lanes` closer than sqrt(h2) to
    /// (px, py, pz), except `skip`, to `list`; returns the lanes' sums of W (times the
    /// lanes' volumes when `weighted`) over the kept ones.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    unsafe fn filter(
        list: &mut Vec<u32>,
        start: usize,
        end: usize,
        lanes: &Lanes,
        p: (__m256, __m256, __m256),
        h2: __m256,
        skip: i32,
        kernel: Option<KernelLanes>,
        weighted: bool,
    ) -> __m256 {
        grow(list, end - start + 8);
        let mut acc = _mm256_setzero_ps();
        let mut len = list.len();
        let out = list.as_mut_ptr();
        let shifts = _mm256_setr_epi32(0, 4, 8, 12, 16, 20, 24, 28);
        let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
        let end_v = _mm256_set1_epi32(end as i32);
        let skip_v = _mm256_set1_epi32(skip);
        let mut j = start;
        while j < end {
            // SAFETY (loads): j < end <= particles, and the lanes hold PAD entries more.
            let dx = _mm256_sub_ps(p.0, _mm256_loadu_ps(lanes.x.as_ptr().add(j)));
            let dy = _mm256_sub_ps(p.1, _mm256_loadu_ps(lanes.y.as_ptr().add(j)));
            let dz = _mm256_sub_ps(p.2, _mm256_loadu_ps(lanes.z.as_ptr().add(j)));
            let d2 = _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(dx, dx), _mm256_mul_ps(dy, dy)), _mm256_mul_ps(dz, dz));
            let idx = _mm256_add_epi32(_mm256_set1_epi32(j as i32), lane);
            let inside = _mm256_andnot_si256(_mm256_cmpeq_epi32(idx, skip_v), _mm256_cmpgt_epi32(end_v, idx));
            let keep = _mm256_and_ps(_mm256_cmp_ps::<_CMP_LT_OQ>(d2, h2), _mm256_castsi256_ps(inside));
            let m = _mm256_movemask_ps(keep) as usize;
            let perm =
                _mm256_and_si256(_mm256_srlv_epi32(_mm256_set1_epi32(PACK[m] as i32), shifts), _mm256_set1_epi32(7));
            // SAFETY (store): `grow` left room for the range's length plus 8 entries
            // after the list's start length, and len has advanced by at most j - start.
            _mm256_storeu_si256(out.add(len) as *mut __m256i, _mm256_permutevar8x32_epi32(idx, perm));
            len += m.count_ones() as usize;
            if let Some(k) = kernel {
                let mut w = _mm256_and_ps(k.w(_mm256_sqrt_ps(d2)), keep);
                if weighted {
                    w = _mm256_mul_ps(w, _mm256_loadu_ps(lanes.w.as_ptr().add(j)));
                }
                acc = _mm256_add_ps(acc, w);
            }
            j += 8;
        }
        // SAFETY: every entry up to len was written by the stores above.
        list.set_len(len);
        acc
    }

    /// [`Inputs::particle_scalar`], 8 candidates at a time.
    ///
    /// # Safety
    /// The CPU must have AVX2; the inputs' lanes must hold the particles of `x` and
    /// `bx` (with volumes `psi`) as `Lanes::fill` writes them.
    #[target_feature(enable = "avx2")]
    pub(super) unsafe fn particle(inp: &Inputs, blk: &mut NeighbourBlock, i: usize) -> (f32, f32) {
        let xi = inp.x[i];
        let p = (_mm256_set1_ps(xi.x), _mm256_set1_ps(xi.y), _mm256_set1_ps(xi.z));
        let h2 = _mm256_set1_ps(inp.h2);
        let kernel = inp.kernel.map(|k| KernelLanes::new(&k));
        let (mut sf, mut sb) = (_mm256_setzero_ps(), _mm256_setzero_ps());
        inp.grid.for_each_range(&xi, |r| {
            let s = filter(&mut blk.fluid, r.start, r.end, inp.fluid_lanes, p, h2, i as i32, kernel, false);
            sf = _mm256_add_ps(sf, s);
        });
        if !inp.bx.is_empty() {
            inp.bgrid.for_each_range(&xi, |r| {
                let s = filter(&mut blk.bnd, r.start, r.end, inp.bnd_lanes, p, h2, -1, kernel, true);
                sb = _mm256_add_ps(sb, s);
            });
        }
        (hsum(sf), hsum(sb))
    }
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
        let nblocks = x.len().div_ceil(BLOCK);
        self.blocks.resize_with(nblocks, NeighbourBlock::default);
        let (kernel, mass, psi) = match &density {
            Some(d) => (Some(d.kernel), d.mass, d.psi),
            None => (None, 0.0, &[][..]),
        };
        assert!(kernel.is_none() || psi.len() == bx.len(), "one boundary volume per boundary particle");
        let wide = self.path.wide();
        if wide {
            let (fl, bl) = (&mut self.fluid_lanes, &mut self.bnd_lanes);
            rayon::join(|| fl.fill(x, &[]), || bl.fill(bx, psi));
        }
        let inp = Inputs {
            x,
            grid,
            bx,
            bgrid,
            h2: h * h,
            kernel,
            psi,
            fluid_lanes: &self.fluid_lanes,
            bnd_lanes: &self.bnd_lanes,
        };
        let rho_chunks = block_chunks(density.map(|d| d.rho), x.len());
        // One block per task (see `compute_accelerations` for why).
        self.blocks.par_iter_mut().zip(rho_chunks.into_par_iter()).enumerate().with_max_len(1).for_each(
            |(b, (blk, mut rho))| {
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
                    let (sf, sb) = inp.particle(blk, i, wide);
                    blk.fluid_off.push(blk.fluid.len() as u32);
                    blk.bnd_off.push(blk.bnd.len() as u32);
                    if let (Some(k), Some(rho)) = (&kernel, rho.as_deref_mut()) {
                        rho[i - start] = mass * k.w_zero() + mass * sf + sb;
                    }
                }
            },
        );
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
