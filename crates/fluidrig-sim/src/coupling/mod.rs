//! Two-way rigid-fluid coupling (Akinci et al. 2012, METHOD.md sections 3 and 6): the
//! only place that sees both the SPH fluid and rapier, and so the only place that
//! converts between nalgebra (ours) and glam (rapier's).
//!
//! Each body's boundary particles are sampled once in its own frame, inside its surface
//! by the wall offset, with Akinci volumes over the body alone. Every step they follow
//! the body's pose with its velocity at each point; the fluid's reactions on them, summed
//! per body in the SPH force pass, go to rapier as one force and one torque.

use crate::assets::mesh::load_mesh;
use crate::assets::{load_robot, load_robot_text, JointKind, LinkTree, ShapeSource};
use crate::bodies::sample_cached;
use crate::budget::Budget;
use crate::rigid::{BodyInit, ColliderShape, MassSpec, RigidWorld};
use crate::scene::{Body, BodySource, Method, Scene};
use fluidrig_sph::boundary_akinci2012::{akinci_psi, BoundarySource};
use fluidrig_sph::kernel::CubicSpline;
use fluidrig_sph::sampling::level_set::{LevelSet, Offset, Primitive};
use fluidrig_sph::sampling::mesh::MeshLevelSet;
use fluidrig_sph::sampling::SamplingParams;
use fluidrig_sph::{FluidWorld, Real, Vec3};
use nalgebra::Isometry3;
use rapier3d::prelude::{Pose, Rotation, Vector as GVec};
use std::ops::Range;
use std::sync::Arc;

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

impl BodyState {
    /// The body's pose as an isometry (its quaternion normalised).
    pub fn isometry(&self) -> nalgebra::Isometry3<f64> {
        let (p, q) = (self.position_m, self.orientation_xyzw);
        nalgebra::Isometry3::from_parts(
            nalgebra::Translation3::new(p[0], p[1], p[2]),
            nalgebra::UnitQuaternion::new_normalize(nalgebra::Quaternion::new(q[3], q[0], q[1], q[2])),
        )
    }
}

/// One coupled rigid body: a primitive body, or one link group of a URDF body.
pub struct CoupledBody {
    /// The scene's name for a primitive or a URDF's root group; `BODY/LINK` for the
    /// other groups of a URDF.
    pub name: String,
    /// The body's single primitive at its origin, when it is one (for the submerged
    /// fraction).
    pub(crate) primitive: Option<Primitive>,
    pub dynamic: bool,
    /// Its particles in the fluid's boundary source.
    pub range: Range<usize>,
    /// The same particles in the body's frame.
    pub(crate) local: Vec<GVec>,
    /// The largest distance of a particle from the body's frame origin.
    pub(crate) reach: f32,
    /// A URDF group's links and their frames in the group's frame (none for a
    /// primitive).
    pub links: Arc<Vec<(String, Isometry3<f64>)>>,
    /// A URDF's link tree, on its root group.
    pub tree: Option<Arc<LinkTree>>,
    /// Its collision shapes in its frame (for markers).
    pub shapes: Arc<Vec<(Isometry3<f64>, ShapeSource)>>,
}

/// How a body's boundary particles are made: mesh and package folders, the kernel and
/// rest density for their volumes, the wall offset inward, the sampler's settings.
#[derive(Clone, Copy)]
pub struct BodySampling<'a> {
    pub(crate) package_paths: &'a [std::path::PathBuf],
    pub(crate) kernel: &'a CubicSpline,
    pub(crate) rho0: Real,
    pub(crate) offset: f64,
    pub(crate) params: &'a SamplingParams,
    /// What a shape's sampling may take.
    pub(crate) budget: Budget,
    /// Where a spawned URDF may read files (`None`: a scene's bodies, anywhere).
    pub(crate) roots: Option<&'a crate::assets::FileRoots>,
    /// The box a body's surface must lie in at its start: the tank grown by its own
    /// size on every side ([`BodySampling::room`]).
    pub(crate) room: [[f64; 3]; 2],
}

