//! Bodies added, removed and placed while a scene runs: what the node's
//! `simulation_interfaces` services do, between two steps.
//!
//! An entity is one scene body: a primitive, or a whole URDF (its link groups are
//! `NAME/LINK` in the coupling, the root group is `NAME`). Spawning samples the body,
//! inserts it in rapier and the boundary, and takes out the fluid it lands in; deleting
//! removes all of its groups; placing moves them rigidly. Each leaves the world ready for
//! the next step (fresh neighbour lists and densities).

use crate::assets::{load_robot, load_robot_text, AssetError, FileRoots, OUTSIDE_ROOTS};
use crate::bodies::{container_walls, sampling_params};
use crate::coupling::{BodySampling, BodyState, Coupling};
use crate::scene::{check_entity_name, limits, Body, BodySource};
use crate::sim::Simulation;
use fluidrig_sph::kernel::CubicSpline;
use nalgebra::Isometry3;
use std::ops::Range;

/// One entity and where its groups are in the coupling.
#[derive(Debug, Clone, PartialEq)]
pub struct Entity {
    pub name: String,
    /// Its link groups in `Coupling::bodies` (contiguous).
    pub(crate) groups: Range<usize>,
    /// The group named `name` (its root link).
    pub(crate) root: usize,
    pub dynamic: bool,
    /// Spawned while running (not in the scene file).
    pub(crate) spawned: bool,
}

/// Why an edit was refused; nothing changed. Each maps onto a `simulation_interfaces`
/// result code in the node.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum EditError {
    #[error("no entity `{0}`")]
    NotFound(String),
    #[error("an entity named `{0}` exists already")]
    NameTaken(String),
    #[error("{0}")]
    BadName(String),
    #[error("{0}")]
    Parse(String),
    #[error("{0}")]
    MissingAssets(String),
    /// A URDF file that cannot be used: missing, or outside the spawn roots (the
    /// same words either way).
    #[error("{0}")]
    NoResource(String),
    #[error("{0}")]
    BadPose(String),
    #[error("{0}")]
    Failed(String),
}

impl Simulation {
    /// The entities, in the coupling's order (the order of `rigid/poses`).
    pub fn entities(&self) -> Vec<Entity> {
        let Some(c) = &self.coupling else { return Vec::new() };
        let mut out: Vec<Entity> = Vec::new();
        for (i, b) in c.bodies.iter().enumerate() {
            let entity = b.name.split('/').next().unwrap_or(&b.name);
            match out.last_mut() {
                Some(e) if e.name == entity => {
                    e.groups.end = i + 1;
                    e.dynamic |= b.dynamic;
                    if b.name == entity {
                        e.root = i;
                    }
                }
                _ => out.push(Entity {
                    name: entity.to_string(),
                    groups: i..i + 1,
                    root: i,
                    dynamic: b.dynamic,
                    spawned: self.spawned.iter().any(|s| s.name == entity),
                }),
            }
        }
        out
    }

    /// The entity named `name`.
    pub fn entity(&self, name: &str) -> Result<Entity, EditError> {
        self.entities().into_iter().find(|e| e.name == name).ok_or_else(|| EditError::NotFound(name.to_string()))
    }

    /// Pose and velocities of an entity's root link.
    pub fn entity_state(&self, name: &str) -> Result<BodyState, EditError> {
        let e = self.entity(name)?;
        let c = self.coupling.as_ref().ok_or_else(|| EditError::NotFound(name.to_string()))?;
        Ok(c.state(e.root))
    }

