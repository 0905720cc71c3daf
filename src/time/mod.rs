//! Choosing the step size: constant, or globally adaptive under the CFL conditions
//! (METHOD.md section 5). Room is left for individual per-particle steps.
//!
//! Global CFL: dt = min(lambda_v h / v_max, lambda_f sqrt(h / a_max),
//! lambda_c h / (c_s + v_max)), clamped to [dt_min, dt_max]. The first two are the
//! paper's; the third is the acoustic limit that WCSPH needs (Monaghan 1992), since
//! pressure waves travel at c_s whatever the flow does.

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

/// The step-size rule of a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stepper {
    Constant { dt: f64 },
    GlobalCfl { lambda_v: f64, lambda_f: f64, lambda_c: f64, dt_min: f64, dt_max: f64 },
}

impl Stepper {
    /// The next step size for support radius `h`, sound speed `c`, and the fluid's
    /// largest speed and acceleration, with the condition that set it.
    pub fn next_dt(&self, h: f64, c: f64, v_max: f64, a_max: f64) -> (f64, DtLimit) {
        match *self {
            Stepper::Constant { dt } => (dt, DtLimit::Constant),
            Stepper::GlobalCfl { lambda_v, lambda_f, lambda_c, dt_min, dt_max } => {
                let candidates = [
                    (if v_max > 0.0 { lambda_v * h / v_max } else { f64::INFINITY }, DtLimit::Velocity),
                    (if a_max > 0.0 { lambda_f * (h / a_max).sqrt() } else { f64::INFINITY }, DtLimit::Force),
                    (lambda_c * h / (c + v_max), DtLimit::Acoustic),
                    (dt_max, DtLimit::DtMax),
                ];
                let (dt, limit) =
                    candidates
                        .into_iter()
                        .fold((f64::INFINITY, DtLimit::DtMax), |best, c| if c.0 < best.0 { c } else { best });
                if dt < dt_min {
                    (dt_min, DtLimit::DtMin)
                } else {
                    (dt, limit)
                }
            }
        }
    }
}
