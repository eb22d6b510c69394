//! `fmu-master`: a fast fixed-step FMI 2.0 Co-Simulation master in Rust, and the benchmark
//! helpers of `docs/performance.md`.
//!
//! * [`md`]: the parts of `modelDescription.xml` a master needs;
//! * [`fmu`]: loading a `.fmu` with `libloading`, one instance = [`fmu::Slave`];
//! * [`system`]: components + connections, the Jacobi master (zero-order hold or first-order
//!   input extrapolation with the FMUs' output derivatives), CSV output;
//! * [`ssp`]: reading an SSP 1.0 archive into a system;
//! * [`bench`]: timing and memory helpers shared by the benches and `scripts/bench`.

pub mod bench;
pub mod fmu;
pub mod md;
pub mod ssp;
pub mod system;

/// Errors are messages that say what failed and where.
#[derive(Debug, Clone)]
pub struct Error(pub String);

impl std::fmt::Display for Error {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}
impl std::error::Error for Error {}

pub fn err(msg: impl Into<String>) -> Error {
    Error(msg.into())
}

/// A `log` logger printing the FMUs' messages (target = instance name) to stderr: warnings and
/// errors always, everything with `verbose`.
pub struct StderrLog {
    pub verbose: bool,
}

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        self.verbose || m.level() <= log::Level::Warn
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            eprintln!("[{}] {}: {}", r.target(), r.level(), r.args());
        }
    }
    fn flush(&self) {}
}

/// Install [`StderrLog`] (once per process; later calls are ignored).
pub fn init_logging(verbose: bool) {
    static LOG: std::sync::OnceLock<StderrLog> = std::sync::OnceLock::new();
    let l = LOG.get_or_init(|| StderrLog { verbose });
    if log::set_logger(l).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}
