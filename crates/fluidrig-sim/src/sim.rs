//! `Simulation`: owns the fluid, the step-size rule, the probes and the counters.
//! `step()` calls named, timed phases in order; the state after a step is consistent
//! (neighbour lists, densities and pressures belong to the new positions), so probes
//! and snapshots read it as is.

use crate::bodies::{container_walls, sampling_params, to_vec3, wall_sheet_offset};
use crate::budget::Budget;
use crate::coupling::Coupling;
use crate::probes::ProbeSet;
use crate::scene::{Method, ProbeKind, Scene};
use fluidrig_sph::boundary_akinci2012::{akinci_psi, BoundarySource, STATIC};
use fluidrig_sph::dfsph::Solve;
use fluidrig_sph::kernel::CubicSpline;
use fluidrig_sph::time::{DtLimit, Stepper};
use fluidrig_sph::util::{Fnv1a, SplitMix64};
use fluidrig_sph::wcsph::Density;
use fluidrig_sph::{FluidWorld, Real, WcsphParams};
use std::time::Instant;

/// The phases of one step, in the order `step()` runs them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Phase {
    Forces,
    StepSize,
    Integrate,
    Rigid,
    /// Sorting the fluid by cell (and dropping escaped particles).
    Sort,
    /// Activity (individual steps) and the neighbour lists with their density sums.
    Neighbours,
    Density,
    /// DFSPH's two pressure solves.
    Pressure,
    Probes,
}

impl Phase {
    /// All phases in order.
    pub const ALL: [Phase; 9] = [
        Phase::Forces,
        Phase::StepSize,
        Phase::Integrate,
        Phase::Rigid,
        Phase::Sort,
        Phase::Neighbours,
        Phase::Density,
        Phase::Pressure,
        Phase::Probes,
    ];
    /// Name in reports.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Forces => "forces",
            Phase::StepSize => "step_size",
            Phase::Integrate => "integrate",
            Phase::Rigid => "rigid",
            Phase::Sort => "sort",
            Phase::Neighbours => "neighbours",
            Phase::Density => "density",
            Phase::Pressure => "pressure",
            Phase::Probes => "probes",
        }
    }
}

/// Wall time spent in each phase.
#[derive(Debug, Clone, Default)]
pub struct PhaseTimes(pub [f64; Phase::ALL.len()]);

impl PhaseTimes {
    fn time<T>(&mut self, phase: Phase, f: impl FnOnce() -> T) -> T {
        let t0 = Instant::now();
        let r = f();
        self.0[phase as usize] += t0.elapsed().as_secs_f64();
        r
    }
    /// Adds `other`'s times phase by phase.
    pub fn add(&mut self, other: &PhaseTimes) {
        self.0.iter_mut().zip(other.0).for_each(|(a, b)| *a += b);
    }
    /// Sum over phases.
    pub fn total(&self) -> f64 {
        self.0.iter().sum()
    }
}

/// Why a simulation stopped.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SimError {
    #[error("blow-up at step {step} (t = {t:.6} s): {cause}")]
    BlowUp { step: u64, t: f64, cause: String },
    #[error("cannot build the scene: {0}")]
    Setup(String),
}

/// Step-size statistics.
#[derive(Debug, Clone)]
pub struct DtStats {
    pub min: f64,
    pub max: f64,
    pub sum: f64,
    /// How many steps each condition set.
    pub(crate) limits: Vec<(DtLimit, u64)>,
    /// Steps an adaptive mode halved because the step it chose would have moved a
    /// particle too far or too fast (see [`Simulation::step`]).
    pub reductions: u64,
}

impl Default for DtStats {
    fn default() -> Self {
        DtStats {
            min: f64::INFINITY,
            max: 0.0,
            sum: 0.0,
            limits: DtLimit::ALL.iter().map(|&l| (l, 0)).collect(),
            reductions: 0,
        }
    }
}

/// What DFSPH's solves did over a run.
#[derive(Debug, Clone, Default)]
pub struct SolveStats {
    pub steps: u64,
    pub density_iterations: u64,
    pub density_max: u32,
    pub divergence_iterations: u64,
    pub divergence_max: u32,
    /// Sums over steps of each solve's final error (fractions of rho0).
    pub density_error_sum: f64,
    pub divergence_error_sum: f64,
    /// Steps in which a solve stopped at its iteration limit short of its tolerance.
    pub unconverged: u64,
    /// The first such step, said in words.
    pub first_unconverged: Option<String>,
}

