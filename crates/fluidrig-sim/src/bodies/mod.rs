//! A scene's boundaries as samples: the Poisson-disk parameters of its walls and bodies,
//! the tank's wall sheet, and the on-disk cache of sampled shapes (keyed by shape, size
//! and parameters) that every sampling goes through.

pub mod cache;

use crate::scene::Scene;
use cache::cached;
use fluidrig_sph::boundary_akinci2012::wall_offset;
use fluidrig_sph::kernel::CubicSpline;
use fluidrig_sph::sampling::level_set::{FlatPatch, LevelSet, Primitive, P3};
use fluidrig_sph::sampling::poisson_disk::SeedParams;
use fluidrig_sph::sampling::{sample_part, SamplingParams};
use fluidrig_sph::{Real, Vec3};

/// The Poisson-disk sampling parameters of a scene's boundaries.
pub fn sampling_params(scene: &Scene) -> SamplingParams {
    let b = &scene.boundary_sampling;
    SamplingParams {
        seed: SeedParams { radius: b.radius_factor * scene.solver.spacing(), k: b.k, e: b.e, seed: scene.seed },
        relaxation: b.relaxation,
        iterations: b.iterations,
        f: b.f,
    }
}

/// Samples `ls` with `params` through the on-disk cache; `what` names the shape and
/// its size exactly (it is part of the cache key with the parameters).
pub fn sample_cached(what: &str, ls: &dyn LevelSet, params: &SamplingParams) -> Vec<[f64; 3]> {
    sample_part_cached(what, ls, params, &|_| true)
}

/// [`sample_cached`] on the part of the surface where `keep` holds; `what` must
/// describe that part too.
pub fn sample_part_cached(
    what: &str,
    ls: &dyn LevelSet,
    params: &SamplingParams,
    keep: &(dyn Fn(&P3) -> bool + Sync),
) -> Vec<[f64; 3]> {
    let (pts, _) = cached(&format!("{what} {params:?}"), || sample_part(ls, params, keep).set.points);
    pts.into_iter().map(|p| [p.x, p.y, p.z]).collect()
}

/// How far behind a flat wall's surface its boundary sheet lies, for this scene's
/// kernel, fluid spacing and sampling (see `wall_offset`).
pub fn wall_sheet_offset(scene: &Scene) -> f64 {
    let s = &scene.solver;
    let (h, spacing) = (s.support_radius(), s.spacing());
    let params = sampling_params(scene);
    let patch = FlatPatch { half: h + 3.0 * spacing };
    let sheet: Vec<Vec3> = sample_cached(&format!("{patch:?}"), &patch, &params).into_iter().map(to_vec3).collect();
    wall_offset(&CubicSpline::new(h as Real), spacing as Real, &sheet) as f64
}

/// The surface a scene's tank walls are sampled on: a box `offset` behind the
/// interior's surfaces, centred on the interior, without its lid when the top is open.
#[derive(Debug, Clone, Copy)]
pub struct TankSheet {
    /// The box, in a frame centred on the interior.
    pub shape: Primitive,
    pub centre: [f64; 3],
    pub offset: f64,
    /// Samples at or above this height (box frame) are the lid's, dropped for an open top.
    pub(crate) lid: Option<f64>,
}

impl TankSheet {
    /// The sheet of `scene`'s tank.
    pub fn of(scene: &Scene) -> TankSheet {
        let c = &scene.container;
        let offset = wall_sheet_offset(scene);
        let size = [0, 1, 2].map(|a| c.max[a] - c.min[a] + 2.0 * offset);
        let lid = c.open_top.then(|| 0.5 * size[2] - 1e-3 * sampling_params(scene).seed.radius);
        TankSheet {
            shape: Primitive::Box { size },
            centre: [0, 1, 2].map(|a| 0.5 * (c.min[a] + c.max[a])),
            offset,
            lid,
        }
    }

    /// Whether a point of the box (its frame) belongs to the walls.
    pub fn keeps(&self, p: &P3) -> bool {
        self.lid.is_none_or(|lid| p.z < lid)
    }

    /// Area of the sampled part.
    pub fn area(&self) -> f64 {
        let Primitive::Box { size } = self.shape else { unreachable!("a tank is a box") };
        self.shape.area() - if self.lid.is_some() { size[0] * size[1] } else { 0.0 }
    }
}

/// Boundary particles of the scene's tank, Poisson-disk sampled on its [`TankSheet`],
/// and how far behind the interior surface they lie.
pub fn container_walls(scene: &Scene) -> (Vec<Vec3>, f64) {
    let sheet = TankSheet::of(scene);
    let params = sampling_params(scene);
    let keep = |p: &P3| sheet.keeps(p);
    let c = sheet.centre;
    let walls = sample_part_cached(
        &format!("{:?} open_top={}", sheet.shape, sheet.lid.is_some()),
        &sheet.shape,
        &params,
        &keep,
    )
    .into_iter()
    .map(|p| to_vec3([p[0] + c[0], p[1] + c[1], p[2] + c[2]]))
    .collect();
    (walls, sheet.offset)
}

/// A point as the fluid's 3-vector.
pub fn to_vec3(p: [f64; 3]) -> Vec3 {
    Vec3::new(p[0] as Real, p[1] as Real, p[2] as Real)
}
