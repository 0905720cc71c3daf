//! `fluidrig bench record`: what recording costs the simulation. The speed benchmark's
//! dam break at about N fluid particles is built once and stepped on, in blocks of a
//! few steps that take turns: no recording, then recording every step (the most frames
//! the physics can make, each a full x y z speed cloud) with zstd, lz4 and no chunk
//! compression; the turns repeat, and each case's median block is compared with the
//! median block without recording (the machine's speed drifts; neighbours in time are
//! compared). The cloud is packed on the physics thread (as in the node); serialising,
//! compressing and writing happen on the recorder thread, which shares the cores.
//!
//! Recording at 30 frames per simulated second (the default) costs one frame per
//! 1 / (30 dt) steps: its slowdown follows from the measured cost of a frame.

use crate::params::Config;
use crate::record::bag::ChunkCompression;
use crate::record::{RecordOptions, Recorder};
use anyhow::{anyhow, Context};
use fluidrig_sim::sim::Simulation;
use fluidrig_sim::snapshot::Snapshot;
use serde::Serialize;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

#[derive(Debug, Clone, Serialize)]
pub struct RecordRow {
    pub(crate) compression: Option<String>,
    /// Blocks of `steps_per_block` steps.
    pub(crate) blocks: usize,
    pub(crate) steps_per_block: usize,
    /// Median over the blocks.
    pub(crate) ms_per_step: f64,
    /// Against the median block without recording.
    pub(crate) slowdown_percent: f64,
    /// What one recorded frame adds to the physics, ms (median step difference).
    pub(crate) ms_per_frame: f64,
    /// Packing the cloud and queueing the frame on the physics thread, ms per frame.
    pub(crate) capture_ms_per_frame: f64,
    pub(crate) frames: u64,
    pub(crate) frames_per_wall_s: f64,
    pub(crate) bytes_per_frame_on_disk: f64,
    pub(crate) bytes_per_frame_raw: f64,
    pub(crate) physics_waited_s: f64,
    /// Closing a block's bag (writing what is queued, the summary), median, s.
    pub(crate) close_s: f64,
}

#[derive(Debug, Clone, Serialize)]
pub struct RecordBench {
    pub(crate) fluid_particles: usize,
    pub(crate) threads: usize,
    pub(crate) mean_dt_s: f64,
    pub(crate) rows: Vec<RecordRow>,
    /// Derived: recording at 30 Hz of simulated time with zstd.
    pub(crate) steps_per_frame_at_30_hz: f64,
    pub(crate) slowdown_percent_at_30_hz: f64,
}

/// One block of steps of one case.
#[derive(Debug, Clone, Default)]
struct Block {
    ms_per_step: f64,
    /// Packing and queueing the frames, on the physics thread.
    capture_s: f64,
    wall_s: f64,
    /// Closing the block's bag.
    close_s: f64,
    frames: f64,
    disk_bytes: f64,
    raw_bytes: f64,
    waited_s: f64,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        0.0
    } else {
        v[v.len() / 2]
    }
}