impl SolveStats {
    fn add(&mut self, density: Solve, divergence: Solve, step: u64, t: f64) {
        self.steps += 1;
        self.density_iterations += density.iterations as u64;
        self.density_max = self.density_max.max(density.iterations);
        self.divergence_iterations += divergence.iterations as u64;
        self.divergence_max = self.divergence_max.max(divergence.iterations);
        self.density_error_sum += density.error;
        self.divergence_error_sum += divergence.error;
        if !(density.converged && divergence.converged) {
            self.unconverged += 1;
            if self.first_unconverged.is_none() {
                let (which, s) = if density.converged { ("divergence-free", divergence) } else { ("density", density) };
                self.first_unconverged = Some(format!(
                    "step {step} (t = {t:.6} s): the {which} solve stopped at its {} iterations with error {:.4} %",
                    s.iterations,
                    100.0 * s.error
                ));
            }
        }
    }
}

/// Largest compression rho / rho0 - 1 a run may reach before it is stopped as blown
/// up: density doubled. WCSPH is tuned (c_s about 10 v_max) for errors near 1 %, and
/// Tait's pressure at twice the rest density is 127 B, hundreds of times any pressure
/// the flow makes; past that the run no longer models water. Violent events that
/// recover stay well below: a 5000 kg/m^3 cube at 10 m/s crushing water against the
/// floor peaked at 41 % (`fluidrig bench stability`).
pub const DENSITY_RUNAWAY: f64 = 1.0;

/// A running scene.
pub struct Simulation {
    pub scene: Scene,
    pub world: FluidWorld,
    /// Rigid bodies and their coupling to the fluid, when the scene has bodies.
    pub coupling: Option<Coupling>,
    pub stepper: Stepper,
    pub probes: ProbeSet,
    /// Simulated time, s.
    pub t: f64,
    pub steps: u64,
    pub fluid_initial: usize,
    pub dt_stats: DtStats,
    /// DFSPH's solves (all zero under WCSPH).
    pub solve_stats: SolveStats,
    pub phase_times: PhaseTimes,
    /// Steps of the damped run before t = 0.
    pub(crate) settle_steps: u64,
    /// Under individual steps, make every particle active in every step (then the
    /// run equals a global-CFL run with the same numbers: a check of the mode).
    pub all_active: bool,
    settling: bool,
    /// Bodies can be spawned, deleted and placed while it runs (see `entities`): the
    /// boundary's unsorted copy is kept for that.
    pub(crate) editable: bool,
    /// Bodies spawned since it was built, as spawned (a reset can keep them).
    pub spawned: Vec<crate::scene::Body>,
    /// What building it, and every body spawned into it, may take.
    pub budget: Budget,
}

impl Simulation {
    /// Builds the particles of `scene` and samples the probes at t = 0.
    pub fn new(scene: &Scene) -> Result<Simulation, SimError> {
        Simulation::within(scene, false, Budget::of_machine())
    }

    /// [`Simulation::new`] for a scene whose bodies change while it runs (the node's).
    pub fn new_editable(scene: &Scene) -> Result<Simulation, SimError> {
        Simulation::within(scene, true, Budget::of_machine())
    }

    /// [`Simulation::new`] (or, `editable`, [`Simulation::new_editable`]) within
    /// `budget`: a scene, or a body spawned later, that would need more is refused.
    pub fn within(scene: &Scene, editable: bool, budget: Budget) -> Result<Simulation, SimError> {
        Simulation::build(scene, editable, budget)
    }