    /// Adds `body` where it says, taking out the fluid within half a spacing of it (as
    /// at the start of a scene); returns how many fluid particles made way. Under
    /// `roots` (a body sent by a remote caller) its URDF file and meshes must lie under
    /// them ([`FileRoots::admits`]).
    pub fn spawn(&mut self, body: Body, roots: Option<&FileRoots>) -> Result<usize, EditError> {
        if !self.editable {
            return Err(EditError::Failed("this simulation was not built for editing".into()));
        }
        check_entity_name(&body.name).map_err(EditError::BadName)?;
        if self.entities().iter().any(|e| e.name == body.name) {
            return Err(EditError::NameTaken(body.name));
        }
        let c = &self.scene.container;
        if !(0..3).all(|a| body.position[a] >= c.min[a] && body.position[a] <= c.max[a])
            || !body.position.iter().chain(&body.rpy).all(|x| x.is_finite())
        {
            return Err(EditError::BadPose(format!(
                "position {:?} m lies outside the tank ({:?} to {:?} m)",
                body.position, c.min, c.max
            )));
        }
        // Classify what is wrong with the URDF before anything is built.
        let classify = |e: AssetError| match e {
            AssetError::MeshNotFound { .. } | AssetError::MeshOutsideRoots { .. } => {
                EditError::MissingAssets(e.to_string())
            }
            _ => EditError::Parse(e.to_string()),
        };
        match &body.source {
            BodySource::UrdfText { text, label, .. } => {
                let dir = self.scene.package_paths.first().map_or(std::path::Path::new("."), |p| p.as_path());
                load_robot_text(text, label, dir, &self.scene.package_paths, roots).map_err(classify)?;
            }
            BodySource::Urdf { path, .. } => {
                let shown = path.display();
                if roots.is_some_and(|r| !r.admits(path)) {
                    return Err(EditError::NoResource(format!("`{shown}` refused: {OUTSIDE_ROOTS}")));
                }
                if !path.is_file() {
                    return Err(EditError::NoResource(format!("`{shown}`: no such file")));
                }
                load_robot(path, &self.scene.package_paths, roots).map_err(classify)?;
            }
            BodySource::Primitive { .. } => {}
        }
        let s = &self.scene.solver;
        let spacing = s.spacing();
        let (_, offset) = container_walls(&self.scene);
        let kernel = CubicSpline::new(self.world.params.h);
        let rho0 = self.world.params.rho0;
        let params = sampling_params(&self.scene);
        let coupling = self.coupling.get_or_insert_with(|| Coupling::empty(&self.scene));
        let how = BodySampling {
            package_paths: &self.scene.package_paths,
            kernel: &kernel,
            rho0,
            offset,
            params: &params,
            budget: self.budget,
            roots,
            room: BodySampling::room(&self.scene),
        };
        let groups = coupling.add_body(&body, &how, &mut self.world.boundary_source).map_err(EditError::Failed)?;
        let moves = coupling.bodies.iter().map(|b| b.dynamic).collect();
        let coupling = &*coupling;
        let removed = self.world.edited(moves, &|p| {
            coupling.occupied_by(
                groups.clone(),
                &nalgebra::Vector3::new(p.x as f64, p.y as f64, p.z as f64),
                0.5 * spacing,
            )
        });
        if let Some(c) = &self.coupling {
            c.update_boundary(&mut self.world);
        }
        self.spawned.push(body);
        Ok(removed)
    }

    /// Removes an entity (all of its links).
    pub fn delete(&mut self, name: &str) -> Result<(), EditError> {
        if !self.editable {
            return Err(EditError::Failed("this simulation was not built for editing".into()));
        }
        let e = self.entity(name)?;
        let Some(c) = self.coupling.as_mut() else { return Err(EditError::NotFound(name.to_string())) };
        c.remove_groups(e.groups, &mut self.world.boundary_source);
        let moves = c.bodies.iter().map(|b| b.dynamic).collect();
        self.world.edited(moves, &|_| false);
        self.spawned.retain(|b| b.name != name);
        Ok(())
    }

    /// Places an entity: its root link at `pose`, moving with `linvel` (at the root's
    /// centre of mass) and `angvel`; the other links move with it rigidly.
    pub fn set_entity_state(
        &mut self,
        name: &str,
        pose: &Isometry3<f64>,
        linvel: [f64; 3],
        angvel: [f64; 3],
    ) -> Result<(), EditError> {
        if !self.editable {
            return Err(EditError::Failed("this simulation was not built for editing".into()));
        }
        let e = self.entity(name)?;
        let t = pose.translation.vector;
        let c = &self.scene.container;
        let finite = t.iter().chain(pose.rotation.coords.iter()).chain(&linvel).chain(&angvel).all(|x| x.is_finite());
        if !finite || !(0..3).all(|a| t[a] >= c.min[a] && t[a] <= c.max[a]) {
            return Err(EditError::BadPose(format!(
                "position [{:.4}, {:.4}, {:.4}] m must be finite and inside the tank ({:?} to {:?} m), \
                 velocities finite",
                t.x, t.y, t.z, c.min, c.max
            )));
        }
        if limits::length(&linvel) > limits::SPEED || limits::length(&angvel) > limits::SPIN {
            return Err(EditError::BadPose(format!(
                "the twist must be at most {} m/s and {} rad/s, got {:.4e} m/s and {:.4e} rad/s",
                limits::SPEED,
                limits::SPIN,
                limits::length(&linvel),
                limits::length(&angvel)
            )));
        }
        let Some(cp) = self.coupling.as_mut() else { return Err(EditError::NotFound(name.to_string())) };
        cp.place(e.groups, e.root, pose, linvel, angvel, &mut self.world);
        let moves = cp.bodies.iter().map(|b| b.dynamic).collect();
        self.world.edited(moves, &|_| false);
        Ok(())
    }
}