/// Runs `reps` turns of blocks of `steps` steps on `threads` workers; writes
/// `DIR/record.json`.
pub fn record(target: usize, steps: usize, reps: usize, threads: usize, out_dir: &Path) -> anyhow::Result<RecordBench> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let scene = super::speed_scene(target)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("worker threads")?;
    let cases = [None, Some(ChunkCompression::Zstd), Some(ChunkCompression::Lz4), Some(ChunkCompression::None)];
    pool.install(|| -> anyhow::Result<RecordBench> {
        let mut sim = Simulation::new(&scene)?;
        for _ in 0..5 {
            sim.step(f64::INFINITY)?;
        }
        let config = Config::defaults(out_dir.to_path_buf());
        let layout = config.layout();
        let (t_start, steps_start) = (sim.t, sim.steps);
        let mut blocks: Vec<Vec<Block>> = vec![Vec::new(); cases.len()];
        for rep in 0..reps {
            for (k, c) in cases.iter().enumerate() {
                let bag = out_dir.join(format!("record_bench_bag_{rep}_{k}"));
                let _ = std::fs::remove_dir_all(&bag);
                let recorder = match c {
                    Some(c) => Some(Recorder::start(RecordOptions::new(&bag, *c)).map_err(|e| anyhow!("{e}"))?),
                    None => None,
                };
                let mut capture = 0.0;
                let t0 = Instant::now();
                for _ in 0..steps {
                    sim.step(f64::INFINITY)?;
                    if let Some(r) = &recorder {
                        let t1 = Instant::now();
                        r.record(&Arc::new(Snapshot::capture(&sim, Some(&config.point_fields))), &layout, false);
                        capture += t1.elapsed().as_secs_f64();
                    }
                }
                let wall = t0.elapsed().as_secs_f64();
                let t2 = Instant::now();
                let summary = recorder.map(|r| r.finish()).transpose().map_err(|e| anyhow!("{e}"))?;
                let close = t2.elapsed().as_secs_f64();
                let _ = std::fs::remove_dir_all(&bag);
                let mut block = Block {
                    ms_per_step: wall * 1e3 / steps as f64,
                    capture_s: capture,
                    wall_s: wall,
                    close_s: close,
                    ..Block::default()
                };
                if let Some(s) = summary {
                    block.frames = s.frames as f64;
                    block.disk_bytes = s.stats.file_bytes as f64;
                    block.raw_bytes = s.stats.payload_bytes as f64;
                    block.waited_s = s.physics_waited_s;
                }
                blocks[k].push(block);
            }
        }
        let mean_dt = (sim.t - t_start) / (sim.steps - steps_start).max(1) as f64;
        let col = |k: usize, f: fn(&Block) -> f64| -> Vec<f64> { blocks[k].iter().map(f).collect() };
        let base = median(&mut col(0, |b| b.ms_per_step));
        let mut rows = Vec::new();
        for (k, c) in cases.iter().enumerate() {
            let ms = median(&mut col(k, |b| b.ms_per_step));
            let sum = |f: fn(&Block) -> f64| col(k, f).iter().sum::<f64>();
            let frames = sum(|b| b.frames);
            let per = |f: fn(&Block) -> f64| if frames > 0.0 { sum(f) / frames } else { 0.0 };
            rows.push(RecordRow {
                compression: c.map(|c| format!("{c:?}").to_lowercase()),
                blocks: reps,
                steps_per_block: steps,
                ms_per_step: ms,
                slowdown_percent: 100.0 * (ms / base - 1.0),
                ms_per_frame: if c.is_some() { ms - base } else { 0.0 },
                capture_ms_per_frame: per(|b| b.capture_s) * 1e3,
                frames: frames as u64,
                frames_per_wall_s: frames / sum(|b| b.wall_s),
                bytes_per_frame_on_disk: per(|b| b.disk_bytes),
                bytes_per_frame_raw: per(|b| b.raw_bytes),
                physics_waited_s: sum(|b| b.waited_s),
                close_s: median(&mut col(k, |b| b.close_s)),
            });
        }
        let steps_per_frame = 1.0 / (30.0 * mean_dt);
        let zstd_frame_ms = rows[1].ms_per_frame.max(0.0);
        let bench = RecordBench {
            fluid_particles: sim.world.fluid.len(),
            threads,
            mean_dt_s: mean_dt,
            steps_per_frame_at_30_hz: steps_per_frame,
            slowdown_percent_at_30_hz: 100.0 * zstd_frame_ms / (steps_per_frame * base),
            rows,
        };
        print_table(&bench, steps, reps);
        let path = out_dir.join("record.json");
        std::fs::write(&path, serde_json::to_string_pretty(&bench)?)
            .with_context(|| format!("writing {}", path.display()))?;
        println!("written {}", path.display());
        Ok(bench)
    })
}

fn print_table(b: &RecordBench, steps: usize, reps: usize) {
    println!(
        "recording cost: dam break, {} fluid particles, {} threads, {reps} turns of {steps}-step blocks \
         (a frame every step: x y z speed clouds, 16 bytes per point; medians of the blocks)",
        b.fluid_particles, b.threads
    );
    println!(
        "{:<8} {:>9} {:>9} {:>9} {:>10} {:>10} {:>13} {:>13} {:>9}",
        "chunks",
        "ms/step",
        "slowdown",
        "ms/frame",
        "capture ms",
        "frames/s",
        "B/frame disk",
        "B/frame raw",
        "waited s"
    );
    for r in &b.rows {
        println!(
            "{:<8} {:>9.2} {:>8.1}% {:>9.2} {:>10.2} {:>10.2} {:>13.0} {:>13.0} {:>9.2}",
            r.compression.as_deref().unwrap_or("no rec."),
            r.ms_per_step,
            r.slowdown_percent,
            r.ms_per_frame,
            r.capture_ms_per_frame,
            r.frames_per_wall_s,
            r.bytes_per_frame_on_disk,
            r.bytes_per_frame_raw,
            r.physics_waited_s
        );
    }
    println!(
        "at 30 frames per simulated second (mean dt {:.2e} s): a frame every {:.0} steps, slowdown {:.3} % (zstd)",
        b.mean_dt_s, b.steps_per_frame_at_30_hz, b.slowdown_percent_at_30_hz
    );
}