    fn build(scene: &Scene, editable: bool, budget: Budget) -> Result<Simulation, SimError> {
        // Nothing is allocated for a scene that would not fit in memory.
        budget.check_scene(scene).map_err(|e| SimError::Setup(e.to_string()))?;
        // Physics code below sees only validated input, but a body can still be too thin
        // to sample: that is reported, not unwrapped.
        let s = &scene.solver;
        let spacing = s.spacing();
        let h = s.support_radius();
        let params = WcsphParams {
            h: h as Real,
            rho0: s.rest_density as Real,
            mass: (s.rest_density * spacing.powi(3)) as Real,
            sound_speed: s.speed_of_sound as Real,
            alpha: s.viscosity_alpha as Real,
            friction: s.boundary_friction as Real,
            adhesion: s.boundary_adhesion as Real,
            boundary_pressure: s.boundary_pressure as Real,
            tension: s.tension,
            gravity: to_vec3(scene.gravity),
            // Switched on below, once the world is built (`enable_continuity`).
            density: Density::Summation,
        };

        let mut rng = SplitMix64::new(scene.seed);
        let jitter = s.initial_jitter * s.particle_radius;
        let (mut x, mut v) = (Vec::new(), Vec::new());
        for b in &scene.fluid_blocks {
            let n = b.lattice_counts(spacing);
            for k in 0..n[2] {
                for j in 0..n[1] {
                    for i in 0..n[0] {
                        let mut p = [0.0; 3];
                        for (a, idx) in [i, j, k].into_iter().enumerate() {
                            let jit = if jitter > 0.0 { jitter * (2.0 * rng.next_f64() - 1.0) } else { 0.0 };
                            p[a] = b.min[a] + (idx as f64 + 0.5) * spacing + jit;
                        }
                        x.push(to_vec3(p));
                        v.push(to_vec3(b.velocity));
                    }
                }
            }
        }

        let c = &scene.container;
        let (walls, offset) = container_walls(scene);
        // Fluid a particle radius past the wall sheet has leaked; above an open tank it
        // may splash up to the tank's height again before it counts as gone.
        let out = offset + s.particle_radius;
        let top = if c.open_top { c.max[2] + (c.max[2] - c.min[2]) } else { c.max[2] + out };
        let domain_min = to_vec3([c.min[0] - out, c.min[1] - out, c.min[2] - out]);
        let domain_max = to_vec3([c.max[0] + out, c.max[1] + out, top]);

        let kernel = CubicSpline::new(params.h);
        let mut boundary = BoundarySource::default();
        boundary.push(&walls, &akinci_psi(&walls, &kernel, params.rho0), STATIC);
        let coupling = if scene.bodies.is_empty() {
            None
        } else {
            let c = Coupling::new(scene, &mut boundary, &kernel, params.rho0, offset, &sampling_params(scene), budget)
                .map_err(SimError::Setup)?;
            // Fluid where a body is (or within half a spacing of its surface) makes way.
            let keep: Vec<bool> = x
                .iter()
                .map(|p| !c.occupied(&nalgebra::Vector3::new(p.x as f64, p.y as f64, p.z as f64), 0.5 * spacing))
                .collect();
            let mut k = keep.iter();
            x.retain(|_| *k.next().unwrap_or(&true));
            let mut k = keep.iter();
            v.retain(|_| *k.next().unwrap_or(&true));
            Some(c)
        };
        for p in &scene.probes {
            if let ProbeKind::BodyState { body } = &p.kind {
                let names: Vec<&str> = coupling.iter().flat_map(|c| c.bodies.iter().map(|b| b.name.as_str())).collect();
                if !names.contains(&body.as_str()) {
                    return Err(SimError::Setup(format!(
                        "probe `{}`: no rigid body `{body}`; the scene has {}",
                        p.name,
                        names.join(", ")
                    )));
                }
            }
        }
        let mut world = FluidWorld::new(params, x, v, boundary, domain_min, domain_max);
        if matches!(scene.time_stepping, Stepper::Individual(_)) {
            world.enable_individual_steps();
        }
        if let Method::Dfsph(p) = scene.solver.method {
            world.enable_dfsph(p);
        }
        if let Density::Continuity { delta } = scene.solver.density {
            world.enable_continuity(delta);
        }
        if let Some(c) = &coupling {
            world.body_moves = c.bodies.iter().map(|b| b.dynamic).collect();
            c.update_boundary(&mut world);
        }
        if !editable {
            world.release_static_boundary_source();
        }

        let stepper = scene.time_stepping;
        let fluid_initial = world.fluid.len();
        let probes = ProbeSet::new(scene);
        let mut sim = Simulation {
            scene: scene.clone(),
            world,
            coupling,
            stepper,
            probes,
            t: 0.0,
            steps: 0,
            fluid_initial,
            dt_stats: DtStats::default(),
            solve_stats: SolveStats::default(),
            phase_times: PhaseTimes::default(),
            settle_steps: 0,
            all_active: false,
            settling: false,
            editable,
            budget,
            spawned: Vec::new(),
        };
        sim.settle()?;
        sim.probes.sample_due(0.0, &sim.world, sim.coupling.as_ref());
        Ok(sim)
    }

    /// The scene's damped run before t = 0, if any: each step scales velocities by
    /// exp(-dt / damping_time), bodies held in place; afterwards time, counters and
    /// timings start from zero.
    fn settle(&mut self) -> Result<(), SimError> {
        let Some(st) = self.scene.settle else { return Ok(()) };
        self.settling = true;
        while st.duration - self.t > 1e-9 {
            let dt = self.step(st.duration - self.t)?;
            self.world.scale_velocities((-dt / st.damping_time).exp() as Real);
        }
        self.settling = false;
        self.settle_steps = self.steps;
        self.t = 0.0;
        self.steps = 0;
        self.dt_stats = DtStats::default();
        self.solve_stats = SolveStats::default();
        self.phase_times = PhaseTimes::default();
        Ok(())
    }

