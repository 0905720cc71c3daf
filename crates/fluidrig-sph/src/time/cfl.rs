//! The CFL conditions and the step-size rule of a scene: constant, globally adaptive,
//! or individual per-particle steps ([`super::individual_steps`]).

use super::individual_steps::ParticleCfl;

/// Which condition set the step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum DtLimit {
    Constant,
    Velocity,
    Force,
    Acoustic,
    DtMax,
    DtMin,
}

impl DtLimit {
    /// All limits, in report order.
    pub const ALL: [DtLimit; 6] =
        [DtLimit::Constant, DtLimit::Velocity, DtLimit::Force, DtLimit::Acoustic, DtLimit::DtMax, DtLimit::DtMin];

    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            DtLimit::Constant => "constant",
            DtLimit::Velocity => "velocity",
            DtLimit::Force => "force",
            DtLimit::Acoustic => "acoustic",
            DtLimit::DtMax => "dt_max",
            DtLimit::DtMin => "dt_min",
        }
    }
}

/// CFL numbers and bounds of an adaptive step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cfl {
    pub lambda_v: f64,
    pub lambda_f: f64,
    /// Acoustic CFL number; infinite drops the acoustic limit.
    pub lambda_c: f64,
    pub dt_min: f64,
    pub dt_max: f64,
}

impl Cfl {
    /// The paper's numbers for global steps of WCSPH, with the acoustic limit.
    pub const GLOBAL: Cfl = Cfl { lambda_v: 0.1, lambda_f: 0.05, lambda_c: 0.2, dt_min: 1e-7, dt_max: 1e-2 };
    /// The paper's numbers for individual steps (half the global ones).
    pub const INDIVIDUAL: Cfl = Cfl { lambda_v: 0.05, lambda_f: 0.025, lambda_c: 0.2, dt_min: 1e-7, dt_max: 1e-2 };

    /// Global steps of DFSPH: the velocity condition alone, 0.2 h (0.4 particle
    /// diameters at h = 4 r, Bender & Koschier's range); no speed of sound limits the
    /// step, and the pressure solves bound the pressure accelerations, so neither the
    /// acoustic nor the force condition applies.
    pub const DFSPH: Cfl =
        Cfl { lambda_v: 0.2, lambda_f: f64::INFINITY, lambda_c: f64::INFINITY, dt_min: 1e-7, dt_max: 5e-3 };

    /// The step for support radius `h`, sound speed `c`, speed `v` and acceleration
    /// `a`, with the condition that set it (before the dt_min clamp).
    pub fn limit(&self, h: f64, c: f64, v: f64, a: f64) -> (f64, DtLimit) {
        let candidates = [
            (if v > 0.0 { self.lambda_v * h / v } else { f64::INFINITY }, DtLimit::Velocity),
            (if a > 0.0 { self.lambda_f * (h / a).sqrt() } else { f64::INFINITY }, DtLimit::Force),
            (self.lambda_c * h / (c + v), DtLimit::Acoustic),
            (self.dt_max, DtLimit::DtMax),
        ];
        candidates.into_iter().fold((f64::INFINITY, DtLimit::DtMax), |best, c| if c.0 < best.0 { c } else { best })
    }

    /// [`Cfl::limit`] clamped to dt_min.
    pub fn next_dt(&self, h: f64, c: f64, v_max: f64, a_max: f64) -> (f64, DtLimit) {
        let (dt, limit) = self.limit(h, c, v_max, a_max);
        if dt < self.dt_min {
            (self.dt_min, DtLimit::DtMin)
        } else {
            (dt, limit)
        }
    }

    /// One particle's own condition in single precision (the individual-step pass),
    /// with the constants of [`Cfl::limit`] pre-multiplied: see [`ParticleCfl`].
    pub fn per_particle(&self, h: f64, c: f64) -> ParticleCfl {
        ParticleCfl::new(
            (self.lambda_v * h) as f32,
            (self.lambda_f * h.sqrt()) as f32,
            (self.lambda_c * h) as f32,
            c as f32,
            self.dt_max as f32,
        )
    }
}

/// The step-size rule of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stepper {
    Constant {
        dt: f64,
    },
    GlobalCfl(Cfl),
    /// Per-particle steps (Algorithm 3); the system step follows the CFL numbers.
    Individual(Cfl),
}

impl Stepper {
    /// The next (system) step size for support radius `h`, sound speed `c`, and the
    /// fluid's largest speed and acceleration, with the condition that set it.
    pub fn next_dt(&self, h: f64, c: f64, v_max: f64, a_max: f64) -> (f64, DtLimit) {
        match self {
            Stepper::Constant { dt } => (*dt, DtLimit::Constant),
            Stepper::GlobalCfl(cfl) | Stepper::Individual(cfl) => cfl.next_dt(h, c, v_max, a_max),
        }
    }

    /// Whether the step adapts (and so may be shortened when it would be unstable).
    pub fn adapts(&self) -> bool {
        !matches!(self, Stepper::Constant { .. })
    }

    /// The shortest step the rule allows.
    pub fn dt_min(&self) -> f64 {
        match self {
            Stepper::Constant { dt } => *dt,
            Stepper::GlobalCfl(cfl) | Stepper::Individual(cfl) => cfl.dt_min,
        }
    }

    /// Name in reports and tables.
    pub fn mode(&self) -> &'static str {
        match self {
            Stepper::Constant { .. } => "constant",
            Stepper::GlobalCfl(_) => "global_cfl",
            Stepper::Individual(_) => "individual",
        }
    }
}
