//! Fuzzing on stable Rust (issue 22): generated scenes, URDFs, mesh files and service
//! requests ([`gen`]) driven through the real path (parse, validate, budget, build, a
//! few steps; for requests the node's own service code and physics thread), with small
//! memory budgets. A case fails when it panics, breaks an invariant (a refused edit
//! that changed the fluid; a result code outside the standard's) or runs past the hang
//! limit (the watchdog then writes the case out and ends the process, as a hang cannot
//! be caught). Failures are written as small files that [`replay`] runs again
//! (`tests/data/fuzz/` keeps those found, as regressions).
//!
//! `fluidrig bench fuzz` runs many cases for the record; `tests/fuzz.rs` a few hundred.

pub mod gen;
mod targets;

use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// What is generated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Kind {
    /// Scene files: parsed, validated, budgeted, built and stepped.
    Scene,
    /// URDF text spawned into a small running scene, stepped, deleted.
    Urdf,
    /// STL (binary, ASCII), OBJ and COLLADA files named by a spawned URDF.
    Mesh,
    /// Requests to every service of the node, as CDR bytes, answered by its service
    /// code and physics thread.
    Service,
}

impl Kind {
    pub const ALL: [Kind; 4] = [Kind::Scene, Kind::Urdf, Kind::Mesh, Kind::Service];

    pub fn name(self) -> &'static str {
        match self {
            Kind::Scene => "scene",
            Kind::Urdf => "urdf",
            Kind::Mesh => "mesh",
            Kind::Service => "service",
        }
    }
}

/// How a run goes.
#[derive(Debug, Clone)]
pub struct Options {
    pub cases: u64,
    /// Case k's bytes come from `seed` and k.
    pub seed: u64,
    /// A case running longer than this is a hang (the process ends).
    pub hang: Duration,
    /// The memory budget of each simulation built (MiB).
    pub budget_mib: f64,
    /// Where failing cases are written (a folder per kind).
    pub failures: PathBuf,
}

/// What a case came to.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Accepted and run.
    Ran,
    /// Refused with a message (the expected end of most bad input).
    Refused(String),
}

/// A case that failed, and where it was written.
#[derive(Debug, Clone)]
pub struct Failure {
    pub case: u64,
    pub why: String,
    pub file: PathBuf,
}

/// A run's tally.
#[derive(Debug, Clone)]
pub struct Tally {
    pub kind: Kind,
    pub cases: u64,
    pub ran: u64,
    pub refused: u64,
    pub failures: Vec<Failure>,
    pub slowest_s: f64,
    pub slowest_case: u64,
    pub wall_s: f64,
    /// The first words of the most common refusals, with counts (what the run tested).
    pub refusals: Vec<(String, u64)>,
}

impl std::fmt::Display for Tally {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} cases in {:.1} s ({} ran, {} refused), {} failures; slowest case {} took {:.2} s",
            self.kind.name(),
            self.cases,
            self.wall_s,
            self.ran,
            self.refused,
            self.failures.len(),
            self.slowest_case,
            self.slowest_s
        )
    }
}

/// An input, as written to a failure file.
#[derive(Debug, Clone)]
pub(crate) enum Input {
    Scene(String),
    Urdf(String),
    /// Mesh bytes, their extension, and the URDF that names them (as `MESH`).
    Mesh {
        bytes: Vec<u8>,
        ext: &'static str,
        urdf: String,
    },
    /// Service calls: name and CDR bytes.
    Calls(Vec<(String, Vec<u8>)>),
}