    /// One step, no longer than `max_dt`. Returns the step taken.
    ///
    /// Blow-up is caught within the step, before anything is written: non-finite
    /// accelerations; a step that would move a particle faster than sound or further
    /// than h/2 (an adaptive mode halves such a step down to dt_min instead, and counts
    /// it); a non-finite particle after the step; a density error past
    /// [`DENSITY_RUNAWAY`]. Each stops the run with the step, the time and the cause.
    pub fn step(&mut self, max_dt: f64) -> Result<f64, SimError> {
        let w = &mut self.world;
        let pt = &mut self.phase_times;
        let dfsph = w.dfsph.is_some();
        let blow_up = |dt: f64, cause: String| SimError::BlowUp { step: self.steps + 1, t: self.t + dt, cause };
        pt.time(Phase::Forces, || w.compute_accelerations());
        let (h, c) = (w.params.h as f64, w.params.sound_speed as f64);
        let (dt, mut limit, a_max) = pt.time(Phase::StepSize, || {
            let (v_max, a_max) = (w.max_speed() as f64, w.max_accel() as f64);
            let (dt, limit) = self.stepper.next_dt(h, c, v_max, a_max);
            (dt, limit, a_max)
        });
        let mut dt = dt.min(max_dt);
        if let Some(i) = (!a_max.is_finite()).then(|| w.first_non_finite_accel()).flatten() {
            return Err(blow_up(
                dt,
                format!(
                    "fluid particle {} has a non-finite acceleration {:?} at x = {:?}",
                    w.fluid.id[i], w.fluid.a[i], w.fluid.x[i]
                ),
            ));
        }
        // DFSPH's velocity condition holds for the predicted velocities too (gravity
        // over a long step is most of a falling particle's speed).
        if let (true, Stepper::GlobalCfl(cfl)) = (dfsph, &self.stepper) {
            let bound = cfl.lambda_v * h;
            let v_pred = pt.time(Phase::StepSize, || w.max_speed_after(dt as Real) as f64);
            if v_pred * dt > bound {
                dt = (bound / v_pred).max(cfl.dt_min);
                limit = DtLimit::Velocity;
            }
        }
        // WCSPH assumes flow far slower than sound, and no particle may cross a large
        // part of its neighbourhood in one step (the CFL bound; lambda_v = 0.1 keeps it
        // to a tenth of h, so half of h is far past it). Checked on the velocities the
        // step would give, before it is taken.
        loop {
            let v_new = pt.time(Phase::StepSize, || w.max_speed_after(dt as Real) as f64);
            let too_fast = !dfsph && v_new > c;
            if !too_fast && v_new * dt <= 0.5 * h {
                break;
            }
            if self.stepper.adapts() && 0.5 * dt >= self.stepper.dt_min() {
                dt *= 0.5;
                self.dt_stats.reductions += 1;
                continue;
            }
            let what = if too_fast {
                format!("faster than the speed of sound {c:.3} m/s")
            } else {
                format!("{:.2} support radii in one step (CFL bound 0.5)", v_new * dt / h)
            };
            return Err(blow_up(
                dt,
                format!(
                    "a fluid particle would move at {v_new:.3} m/s, {what}; the step {dt:.3e} s is too large, \
                     or the speed of sound too small, for this flow"
                ),
            ));
        }
        let density_solve = if dfsph {
            let solve = pt.time(Phase::Pressure, || {
                w.predict_velocities(dt as Real);
                w.solve_density(dt as Real)
            });
            // The solve's pressures may speed particles up past the bound.
            let v_new = w.max_speed() as f64;
            if !(v_new * dt <= 0.5 * h) {
                return Err(blow_up(
                    dt,
                    format!(
                        "after the pressure solve a fluid particle would move at {v_new:.3} m/s, {:.2} support \
                         radii in one step (CFL bound 0.5); the step {dt:.3e} s is too large for this flow",
                        v_new * dt / h
                    ),
                ));
            }
            pt.time(Phase::Integrate, || w.advance_positions(dt as Real));
            solve
        } else {
            pt.time(Phase::Integrate, || w.integrate(dt as Real));
            None
        };
        // Bodies are held where they are while the fluid settles before t = 0.
        if let Some(c) = self.coupling.as_mut().filter(|_| !self.settling) {
            pt.time(Phase::Rigid, || {
                c.step(w, dt);
                c.update_moving_boundary(w);
            });
        }
        if let Some(i) = w.first_non_finite() {
            return Err(blow_up(
                dt,
                format!(
                    "fluid particle {} became non-finite (x = {:?}, v = {:?}); the step {dt:.3e} s \
                     is too large for this resolution and speed of sound",
                    w.fluid.id[i], w.fluid.x[i], w.fluid.v[i]
                ),
            ));
        }
        let all_active = self.all_active;
        pt.time(Phase::Sort, || w.sort_particles());
        pt.time(Phase::Neighbours, || {
            if let Stepper::Individual(cfl) = &self.stepper {
                let pc = cfl.per_particle(h, c);
                w.update_activity(&|v, a| pc.dt(v, a), all_active);
            }
            w.build_lists();
        });
        pt.time(Phase::Density, || w.compute_densities());
        if let Some(density) = density_solve {
            let divergence = pt.time(Phase::Pressure, || w.solve_divergence(dt as Real)).unwrap_or_default();
            self.solve_stats.add(density, divergence, self.steps + 1, self.t + dt);
        }
        let (worst, rho) = w.max_compression();
        if !(worst <= DENSITY_RUNAWAY) {
            return Err(blow_up(
                dt,
                format!(
                    "density error runaway: a fluid particle reached rho = {rho:.1} kg/m^3, compressed {:.0} % \
                     (limit {:.0} %); the speed of sound is too small for this flow, or the step too large",
                    100.0 * worst,
                    100.0 * DENSITY_RUNAWAY
                ),
            ));
        }
        self.t += dt;
        self.steps += 1;
        let st = &mut self.dt_stats;
        st.min = st.min.min(dt);
        st.max = st.max.max(dt);
        st.sum += dt;
        if let Some(e) = st.limits.iter_mut().find(|e| e.0 == limit) {
            e.1 += 1;
        }
        if !self.settling {
            let (t, world, probes, coupling) = (self.t, &self.world, &mut self.probes, self.coupling.as_ref());
            pt.time(Phase::Probes, || probes.sample_due(t, world, coupling));
        }
        Ok(dt)
    }

