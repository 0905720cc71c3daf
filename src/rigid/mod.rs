//! The rigid-body world: rapier3d bodies, colliders and the tank, in rapier's own
//! (glam) math types. Conversions to and from the SPH side live in `coupling`.

use crate::sampling::level_set::Primitive;
use rapier3d::prelude::*;

/// A rapier world with the scene's bodies, in scene order.
pub struct RigidWorld {
    pub world: PhysicsWorld,
    pub handles: Vec<RigidBodyHandle>,
}

/// Initial state of one body.
pub struct BodyInit {
    pub shape: Primitive,
    pub mass: f32,
    pub pose: Pose,
    pub dynamic: bool,
    pub linvel: Vector,
    pub angvel: Vector,
}

fn collider(shape: &Primitive) -> ColliderBuilder {
    match *shape {
        Primitive::Box { size } => {
            ColliderBuilder::cuboid(size[0] as f32 / 2.0, size[1] as f32 / 2.0, size[2] as f32 / 2.0)
        }
        Primitive::Sphere { radius } => ColliderBuilder::ball(radius as f32),
        // rapier's cylinder stands along y; URDF's along z: turn it a quarter about x.
        Primitive::Cylinder { radius, length } => ColliderBuilder::cylinder(length as f32 / 2.0, radius as f32)
            .rotation(Vector::new(std::f32::consts::FRAC_PI_2, 0.0, 0.0)),
        Primitive::Capsule { radius, length } => ColliderBuilder::capsule_z(length as f32 / 2.0, radius as f32),
    }
}

impl RigidWorld {
    /// An empty world with `gravity`.
    pub fn new(gravity: Vector) -> Self {
        let mut world = PhysicsWorld::new();
        world.gravity = gravity;
        RigidWorld { world, handles: Vec::new() }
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

    /// Adds a body; returns its index.
    pub fn add_body(&mut self, b: &BodyInit) -> usize {
        let rb = if b.dynamic { RigidBodyBuilder::dynamic() } else { RigidBodyBuilder::fixed() }
            .pose(b.pose)
            .linvel(b.linvel)
            .angvel(b.angvel)
            // A sleeping body would ignore the fluid's pushes until something woke it.
            .can_sleep(false)
            .build();
        let h = self.world.bodies.insert(rb);
        let volume = crate::scene::primitive_volume(&b.shape) as f32;
        let col = collider(&b.shape).density(b.mass / volume).build();
        let RigidWorld { world, .. } = self;
        world.colliders.insert_with_parent(col, h, &mut world.bodies);
        self.handles.push(h);
        self.handles.len() - 1
    }

    /// The body at `index`.
    pub fn body(&self, index: usize) -> &RigidBody {
        &self.world.bodies[self.handles[index]]
    }

    /// Applies `forces` (force, torque about the centre of mass, per body) for one step
    /// of `dt`, then steps the world.
    pub fn step(&mut self, dt: f32, forces: &[(Vector, Vector)]) {
        for (h, (f, t)) in self.handles.iter().zip(forces) {
            let rb = &mut self.world.bodies[*h];
            rb.reset_forces(false);
            rb.reset_torques(false);
            if rb.is_dynamic() {
                rb.add_force(*f, true);
                rb.add_torque(*t, true);
            }
        }
        self.world.integration_parameters.dt = dt;
        self.world.step();
    }
}