impl Input {
    /// Writes the input under `dir` as `NAME.*` (what [`replay`] reads).
    fn write(&self, dir: &Path, name: &str) -> std::io::Result<PathBuf> {
        std::fs::create_dir_all(dir)?;
        let p = |ext: &str| dir.join(format!("{name}.{ext}"));
        Ok(match self {
            Input::Scene(t) => {
                std::fs::write(p("yaml"), t)?;
                p("yaml")
            }
            Input::Urdf(t) => {
                std::fs::write(p("urdf"), t)?;
                p("urdf")
            }
            Input::Mesh { bytes, ext, urdf } => {
                let mesh = format!("{name}.{ext}");
                std::fs::write(dir.join(&mesh), bytes)?;
                std::fs::write(p("urdf"), urdf.replace(targets::MESH, &mesh))?;
                p("urdf")
            }
            Input::Calls(calls) => {
                let lines: Vec<String> = calls.iter().map(|(s, b)| format!("{s} {}", hex(b))).collect();
                std::fs::write(p("calls"), lines.join("\n") + "\n")?;
                p("calls")
            }
        })
    }
}

fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

fn unhex(s: &str) -> Option<Vec<u8>> {
    (0..s.len() / 2).map(|i| u8::from_str_radix(s.get(2 * i..2 * i + 2)?, 16).ok()).collect()
}

/// Case `k`'s bytes: SplitMix64 from the seed and k.
fn case_bytes(seed: u64, k: u64, n: usize) -> Vec<u8> {
    let mut x = seed ^ k.wrapping_mul(0x9e37_79b9_7f4a_7c15);
    (0..n.div_ceil(8))
        .flat_map(|_| {
            x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
            let mut z = x;
            z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
            (z ^ (z >> 31)).to_le_bytes()
        })
        .take(n)
        .collect()
}

/// The case running on each thread, and since when: what the watchdog looks at.
static RUNNING: Mutex<Vec<(std::thread::ThreadId, Instant, PathBuf)>> = Mutex::new(Vec::new());
/// Where the last panic happened (the hook keeps it; the payload has only the message).
static LAST_PANIC: Mutex<Option<String>> = Mutex::new(None);

fn watchdog(hang: Duration) {
    static STARTED: std::sync::Once = std::sync::Once::new();
    STARTED.call_once(|| {
        let _ = std::thread::Builder::new().name("fuzz-watchdog".into()).spawn(move || loop {
            std::thread::sleep(Duration::from_millis(250));
            let running = RUNNING.lock().map(|r| r.clone()).unwrap_or_default();
            if let Some((_, t0, file)) = running.iter().find(|(_, t0, _)| t0.elapsed() > hang) {
                eprintln!(
                    "fuzz: a case has run {:.1} s (limit {:.0} s): a hang; its input is {}",
                    t0.elapsed().as_secs_f64(),
                    hang.as_secs_f64(),
                    file.display()
                );
                std::process::exit(3);
            }
        });
        // Panics are counted, not printed: keep where they happened.
        std::panic::set_hook(Box::new(|info| {
            let at = info.location().map(|l| format!("{}:{}", l.file(), l.line())).unwrap_or_default();
            if let Ok(mut p) = LAST_PANIC.lock() {
                *p = Some(at);
            }
        }));
    });
}

/// Sampled shapes of generated bodies go to a cache of the run's own
/// (`FAILURES/sample-cache`), not the user's, unless `FLUIDRIG_CACHE_DIR` is set.
fn keep_cache_apart(failures: &Path) {
    static SET: std::sync::Once = std::sync::Once::new();
    SET.call_once(|| {
        if std::env::var_os("FLUIDRIG_CACHE_DIR").is_none() {
            // Set once, before the first case builds a body.
            std::env::set_var("FLUIDRIG_CACHE_DIR", failures.join("sample-cache"));
        }
    });
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    let msg = fluidrig_sim::assets::mesh::panic_text(payload).unwrap_or_else(|| "a panic".into());
    let at = LAST_PANIC.lock().ok().and_then(|p| p.clone()).unwrap_or_default();
    format!("panic at {at}: {msg}")
}

