//! The rigid-body world: rapier3d bodies, colliders, joints and the tank, in rapier's
//! own (glam) math types. Conversions to and from the SPH side live in `coupling`.

use fluidrig_sph::sampling::level_set::Primitive;
use rapier3d::prelude::*;

/// A rapier world with the scene's rigid bodies (URDF link groups count one each).
pub struct RigidWorld {
    pub(crate) world: PhysicsWorld,
    pub(crate) handles: Vec<RigidBodyHandle>,
    /// Per body (as `handles`): its added-mass stabilisation, if any.
    added: Vec<AddedMass>,
}

/// The added-mass stabilisation of one body (see [`RigidWorld::set_added_mass`]).
#[derive(Debug, Clone, Copy, Default)]
struct AddedMass {
    /// m_a / m of the body; 0 for none.
    ratio: f32,
    /// The body's acceleration over the last step.
    accel: Vector,
    /// The fluid's impulse not yet passed on to the body: the sum of F dt minus the
    /// force applied, k m (a_last - a_first) dt (see [`RigidWorld::set_added_mass`]).
    deferred: Vector,
}

/// The geometry of one collider.
#[derive(Debug, Clone)]
pub enum ColliderShape {
    Primitive(Primitive),
    /// A mesh on a dynamic body, by its convex hull (rapier's mesh-mesh contacts need
    /// volume).
    ConvexHull(Vec<Vector>),
    /// A mesh on a fixed body.
    TriMesh(Vec<Vector>, Vec<[u32; 3]>),
}

/// How a body's mass is set.
#[derive(Debug, Clone, Copy)]
pub enum MassSpec {
    /// Uniform density over its colliders.
    Density(f32),
    /// URDF inertials: mass, centre of mass and inertia tensor in the body's frame.
    Explicit { mass: f32, com: Vector, inertia: Matrix },
}

/// Initial state of one rigid body.
pub struct BodyInit {
    pub(crate) colliders: Vec<(Pose, ColliderShape)>,
    pub(crate) mass: MassSpec,
    pub(crate) pose: Pose,
    pub(crate) dynamic: bool,
    pub(crate) linvel: Vector,
    pub(crate) angvel: Vector,
}

fn collider(shape: &ColliderShape) -> Option<ColliderBuilder> {
    Some(match shape {
        ColliderShape::Primitive(p) => match *p {
            Primitive::Box { size } => {
                ColliderBuilder::cuboid(size[0] as f32 / 2.0, size[1] as f32 / 2.0, size[2] as f32 / 2.0)
            }
            Primitive::Sphere { radius } => ColliderBuilder::ball(radius as f32),
            // rapier's cylinder stands along y; URDF's along z: turned below.
            Primitive::Cylinder { radius, length } => ColliderBuilder::cylinder(length as f32 / 2.0, radius as f32),
            Primitive::Capsule { radius, length } => ColliderBuilder::capsule_z(length as f32 / 2.0, radius as f32),
        },
        ColliderShape::ConvexHull(pts) => ColliderBuilder::convex_hull(pts)?,
        ColliderShape::TriMesh(v, i) => ColliderBuilder::trimesh(v.clone(), i.clone()).ok()?,
    })
}

/// A quarter turn about x: rapier's y-axis cylinder onto URDF's z axis.
fn shape_frame(shape: &ColliderShape) -> Pose {
    match shape {
        ColliderShape::Primitive(Primitive::Cylinder { .. }) => {
            Pose::from_rotation(Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2))
        }
        _ => Pose::IDENTITY,
    }
}

