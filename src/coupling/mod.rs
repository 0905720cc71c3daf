//! Two-way rigid-fluid coupling (Akinci et al. 2012, METHOD.md sections 3 and 6): the
//! only place that sees both the SPH fluid and rapier, and so the only place that
//! converts between nalgebra (ours) and glam (rapier's).
//!
//! Each body's boundary particles are sampled once in its own frame, inside its surface
//! by the wall offset, with Akinci volumes over the body alone. Every step they follow
//! the body's pose with its velocity at each point; the fluid's reactions on them, summed
//! per body in the SPH force pass, go to rapier as one force and one torque.

use crate::rigid::{BodyInit, RigidWorld};
use crate::sampling::level_set::{Offset, Primitive};
use crate::sampling::SamplingParams;
use crate::scene::Scene;
use crate::sim::sample_cached;
use crate::sph::boundary_akinci2012::{akinci_psi, BoundarySource};
use crate::sph::kernel::CubicSpline;
use crate::sph::{FluidWorld, Real, Vec3};
use nalgebra::UnitQuaternion;
use rapier3d::prelude::{Pose, Rotation, Vector as GVec};
use std::ops::Range;

fn to_glam(v: [f64; 3]) -> GVec {
    GVec::new(v[0] as f32, v[1] as f32, v[2] as f32)
}

fn to_sph(v: GVec) -> Vec3 {
    Vec3::new(v.x, v.y, v.z)
}

/// A body's state as probes and publishers read it (SI, world frame).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct BodyState {
    pub position_m: [f64; 3],
    /// Unit quaternion x, y, z, w.
    pub orientation_xyzw: [f64; 4],
    pub linear_velocity_m_s: [f64; 3],
    pub angular_velocity_rad_s: [f64; 3],
    /// Fraction of the body's volume below the local free surface, for boxes and spheres
    /// (from the `body_state` probe; `None` where the shape does not allow it).
    pub submerged_fraction: Option<f64>,
}

/// One coupled body.
pub struct CoupledBody {
    pub name: String,
    pub shape: Primitive,
    pub dynamic: bool,
    /// Its particles in the fluid's boundary source.
    pub range: Range<usize>,
    /// The same particles in the body's frame.
    pub local: Vec<GVec>,
}

/// The rigid world and the bodies' boundary particles.
pub struct Coupling {
    pub rigid: RigidWorld,
    pub bodies: Vec<CoupledBody>,
}

impl Coupling {
    /// Builds the scene's bodies in rapier (with the tank as fixed colliders) and
    /// appends their boundary particles, placed at their initial poses, to `src`.
    pub fn new(
        scene: &Scene,
        src: &mut BoundarySource,
        kernel: &CubicSpline,
        rho0: Real,
        offset: f64,
        params: &SamplingParams,
    ) -> Result<Coupling, String> {
        let mut rigid = RigidWorld::new(to_glam(scene.gravity));
        let c = &scene.container;
        rigid.add_tank(c.min, c.max, c.open_top);
        let mut bodies = Vec::new();
        for (i, b) in scene.bodies.iter().enumerate() {
            let q = UnitQuaternion::from_euler_angles(b.rpy[0], b.rpy[1], b.rpy[2]);
            let rot = Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32);
            let pose = Pose::from_parts(to_glam(b.position), rot);
            rigid.add_body(&BodyInit {
                shape: b.shape,
                mass: b.mass as f32,
                pose,
                dynamic: b.dynamic,
                linvel: to_glam(b.linear_velocity),
                angvel: to_glam(b.angular_velocity),
            });
            let inner = Offset { base: &b.shape, iso: -offset };
            let pts = sample_cached(&format!("{:?} inward {offset:e}", b.shape), &inner, params);
            if pts.is_empty() {
                return Err(format!(
                    "body `{}` is too thin for its boundary particles: they sit {offset:.4} m inside its surface",
                    b.name
                ));
            }
            let local: Vec<GVec> = pts.iter().map(|p| to_glam(*p)).collect();
            let body_pts: Vec<Vec3> = local.iter().map(|p| to_sph(*p)).collect();
            let psi = akinci_psi(&body_pts, kernel, rho0);
            let world_pts: Vec<Vec3> = local.iter().map(|p| to_sph(pose.transform_point(*p))).collect();
            let range = src.push(&world_pts, &psi, i as u32);
            bodies.push(CoupledBody { name: b.name.clone(), shape: b.shape, dynamic: b.dynamic, range, local });
        }
        Ok(Coupling { rigid, bodies })
    }

    /// Moves the bodies' boundary particles to their poses, with each body's velocity at
    /// each particle, and re-sorts the boundary if anything moved.
    pub fn update_boundary(&self, w: &mut FluidWorld) {
        let mut moved = false;
        for (i, b) in self.bodies.iter().enumerate() {
            let rb = self.rigid.body(i);
            let com = rb.center_of_mass();
            w.body_com[i] = to_sph(com);
            if !b.dynamic {
                continue;
            }
            let (pose, v, omega) = (*rb.position(), rb.linvel(), rb.angvel());
            for (k, p) in b.range.clone().zip(&b.local) {
                let x = pose.transform_point(*p);
                w.boundary_source.x[k] = to_sph(x);
                w.boundary_source.v[k] = to_sph(v + omega.cross(x - com));
            }
            moved = true;
        }
        if moved {
            w.rebuild_boundary();
        }
    }

    /// One rigid step of `dt` under the fluid's forces from the last force pass.
    pub fn step(&mut self, w: &FluidWorld, dt: f64) {
        let forces: Vec<(GVec, GVec)> =
            w.body_forces.iter().map(|[f, t]| (to_glam([f.x, f.y, f.z]), to_glam([t.x, t.y, t.z]))).collect();
        self.rigid.step(dt as f32, &forces);
    }

    /// Pose and velocities of body `i` (no submerged fraction: see the probe).
    pub fn state(&self, i: usize) -> BodyState {
        let rb = self.rigid.body(i);
        let p = rb.position();
        let (t, r, v, w) = (p.translation, p.rotation, rb.linvel(), rb.angvel());
        BodyState {
            position_m: [t.x as f64, t.y as f64, t.z as f64],
            orientation_xyzw: [r.x as f64, r.y as f64, r.z as f64, r.w as f64],
            linear_velocity_m_s: [v.x as f64, v.y as f64, v.z as f64],
            angular_velocity_rad_s: [w.x as f64, w.y as f64, w.z as f64],
            submerged_fraction: None,
        }
    }

    /// Index of the body named `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }

    /// Vertical extent (lowest, highest z) of body `i` at its pose, for the submerged
    /// fraction: exact for spheres and boxes (from the box's corners).
    pub fn vertical_extent(&self, i: usize) -> Option<(f64, f64)> {
        let rb = self.rigid.body(i);
        let p = rb.position();
        match self.bodies[i].shape {
            Primitive::Sphere { radius } => Some((p.translation.z as f64 - radius, p.translation.z as f64 + radius)),
            Primitive::Box { size } => {
                let mut lo = f64::INFINITY;
                let mut hi = f64::NEG_INFINITY;
                for k in 0..8 {
                    let c = GVec::new(
                        size[0] as f32 * if k & 1 == 0 { -0.5 } else { 0.5 },
                        size[1] as f32 * if k & 2 == 0 { -0.5 } else { 0.5 },
                        size[2] as f32 * if k & 4 == 0 { -0.5 } else { 0.5 },
                    );
                    let z = p.transform_point(c).z as f64;
                    lo = lo.min(z);
                    hi = hi.max(z);
                }
                Some((lo, hi))
            }
            _ => None,
        }
    }
}
