//! A `log::Log` that records every message in memory, so tests can assert on the FMU's log
//! text. FMU messages reach the `log` crate through `fmi_sys`'s C logger
//! (`callback_logger_handler`, used by the `fmi` crate and by [`crate::raw`]) with the instance
//! name as target and the level from the `fmi2Status` (Error/Fatal -> Error, Warning -> Warn,
//! OK -> Info, Discard -> Trace).
//!
//! Set `FMU_TEST_ECHO_LOG=1` to also print every message to stderr.

use log::{Level, LevelFilter, Log, Metadata, Record};
use std::sync::{Mutex, Once};

#[derive(Clone, Debug)]
pub struct Captured {
    pub target: String,
    pub level: Level,
    pub message: String,
}

static LOGS: Mutex<Vec<Captured>> = Mutex::new(Vec::new());

struct Capture {
    echo: bool,
}

impl Log for Capture {
    fn enabled(&self, _: &Metadata) -> bool {
        true
    }
    fn log(&self, record: &Record) {
        let c = Captured { target: record.target().to_string(), level: record.level(), message: record.args().to_string() };
        if self.echo {
            eprintln!("[{} {}] {}", c.level, c.target, c.message);
        }
        LOGS.lock().unwrap_or_else(|e| e.into_inner()).push(c);
    }
    fn flush(&self) {}
}

/// Install the capture (idempotent). Every helper that creates an instance calls it.
pub fn install() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let echo = std::env::var_os("FMU_TEST_ECHO_LOG").is_some_and(|v| v != "0");
        let logger: &'static Capture = Box::leak(Box::new(Capture { echo }));
        log::set_logger(logger).expect("another logger is already installed in this test binary");
        log::set_max_level(LevelFilter::Trace);
    });
}

/// Every message logged so far with `target` (an instance name), in order.
pub fn messages_for(target: &str) -> Vec<Captured> {
    LOGS.lock().unwrap_or_else(|e| e.into_inner()).iter().filter(|c| c.target == target).cloned().collect()
}

/// `true` when `needle` occurs in `haystack` as a whole token: case-insensitive, and the
/// characters around it are not identifier/number characters (so `k` does not match inside
/// `k_t`, and `2` does not match inside `12`).
pub fn mentions(haystack: &str, needle: &str) -> bool {
    let h = haystack.to_lowercase();
    let n = needle.to_lowercase();
    if n.is_empty() {
        return true;
    }
    let word = |c: char| c.is_alphanumeric() || c == '_' || c == '.';
    let mut from = 0;
    while let Some(i) = h[from..].find(&n) {
        let s = from + i;
        let e = s + n.len();
        let before_ok = h[..s].chars().next_back().is_none_or(|c| !word(c) || !n.starts_with(word));
        let after_ok = h[e..].chars().next().is_none_or(|c| !word(c) || !n.ends_with(word));
        if before_ok && after_ok {
            return true;
        }
        from = s + h[s..].chars().next().map_or(1, char::len_utf8);
    }
    false
}

/// Render messages for an assertion failure.
pub fn render(msgs: &[Captured]) -> String {
    if msgs.is_empty() {
        return "    (no message)".into();
    }
    msgs.iter().map(|c| format!("    [{}] {}", c.level, c.message)).collect::<Vec<_>>().join("\n")
}

#[cfg(test)]
mod tests {
    use super::mentions;
    #[test]
    fn token_matching() {
        assert!(mentions("variable `k` (vr 13)", "k"));
        assert!(!mentions("variable `k_t` (vr 14)", "k"));
        assert!(mentions("value -1 rejected", "-1"));
        assert!(!mentions("value -12 rejected", "-1"));
        assert!(!mentions("vr 12", "2"));
        assert!(mentions("value NaN is not finite", "nan"));
        assert!(mentions("value inf is", "inf"));
        assert!(!mentions("information", "inf"));
        assert!(mentions("fmi2SetReal: x", "fmi2SetReal"));
        assert!(mentions("= 0.5 but", "0.5"));
        assert!(!mentions("= 0.55 but", "0.5"));
    }
}
