//! What a frame is: the simulation's state at one instant as plain arrays, copied out of
//! the [`Simulation`] so that the ROS side and the recorder turn it into messages on
//! their own threads (shared as an `Arc`), while the physics goes on.

use crate::assets::{LinkTree, ShapeSource};
use crate::coupling::BodyState;
use crate::sim::Simulation;
use nalgebra::Isometry3;
use std::sync::Arc;

/// A per-particle value a snapshot may carry besides the positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FluidField {
    Speed,
    Pressure,
    Density,
}

impl FluidField {
    /// The field's name (in clouds and in the `point_fields` parameter).
    pub fn name(self) -> &'static str {
        match self {
            FluidField::Speed => "speed",
            FluidField::Pressure => "pressure",
            FluidField::Density => "density",
        }
    }

    /// Parses a field name.
    pub fn parse(s: &str) -> Result<FluidField, String> {
        match s {
            "speed" => Ok(FluidField::Speed),
            "pressure" => Ok(FluidField::Pressure),
            "density" => Ok(FluidField::Density),
            other => Err(format!("unknown point field `{other}` (speed, pressure or density)")),
        }
    }
}

/// The fluid's particles, in the simulation's (cell-sorted) order.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct FluidSnapshot {
    pub x: Vec<[f32; 3]>,
    /// The fields asked for, each with one value per particle.
    pub(crate) fields: Vec<(FluidField, Vec<f32>)>,
}

impl FluidSnapshot {
    /// The values of `field`, if it was captured.
    pub fn field(&self, field: FluidField) -> Option<&[f32]> {
        self.fields.iter().find(|(f, _)| *f == field).map(|(_, v)| v.as_slice())
    }

    pub fn len(&self) -> usize {
        self.x.len()
    }

    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }
}

/// One link group's pose.
#[derive(Debug, Clone, PartialEq)]
pub struct BodyPose {
    /// TF frame: the entity's name for its root, `ENTITY/LINK` for other links.
    pub frame: String,
    pub entity_root: bool,
    pub dynamic: bool,
    pub state: BodyState,
    /// A URDF group's links and their frames in the group's frame (none for a
    /// primitive).
    pub links: Arc<Vec<(String, Isometry3<f64>)>>,
    /// A URDF's link tree, on its root group.
    pub tree: Option<Arc<LinkTree>>,
    /// The fluid's force on the body from the last force pass (N), and its torque
    /// about the body's frame origin (N m), both in world axes.
    pub fluid_force: [f64; 3],
    pub fluid_torque: [f64; 3],
    /// Its collision shapes in its frame.
    pub shapes: Arc<Vec<(Isometry3<f64>, ShapeSource)>>,
}

/// The state at one instant.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Snapshot {
    /// Simulated seconds.
    pub t: f64,
    pub steps: u64,
    /// `None` when nobody needs the fluid (no cloud subscriber, no recorder).
    pub fluid: Option<FluidSnapshot>,
    pub bodies: Vec<BodyPose>,
    /// The tank's inner box, lowest and highest corner.
    pub tank: [[f64; 3]; 2],
}

impl Snapshot {
    /// The simulation's state now; the fluid only when `fluid` names what to carry.
    pub fn capture(sim: &Simulation, fluid: Option<&[FluidField]>) -> Snapshot {
        let fluid = fluid.map(|fields| {
            let f = &sim.world.fluid;
            let n = f.len();
            FluidSnapshot {
                x: f.x.iter().map(|p| [p.x, p.y, p.z]).collect(),
                fields: fields
                    .iter()
                    .map(|&field| {
                        let v = match field {
                            FluidField::Speed => f.v.iter().map(|v| v.norm()).collect(),
                            FluidField::Pressure => (0..n).map(|i| f.pressure(i)).collect(),
                            FluidField::Density => f.rho.clone(),
                        };
                        (field, v)
                    })
                    .collect(),
            }
        });
        let mut bodies = Vec::new();
        if let Some(c) = &sim.coupling {
            let w = &sim.world;
            for (i, b) in c.bodies.iter().enumerate() {
                let state = c.state(i);
                let [f, t_com] = w.body_forces.get(i).copied().unwrap_or_default();
                let com = w.body_com.get(i).map_or(nalgebra::Vector3::zeros(), |c| c.map(|x| x as f64));
                let origin = nalgebra::Vector3::from(state.position_m);
                let torque = t_com + (com - origin).cross(&f);
                bodies.push(BodyPose {
                    frame: b.name.clone(),
                    entity_root: !b.name.contains('/'),
                    dynamic: b.dynamic,
                    state,
                    links: b.links.clone(),
                    tree: b.tree.clone(),
                    fluid_force: f.into(),
                    fluid_torque: torque.into(),
                    shapes: b.shapes.clone(),
                });
            }
        }
        Snapshot { t: sim.t, steps: sim.steps, fluid, bodies, tank: [sim.scene.container.min, sim.scene.container.max] }
    }
}
