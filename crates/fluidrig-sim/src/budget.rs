//! Memory budgets checked before anything is allocated (issue 22): a scene's fluid
//! blocks and tank walls, and every shape a body is sampled from, are estimated from
//! their counts and areas first, and refused when they would not fit, with the count,
//! the estimate and the limit in the message. Without this a mistyped size (a fluid
//! block of 5e10 particles, a URDF box of 1e7 m) made the allocator abort the process,
//! the running node included.

use crate::scene::{BodySource, Method, Primitive, Scene};

/// Peak bytes per fluid particle of a run (struct of arrays, sort buffers, neighbour
/// lists): 334-370 measured at 1M particles (`fluidrig bench speed`), rounded up.
pub const FLUID_BYTES: f64 = 400.0;

/// What DFSPH adds per fluid particle: V grad W of each pair, 12 bytes for each of
/// about 33.5 fluid neighbours at h = 4 r (4/3 pi (2 spacings)^3 / spacing^3; 402 bytes),
/// boundary pairs near walls, and ten per-particle values (41 bytes). Measured: 518-521
/// more peak bytes per fluid particle than WCSPH at 11k and 94k particles (`fluidrig
/// bench speed --method dfsph` against the WCSPH rows); rounded up.
pub const DFSPH_BYTES: f64 = 550.0;

/// Peak bytes per boundary sample while a surface is sampled (seeding grid, relaxation,
/// the cache's copy), with headroom: `fluidrig sample` on a sphere of radius 0.5 m took
/// 27 MB at r = 5 mm (97,021 samples) and 48 MB at 3.5 mm (197,977), about 210 B for
/// each sample more; [`max_samples`] overestimates a maximal set by 1.5x besides.
pub const SAMPLE_BYTES: f64 = 400.0;

/// The most Poisson-disk samples of radius `r` an `area` can hold: hexagonal packing,
/// one sample per sqrt(3)/2 r^2 (a maximal Poisson-disk set holds fewer).
pub fn max_samples(area: f64, r: f64) -> f64 {
    area / (0.5 * 3f64.sqrt() * r * r)
}

/// Something that would not fit in memory.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "{what}: about {count:.3e} particles, an estimated {}, over the memory budget of {} ({})",
    human(*.need), human(.budget.bytes), .budget.why
)]
pub struct OverBudget {
    pub what: String,
    pub count: f64,
    /// Estimated bytes.
    pub need: f64,
    pub budget: Budget,
}

/// How much memory a run may take, and where the figure comes from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Budget {
    pub bytes: f64,
    /// Said after the figure in a refusal: "half the memory available", "--max-memory".
    pub why: &'static str,
}

/// Bytes in MiB or GiB, for messages.
pub fn human(bytes: f64) -> String {
    if bytes >= GIB {
        format!("{:.1} GiB", bytes / GIB)
    } else {
        format!("{:.1} MiB", bytes / (1024.0 * 1024.0))
    }
}

/// What a scene will hold before its bodies are built (their URDFs and meshes are read
/// when they are sampled, and checked then).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub fluid_particles: f64,
    /// The tank walls' boundary particles, at most.
    pub wall_particles: f64,
    /// The primitive bodies' boundary particles, at most.
    pub body_particles: f64,
    /// Peak bytes per particle of the run ([`FLUID_BYTES`], plus [`DFSPH_BYTES`] under
    /// DFSPH).
    pub per_particle: f64,
}

impl Estimate {
    /// The scene's estimate.
    pub fn of(scene: &Scene) -> Estimate {
        let r = crate::bodies::sampling_params(scene).seed.radius;
        let spacing = scene.solver.spacing();
        let fluid = scene
            .fluid_blocks
            .iter()
            // The lattice the simulation fills, multiplied in f64: a block too large to
            // build must not overflow the count that refuses it.
            .map(|b| b.lattice_counts(spacing).iter().map(|&n| n as f64).product::<f64>())
            .sum();
        let c = &scene.container;
        let container_area = Primitive::Box { size: [0, 1, 2].map(|a| c.max[a] - c.min[a]) }.area();
        let bodies = scene
            .bodies
            .iter()
            .map(|b| match &b.source {
                BodySource::Primitive { shape, .. } => max_samples(shape.area(), r),
                BodySource::Urdf { .. } | BodySource::UrdfText { .. } => 0.0,
            })
            .sum();
        let per_particle = match scene.solver.method {
            Method::Wcsph => FLUID_BYTES,
            Method::Dfsph(_) => FLUID_BYTES + DFSPH_BYTES,
        };
        Estimate {
            fluid_particles: fluid,
            wall_particles: max_samples(container_area, r),
            body_particles: bodies,
            per_particle,
        }
    }

    /// Estimated peak bytes: the run, or the sampling of the largest part, whichever
    /// is more.
    pub fn bytes(&self) -> f64 {
        let run = (self.fluid_particles + self.wall_particles + self.body_particles) * self.per_particle;
        run.max(self.wall_particles.max(self.body_particles) * SAMPLE_BYTES)
    }
}

impl Budget {
    /// Half the memory available now (`MemAvailable` of /proc/meminfo), or 8 GiB where
    /// that cannot be read.
    pub fn of_machine() -> Budget {
        let available = std::fs::read_to_string("/proc/meminfo").ok().and_then(|m| {
            let line = m.lines().find(|l| l.starts_with("MemAvailable:"))?;
            let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
            Some(kib * 1024.0)
        });
        Budget { bytes: available.map_or(8.0 * GIB, |b| 0.5 * b), why: "half the memory available" }
    }

    /// `gib` GiB, as the user set it (`why` names where: a flag, a parameter); `None`
    /// or 0 leaves [`Budget::of_machine`]'s.
    pub fn given(gib: Option<f64>, why: &'static str) -> Budget {
        match gib {
            Some(g) if g > 0.0 => Budget { bytes: g * GIB, why },
            _ => Budget::of_machine(),
        }
    }

    /// Refuses `count` things of `bytes_each` named `what` beyond the budget.
    pub fn check(&self, what: &str, count: f64, bytes_each: f64) -> Result<(), OverBudget> {
        let need = count * bytes_each;
        if need.is_finite() && need <= self.bytes {
            Ok(())
        } else {
            Err(OverBudget { what: what.to_string(), count, need, budget: *self })
        }
    }

    /// Refuses to sample a surface of `area` at Poisson radius `radius` (nor to build a
    /// mesh's bucket grid for it) beyond the budget; `what` names the shape.
    pub fn check_shape(&self, what: &str, area: f64, radius: f64) -> Result<(), OverBudget> {
        self.check(&format!("{what}: a collision shape of {area:.3e} m^2"), max_samples(area, radius), SAMPLE_BYTES)
    }

    /// Refuses a scene whose fluid and walls would not fit.
    pub fn check_scene(&self, scene: &Scene) -> Result<Estimate, OverBudget> {
        let e = Estimate::of(scene);
        self.check("the fluid blocks", e.fluid_particles, e.per_particle)?;
        self.check("the tank walls", e.wall_particles, SAMPLE_BYTES)?;
        self.check("the scene", e.fluid_particles + e.wall_particles + e.body_particles, e.per_particle)?;
        Ok(e)
    }
}

const GIB: f64 = 1024.0 * 1024.0 * 1024.0;