    /// Mean fraction of fluid particles active per step under individual steps (1
    /// otherwise).
    pub fn active_fraction(&self) -> f64 {
        match &self.world.fluid.steps {
            Some(st) if st.particle_steps > 0 => st.active_sum as f64 / st.particle_steps as f64,
            _ => 1.0,
        }
    }

    /// Steps until simulated time `t_end`, calling `progress` after each step.
    pub fn run_until(&mut self, t_end: f64, mut progress: impl FnMut(&Simulation)) -> Result<(), SimError> {
        self.run_while(t_end, |s| {
            progress(s);
            true
        })
    }

    /// Like [`Simulation::run_until`], stopping early after a step where `go_on` says no.
    pub fn run_while(&mut self, t_end: f64, mut go_on: impl FnMut(&Simulation) -> bool) -> Result<(), SimError> {
        // Steps below a nanosecond only round off the end time.
        while t_end - self.t > 1e-9 {
            self.step(t_end - self.t)?;
            if !go_on(self) {
                break;
            }
        }
        Ok(())
    }

    /// A fingerprint of the particle state (positions and velocities, bit for bit).
    pub fn state_hash(&self) -> u64 {
        let mut h = Fnv1a::default();
        let f = &self.world.fluid;
        for i in 0..f.len() {
            h.write_u32(f.id[i]);
            for c in f.x[i].iter().chain(f.v[i].iter()) {
                h.write_u32(c.to_bits());
            }
        }
        h.finish()
    }
}

/// Builds the scene's rigid bodies once (URDFs read, meshes loaded, bodies sampled) and
/// returns each rigid body's name and boundary particle count: what `check` reports.
pub fn check_bodies(scene: &Scene, budget: Budget) -> Result<Vec<(String, usize)>, SimError> {
    if scene.bodies.is_empty() {
        return Ok(Vec::new());
    }
    let s = &scene.solver;
    let kernel = CubicSpline::new(s.support_radius() as Real);
    let mut src = BoundarySource::default();
    let c = Coupling::new(
        scene,
        &mut src,
        &kernel,
        s.rest_density as Real,
        wall_sheet_offset(scene),
        &sampling_params(scene),
        budget,
    )
    .map_err(SimError::Setup)?;
    Ok(c.bodies.iter().map(|b| (b.name.clone(), b.range.len())).collect())
}