impl BodySampling<'_> {
    /// The tank of `scene` grown by its size on every side: a link placed beyond it
    /// (a URDF joint 1e9 m long) is refused rather than simulated.
    pub fn room(scene: &crate::scene::Scene) -> [[f64; 3]; 2] {
        let c = &scene.container;
        let size: [f64; 3] = std::array::from_fn(|a| c.max[a] - c.min[a]);
        [std::array::from_fn(|a| c.min[a] - size[a]), std::array::from_fn(|a| c.max[a] + size[a])]
    }
}

/// The rigid world and the bodies' boundary particles.
pub struct Coupling {
    pub rigid: RigidWorld,
    pub bodies: Vec<CoupledBody>,
    /// Every collision shape at its initial world pose, to clear the fluid out of it.
    /// with the index of its group in `bodies`.
    initial_shapes: Vec<(usize, Isometry3<f64>, Box<dyn LevelSet>)>,
    /// Which bodies' particles were left where they were (see
    /// [`Coupling::update_moving_boundary`]), and how much that saved.
    skip: std::sync::Mutex<Skipped>,
    /// Whether dynamic bodies take the added-mass stabilisation
    /// ([`RigidWorld::set_added_mass`]): under DFSPH, whose steps are long enough for
    /// light bodies to be unstable without it.
    added_mass: bool,
}

/// Bodies whose boundary particles [`Coupling::update_moving_boundary`] left in place.
#[derive(Debug, Default, Clone)]
pub struct Skipped {
    /// Per body: the frame origin at which its particles were last written (`None`:
    /// not known, so they are written).
    written: Vec<Option<GVec>>,
    /// Body-steps and particle moves skipped over the run.
    pub body_steps: u64,
    pub particles: u64,
}

struct Group {
    name: String,
    shapes: Vec<(Isometry3<f64>, ShapeSource)>,
    mass: MassSpec,
    pose: Isometry3<f64>,
    dynamic: bool,
    primitive: Option<Primitive>,
    links: Arc<Vec<(String, Isometry3<f64>)>>,
    tree: Option<Arc<LinkTree>>,
}

fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation;
    Pose::from_parts(to_glam([t.x, t.y, t.z]), Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32))
}

/// FNV-1a of a file's bytes: meshes are cached by content, not by name.
fn file_hash(path: &std::path::Path) -> u64 {
    let mut h = fluidrig_sph::util::Fnv1a::default();
    h.write_bytes(&std::fs::read(path).unwrap_or_default());
    h.finish()
}

/// The link groups and joints of a URDF body at `body_pose`.
fn urdf_groups(
    b: &Body,
    model: &crate::assets::RobotModel,
    fixed_root: bool,
    file: &str,
    body_pose: Isometry3<f64>,
) -> Result<(Vec<Group>, Vec<crate::assets::JointModel>), String> {
    let mut groups = Vec::new();
    for (g, lg) in model.groups.iter().enumerate() {
        let dynamic = b.dynamic && !(g == model.root && fixed_root);
        if dynamic && !(lg.mass > 0.0) {
            return Err(format!(
                "{file}: link `{}` of body `{}` moves but has no mass (give its <inertial> a positive mass)",
                lg.name, b.name
            ));
        }
        let i = lg.inertia;
        groups.push(Group {
            name: if g == model.root { b.name.clone() } else { format!("{}/{}", b.name, lg.name) },
            shapes: lg.shapes.clone(),
            mass: MassSpec::Explicit {
                mass: lg.mass as f32,
                com: to_glam([lg.com.x, lg.com.y, lg.com.z]),
                inertia: rapier3d::prelude::Matrix::from_cols_array(&[
                    i[(0, 0)] as f32,
                    i[(1, 0)] as f32,
                    i[(2, 0)] as f32,
                    i[(0, 1)] as f32,
                    i[(1, 1)] as f32,
                    i[(2, 1)] as f32,
                    i[(0, 2)] as f32,
                    i[(1, 2)] as f32,
                    i[(2, 2)] as f32,
                ]),
            },
            pose: body_pose * lg.pose,
            dynamic,
            primitive: None,
            links: Arc::new(lg.link_poses.clone()),
            tree: (g == model.root).then(|| model.tree.clone()),
        });
    }
    Ok((groups, model.joints.clone()))
}