impl RigidWorld {
    /// An empty world with `gravity`.
    pub fn new(gravity: Vector) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = gravity;
        RigidWorld { world, handles: Vec::new(), added: Vec::new() }
    }

    /// The tank's floor and walls (and lid) as fixed colliders 10 cm thick outside the
    /// interior `min..max`.
    pub fn add_tank(&mut self, min: [f64; 3], max: [f64; 3], open_top: bool) {
        let t = 0.1f32;
        let (lo, hi) = (min.map(|x| x as f32), max.map(|x| x as f32));
        let c = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let hs = [0, 1, 2].map(|a| 0.5 * (hi[a] - lo[a]));
        let mut slabs = vec![
            ([c[0], c[1], lo[2] - t / 2.0], [hs[0] + t, hs[1] + t, t / 2.0]),
            ([lo[0] - t / 2.0, c[1], c[2]], [t / 2.0, hs[1] + t, hs[2]]),
            ([hi[0] + t / 2.0, c[1], c[2]], [t / 2.0, hs[1] + t, hs[2]]),
            ([c[0], lo[1] - t / 2.0, c[2]], [hs[0], t / 2.0, hs[2]]),
            ([c[0], hi[1] + t / 2.0, c[2]], [hs[0], t / 2.0, hs[2]]),
        ];
        if !open_top {
            slabs.push(([c[0], c[1], hi[2] + t / 2.0], [hs[0] + t, hs[1] + t, t / 2.0]));
        }
        for (p, h) in slabs {
            self.world
                .colliders
                .insert(ColliderBuilder::cuboid(h[0], h[1], h[2]).translation(Vector::new(p[0], p[1], p[2])).build());
        }
    }

    /// Adds a body; returns its index, or why a collider could not be built.
    pub fn add_body(&mut self, b: &BodyInit) -> Result<usize, String> {
        let mut rb = if b.dynamic { RigidBodyBuilder::dynamic() } else { RigidBodyBuilder::fixed() }
            .pose(b.pose)
            .linvel(b.linvel)
            .angvel(b.angvel)
            // A sleeping body would ignore the fluid's pushes until something woke it.
            .can_sleep(false);
        let density = match b.mass {
            MassSpec::Density(d) => d,
            MassSpec::Explicit { mass, com, inertia } => {
                rb = rb.additional_mass_properties(MassProperties::with_inertia_matrix(com, mass, inertia));
                0.0
            }
        };
        let h = self.world.bodies.insert(rb.build());
        for (pose, shape) in &b.colliders {
            let col = collider(shape)
                .ok_or_else(|| format!("cannot build a collider for {shape:?}"))?
                .position(*pose * shape_frame(shape))
                .density(density)
                .build();
            let RigidWorld { world, .. } = self;
            world.colliders.insert_with_parent(col, h, &mut world.bodies);
        }
        self.handles.push(h);
        self.added.push(AddedMass::default());
        Ok(self.handles.len() - 1)
    }

    /// A revolute (free about the joint frame's x) or prismatic (along it) joint between
    /// bodies `parent` and `child`, with its frame in each body's frame and optional
    /// limits.
    pub fn add_joint(
        &mut self,
        parent: usize,
        child: usize,
        revolute: bool,
        frame1: Pose,
        frame2: Pose,
        limits: Option<[f32; 2]>,
    ) {
        let (mask, axis) = if revolute {
            (JointAxesMask::LOCKED_REVOLUTE_AXES, JointAxis::AngX)
        } else {
            (JointAxesMask::LOCKED_PRISMATIC_AXES, JointAxis::LinX)
        };
        let mut j = GenericJointBuilder::new(mask).local_frame1(frame1).local_frame2(frame2).contacts_enabled(false);
        if let Some(l) = limits {
            j = j.limits(axis, l);
        }
        let (h1, h2) = (self.handles[parent], self.handles[child]);
        self.world.impulse_joints.insert(h1, h2, j.build(), true);
    }

    /// Removes the body at `index` with its colliders and joints; later bodies move
    /// down one index.
    pub fn remove_body(&mut self, index: usize) {
        let h = self.handles.remove(index);
        self.added.remove(index);
        self.world.remove_body(h);
    }

    /// The fluid's impulse on the body at `index` that its added mass has held back so
    /// far (zero without one): part of the momentum in flight between fluid and body.
    pub fn deferred_impulse(&self, index: usize) -> Vector {
        self.added[index].deferred
    }

    /// The body at `index`, to move it.
    pub fn body_mut(&mut self, index: usize) -> &mut RigidBody {
        &mut self.world.bodies[self.handles[index]]
    }

    /// The body at `index`.
    pub fn body(&self, index: usize) -> &RigidBody {
        &self.world.bodies[self.handles[index]]
    }

    /// Gives the dynamic body at `index` an added mass of `rho0` times its colliders'
    /// volume, against which the fluid's force is applied (see [`Self::step`]).
    ///
    /// A body lighter than the water it moves is unstable when the fluid's force is
    /// computed with the body's velocity held and applied after it (the added-mass
    /// instability of explicit coupling): the force answers last step's acceleration
    /// with -m_A a, so a body of mass m < m_A overshoots by m_A / m each step. Under
    /// WCSPH's acoustic steps the answer spreads over many steps; under DFSPH's it
    /// comes at once. With an added mass m_a the body takes
    /// a = (F + m g + m_a a_last) / (m + m_a), whose error shrinks by
    /// (m_a - m_A) / (m + m_a) a step: stable for m_a > (m_A - m) / 2, exact in one step
    /// at m_a = m_A (a translating box's m_A is 0.6 to 1 times the water it displaces,
    /// more beside a wall). In steady motion a_last = a and it is Newton's law; over a
    /// run the impulse the body receives differs from the fluid's by
    /// m_a dt (a_first - a_last).
    pub fn set_added_mass(&mut self, index: usize, rho0: f32) {
        let rb = &self.world.bodies[self.handles[index]];
        let volume: f32 = rb.colliders().iter().map(|c| self.world.colliders[*c].volume()).sum();
        if rb.is_dynamic() && rb.mass() > 0.0 && volume.is_finite() {
            self.added[index].ratio = rho0 * volume / rb.mass();
        }
    }

    /// Applies `forces` (force, torque about the centre of mass, per body) for one step
    /// of `dt`, then steps the world. A body with an added mass
    /// ([`Self::set_added_mass`]) takes the force (F + k m (a_last - g)) / (1 + k),
    /// k = m_a / m, which gives it the acceleration above.
    pub fn step(&mut self, dt: f32, forces: &[(Vector, Vector)]) {
        let g = self.world.gravity;
        for ((h, (f, t)), am) in self.handles.iter().zip(forces).zip(&mut self.added) {
            let rb = &mut self.world.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
            if rb.is_dynamic() {
                let k = am.ratio;
                let applied = if k > 0.0 { (*f + k * rb.mass() * (am.accel - g)) / (1.0 + k) } else { *f };
                am.deferred += (*f - applied) * dt;
                rb.add_force(applied, true);
                rb.add_torque(*t, true);
            }
        }
        let before: Vec<Vector> = self.handles.iter().map(|h| self.world.bodies[*h].linvel()).collect();
        self.world.integration_parameters.dt = dt;
        self.world.step();
        for ((h, am), v0) in self.handles.iter().zip(&mut self.added).zip(before) {
            if am.ratio > 0.0 {
                am.accel = (self.world.bodies[*h].linvel() - v0) / dt;
            }
        }
    }
}
