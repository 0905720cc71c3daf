//! The cubic spline kernel (Monaghan 1992) with compact support `h`.
//!
//! With q = |x| / h and sigma = 8 / (pi h^3):
//! W = sigma (6 q^3 - 6 q^2 + 1) for q <= 1/2, W = 2 sigma (1 - q)^3 for q <= 1, 0 beyond
//! (METHOD.md section 1). The gradient is dW/dr x / |x|.

use super::{Real, Vec3};

/// Cubic spline kernel for a fixed support radius.
#[derive(Debug, Clone, Copy)]
pub struct CubicSpline {
    h: Real,
    inv_h: Real,
    sigma: Real,
}

impl CubicSpline {
    /// A kernel with support radius `h`.
    pub fn new(h: Real) -> Self {
        let sigma = 8.0 / (std::f32::consts::PI * h * h * h);
        CubicSpline { h, inv_h: 1.0 / h, sigma }
    }

    /// Support radius h.
    pub fn support(&self) -> Real {
        self.h
    }

    /// W(r). Both pieces are computed and one is selected, without a branch: in a
    /// settled fluid the nearest neighbours sit near q = 1/2 (one spacing, h / 2), where
    /// a branch would be mispredicted often.
    #[inline(always)]
    pub fn w(&self, r: Real) -> Real {
        let q = r * self.inv_h;
        let t = (1.0 - q).max(0.0);
        let inner = self.sigma * (6.0 * q * q * (q - 1.0) + 1.0);
        let outer = 2.0 * self.sigma * t * t * t;
        if q <= 0.5 {
            inner
        } else {
            outer
        }
    }

    /// W(0), the self contribution.
    /// (1 / h, sigma): what a vectorised [`Self::w`] needs.
    pub fn lane_constants(&self) -> (Real, Real) {
        (self.inv_h, self.sigma)
    }

    pub fn w_zero(&self) -> Real {
        self.sigma
    }

    /// grad W at offset `d` of length `r` (passed in since callers have it).
    /// Branch-free like [`Self::w`]; zero beyond the support and at r = 0.
    #[inline(always)]
    pub fn grad(&self, d: Vec3, r: Real) -> Vec3 {
        let q = r * self.inv_h;
        let t = (1.0 - q).max(0.0);
        let inner = self.sigma * self.inv_h * q * (18.0 * q - 12.0);
        let outer = -6.0 * self.sigma * self.inv_h * t * t;
        let dwdr = if q <= 0.5 { inner } else { outer };
        let f = if r > 1e-9 * self.h { dwdr / r } else { 0.0 };
        d * f
    }
}