impl Coupling {
    /// The rigid world of `scene` with its tank and no bodies yet.
    pub fn empty(scene: &Scene) -> Coupling {
        let mut rigid = RigidWorld::new(to_glam(scene.gravity));
        let c = &scene.container;
        rigid.add_tank(c.min, c.max, c.open_top);
        let added_mass = matches!(scene.solver.method, Method::Dfsph(_));
        Coupling { rigid, bodies: Vec::new(), initial_shapes: Vec::new(), skip: Default::default(), added_mass }
    }

    /// Builds the scene's bodies in rapier (with the tank as fixed colliders), URDF link
    /// groups and joints included, and appends their boundary particles, placed at
    /// their initial poses, to `src`.
    pub fn new(
        scene: &Scene,
        src: &mut BoundarySource,
        kernel: &CubicSpline,
        rho0: Real,
        offset: f64,
        params: &SamplingParams,
        budget: Budget,
    ) -> Result<Coupling, String> {
        let mut c = Coupling::empty(scene);
        for b in &scene.bodies {
            let how = BodySampling {
                package_paths: &scene.package_paths,
                kernel,
                rho0,
                offset,
                params,
                budget,
                roots: None,
                room: BodySampling::room(scene),
            };
            c.add_body(b, &how, src)?;
        }
        Ok(c)
    }

    /// Adds one body (a primitive, or a URDF's link groups and joints) at its pose, its
    /// boundary particles appended to `src`; returns the range of its groups in
    /// `bodies`. On error nothing is added.
    pub fn add_body(&mut self, b: &Body, how: &BodySampling, src: &mut BoundarySource) -> Result<Range<usize>, String> {
        self.forget_written();
        let first = self.bodies.len();
        let shapes_before = self.initial_shapes.len();
        let result = self.try_add_body(b, how, src);
        if result.is_err() {
            self.remove_groups(first..self.bodies.len(), src);
            self.initial_shapes.truncate(shapes_before);
        }
        result.map(|()| first..self.bodies.len())
    }

