//! The command line: `simulate`, `check` and `bench`. A library function so tests
//! drive the same code in-process; `main.rs` only calls [`run`].
//!
//! Exit status: 0 on success, 2 for bad input (scene file, flags), 1 when a run fails.

use crate::bench;
use crate::error::{input_error, InputError};
use crate::record::bag::{BagError, ChunkCompression};
use anyhow::{anyhow, Context};
use clap::{Parser, Subcommand};
use fluidrig_sim::assets::mesh::MeshError;
use fluidrig_sim::assets::AssetError;
use fluidrig_sim::bodies::container_walls;
use fluidrig_sim::budget::{human, Budget};
use fluidrig_sim::report::Report;
use fluidrig_sim::scene::{Scene, SceneError};
use fluidrig_sim::sim::{check_bodies, SimError, Simulation};
use fluidrig_sph::sampling::Relaxation;
use fluidrig_sph::time::Stepper;
use std::ffi::OsString;
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

#[derive(Debug, Parser)]
#[command(name = "fluidrig", version, about = "Water and rigid bodies: SPH fluid coupled with rigid bodies")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run a scene offline (no ROS) and write a JSON report.
    Simulate {
        /// Scene file (YAML).
        scene: PathBuf,
        /// Simulated seconds, instead of the scene's `duration_s`.
        #[arg(long)]
        duration: Option<f64>,
        /// Where to write the JSON report.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Memory budget in GiB (default: half the memory available): a scene or body
        /// that would need more is refused before anything is allocated.
        #[arg(long, value_name = "GIB")]
        max_memory: Option<f64>,
        /// Record the node's topics (/clock, fluid/particles, rigid/poses, /tf, /tf_static)
        /// into this new rosbag2 directory (MCAP), stamped with simulated time.
        #[arg(long, value_name = "DIR")]
        record: Option<PathBuf>,
        /// Frames recorded per simulated second (the node's publish_rate).
        #[arg(long, default_value_t = 30.0, value_name = "HZ")]
        record_rate: f64,
        /// Per-point values besides x y z in the recorded clouds (the node's point_fields).
        #[arg(long, value_delimiter = ',', default_value = "speed")]
        point_fields: Vec<String>,
        /// MCAP chunk compression.
        #[arg(long, value_enum, default_value = "zstd")]
        compression: ChunkCompression,
    },
    /// Play a recording (a rosbag2 MCAP directory or one .mcap file) as ROS 2 topics with
    /// /clock, from node `fluidrig_replay`; ROS arguments follow `--ros-args`.
    Replay {
        /// The rosbag2 directory (or an .mcap file).
        bag: PathBuf,
        /// Speed: 2 plays twice as fast as recorded.
        #[arg(long, default_value_t = 1.0)]
        rate: f64,
        /// Start over at the end, until stopped.
        #[arg(long = "loop")]
        looping: bool,
        /// Skip this many seconds from the recording's start.
        #[arg(long, default_value_t = 0.0, value_name = "S")]
        start: f64,
        /// Wait this long before the first message (lets subscribers discover the node).
        #[arg(long, default_value_t = 0.0, value_name = "S")]
        delay: f64,
        #[arg(skip)]
        ros_args: Vec<String>,
    },
    /// Make a recording cut short (SIGKILL) whole again: its readable messages into a
    /// complete MCAP file (summary, index, footer) that rosbags and `ros2 bag` read.
    Reindex {
        /// The rosbag2 directory.
        bag: PathBuf,
        /// Chunk compression of the rewritten file.
        #[arg(long, value_enum, default_value = "zstd")]
        compression: ChunkCompression,
    },
    /// Run a scene as the ROS 2 node `fluidrig` (topics, services, parameters); ROS
    /// arguments follow `--ros-args` (`-p name:=value`, `--params-file F`, `-r __ns:=/x`,
    /// `-r __node:=name`, remaps). Stops on SIGINT or SIGTERM.
    Run {
        /// Scene file (YAML); default: config/scenes/dam_break_floating_body.yaml, or the
        /// `scene` parameter.
        scene: Option<PathBuf>,
        /// Worker threads for the physics (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Memory budget in GiB (default: half the memory available): a scene or body
        /// that would need more is refused before anything is allocated.
        #[arg(long, value_name = "GIB")]
        max_memory: Option<f64>,
        /// Throughput benchmark: while paused, publish the current frame again this many
        /// times per wall second.
        #[arg(long, hide = true)]
        republish_hz: Option<f64>,
        /// Record every published frame into this new rosbag2 directory (MCAP).
        #[arg(long, value_name = "DIR")]
        record: Option<PathBuf>,
        /// MCAP chunk compression of the recording.
        #[arg(long, value_enum, default_value = "zstd")]
        compression: ChunkCompression,
        /// The arguments after `--ros-args` (filled in before parsing).
        #[arg(skip)]
        ros_args: Vec<String>,
    },
    /// Validate a scene file and print what it describes.
    Check {
        /// Scene file (YAML).
        scene: PathBuf,
        /// Memory budget in GiB (default: half the memory available): a scene or body
        /// that would need more is refused before anything is allocated.
        #[arg(long, value_name = "GIB")]
        max_memory: Option<f64>,
    },
    /// Sample a URDF's collision shapes, a mesh, or a scene's walls into boundary
    /// particles and report their quality.
    Sample {
        /// A URDF (.urdf), a mesh (.stl, .obj, .dae) or a scene (.yaml).
        input: PathBuf,
        /// Poisson-disk radius in metres (a scene's own by default).
        #[arg(long)]
        radius: Option<f64>,
        /// Relaxation sweeps.
        #[arg(long, default_value_t = 30)]
        iterations: u32,
        /// density_gradient (the paper's), random (Schechter and Bridson) or none.
        #[arg(long, default_value = "density-gradient")]
        relaxation: RelaxationArg,
        /// Write the samples as PLY.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Write the JSON report.
        #[arg(long)]
        report: Option<PathBuf>,
        /// Memory budget in GiB (default: half the memory available): a scene or body
        /// that would need more is refused before anything is allocated.
        #[arg(long, value_name = "GIB")]
        max_memory: Option<f64>,
    },
    /// Benchmarks (timings are reported, never asserted).
    Bench {
        #[command(subcommand)]
        which: BenchCommand,
    },
}

