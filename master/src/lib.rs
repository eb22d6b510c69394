//! `fmu-master`: a fast fixed-step FMI 2.0 Co-Simulation master in Rust, and the benchmark
//! helpers of `docs/performance.md`.
//!
//! * [`md`]: the parts of `modelDescription.xml` a master needs;
//! * [`fmu`]: loading a `.fmu` with `libloading`, one instance = [`fmu::Slave`];
//! * [`system`]: components + connections, the Jacobi master (zero-order hold or first-order
//!   input extrapolation with the FMUs' output derivatives), CSV output;
//! * [`ssp`]: reading an SSP 1.0 archive into a system;
//! * [`ssv`]: SSP 1.0 parameter value files (`.ssv`), read strictly and checked against the
//!   modelDescriptions;
//! * [`metrics`]: the sweep metrics computed from a recorded trajectory (`--metric`), and the
//!   check for non-finite values;
//! * [`bench`]: timing and memory helpers shared by the benches and `scripts/bench`.

pub mod bench;
pub mod fmu;
pub mod md;
pub mod metrics;
pub mod ssp;
pub mod ssv;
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
            stderr_line(&format!("[{}] {}: {}", r.target(), r.level(), r.args()));
        }
    }
    fn flush(&self) {}
}

static CAPTURE: std::sync::Mutex<Option<String>> = std::sync::Mutex::new(None);

/// A line for stderr: printed, or kept while [`capture_stderr`] is on (`fmu-master batch`
/// returns a run's lines with its result: the text a `simulate` process would have printed).
pub fn stderr_line(line: &str) {
    let mut c = CAPTURE.lock().unwrap_or_else(|p| p.into_inner());
    match c.as_mut() {
        Some(buf) => {
            buf.push_str(line);
            buf.push('\n');
        }
        None => eprintln!("{line}"),
    }
}

/// Start keeping [`stderr_line`]s (`true`) or stop (`false`); returns the lines kept since the
/// last call.
pub fn capture_stderr(on: bool) -> String {
    let mut c = CAPTURE.lock().unwrap_or_else(|p| p.into_inner());
    let kept = c.take().unwrap_or_default();
    if on {
        *c = Some(String::new());
    }
    kept
}

/// Install [`StderrLog`] (once per process; later calls are ignored).
pub fn init_logging(verbose: bool) {
    static LOG: std::sync::OnceLock<StderrLog> = std::sync::OnceLock::new();
    let l = LOG.get_or_init(|| StderrLog { verbose });
    if log::set_logger(l).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}