    fn try_add_body(&mut self, b: &Body, how: &BodySampling, src: &mut BoundarySource) -> Result<(), String> {
        let BodySampling { package_paths, kernel, rho0, offset, params, budget, roots, room } = *how;
        let body_pose = crate::assets::pose(b.position, b.rpy);
        let first = self.bodies.len();
        let (groups, joints) = match &b.source {
            BodySource::Primitive { shape, mass } => (
                vec![Group {
                    name: b.name.clone(),
                    shapes: vec![(Isometry3::identity(), ShapeSource::Primitive(*shape))],
                    mass: MassSpec::Density((*mass / shape.volume()) as f32),
                    pose: body_pose,
                    dynamic: b.dynamic,
                    primitive: Some(*shape),
                    links: Arc::default(),
                    tree: None,
                }],
                Vec::new(),
            ),
            BodySource::Urdf { path, fixed_root } => {
                let model = load_robot(path, package_paths, roots).map_err(|e| e.to_string())?;
                urdf_groups(b, &model, *fixed_root, &path.display().to_string(), body_pose)?
            }
            BodySource::UrdfText { text, label, fixed_root } => {
                let dir = package_paths.first().map_or(std::path::Path::new("."), |p| p.as_path());
                let model = load_robot_text(text, label, dir, package_paths, roots).map_err(|e| e.to_string())?;
                urdf_groups(b, &model, *fixed_root, label, body_pose)?
            }
        };
        for g in groups {
            let group_shapes = Arc::new(g.shapes.clone());
            let mut colliders = Vec::new();
            let mut local: Vec<GVec> = Vec::new();
            let mut shapes = Vec::new();
            for (shape_pose, shape) in &g.shapes {
                // Nothing is sampled (nor a mesh's bucket grid built) that would not fit.
                let what = format!("body `{}`", g.name);
                let fits = |area| budget.check_shape(&what, area, params.seed.radius).map_err(|e| e.to_string());
                let (ls, key, collider): (Box<dyn LevelSet>, String, ColliderShape) = match shape {
                    ShapeSource::Primitive(p) => {
                        fits(p.area())?;
                        (Box::new(*p), format!("{p:?}"), ColliderShape::Primitive(*p))
                    }
                    ShapeSource::Mesh { path, scale } => {
                        let (mesh, closed) = load_mesh(path, *scale).map_err(|e| e.to_string())?;
                        fits(mesh.area())?;
                        let verts: Vec<GVec> = mesh.vertices.iter().map(|v| to_glam([v.x, v.y, v.z])).collect();
                        let col = if g.dynamic {
                            ColliderShape::ConvexHull(verts)
                        } else {
                            ColliderShape::TriMesh(verts, mesh.triangles.clone())
                        };
                        let key = format!("mesh {:016x} scale {scale:?} closed {closed}", file_hash(path));
                        (Box::new(MeshLevelSet::new(mesh, closed, 4.0 * params.seed.radius + offset)), key, col)
                    }
                };
                let inner = Offset { base: ls.as_ref(), iso: -offset };
                let pts = sample_cached(&format!("{key} inward {offset:e}"), &inner, params);
                local.extend(pts.iter().map(|p| {
                    let q = shape_pose.transform_point(&nalgebra::Point3::new(p[0], p[1], p[2]));
                    to_glam([q.x, q.y, q.z])
                }));
                colliders.push((to_pose(shape_pose), collider));
                shapes.push((g.pose * shape_pose, ls));
            }
            if local.is_empty() {
                return Err(format!(
                    "body `{}` is too thin for its boundary particles: they sit {offset:.4} m inside its surface",
                    g.name
                ));
            }
            if let Some(p) = local
                .iter()
                .map(|p| g.pose.transform_point(&nalgebra::Point3::new(p.x as f64, p.y as f64, p.z as f64)))
                .find(|p| !(0..3).all(|a| p[a] >= room[0][a] && p[a] <= room[1][a]))
            {
                return Err(format!(
                    "body `{}` reaches [{:.4e}, {:.4e}, {:.4e}] m, beyond the tank by more than its size \
                     ({:?} to {:?} m): is a joint origin or collision origin mistyped?",
                    g.name, p.x, p.y, p.z, room[0], room[1]
                ));
            }
            let pose = to_pose(&g.pose);
            let index = self.rigid.add_body(&BodyInit {
                colliders,
                mass: g.mass,
                pose,
                dynamic: g.dynamic,
                linvel: to_glam(b.linear_velocity),
                angvel: to_glam(b.angular_velocity),
            })?;
            if self.added_mass {
                self.rigid.set_added_mass(index, rho0);
            }
            let body_pts: Vec<Vec3> = local.iter().map(|p| to_sph(*p)).collect();
            let psi = akinci_psi(&body_pts, kernel, rho0);
            let world_pts: Vec<Vec3> = local.iter().map(|p| to_sph(pose.transform_point(*p))).collect();
            let range = src.push(&world_pts, &psi, index as u32);
            self.initial_shapes.extend(shapes.into_iter().map(|(p, ls)| (index, p, ls)));
            let reach = local.iter().map(|p| p.length()).fold(0.0f32, f32::max);
            self.bodies.push(CoupledBody {
                name: g.name,
                primitive: g.primitive,
                dynamic: g.dynamic,
                range,
                local,
                reach,
                links: g.links,
                tree: g.tree,
                shapes: group_shapes,
            });
        }
        for j in joints {
            let frame = |anchor: &nalgebra::Vector3<f64>, axis: &nalgebra::Vector3<f64>| {
                let ax = to_glam([axis.x, axis.y, axis.z]).normalize();
                Pose::from_parts(to_glam([anchor.x, anchor.y, anchor.z]), Rotation::from_rotation_arc(GVec::X, ax))
            };
            let (revolute, limits) = match j.kind {
                JointKind::Revolute { limits } => (true, limits),
                JointKind::Prismatic { limits } => (false, Some(limits)),
            };
            self.rigid.add_joint(
                first + j.parent,
                first + j.child,
                revolute,
                frame(&j.anchor_in_parent, &j.axis_in_parent),
                frame(&j.anchor_in_child, &j.axis_in_child),
                limits.map(|l| [l[0] as f32, l[1] as f32]),
            );
        }
        Ok(())
    }