#[derive(Debug, Subcommand)]
enum BenchCommand {
    /// Cost per fluid-particle step of the dam break at several particle counts.
    Speed {
        /// Target fluid particle counts.
        #[arg(long, value_delimiter = ',', default_value = "10000,30000,100000,300000,1000000")]
        sizes: Vec<usize>,
        /// Timed steps per size (after 10 warm-up steps).
        #[arg(long, default_value_t = 30)]
        steps: usize,
        /// Worker thread counts to run each size with (default: 1 and all cores).
        #[arg(long, value_delimiter = ',')]
        threads: Option<Vec<usize>>,
        /// Simulated seconds of the dam break to run before timing (0: the column at
        /// rest; 0.1: the surge has reached the far wall).
        #[arg(long, default_value_t = 0.0)]
        flow_s: f64,
        /// The pressure solver (DFSPH's rows also give the cost per solver iteration).
        #[arg(long, value_enum, default_value = "wcsph")]
        method: SolverMethod,
        /// Folder for speed.json and speed.svg (speed_dfsph.* under DFSPH).
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
    },
    /// One row of `bench speed`, as JSON on stdout (run by `bench speed` in a process of
    /// its own).
    #[command(hide = true)]
    SpeedRow {
        #[arg(long)]
        size: usize,
        #[arg(long)]
        threads: usize,
        #[arg(long)]
        steps: usize,
        #[arg(long, default_value_t = 0.0)]
        flow_s: f64,
        #[arg(long)]
        paired: bool,
        #[arg(long, value_enum, default_value = "wcsph")]
        method: SolverMethod,
    },
    /// Constant, global-CFL and individual steps against a reference: error and run time
    /// (table, JSON and SVG plot).
    Stepping {
        /// Folder for stepping.md, stepping.json and stepping.svg.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Fraction of each scene's duration to simulate (1 = all of it).
        #[arg(long, default_value_t = 1.0)]
        duration_factor: f64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Fuzzing: generated scenes, URDFs, meshes and service requests through the real
    /// path with small budgets; counts panics, broken invariants and hangs, writes each
    /// failing case to `--out/fuzz/KIND/` (`--replay FILE` runs one again). Fails if any
    /// case failed.
    Fuzz {
        /// What to generate (default: every kind).
        #[arg(long, value_enum, value_delimiter = ',')]
        kinds: Vec<crate::fuzz::Kind>,
        /// Cases per kind.
        #[arg(long, default_value_t = 10_000)]
        cases: u64,
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A case running longer than this many seconds is a hang (the run ends).
        #[arg(long, default_value_t = 10.0)]
        hang_s: f64,
        /// Memory budget of each simulation built, MiB.
        #[arg(long, default_value_t = 64.0)]
        budget_mib: f64,
        /// Runs one case written by an earlier run (.yaml, .urdf, .calls) and says what
        /// became of it.
        #[arg(long)]
        replay: Option<PathBuf>,
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The stress suite: heavy and light bodies, a shaken tank, a long rest, a step too
    /// large (table and JSON); fails if a case misbehaves.
    Stability {
        /// Folder for stability.md and stability.json.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// 10,000 steps of the tank at rest instead of 100,000.
        #[arg(long)]
        quick: bool,
        /// The pressure solver every case runs with.
        #[arg(long, value_enum, default_value = "wcsph")]
        method: SolverMethod,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// What recording costs: the dam break in alternating blocks without a recording and
    /// recording every step (zstd, lz4, none chunks): time per step, slowdown, cost per
    /// frame, bytes per frame, and the slowdown at 30 frames per simulated second (table
    /// and JSON).
    Record {
        /// Target fluid particle count.
        #[arg(long, default_value_t = 100_000)]
        particles: usize,
        /// Steps per block.
        #[arg(long, default_value_t = 20)]
        steps: usize,
        /// Turns (each case runs one block per turn).
        #[arg(long, default_value_t = 5)]
        turns: usize,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// Folder for record.json (and the bags while they are written).
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
    },
    /// Lobovsky et al. 2014's dam break against the experiment's pressure bands at S1
    /// and S3 and its surge front, under summation and continuity density (WCSPH) and
    /// DFSPH, at each particle radius (table and JSON).
    Loads {
        /// Folder for loads.md and loads.json.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Particle radii in m, comma-separated (default: the scene's, 5 mm); for the
        /// convergence table 0.0075,0.005,0.00333.
        #[arg(long, value_delimiter = ',')]
        radii: Vec<f64>,
        /// The tank's wall friction (`boundary_friction`), comma-separated values to run
        /// each at (default: the scene's, 0.1).
        #[arg(long, value_delimiter = ',')]
        frictions: Vec<f64>,
        /// The options to run, comma-separated (default: the first four; dfsph-flow on request).
        #[arg(long, value_enum, value_delimiter = ',')]
        options: Vec<bench::loads::LoadsOption>,
        /// Fraction of the scene's duration to run (T = 7 at 1).
        #[arg(long, default_value_t = 1.0)]
        duration_factor: f64,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// Time to solution: a dam break under WCSPH and DFSPH settings in rounds of
    /// alternating order; wall seconds per simulated second, compression, front, and
    /// each setting's speed against WCSPH's in the same round (table and JSON).
    Solution {
        /// Folder for solution.md and solution.json.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Scene file (YAML) with a `fluid_stats` and a `surge_front` probe (default:
        /// config/scenes/dam_break_column_r10.yaml, the 100k column).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// The settings to run, comma-separated (default: all five).
        #[arg(long, value_enum, value_delimiter = ',')]
        settings: Vec<bench::solution::SolutionSetting>,
        /// Rounds of every setting, each in the other order.
        #[arg(long, default_value_t = 2)]
        rounds: usize,
        /// Simulated seconds, instead of the scene's `duration_s`.
        #[arg(long)]
        duration: Option<f64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The floating box's submerged fraction at rest against Archimedes, at several
    /// particle sizes and densities under both solvers (table and JSON).
    Buoyancy {
        /// Folder for buoyancy.md and buoyancy.json.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Particle radii in m (the scene's 3 mm, 1.5x and 2x coarser by default).
        #[arg(long, value_delimiter = ',', default_values_t = [0.003, 0.0045, 0.006])]
        radii: Vec<f64>,
        /// Box densities in kg/m^3.
        #[arg(long, value_delimiter = ',', default_values_t = [250.0, 500.0, 750.0])]
        densities: Vec<f64>,
        /// WCSPH's boundary pressure multiples to run (`solver.boundary_pressure`: 2
        /// mirrors, 1 is conservative), each a set of WCSPH rows.
        #[arg(long, value_delimiter = ',', default_values_t = [2.0, 1.0])]
        boundary_pressure: Vec<f64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
    /// The paper's 2D sampling experiment (table and SVG plot) and the sphere timing.
    Sampling2d {
        /// Folder for sampling2d.svg and sampling2d.json.
        #[arg(long, default_value = "bench_out")]
        out: PathBuf,
        /// Relaxation iterations.
        #[arg(long, default_value_t = 100)]
        iterations: u32,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
    },
}

/// A pressure solver, as benchmarks' `--method` names it.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum SolverMethod {
    Wcsph,
    Dfsph,
}

impl SolverMethod {
    /// The method, DFSPH at its defaults.
    pub fn method(self) -> fluidrig_sim::scene::Method {
        match self {
            SolverMethod::Wcsph => fluidrig_sim::scene::Method::Wcsph,
            SolverMethod::Dfsph => fluidrig_sim::scene::Method::dfsph(),
        }
    }
}

#[derive(Debug, Clone, Copy, clap::ValueEnum)]
enum RelaxationArg {
    DensityGradient,
    Random,
    None,
}

/// Parses `args` (program name first) and runs the subcommand.
pub fn run<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let args: Vec<String> = args.into_iter().map(|a| a.into().to_string_lossy().into_owned()).collect();
    let (args, ros) = crate::ros::args::RosArgs::split(&args);
    let cli = match Cli::try_parse_from(args) {
        Ok(mut c) => {
            if let Command::Run { ros_args, .. } | Command::Replay { ros_args, .. } = &mut c.command {
                *ros_args = ros;
            } else if !ros.is_empty() {
                eprintln!("fluidrig: error: --ros-args applies to `fluidrig run` and `fluidrig replay` only");
                return ExitCode::from(2);
            }
            c
        }
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(e.exit_code().clamp(0, 255) as u8);
        }
    };
    match dispatch(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fluidrig: error: {e:#}");
            let input = e.chain().any(|c| {
                c.is::<SceneError>()
                    || c.is::<InputError>()
                    || c.is::<MeshError>()
                    || c.is::<AssetError>()
                    || matches!(c.downcast_ref::<SimError>(), Some(SimError::Setup(_)))
            });
            ExitCode::from(if input { 2 } else { 1 })
        }
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Simulate {
            scene,
            duration,
            report,
            threads,
            max_memory,
            record,
            record_rate,
            point_fields,
            compression,
        } => {
            let budget = budget(max_memory)?;
            let record = match record {
                Some(dir) => {
                    // The node's parameters, checked as the node checks them.
                    use crate::params::ParamValue;
                    let mut config = crate::params::Config::defaults(scene.clone());
                    config
                        .set("publish_rate", &ParamValue::Double(record_rate))
                        .map_err(|e| input_error(format!("--record-rate: {e}")))?;
                    config
                        .set("point_fields", &ParamValue::StringArray(point_fields))
                        .map_err(|e| input_error(format!("--point-fields: {e}")))?;
                    check_new_dir(&dir)?;
                    Some(SimRecord { dir, config, compression })
                }
                None => None,
            };
            simulate(scene, duration, report, threads, record, budget)
        }
        Command::Check { scene, max_memory } => check(scene, budget(max_memory)?),
        Command::Reindex { bag, compression } => {
            use crate::record::reindex::{reindex, Reindexed};
            match reindex(&bag, compression)? {
                Reindexed::AlreadyComplete => println!("{}: already complete, left as it is", bag.display()),
                Reindexed::Rewritten { messages, cut } => println!(
                    "{}: rewritten with its {messages} whole messages{}",
                    bag.display(),
                    cut.map(|c| format!(" (the old file stopped there: {c})")).unwrap_or_default()
                ),
            }
            Ok(())
        }
        Command::Run { scene, threads, max_memory, republish_hz, record, compression, ros_args } => {
            budget(max_memory)?; // checked here; the node applies it (parameter max_memory_gib)
            if threads == Some(0) {
                return Err(input_error("--threads: must be at least 1, got 0"));
            }
            if republish_hz.is_some_and(|r| !(r > 0.0 && r <= 1000.0)) {
                return Err(input_error("--republish-hz: must lie in (0, 1000]"));
            }
            if let Some(dir) = &record {
                check_new_dir(dir)?;
            }
            crate::ros::node::run(scene, &ros_args, threads, max_memory, republish_hz, record.map(|d| (d, compression)))
        }
        Command::Replay { bag, rate, looping, start, delay, ros_args } => {
            if !(rate.is_finite() && rate > 0.0) {
                return Err(input_error(format!("--rate: must be a positive factor, got {rate}")));
            }
            if ![start, delay].iter().all(|s| s.is_finite() && *s >= 0.0) {
                return Err(input_error("--start and --delay: must be seconds >= 0"));
            }
            let opts = crate::ros::replay::ReplayOptions { rate, looping, start_s: start, delay_s: delay };
            crate::ros::replay::replay(&bag, &opts, &ros_args)
        }
        Command::Sample { input, radius, iterations, relaxation, out, report, max_memory } => {
            let budget = budget(max_memory)?;
            let relaxation = match relaxation {
                RelaxationArg::DensityGradient => Relaxation::DensityGradient,
                RelaxationArg::Random => Relaxation::Random,
                RelaxationArg::None => Relaxation::None,
            };
            crate::sample_tool::run(&input, radius, iterations, relaxation, out.as_deref(), report.as_deref(), budget)
        }
        Command::Bench { which: BenchCommand::Speed { sizes, steps, threads, flow_s, method, out } } => {
            let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
            let threads = threads.unwrap_or_else(|| if cores > 1 { vec![1, cores] } else { vec![1] });
            if threads.contains(&0) || sizes.contains(&0) || steps == 0 {
                return Err(input_error("--threads, --sizes and --steps must be at least 1"));
            }
            if !(flow_s >= 0.0 && flow_s.is_finite()) {
                return Err(input_error(format!("--flow-s must be a finite number of seconds >= 0, got {flow_s}")));
            }
            bench::speed(&sizes, steps, &threads, flow_s, method.method(), &out)
        }
        Command::Bench { which: BenchCommand::SpeedRow { size, threads, steps, flow_s, paired, method } } => {
            if size == 0 || threads == 0 || steps == 0 {
                return Err(input_error("--size, --threads and --steps must be at least 1"));
            }
            let row = bench::speed_row(size, threads, steps, flow_s, paired, method.method())?;
            println!("{}", serde_json::to_string(&row)?);
            Ok(())
        }
        Command::Bench { which: BenchCommand::Stepping { out, duration_factor, threads } } => {
            if !(duration_factor > 0.0 && duration_factor <= 1.0) {
                return Err(input_error(format!("--duration-factor must lie in (0, 1], got {duration_factor}")));
            }
            let pool = thread_pool(threads)?;
            pool.install(|| bench::stepping::stepping(&out, duration_factor))
        }
        Command::Bench {
            which: BenchCommand::Fuzz { kinds, cases, seed, hang_s, budget_mib, replay, out, threads },
        } => {
            let pool = thread_pool(threads)?;
            if !(hang_s.is_finite() && hang_s > 0.0 && budget_mib.is_finite() && budget_mib > 0.0) {
                return Err(input_error("--hang-s and --budget-mib must be positive"));
            }
            pool.install(|| bench::fuzz::fuzz(&kinds, cases, seed, hang_s, budget_mib, replay.as_deref(), &out))
        }
        Command::Bench { which: BenchCommand::Stability { out, quick, method, threads } } => {
            let pool = thread_pool(threads)?;
            pool.install(|| bench::stability::stability(&out, quick, method.method()))
        }
        Command::Bench { which: BenchCommand::Record { particles, steps, turns, threads, out } } => {
            let threads = threads.unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()));
            if particles == 0 || steps == 0 || turns == 0 || threads == 0 {
                return Err(input_error("--particles, --steps, --turns and --threads must be at least 1"));
            }
            bench::record::record(particles, steps, turns, threads, &out).map(|_| ())
        }
        Command::Bench { which: BenchCommand::Loads { out, radii, frictions, options, duration_factor, threads } } => {
            if !(duration_factor > 0.0 && duration_factor <= 1.0) {
                return Err(input_error(format!("--duration-factor must lie in (0, 1], got {duration_factor}")));
            }
            if let Some(r) = radii.iter().find(|r| !(r.is_finite() && **r >= 0.001 && **r <= 0.05)) {
                return Err(input_error(format!("--radii: {r} m is outside [0.001, 0.05] m")));
            }
            if let Some(f) = frictions.iter().find(|f| !(f.is_finite() && **f >= 0.0)) {
                return Err(input_error(format!("--frictions: {f} is not a finite number at least 0")));
            }
            let runs = bench::loads::LoadsRuns { radii, frictions, options, duration_factor };
            let pool = thread_pool(threads)?;
            pool.install(|| bench::loads::loads(&out, &runs))
        }
        Command::Bench { which: BenchCommand::Solution { out, scene, settings, rounds, duration, threads } } => {
            if rounds == 0 {
                return Err(input_error("--rounds must be at least 1"));
            }
            let duration = checked_duration(duration)?;
            let path = scene.unwrap_or_else(|| {
                std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scenes/dam_break_column_r10.yaml")
            });
            let scene = Scene::load(&path)?;
            let pool = thread_pool(threads)?;
            pool.install(|| bench::solution::solution(&out, &scene, &settings, rounds, duration))
        }
        Command::Bench { which: BenchCommand::Buoyancy { out, radii, densities, boundary_pressure, threads } } => {
            if let Some(r) = radii.iter().find(|r| !(r.is_finite() && **r >= 0.001 && **r <= 0.01)) {
                return Err(input_error(format!("--radii: {r} m is outside [0.001, 0.01] m")));
            }
            if let Some(d) = densities.iter().find(|d| !(d.is_finite() && **d > 0.0 && **d < 1000.0)) {
                return Err(input_error(format!("--densities: {d} kg/m^3 does not float (0, 1000)")));
            }
            if let Some(b) = boundary_pressure.iter().find(|b| !(b.is_finite() && (0.0..=2.0).contains(*b))) {
                return Err(input_error(format!("--boundary-pressure: {b} is outside [0, 2]")));
            }
            let pool = thread_pool(threads)?;
            pool.install(|| bench::buoyancy::buoyancy(&out, &radii, &densities, &boundary_pressure))
        }
        Command::Bench { which: BenchCommand::Sampling2d { out, iterations, threads } } => {
            let pool = thread_pool(threads)?;
            pool.install(|| bench::sampling2d(&out, iterations))
        }
    }
}

/// A `--duration` flag: none, or a positive number of seconds (else an input error).
fn checked_duration(duration: Option<f64>) -> anyhow::Result<Option<f64>> {
    match duration {
        Some(d) if !(d.is_finite() && d > 0.0) => {
            Err(input_error(format!("--duration: must be a positive number of seconds, got {d}")))
        }
        d => Ok(d),
    }
}

/// `simulate --record`: where, and the node parameters that shape the frames (publish
/// rate, point fields; the rest at the node's defaults).
struct SimRecord {
    dir: PathBuf,
    config: crate::params::Config,
    compression: ChunkCompression,
}

/// A bag error from bad input exits with status 2.
fn check_new_dir(dir: &std::path::Path) -> anyhow::Result<()> {
    crate::record::bag::check_new_dir(dir).map_err(|e| match e {
        BagError::Input(m) => input_error(m),
        e => e.into(),
    })
}

fn thread_pool(threads: Option<usize>) -> anyhow::Result<rayon::ThreadPool> {
    let mut b = rayon::ThreadPoolBuilder::new();
    if let Some(n) = threads {
        if n == 0 {
            return Err(InputError("--threads: must be at least 1, got 0".into()).into());
        }
        b = b.num_threads(n);
    }
    b.build().context("cannot start the worker threads")
}

/// Set by SIGINT or SIGTERM while `simulate --record` runs.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

fn simulate(
    path: PathBuf,
    duration: Option<f64>,
    report_path: Option<PathBuf>,
    threads: Option<usize>,
    record: Option<SimRecord>,
    budget: Budget,
) -> anyhow::Result<()> {
    use crate::app::{frame_due, next_frame_time};
    use crate::record::{RecordOptions, Recorder};
    use fluidrig_sim::snapshot::Snapshot;
    use std::sync::atomic::Ordering;
    use std::sync::Arc;
    let scene = Scene::load(&path)?;
    let duration = checked_duration(duration)?.unwrap_or(scene.duration);
    if record.is_some() {
        // A signal ends the run between two steps and the recording is closed properly.
        // (A second handler in one process, as in tests, is refused: the first one stays.)
        let _ = ctrlc::set_handler(|| INTERRUPTED.store(true, Ordering::Relaxed));
    }
    let pool = thread_pool(threads)?;
    let threads = pool.current_num_threads();
    let (sim, wall) = pool.install(|| -> anyhow::Result<(Simulation, f64)> {
        let t0 = Instant::now();
        let mut sim =
            Simulation::within(&scene, false, budget).with_context(|| format!("{}: setting up", path.display()))?;
        let config =
            record.as_ref().map_or_else(|| crate::params::Config::defaults(path.clone()), |r| r.config.clone());
        let layout = config.layout();
        let mut recorder = match &record {
            Some(r) => {
                let mut opts = RecordOptions::new(&r.dir, r.compression);
                opts.custom_data.insert("scene".into(), path.display().to_string());
                let rec = Recorder::start(opts).map_err(|e| anyhow!("{e}"))?;
                rec.record(&Arc::new(Snapshot::capture(&sim, Some(&config.point_fields))), &layout, true);
                Some(rec)
            }
            None => None,
        };
        let mut next_frame = next_frame_time(sim.t, config.publish_rate);
        let bar = progress_bar(duration);
        let mut last_shown = 0u64;
        let result = sim.run_while(duration, |s| {
            if let Some(b) = &bar {
                let pos = (s.t / duration * 1000.0) as u64;
                if pos != last_shown {
                    last_shown = pos;
                    b.set_position(pos);
                    b.set_message(format!("t = {:.4} s, step {}", s.t, s.steps));
                }
            }
            if let Some(r) = &recorder {
                if frame_due(s.t, next_frame, config.publish_rate) {
                    next_frame = next_frame_time(s.t, config.publish_rate);
                    if !r.record(&Arc::new(Snapshot::capture(s, Some(&config.point_fields))), &layout, false) {
                        return false; // the writer failed: its error follows
                    }
                }
            }
            !INTERRUPTED.load(Ordering::Relaxed)
        });
        if let Some(b) = &bar {
            b.finish_and_clear();
        }
        // Close the recording whatever happened (a blow-up keeps what led to it).
        match recorder.take().map(|r| r.finish()) {
            Some(Ok(summary)) => println!("{summary}"),
            Some(Err(e)) => return Err(anyhow!("recording: {e}")),
            None => {}
        }
        result.with_context(|| format!("simulating {}", path.display()))?;
        if INTERRUPTED.load(Ordering::Relaxed) {
            return Err(anyhow!("interrupted by a signal at t = {:.4} s; the recording is closed", sim.t));
        }
        Ok((sim, t0.elapsed().as_secs_f64()))
    })?;
    let report = Report::new(&sim, wall, threads);
    println!(
        "{}: {} fluid + {} boundary particles, {} steps to t = {:.4} s in {:.2} s wall \
         ({:.3} us per particle-step, dt {:.2e}..{:.2e} s, {} escaped)",
        report.scene,
        report.particles.fluid,
        report.particles.boundary,
        report.steps,
        report.simulated_s,
        report.timing.wall_s,
        report.timing.us_per_particle_step,
        report.dt_s.min,
        report.dt_s.max,
        report.particles.escaped
    );
    if let Some(p) = report_path {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(&p, text).with_context(|| format!("writing the report {}", p.display()))?;
        println!("report written to {}", p.display());
    }
    Ok(())
}

fn progress_bar(duration: f64) -> Option<indicatif::ProgressBar> {
    if !std::io::stderr().is_terminal() {
        return None;
    }
    let b = indicatif::ProgressBar::new(1000);
    let style = indicatif::ProgressStyle::with_template("{bar:40} {percent:>3}% {msg} (eta {eta})")
        .map_err(|e| anyhow!("{e}"))
        .ok()?;
    b.set_style(style);
    b.set_message(format!("0 of {duration} s"));
    Some(b)
}

/// The budget `--max-memory` gives (GiB), else half the memory available.
fn budget(max_memory: Option<f64>) -> anyhow::Result<Budget> {
    match max_memory {
        Some(g) if !(g.is_finite() && g > 0.0) => {
            Err(input_error(format!("--max-memory: must be a positive number of GiB, got {g}")))
        }
        g => Ok(Budget::given(g, "--max-memory")),
    }
}

fn check(path: PathBuf, budget: Budget) -> anyhow::Result<()> {
    let scene = Scene::load(&path)?;
    let s = &scene.solver;
    let estimate = budget.check_scene(&scene).map_err(|e| input_error(format!("{}: {e}", path.display())))?;
    let (walls, offset) = container_walls(&scene);
    let bodies = check_bodies(&scene, budget).with_context(|| format!("{}: building the bodies", path.display()))?;
    println!("{}: valid scene `{}`", path.display(), scene.name);
    println!("  fluid particles     {}", scene.fluid_particle_count());
    println!("  boundary particles  {} (container walls, {offset:.3e} m behind the interior)", walls.len());
    println!(
        "  memory estimate     {} at most ({:.3e} fluid, {:.3e} wall and {:.3e} primitive body particles \
         at most; budget {}, {})",
        human(estimate.bytes()),
        estimate.fluid_particles,
        estimate.wall_particles,
        estimate.body_particles,
        human(budget.bytes),
        budget.why
    );
    println!("  particle radius     {} m, support h = {} m", s.particle_radius, s.support_radius());
    println!("  speed of sound      {:.3} m/s", s.speed_of_sound);
    match scene.time_stepping {
        Stepper::Constant { dt } => println!("  time stepping       constant, dt = {dt:e} s"),
        Stepper::GlobalCfl(cfl) | Stepper::Individual(cfl) => println!(
            "  time stepping       {}, lambda_v {}, lambda_f {}, lambda_c {}, dt in [{:e}, {:e}] s",
            scene.time_stepping.mode(),
            cfl.lambda_v,
            cfl.lambda_f,
            cfl.lambda_c,
            cfl.dt_min,
            cfl.dt_max
        ),
    }
    println!("  duration            {} s, seed {}", scene.duration, scene.seed);
    for (name, n) in bodies {
        println!("  rigid body          {name} ({n} boundary particles)");
    }
    for p in &scene.probes {
        println!("  probe               {} ({}, {} Hz)", p.name, p.kind.kind_name(), p.rate_hz);
    }
    Ok(())
}
