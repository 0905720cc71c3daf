//! `fluidrig sample`: samples the collision shapes of a URDF, a mesh file or a scene's
//! walls into boundary particles and reports their quality, per shape.

use anyhow::Context;
use fluidrig_sim::assets::mesh::load_mesh;
use fluidrig_sim::assets::{collision_shapes, CollisionShape, ShapeSource};
use fluidrig_sim::budget::Budget;
use fluidrig_sim::scene::Scene;
use fluidrig_sph::sampling::level_set::{LevelSet, P3};
use fluidrig_sph::sampling::mesh::MeshLevelSet;
use fluidrig_sph::sampling::quality::{measure_part, Quality};
use fluidrig_sph::sampling::{sample_part, Relaxation, SamplingParams};
use nalgebra::Isometry3;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One sampled shape in the report.
#[derive(Debug, Clone, Serialize)]
pub struct ShapeReport {
    pub(crate) name: String,
    pub(crate) link: String,
    pub(crate) kind: String,
    /// Whether inside and outside are known (false for an open mesh).
    pub(crate) signed: bool,
    pub(crate) quality: Quality,
    /// Samples violating the Poisson criterion after each relaxation sweep.
    pub(crate) violations: Vec<usize>,
    pub(crate) seconds: Seconds,
}

#[derive(Debug, Clone, Serialize)]
pub struct Seconds {
    pub(crate) seeding: f64,
    pub(crate) relaxation: f64,
    pub(crate) maximality: f64,
}

/// The whole report of `fluidrig sample`.
#[derive(Debug, Clone, Serialize)]
pub struct SampleReport {
    pub(crate) input: String,
    pub(crate) radius_m: f64,
    pub(crate) iterations: u32,
    pub(crate) relaxation: Relaxation,
    pub(crate) total_samples: usize,
    pub(crate) shapes: Vec<ShapeReport>,
}

struct Job {
    name: String,
    link: String,
    kind: String,
    origin: Isometry3<f64>,
    level_set: Box<dyn LevelSet>,
    area: Option<f64>,
    signed: bool,
    /// Keep only samples for which this holds (the open lid of a tank).
    keep: Box<dyn Fn(&P3) -> bool + Sync>,
}

fn jobs_for_shapes(shapes: Vec<CollisionShape>, radius: f64, budget: Budget) -> anyhow::Result<Vec<Job>> {
    let mut jobs = Vec::new();
    for s in shapes {
        // Nothing is sampled (nor a mesh's bucket grid built) that would not fit.
        let fits =
            |area| budget.check_shape(&s.name, area, radius).map_err(|e| crate::error::input_error(e.to_string()));
        let (kind, level_set, area, signed): (String, Box<dyn LevelSet>, Option<f64>, bool) = match &s.shape {
            ShapeSource::Primitive(p) => {
                fits(p.area())?;
                (format!("{p:?}"), Box::new(*p), Some(p.area()), true)
            }
            ShapeSource::Mesh { path, scale } => {
                let (mesh, closed) = load_mesh(path, *scale)?;
                fits(mesh.area())?;
                if !closed {
                    eprintln!(
                        "warning: {}: the mesh is not closed, so inside and outside are undefined; \
                         sampling its unsigned distance (the surface itself)",
                        path.display()
                    );
                }
                let area = mesh.area();
                (
                    format!("mesh {}", path.display()),
                    Box::new(MeshLevelSet::new(mesh, closed, 4.0 * radius)),
                    Some(area),
                    closed,
                )
            }
        };
        jobs.push(Job {
            name: s.name,
            link: s.link,
            kind,
            origin: s.link_pose * s.origin,
            level_set,
            area,
            signed,
            keep: Box::new(|_| true),
        });
    }
    Ok(jobs)
}