    /// Removes the groups `groups` (one body's, contiguous) from rapier, the coupling and
    /// `src`; later groups move down, their boundary particles renumbered.
    pub fn remove_groups(&mut self, groups: Range<usize>, src: &mut BoundarySource) {
        self.forget_written();
        if groups.is_empty() {
            return;
        }
        let n = groups.len();
        let first_particle = self.bodies[groups.start].range.start;
        let end_particle = self.bodies[groups.end - 1].range.end;
        let removed = end_particle - first_particle;
        src.x.drain(first_particle..end_particle);
        src.v.drain(first_particle..end_particle);
        src.psi.drain(first_particle..end_particle);
        src.body.drain(first_particle..end_particle);
        for id in src.body.iter_mut() {
            if *id != fluidrig_sph::boundary_akinci2012::STATIC && *id as usize >= groups.end {
                *id -= n as u32;
            }
        }
        for i in groups.clone().rev() {
            self.rigid.remove_body(i);
        }
        self.bodies.drain(groups.clone());
        for b in &mut self.bodies[groups.start..] {
            b.range = b.range.start - removed..b.range.end - removed;
        }
        self.initial_shapes.retain(|(g, _, _)| !groups.contains(g));
        for (g, _, _) in &mut self.initial_shapes {
            if *g >= groups.end {
                *g -= n;
            }
        }
    }

    /// Whether `p` lies inside a body at its initial pose, or within `margin` of it.
    pub fn occupied(&self, p: &nalgebra::Vector3<f64>, margin: f64) -> bool {
        self.occupied_by(0..self.bodies.len(), p, margin)
    }

    /// [`Self::occupied`] for the groups `groups` alone (a body just spawned).
    pub fn occupied_by(&self, groups: Range<usize>, p: &nalgebra::Vector3<f64>, margin: f64) -> bool {
        self.initial_shapes.iter().filter(|(g, _, _)| groups.contains(g)).any(|(_, pose, ls)| {
            let q = pose.inverse_transform_point(&nalgebra::Point3::from(*p));
            ls.phi(&q.coords) < margin
        })
    }

    /// Moves the bodies' boundary particles to their poses, with each body's velocity at
    /// each particle, and re-sorts the boundary if anything moved.
    pub fn update_boundary(&self, w: &mut FluidWorld) {
        self.write_boundary(w, &|_, _| false);
    }

    /// [`Self::update_boundary`] after a step, but a body that touches no fluid keeps
    /// its particles where they are, unsorted again: one whose particles, where they are
    /// and where it now is, lie further than 1.5 h from the box around every fluid
    /// particle (no fluid particle can list them; they are written again as soon as it
    /// comes near). The bodies themselves move on in rapier.
    pub fn update_moving_boundary(&self, w: &mut FluidWorld) {
        let Some((lo, hi)) = w.fluid_bounds() else {
            // No fluid: nothing reads any body's particles.
            return self.write_boundary(w, &|i, _| {
                self.skip.lock().is_ok_and(|s| s.written.get(i).is_some_and(|x| x.is_some()))
            });
        };
        let margin = 1.5 * w.params.h;
        let far = |c: GVec, reach: f32| {
            let c = to_sph(c);
            let gap = (lo - c).sup(&(c - hi)).sup(&Vec3::zeros());
            gap.norm() > reach + margin
        };
        let skip = |i: usize, origin: GVec| -> bool {
            let reach = self.bodies[i].reach;
            let written = self.skip.lock().map(|s| s.written.get(i).copied().flatten()).unwrap_or(None);
            far(origin, reach) && written.is_some_and(|at| far(at, reach))
        };
        self.write_boundary(w, &skip);
    }

    /// After bodies were added, removed or placed by hand: every body's particles are
    /// written in the next update.
    fn forget_written(&mut self) {
        if let Ok(s) = self.skip.get_mut() {
            s.written.clear();
        }
    }

    /// Body-steps and particle moves [`Self::update_moving_boundary`] skipped so far.
    pub fn skipped(&self) -> (u64, u64) {
        self.skip.lock().map(|s| (s.body_steps, s.particles)).unwrap_or((0, 0))
    }

