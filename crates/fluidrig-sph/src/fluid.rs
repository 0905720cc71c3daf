//! The fluid's state as a struct of arrays, kept sorted by grid cell, and the
//! permutation that keeps it so.

use crate::time::individual_steps::ParticleSteps;
use crate::{Real, Vec3};
use rayon::prelude::*;

/// Fluid particles as a struct of arrays, kept sorted by grid cell.
#[derive(Debug, Clone, Default)]
pub struct FluidParticles {
    pub x: Vec<Vec3>,
    pub v: Vec<Vec3>,
    /// Accelerations of the step's force pass. Under global steps they are the step's
    /// own: the sort that ends the step uses this array as its scratch (see
    /// [`Self::permute`]), so between steps it holds no accelerations. Under individual
    /// steps they are kept, since an inactive particle moves with its last one.
    pub a: Vec<Vec3>,
    pub rho: Vec<Real>,
    /// Pressure from the equation of state, unclamped, over density squared: p / rho^2,
    /// the form the pressure force uses per pair (see [`Self::pressure`]).
    pub(crate) p_rho2: Vec<Real>,
    /// DFSPH's divergence-free pressure of each particle from the last step (its warm
    /// start), m^2/s^2; empty under WCSPH.
    pub(crate) kappa_v: Vec<Real>,
    /// drho/dt of the last force pass under continuity density (empty otherwise). It
    /// is spent by the step's integration, before the sort, so it is not permuted.
    pub(crate) drho: Vec<Real>,
    /// Stable identity of each particle across reorderings.
    pub id: Vec<u32>,
    /// Per-particle step state, under individual time steps only.
    pub steps: Option<ParticleSteps>,
}

impl FluidParticles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
    /// Pressure of particle `i`, unclamped.
    #[inline(always)]
    pub fn pressure(&self, i: usize) -> Real {
        self.p_rho2[i] * self.rho[i] * self.rho[i]
    }
    /// Whether particle `i` has a finite position, velocity and density.
    #[inline]
    pub fn is_finite_at(&self, i: usize) -> bool {
        self.x[i].iter().all(|c| c.is_finite()) && self.v[i].iter().all(|c| c.is_finite()) && self.rho[i].is_finite()
    }
    /// Puts the particles in `order` (old indices), through kept buffers instead of a
    /// fresh array per field: a fresh array per field and step would be mapped and
    /// zero-filled by the kernel page by page, at 1M particles some 10,000 page faults
    /// per step, 7 % of a 2-thread step (measured: with glibc's mmap threshold raised,
    /// which keeps freed arrays on the heap, 0.226 against 0.242 us per particle-step).
    /// The 3-vectors are swapped in turn with a scratch array: under global steps `a`
    /// itself (its accelerations are spent, see its field; that saves 12 bytes per
    /// particle at the memory peak), else `vecs`. The 4-byte and smaller values go
    /// through `words` and are copied back.
    pub(crate) fn permute(&mut self, order: &[u32], vecs: &mut Vec<Vec3>, words: &mut Vec<u32>) {
        fn vec3s(v: &mut Vec<Vec3>, order: &[u32], scratch: &mut Vec<Vec3>) {
            order.par_iter().map(|&i| v[i as usize]).collect_into_vec(scratch);
            std::mem::swap(v, scratch);
        }
        fn words_of<T: Word>(v: &mut Vec<T>, order: &[u32], scratch: &mut Vec<u32>) {
            order.par_iter().map(|&i| v[i as usize].to_word()).collect_into_vec(scratch);
            v.truncate(order.len());
            v.par_iter_mut().zip(scratch.par_iter()).for_each(|(v, &w)| *v = T::from_word(w));
        }
        if self.steps.is_some() {
            vec3s(&mut self.x, order, vecs);
            vec3s(&mut self.v, order, vecs);
            vec3s(&mut self.a, order, vecs);
        } else {
            vec3s(&mut self.x, order, &mut self.a);
            vec3s(&mut self.v, order, &mut self.a);
            self.a.resize(order.len(), Vec3::zeros());
        }
        words_of(&mut self.rho, order, words);
        words_of(&mut self.p_rho2, order, words);
        words_of(&mut self.id, order, words);
        if !self.kappa_v.is_empty() {
            words_of(&mut self.kappa_v, order, words);
        }
        if let Some(s) = &mut self.steps {
            words_of(&mut s.age, order, words);
            words_of(&mut s.drho, order, words);
            words_of(&mut s.active, order, words);
        }
    }
}

/// A particle value that fits in 32 bits, for [`FluidParticles::permute`]'s buffer.
trait Word: Copy + Send + Sync {
    fn to_word(self) -> u32;
    fn from_word(w: u32) -> Self;
}

impl Word for f32 {
    fn to_word(self) -> u32 {
        self.to_bits()
    }
    fn from_word(w: u32) -> f32 {
        f32::from_bits(w)
    }
}

impl Word for u32 {
    fn to_word(self) -> u32 {
        self
    }
    fn from_word(w: u32) -> u32 {
        w
    }
}

impl Word for bool {
    fn to_word(self) -> u32 {
        self as u32
    }
    fn from_word(w: u32) -> bool {
        w != 0
    }
}