/// Runs `opts.cases` cases of `kind`.
pub fn run(kind: Kind, opts: &Options) -> Tally {
    watchdog(opts.hang);
    keep_cache_apart(&opts.failures);
    let dir = opts.failures.join(kind.name());
    let mut target = targets::Target::new(kind, opts.budget_mib, &dir);
    let mut tally = Tally {
        kind,
        cases: 0,
        ran: 0,
        refused: 0,
        failures: Vec::new(),
        slowest_s: 0.0,
        slowest_case: 0,
        wall_s: 0.0,
        refusals: Vec::new(),
    };
    let mut refusals: std::collections::HashMap<String, u64> = Default::default();
    let t_run = Instant::now();
    let me = std::thread::current().id();
    for k in 0..opts.cases {
        let bytes = case_bytes(opts.seed, k, 4096);
        let input = target.generate(&mut gen::Gen::new(&bytes));
        // Written before it runs, so that a hang leaves it behind; removed unless it fails.
        let name = format!("case-{}-{k}", opts.seed);
        let file = input.write(&dir.join("current"), &name).unwrap_or_default();
        if let Ok(mut r) = RUNNING.lock() {
            r.retain(|(t, _, _)| *t != me);
            r.push((me, Instant::now(), file.clone()));
        }
        let t0 = Instant::now();
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target.drive(&input)));
        let took = t0.elapsed().as_secs_f64();
        if let Ok(mut r) = RUNNING.lock() {
            r.retain(|(t, _, _)| *t != me);
        }
        let _ = std::fs::remove_dir_all(dir.join("current"));
        let failed = match result {
            Ok(Ok(Outcome::Ran)) => {
                tally.ran += 1;
                None
            }
            Ok(Ok(Outcome::Refused(why))) => {
                tally.refused += 1;
                // Without the file name in front, and numbers blanked, so alike refusals
                // count together.
                let text = why.split_once(": ").map_or(why.as_str(), |(_, rest)| rest);
                let head: String = text.chars().take(70).map(|c| if c.is_ascii_digit() { '#' } else { c }).collect();
                *refusals.entry(head).or_default() += 1;
                None
            }
            Ok(Err(broken)) => Some(broken),
            Err(payload) => {
                target.recover();
                Some(panic_message(payload.as_ref()))
            }
        };
        if let Some(why) = failed {
            let file = input.write(&dir, &name).unwrap_or_default();
            tally.failures.push(Failure { case: k, why, file });
        }
        if took > opts.hang.as_secs_f64() / 4.0 {
            // Not a failure, but worth a look: kept under `slow/`.
            let _ = input.write(&dir.join("slow"), &name);
        }
        if took > tally.slowest_s {
            tally.slowest_s = took;
            tally.slowest_case = k;
        }
        tally.cases += 1;
    }
    target.finish();
    tally.wall_s = t_run.elapsed().as_secs_f64();
    let mut r: Vec<(String, u64)> = refusals.into_iter().collect();
    r.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
    r.truncate(12);
    tally.refusals = r;
    tally
}

/// Runs a case written by a run (or kept under `tests/data/fuzz/`) again: `.yaml` a
/// scene, `.urdf` a spawned URDF (meshes named beside it), `.calls` service calls.
/// `Err` says how it failed.
pub fn replay(file: &Path, budget_mib: f64) -> Result<Outcome, String> {
    let read = || std::fs::read_to_string(file).map_err(|e| format!("{}: {e}", file.display()));
    let ext = file.extension().and_then(|e| e.to_str()).unwrap_or("");
    let (kind, input) = match ext {
        "yaml" => (Kind::Scene, Input::Scene(read()?)),
        "urdf" => (Kind::Urdf, Input::Urdf(read()?)),
        "calls" => {
            let calls = read()?
                .lines()
                .filter_map(|l| {
                    let (s, h) = l.split_once(' ')?;
                    Some((s.to_string(), unhex(h.trim())?))
                })
                .collect();
            (Kind::Service, Input::Calls(calls))
        }
        _ => return Err(format!("{}: not a fuzz case (.yaml, .urdf or .calls)", file.display())),
    };
    watchdog(Duration::from_secs(60));
    let scratch = std::env::temp_dir().join(format!("fluidrig-fuzz-replay-{}", std::process::id()));
    let mut target = targets::Target::new(kind, budget_mib, &scratch);
    let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| target.drive_file(&input, file)))
        .map_err(|p| panic_message(p.as_ref()))?;
    target.finish();
    r
}
