//! `fluidrig bench record`: what recording costs the simulation. The speed benchmark's
//! dam break at about N fluid particles runs a fixed number of steps without a
//! recording, then recording frames at 30 Hz of simulated time (what `simulate
//! --record` and the node do by default) and recording every step (the most frames the
//! physics can make, each a full x y z speed cloud), with each chunk compression.
//! Reported: wall time per step and the slowdown, frames per wall second, bytes per
//! frame on disk and before compression, the time the physics waited for the writer.
//! The cloud is packed on the physics thread (as in the node); everything else happens
//! on the recorder thread, which shares the cores with the physics.

use crate::record::bag::ChunkCompression;
use crate::record::{RecordOptions, Recorder};
use crate::ros::node::Config;
use crate::ros::physics::{frame_due, next_frame_time, Frame};
use crate::sim::Simulation;
use anyhow::{anyhow, Context};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

#[derive(Debug, Clone, Serialize)]
pub struct RecordRow {
    pub case: String,
    pub compression: Option<String>,
    /// Frames per simulated second asked for (None: every step).
    pub rate_hz: Option<f64>,
    pub steps: usize,
    pub frames: u64,
    pub wall_s: f64,
    pub ms_per_step: f64,
    /// Against the run without a recording.
    pub slowdown_percent: f64,
    pub frames_per_wall_s: f64,
    pub bytes_per_frame_on_disk: f64,
    pub bytes_per_frame_raw: f64,
    pub physics_waited_s: f64,
    /// Closing the bag after the last step (writing what is queued, the summary).
    pub close_s: f64,
}

/// Runs the cases on `threads` workers; writes `DIR/record.json`.
pub fn record(target: usize, steps: usize, threads: usize, out_dir: &Path) -> anyhow::Result<Vec<RecordRow>> {
    std::fs::create_dir_all(out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let scene = super::speed_scene(target)?;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().context("worker threads")?;
    let cases: [(&str, Option<ChunkCompression>, Option<f64>); 5] = [
        ("no recording", None, None),
        ("30 Hz of simulated time", Some(ChunkCompression::Zstd), Some(30.0)),
        ("every step", Some(ChunkCompression::Zstd), None),
        ("every step", Some(ChunkCompression::Lz4), None),
        ("every step", Some(ChunkCompression::None), None),
    ];
    let mut rows: Vec<RecordRow> = Vec::new();
    let mut particles = 0;
    for (k, (case, compression, rate)) in cases.into_iter().enumerate() {
        let bag = out_dir.join(format!("record_bench_bag_{k}"));
        let _ = std::fs::remove_dir_all(&bag);
        let row = pool.install(|| -> anyhow::Result<RecordRow> {
            let mut sim = Simulation::new(&scene)?;
            particles = sim.world.fluid.len();
            for _ in 0..5 {
                sim.step(f64::INFINITY)?;
            }
            let config = Config::defaults(out_dir.to_path_buf());
            let layout = config.layout();
            let recorder = match compression {
                Some(c) => Some(Recorder::start(RecordOptions::new(&bag, c)).map_err(|e| anyhow!("{e}"))?),
                None => None,
            };
            let mut next = next_frame_time(sim.t, rate.unwrap_or(1.0));
            let t0 = Instant::now();
            for _ in 0..steps {
                sim.step(f64::INFINITY)?;
                let due = match rate {
                    Some(r) => frame_due(sim.t, next, r),
                    None => true,
                };
                if let (Some(r), true) = (&recorder, due) {
                    if let Some(hz) = rate {
                        next = next_frame_time(sim.t, hz);
                    }
                    r.record(&Frame::capture(&sim, Some(&layout), &config.world_frame, false));
                }
            }
            let wall = t0.elapsed().as_secs_f64();
            let t1 = Instant::now();
            let summary = recorder.map(|r| r.finish()).transpose().map_err(|e| anyhow!("{e}"))?;
            let close_s = t1.elapsed().as_secs_f64();
            let _ = std::fs::remove_dir_all(&bag);
            let frames = summary.as_ref().map_or(0, |s| s.frames);
            let per = |b: u64| if frames > 0 { b as f64 / frames as f64 } else { 0.0 };
            Ok(RecordRow {
                case: case.to_string(),
                compression: compression.map(|c| format!("{c:?}").to_lowercase()),
                rate_hz: rate,
                steps,
                frames,
                wall_s: wall,
                ms_per_step: wall * 1e3 / steps as f64,
                slowdown_percent: 0.0,
                frames_per_wall_s: frames as f64 / wall,
                bytes_per_frame_on_disk: summary.as_ref().map_or(0.0, |s| per(s.file_bytes)),
                bytes_per_frame_raw: summary.as_ref().map_or(0.0, |s| per(s.stats.payload_bytes)),
                physics_waited_s: summary.as_ref().map_or(0.0, |s| s.physics_waited_s),
                close_s,
            })
        })?;
        rows.push(row);
    }
    let base = rows[0].ms_per_step;
    for r in &mut rows {
        r.slowdown_percent = 100.0 * (r.ms_per_step / base - 1.0);
    }
    println!(
        "recording cost: dam break, {particles} fluid particles, {threads} threads, {steps} steps per case \
         (clouds x y z speed, {} bytes per point)",
        16
    );
    println!(
        "{:<26} {:>6} {:>7} {:>9} {:>9} {:>10} {:>13} {:>13} {:>9}",
        "case", "chunks", "frames", "ms/step", "slowdown", "frames/s", "B/frame disk", "B/frame raw", "waited s"
    );
    for r in &rows {
        println!(
            "{:<26} {:>6} {:>7} {:>9.2} {:>8.1}% {:>10.2} {:>13.0} {:>13.0} {:>9.2}",
            r.case,
            r.compression.as_deref().unwrap_or("-"),
            r.frames,
            r.ms_per_step,
            r.slowdown_percent,
            r.frames_per_wall_s,
            r.bytes_per_frame_on_disk,
            r.bytes_per_frame_raw,
            r.physics_waited_s
        );
    }
    let path = out_dir.join("record.json");
    std::fs::write(&path, serde_json::to_string_pretty(&rows)?)
        .with_context(|| format!("writing {}", path.display()))?;
    println!("written {}", path.display());
    Ok(rows)
}
