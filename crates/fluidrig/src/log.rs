//! The node's log: each line to stderr (`fluidrig: ...`, `fluidrig: warning: ...`) and,
//! once the node exists, to `/rosout` (`rcl_interfaces/Log`), both filtered by the
//! level `--ros-args --log-level` sets (default info). Lines said before the node's
//! `/rosout` writer exists (the command line's warnings) are kept, a few, and sent
//! when it comes.
//!
//! Any thread may log; sending to `/rosout` never waits on a subscriber (a best-effort
//! write of a latched, keep-last-1 topic).

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Mutex;

/// Severity, numbered as `rcl_interfaces/Log` numbers it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Debug = 10,
    Info = 20,
    Warn = 30,
    Error = 40,
    Fatal = 50,
}

impl Level {
    /// A `--log-level` value as ROS 2 spells it (any case; `warning` too).
    pub fn parse(s: &str) -> Result<Level, String> {
        // `--log-level NAME:=LEVEL` sets one logger's level: the node's name is the
        // only logger here.
        let level = s.rsplit(":=").next().unwrap_or(s);
        match level.to_ascii_lowercase().as_str() {
            "debug" => Ok(Level::Debug),
            "info" => Ok(Level::Info),
            "warn" | "warning" => Ok(Level::Warn),
            "error" => Ok(Level::Error),
            "fatal" => Ok(Level::Fatal),
            _ => Err(format!("--log-level: expected debug, info, warn, error or fatal, got `{s}`")),
        }
    }

    fn prefix(self) -> &'static str {
        match self {
            Level::Debug => "debug: ",
            Level::Info => "",
            Level::Warn => "warning: ",
            Level::Error => "error: ",
            Level::Fatal => "fatal: ",
        }
    }
}

/// Where lines go besides stderr.
type Sink = Box<dyn Fn(Level, &str) + Send + Sync>;

static LEVEL: AtomicU8 = AtomicU8::new(Level::Info as u8);

/// The sink, or the lines waiting for one (at most [`EARLY`]).
struct Outlet {
    sink: Option<Sink>,
    early: Vec<(Level, String)>,
}

const EARLY: usize = 64;

static OUTLET: Mutex<Outlet> = Mutex::new(Outlet { sink: None, early: Vec::new() });

/// Lines below `level` are dropped from now on.
pub fn set_level(level: Level) {
    LEVEL.store(level as u8, Ordering::Relaxed);
}

/// Whether a line at `level` is said.
pub fn enabled(level: Level) -> bool {
    level as u8 >= LEVEL.load(Ordering::Relaxed)
}

/// Sends every line to `sink` too, from now on (and the lines said before it).
pub fn set_sink(sink: impl Fn(Level, &str) + Send + Sync + 'static) {
    if let Ok(mut o) = OUTLET.lock() {
        for (level, line) in std::mem::take(&mut o.early) {
            sink(level, &line);
        }
        o.sink = Some(Box::new(sink));
    }
}

/// Stops sending lines anywhere but stderr (the node is going away).
pub fn clear_sink() {
    if let Ok(mut o) = OUTLET.lock() {
        o.sink = None;
    }
}

/// Says `line` at `level`: to stderr, and to the sink when there is one.
pub fn say(level: Level, line: &str) {
    if !enabled(level) {
        return;
    }
    eprintln!("fluidrig: {}{line}", level.prefix());
    if let Ok(mut o) = OUTLET.lock() {
        match &o.sink {
            Some(sink) => sink(level, line),
            None if o.early.len() < EARLY => o.early.push((level, line.to_string())),
            None => {}
        }
    }
}

/// `info!("...", args)`: a line at INFO (and so on for the other levels).
#[macro_export]
macro_rules! info {
    ($($t:tt)*) => { $crate::log::say($crate::log::Level::Info, &format!($($t)*)) };
}
#[macro_export]
macro_rules! warn {
    ($($t:tt)*) => { $crate::log::say($crate::log::Level::Warn, &format!($($t)*)) };
}
#[macro_export]
macro_rules! error {
    ($($t:tt)*) => { $crate::log::say($crate::log::Level::Error, &format!($($t)*)) };
}

#[cfg(test)]
mod tests {
    use super::Level;

    #[test]
    fn levels_parse_as_ros_2_spells_them() {
        assert_eq!(Level::parse("WARN"), Ok(Level::Warn));
        assert_eq!(Level::parse("warning"), Ok(Level::Warn));
        assert_eq!(Level::parse("fluidrig:=debug"), Ok(Level::Debug));
        assert!(Level::parse("loud").unwrap_err().contains("loud"));
        assert!(Level::Warn > Level::Info && (Level::Error as u8) == 40);
    }
}