/// Runs `fluidrig sample`.
pub fn run(
    input: &Path,
    radius: Option<f64>,
    iterations: u32,
    relaxation: Relaxation,
    out: Option<&Path>,
    report: Option<&Path>,
    budget: Budget,
) -> anyhow::Result<()> {
    let ext = input.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let need_radius = || -> anyhow::Result<f64> {
        let r = radius.ok_or_else(|| crate::error::input_error("--radius: required for URDF and mesh inputs"))?;
        if r.is_finite() && r > 0.0 {
            Ok(r)
        } else {
            Err(crate::error::input_error(format!("--radius: must be a positive length in metres, got {r}")))
        }
    };
    let (jobs, r) = match ext.as_str() {
        "urdf" => {
            let r = need_radius()?;
            (jobs_for_shapes(collision_shapes(input, &[])?, r, budget)?, r)
        }
        "stl" | "obj" | "dae" => {
            let r = need_radius()?;
            let shape = CollisionShape {
                link: String::new(),
                name: input.file_name().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default(),
                origin: Isometry3::identity(),
                link_pose: Isometry3::identity(),
                shape: ShapeSource::Mesh { path: PathBuf::from(input), scale: [1.0; 3] },
            };
            (jobs_for_shapes(vec![shape], r, budget)?, r)
        }
        "yaml" | "yml" => {
            let scene = Scene::load(input)?;
            let params = fluidrig_sim::bodies::sampling_params(&scene);
            let r = radius.unwrap_or(params.seed.radius);
            budget.check_scene(&scene).map_err(|e| crate::error::input_error(format!("{}: {e}", input.display())))?;
            let sheet = fluidrig_sim::bodies::TankSheet::of(&scene);
            let c = sheet.centre;
            let job = Job {
                name: "container".into(),
                link: String::new(),
                kind: format!("{:?} behind the interior by {:.4e} m", sheet.shape, sheet.offset),
                origin: Isometry3::translation(c[0], c[1], c[2]),
                level_set: Box::new(sheet.shape),
                area: Some(sheet.area()),
                signed: true,
                keep: Box::new(move |p: &P3| sheet.keeps(p)),
            };
            (vec![job], r)
        }
        _ => {
            return Err(crate::error::input_error(format!(
                "{}: unknown input type `.{ext}`: give a URDF (.urdf), a mesh (.stl, .obj, .dae) or a scene (.yaml)",
                input.display()
            )))
        }
    };
    let params = SamplingParams { relaxation, iterations, ..SamplingParams::paper(r, 1) };
    let mut shapes = Vec::new();
    let mut cloud: Vec<(P3, usize)> = Vec::new();
    println!("{}: Poisson radius {r} m, {iterations} relaxation sweeps ({relaxation:?})", input.display());
    println!(
        "{:<28} {:>8} {:>9} {:>8} {:>8} {:>9} {:>9} {:>9}",
        "shape", "samples", "min/r", "nn/r", "gap/r", "hex frac", "seed s", "relax s"
    );
    for (k, job) in jobs.into_iter().enumerate() {
        let s = sample_part(job.level_set.as_ref(), &params, job.keep.as_ref());
        let set = s.set;
        let q = measure_part(&set, job.level_set.as_ref(), job.area, 20_000, 7, job.keep.as_ref());
        println!(
            "{:<28} {:>8} {:>9.4} {:>8.3} {:>8.3} {:>9} {:>9.3} {:>9.3}",
            job.name,
            q.count,
            q.min_pair_distance,
            q.mean_nearest_neighbour,
            q.largest_gap,
            q.hexagonal_fraction.map(|h| format!("{h:.3}")).unwrap_or_else(|| "-".into()),
            s.seconds[0],
            s.seconds[1]
        );
        cloud.extend(set.points.iter().map(|p| (job.origin.transform_point(&(*p).into()).coords, k)));
        shapes.push(ShapeReport {
            name: job.name,
            link: job.link,
            kind: job.kind,
            signed: job.signed,
            quality: q,
            violations: s.relaxation.violations,
            seconds: Seconds { seeding: s.seconds[0], relaxation: s.seconds[1], maximality: s.seconds[2] },
        });
    }
    let rep = SampleReport {
        input: input.display().to_string(),
        radius_m: r,
        iterations,
        relaxation,
        total_samples: cloud.len(),
        shapes,
    };
    if let Some(p) = out {
        write_ply(p, &cloud).with_context(|| format!("writing {}", p.display()))?;
        println!("{} samples written to {}", cloud.len(), p.display());
    }
    if let Some(p) = report {
        std::fs::write(p, serde_json::to_string_pretty(&rep)?).with_context(|| format!("writing {}", p.display()))?;
        println!("report written to {}", p.display());
    }
    Ok(())
}

/// ASCII PLY with each sample's position (in the root link's frame, joints at zero)
/// and shape index.
fn write_ply(path: &Path, pts: &[(P3, usize)]) -> std::io::Result<()> {
    use std::fmt::Write;
    let mut s = String::new();
    let _ = write!(
        s,
        "ply\nformat ascii 1.0\ncomment fluidrig boundary samples\nelement vertex {}\nproperty float x\nproperty float y\nproperty float z\nproperty int shape\nend_header\n",
        pts.len()
    );
    for (p, k) in pts {
        let _ = writeln!(s, "{} {} {} {k}", p.x, p.y, p.z);
    }
    std::fs::write(path, s)
}