    /// Writes the moving bodies' particles (position and velocity) where each body is,
    /// but for those `keep(i, origin)` leaves where they are; re-sorts the boundary if
    /// any moved.
    fn write_boundary(&self, w: &mut FluidWorld, keep: &dyn Fn(usize, GVec) -> bool) {
        let mut moved = false;
        let mut kept = Vec::new();
        for (i, b) in self.bodies.iter().enumerate() {
            let rb = self.rigid.body(i);
            let com = rb.center_of_mass();
            w.body_com[i] = to_sph(com);
            if !b.dynamic {
                continue;
            }
            let (pose, v, omega) = (*rb.position(), rb.linvel(), rb.angvel());
            if keep(i, pose.translation) {
                kept.push(i);
                continue;
            }
            for (k, p) in b.range.clone().zip(&b.local) {
                let x = pose.transform_point(*p);
                w.boundary_source.x[k] = to_sph(x);
                w.boundary_source.v[k] = to_sph(v + omega.cross(x - com));
            }
            moved = true;
        }
        if let Ok(mut s) = self.skip.lock() {
            s.written.resize(self.bodies.len(), None);
            for (i, b) in self.bodies.iter().enumerate() {
                if kept.contains(&i) {
                    s.body_steps += 1;
                    s.particles += b.range.len() as u64;
                } else if b.dynamic {
                    s.written[i] = Some(self.rigid.body(i).position().translation);
                }
            }
        }
        if moved {
            w.rebuild_boundary();
        }
    }

    /// Moves the groups `groups` (one body's) rigidly so that group `root` gets `pose`,
    /// with `linvel` at root's centre of mass and `angvel` for all of them (the
    /// velocities only where a group is dynamic); their boundary particles follow,
    /// static ones included. The caller re-sorts the boundary (`FluidWorld::edited`).
    pub fn place(
        &mut self,
        groups: Range<usize>,
        root: usize,
        pose: &Isometry3<f64>,
        linvel: [f64; 3],
        angvel: [f64; 3],
        w: &mut FluidWorld,
    ) {
        self.forget_written();
        let delta = to_pose(pose) * self.rigid.body(root).position().inverse();
        let (v, omega) = (to_glam(linvel), to_glam(angvel));
        for i in groups.clone() {
            let rb = self.rigid.body_mut(i);
            let p = delta * *rb.position();
            rb.set_position(p, true);
        }
        let com_root = self.rigid.body(root).center_of_mass();
        for i in groups {
            let dynamic = self.bodies[i].dynamic;
            let rb = self.rigid.body_mut(i);
            let com = rb.center_of_mass();
            if dynamic {
                rb.set_linvel(v + omega.cross(com - com_root), true);
                rb.set_angvel(omega, true);
            }
            let (pose, lv, av) = (*rb.position(), rb.linvel(), rb.angvel());
            let b = &self.bodies[i];
            for (k, p) in b.range.clone().zip(&b.local) {
                let x = pose.transform_point(*p);
                w.boundary_source.x[k] = to_sph(x);
                w.boundary_source.v[k] = if dynamic { to_sph(lv + av.cross(x - com)) } else { Vec3::zeros() };
            }
            w.body_com[i] = to_sph(com);
        }
    }

    /// One rigid step of `dt` under the fluid's forces from the last force pass.
    pub fn step(&mut self, w: &FluidWorld, dt: f64) {
        let forces: Vec<(GVec, GVec)> =
            w.body_forces.iter().map(|[f, t]| (to_glam([f.x, f.y, f.z]), to_glam([t.x, t.y, t.z]))).collect();
        self.rigid.step(dt as f32, &forces);
    }

    /// Kinetic energy (J), mass (kg) and centre of mass of body `i`.
    pub fn energy_parts(&self, i: usize) -> (f64, f64, nalgebra::Vector3<f64>) {
        let rb = self.rigid.body(i);
        let c = rb.center_of_mass();
        (rb.kinetic_energy() as f64, rb.mass() as f64, nalgebra::Vector3::new(c.x as f64, c.y as f64, c.z as f64))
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
        match self.bodies[i].primitive? {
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
