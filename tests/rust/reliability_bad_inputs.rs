//! Bad model inputs: every bad input tried, what the FMU answers, what the instance is like
//! afterwards, and whether that is what it must answer. The table `docs/bad-inputs.md` is
//! written by this test from the actual answers (rewritten when it differs; do not edit it by
//! hand; `BAD_INPUTS_TABLE=FILE` writes it to FILE instead).
//!
//! Expectations (a row failing its expectation fails the test):
//! * rejected: fmi2Error, an error message "<function>: <reason>", the instance in the Error
//!   state (FMI 2.0.4 sections 3.2.3 and 4.2.4: every fmi2Error leads there, docs/design.md)
//!   and otherwise unchanged (its serialized state byte-identical but for the state-machine
//!   word), the next fmi2DoStep refused, and after fmi2SetFMUstate of a state taken before the
//!   call the next valid call succeeds;
//! * step fails: fmi2Error, the instance in the Error state with its simulation state changed,
//!   fmi2Reset recovers;
//! * NULL: fmi2Instantiate returns NULL (with an error message when there is a logger);
//! * either: no expectation on the status (physically absurd but finite values, documented),
//!   but whatever is answered, the instance can be reset and freed.
#![allow(non_upper_case_globals)]

#[path = "reliability_common.rs"]
mod rcommon;

use integration_tests::fmi2_export::types::*;
use rcommon::{ERROR_STATE_WORD, Lib, Recorder, Slave, callbacks, figure, lib, split_state_word, vr};
use std::ffi::CString;
use std::fmt::Write as _;
use std::ptr::{null, null_mut};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    Instantiated,
    Init,
    StepComplete,
}

impl Phase {
    fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::Init => "InitializationMode",
            Phase::StepComplete => "StepComplete",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Expect {
    Rejected,
    StepFails,
    Either,
    Null,
    Instance,
}

struct Row {
    fmu: String,
    input: String,
    call: String,
    answer: String,
    message: String,
    after: String,
    expect: Expect,
    ok: bool,
}

#[derive(Default)]
struct Table {
    rows: Vec<Row>,
}

/// A fresh instance in `phase` (StepComplete after one 1 ms step).
fn fresh(l: &'static Lib, phase: Phase) -> Slave<'static> {
    let s = Slave::new(l, "bad-input", false);
    let api = &l.api;
    if phase != Phase::Instantiated {
        s.ok(unsafe { (api.fmi2SetupExperiment)(s.c, 0, 0.0, 0.0, 0, 0.0) }, "setup");
        s.ok(unsafe { (api.fmi2EnterInitializationMode)(s.c) }, "enter");
    }
    if phase == Phase::StepComplete {
        s.ok(unsafe { (api.fmi2ExitInitializationMode)(s.c) }, "exit");
        s.ok(s.do_step(0.0, 1e-3), "first step");
    }
    s
}

/// Messages for the table: pointer values (not reproducible) replaced, one line, `|` escaped.
fn clean(m: &str) -> String {
    let mut out = String::new();
    let mut rest = m;
    while let Some(i) = rest.find("0x") {
        out.push_str(&rest[..i]);
        let tail = &rest[i + 2..];
        let n = tail.chars().take_while(|c| c.is_ascii_hexdigit()).count();
        out.push_str(if n >= 3 { "0x…" } else { &rest[i..i + 2 + n] });
        rest = &tail[n..];
    }
    out.push_str(rest);
    let out = out.replace('|', "\\|").replace('\n', " ");
    if out.chars().count() > 260 { format!("{}…", out.chars().take(260).collect::<String>()) } else { out }
}

/// The continuation of a valid master after the call: finish initialization if needed, step.
fn next_valid(s: &Slave, phase: Phase) -> Result<(), String> {
    let api = &s.lib.api;
    let t = if phase == Phase::StepComplete { s.time() } else { 0.0 };
    unsafe {
        if phase == Phase::Instantiated {
            if (api.fmi2SetupExperiment)(s.c, 0, 0.0, 0.0, 0, 0.0) != fmi2OK || (api.fmi2EnterInitializationMode)(s.c) != fmi2OK {
                return Err("setup/enter refused".into());
            }
        }
        if phase != Phase::StepComplete && (api.fmi2ExitInitializationMode)(s.c) != fmi2OK {
            return Err(format!("fmi2ExitInitializationMode: {:?}", s.rec.all().last().map(|r| r.message.clone())));
        }
    }
    match s.do_step(t, 1e-3) {
        fmi2OK => Ok(()),
        st => Err(format!("next fmi2DoStep: {} {:?}", status_name(st), s.rec.all().last().map(|r| r.message.clone()))),
    }
}

impl Table {
    /// A call on an instance in `phase`.
    fn call(&mut self, l: &'static Lib, input: &str, call: &str, phase: Phase, expect: Expect, f: impl FnOnce(&Slave) -> fmi2Status) {
        self.call_after(l, input, call, phase, |_| {}, expect, f)
    }

    /// A call on an instance in `phase` after `prep` (valid calls, not judged).
    #[allow(clippy::too_many_arguments)]
    fn call_after(
        &mut self,
        l: &'static Lib,
        input: &str,
        call: &str,
        phase: Phase,
        prep: impl FnOnce(&Slave),
        expect: Expect,
        f: impl FnOnce(&Slave) -> fmi2Status,
    ) {
        let s = fresh(l, phase);
        prep(&s);
        let before = s.state_bytes();
        let taken = s.get_state();
        let from = s.rec.len();
        let st = f(&s);
        let errs = s.rec.errors_since(from);
        let message = errs.first().map(|m| clean(m)).unwrap_or_else(|| "—".into());
        let logged_ok = st != fmi2Error
            || errs.first().is_some_and(|m| m.len() > 12 && m.starts_with("fmi2") && m.contains("; the instance is now in the Error state"));
        let (after_rest, after_word) = split_state_word(&s.state_bytes());
        let in_error = st == fmi2Error && after_word == ERROR_STATE_WORD && {
            let from2 = s.rec.len();
            s.do_step(0.0, 1e-3) == fmi2Error && s.rec.errors_since(from2).first().is_some_and(|m| m.contains("not allowed in state Error"))
        };
        // rejected: nothing but the state-machine word changed
        let unchanged = in_error && after_rest == split_state_word(&before).0;
        let (after, ok) = if unchanged {
            s.set_state(taken);
            match next_valid(&s, phase) {
                Ok(()) => (
                    "Error state, otherwise unchanged; after fmi2SetFMUstate (the state before) the next valid call succeeds".to_string(),
                    expect == Expect::Rejected || expect == Expect::Either,
                ),
                Err(e) => (format!("Error state, otherwise unchanged, but after fmi2SetFMUstate {e}"), false),
            }
        } else if in_error {
            let r = s.reset();
            (
                format!("Error state (fmi2DoStep refused); fmi2Reset: {}", status_name(r)),
                r == fmi2OK && (expect == Expect::StepFails || expect == Expect::Either),
            )
        } else if st == fmi2OK {
            let n = next_valid(&s, phase);
            let r = s.reset();
            (
                match &n {
                    Ok(()) if phase == Phase::StepComplete => "accepted; the next step succeeds".to_string(),
                    Ok(()) => "accepted; initialization and the next step succeed".to_string(),
                    Err(e) => format!("accepted; then {e}; fmi2Reset: {}", status_name(r)),
                },
                expect == Expect::Either && r == fmi2OK,
            )
        } else {
            (format!("changed the instance without entering Error (status {})", status_name(st)), false)
        };
        self.rows.push(Row {
            fmu: l.name.clone(),
            input: input.to_string(),
            call: format!("{call} in {}", phase.name()),
            answer: status_name(st).to_string(),
            message,
            after,
            expect,
            ok: ok && logged_ok,
        });
    }

    /// An accepted input, then a step: what the step answers.
    fn then_step(&mut self, l: &'static Lib, input: &str, call: &str, expect: Expect, set: impl FnOnce(&Slave) -> fmi2Status) {
        let s = fresh(l, Phase::StepComplete);
        let st = set(&s);
        assert_eq!(st, fmi2OK, "{}: {input}: the set itself must be accepted", l.name);
        // Outputs that became non-finite through the accepted (finite) input: fmi2GetReal must
        // refuse them with fmi2Error naming the variable (issue 10 item 6), never hand them out
        // with fmi2OK.
        let outs: Vec<&integration_tests::vr::Var> =
            integration_tests::vr::variables(&l.name).iter().filter(|v| v.causality == "output" && v.base_type == "Real").collect();
        let (mut refused, mut odd) = (Vec::new(), Vec::new());
        for v in &outs {
            let mut y = [f64::NAN];
            let mut before = s.get_state();
            let from = s.rec.len();
            let st = s.get_reals(&[v.value_reference], &mut y);
            let errs = s.rec.errors_since(from);
            if st == fmi2Error {
                // the refusal put the instance in the Error state (FMI 2.0.4 4.2.4); the step
                // below is judged from the state before it
                s.set_state(before);
            }
            s.free_state(&mut before);
            if st == fmi2OK {
                if !y[0].is_finite() {
                    odd.push(format!("{} = {} (with fmi2OK)", v.name, y[0]));
                }
            } else if st == fmi2Error && errs.first().is_some_and(|m| m.contains(&format!("`{}`", v.name)) && m.contains("not finite")) {
                refused.push(v.name.clone());
            } else {
                odd.push(format!("{}: fmi2GetReal {} without naming it: {errs:?}", v.name, status_name(st)));
            }
        }
        let from = s.rec.len();
        let t = s.time();
        let st = s.do_step(t, 1e-3);
        let errs = s.rec.errors_since(from);
        let broken = st == fmi2Error && errs.first().is_some_and(|m| m.contains("now in the Error state"));
        let r = s.reset();
        let mut after = if st == fmi2OK {
            "the step succeeds".to_string()
        } else if broken {
            format!("Error state; fmi2Reset: {}", status_name(r))
        } else {
            "rejected".to_string()
        };
        if !refused.is_empty() {
            after = format!("fmi2GetReal before the step refuses the non-finite {} (fmi2Error); {after}", refused.join(", "));
        }
        if !odd.is_empty() {
            after = format!("fmi2GetReal before the step gives {}; {after}", odd.join(", "));
        }
        let ok = odd.is_empty() && r == fmi2OK && st != fmi2Discard && match expect {
            Expect::StepFails => broken,
            Expect::Either => true,
            _ => false,
        };
        self.rows.push(Row {
            fmu: l.name.clone(),
            input: input.to_string(),
            call: format!("{call}, then fmi2DoStep in StepComplete"),
            answer: format!("set: fmi2OK, step: {}", status_name(st)),
            message: errs.first().map(|m| clean(m)).unwrap_or_else(|| "—".into()),
            after,
            expect,
            ok,
        });
    }

    /// fmi2Instantiate with some arguments replaced.
    #[allow(clippy::too_many_arguments)]
    fn instantiate(
        &mut self,
        l: &'static Lib,
        input: &str,
        name: Option<&[u8]>,
        kind: fmi2Type,
        guid: Option<&[u8]>,
        res: Option<&[u8]>,
        functions: u8, // 0 normal, 1 NULL struct, 2 NULL logger
        expect: Expect,
    ) {
        let logged_name = match name.map(std::str::from_utf8) {
            Some(Ok(n)) => n.to_string(),
            _ => "(unnamed)".to_string(),
        };
        let rec = Recorder::new(Some(&logged_name));
        let mut cb = callbacks(&rec);
        if functions == 2 {
            cb.logger = None;
        }
        let cs = |b: Option<&[u8]>| b.map(|b| CString::new(b.to_vec()).unwrap());
        let (n, g, r) = (cs(name), cs(guid), cs(res));
        let p = |c: &Option<CString>| c.as_ref().map_or(null(), |c| c.as_ptr());
        let c = unsafe { (l.api.fmi2Instantiate)(p(&n), kind, p(&g), p(&r), if functions == 1 { null() } else { &*cb }, 0, 0) };
        let msgs = rec.all();
        let message = msgs.iter().find(|m| m.status == fmi2Error).map(|m| clean(&m.message)).unwrap_or_else(|| "—".into());
        let (answer, after, ok) = if c.is_null() {
            let logged = functions != 0 || message.starts_with("fmi2Instantiate: ");
            ("NULL".to_string(), "no instance".to_string(), expect == Expect::Null && logged)
        } else {
            let api = &l.api;
            let works = unsafe {
                (api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0) == fmi2OK
                    && (api.fmi2EnterInitializationMode)(c) == fmi2OK
                    && (api.fmi2ExitInitializationMode)(c) == fmi2OK
                    && if kind == fmi2ModelExchange {
                        // Event Mode -> Continuous-Time Mode, then time advances
                        (api.fmi2EnterContinuousTimeMode)(c) == fmi2OK && (api.fmi2SetTime)(c, 1e-3) == fmi2OK
                    } else {
                        (api.fmi2DoStep)(c, 0.0, 1e-3, 1) == fmi2OK
                    }
            };
            unsafe { (api.fmi2FreeInstance)(c) };
            (
                "an instance".to_string(),
                if works { "initializes and steps normally; freed".to_string() } else { "does not work".to_string() },
                expect == Expect::Instance && works,
            )
        };
        let v = rec.take_violations();
        assert!(v.is_empty(), "{input}: logger contract: {v:?}");
        self.rows.push(Row {
            fmu: l.name.clone(),
            input: input.to_string(),
            call: "fmi2Instantiate".into(),
            answer,
            message,
            after,
            expect,
            ok,
        });
    }

    fn markdown(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "# Bad inputs and what the FMUs answer\n\n\
             Generated by `cargo test --release -p integration-tests --test reliability_bad_inputs`\n\
             (tests/rust/reliability_bad_inputs.rs) from the answers of the packaged FMUs in `dist/`;\n\
             do not edit by hand. Every row is checked against its expectation: **rejected** = `fmi2Error`,\n\
             an error message `<function>: <reason>`, the instance in the Error state (every `fmi2Error`\n\
             leads there, FMI 2.0.4 sections 3.2.3 and 4.2.4; docs/design.md) and otherwise byte-identical,\n\
             `fmi2DoStep` refused, and after `fmi2SetFMUstate` of the state before the call the next valid\n\
             call succeeds; **step fails** = `fmi2Error`, the Error state with the simulation state changed,\n\
             `fmi2Reset` recovers;\n\
             **NULL** / **instance** = what `fmi2Instantiate` must return; **either** = a finite but absurd\n\
             value whose answer is documented here, not prescribed (the instance must still reset and\n\
             free). See docs/reliability.md for the rest of the reliability tests.\n\n\
             {} rows, {} FMU answers as expected.\n",
            self.rows.len(),
            self.rows.iter().filter(|r| r.ok).count()
        );
        let _ = writeln!(s, "| # | FMU | bad input | call (state) | answer | message logged | afterwards | expected |");
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for (i, r) in self.rows.iter().enumerate() {
            let exp = match r.expect {
                Expect::Rejected => "rejected",
                Expect::StepFails => "step fails",
                Expect::Either => "either",
                Expect::Null => "NULL",
                Expect::Instance => "instance",
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {}{} |",
                i + 1,
                r.fmu,
                r.input.replace('|', "\\|"),
                r.call,
                r.answer,
                r.message,
                r.after,
                exp,
                if r.ok { "" } else { " **NOT MET**" }
            );
        }
        s
    }
}

fn fmt_value(x: f64) -> String {
    if x.is_nan() { "NaN".into() } else { format!("{x:e}") }
}

/// (name, vr, min, max, exclusive lower bound 0) of every Real parameter; (name, vr, min, max)
/// of every Integer parameter, from the packaged modelDescription.xml.
fn parameters(md: &str) -> (Vec<(String, u32, Option<f64>, Option<f64>, bool)>, Vec<(String, u32, i32, i32)>) {
    let mut reals = Vec::new();
    let mut ints = Vec::new();
    for chunk in md.split("<ScalarVariable ").skip(1) {
        let body = &chunk[..chunk.find("</ScalarVariable>").unwrap_or(chunk.len())];
        let head = format!("<x {}>", &body[..body.find('>').unwrap()]);
        let attr = |a: &str| integration_tests::xml_attr(&head, "x", a);
        if attr("causality").as_deref() != Some("parameter") {
            continue;
        }
        let name = attr("name").unwrap();
        let vr: u32 = attr("valueReference").unwrap().parse().unwrap();
        let tag = |t: &str| body.find(&format!("<{t}")).map(|i| body[i..].split('>').next().unwrap().to_string() + ">");
        if let Some(t) = tag("Real") {
            let min = integration_tests::xml_attr(&t, "Real", "min").and_then(|v| v.parse().ok());
            let max = integration_tests::xml_attr(&t, "Real", "max").and_then(|v| v.parse().ok());
            let excl = attr("description").is_some_and(|d| d.contains("(&gt; 0)") || d.contains("(> 0)"));
            reals.push((name, vr, min, max, excl));
        } else if let Some(t) = tag("Integer") {
            let min = integration_tests::xml_attr(&t, "Integer", "min").and_then(|v| v.parse().ok()).unwrap_or(i32::MIN);
            let max = integration_tests::xml_attr(&t, "Integer", "max").and_then(|v| v.parse().ok()).unwrap_or(i32::MAX);
            ints.push((name, vr, min, max));
        }
    }
    (reals, ints)
}

fn set_real(s: &Slave, vr: u32, x: f64) -> fmi2Status {
    s.set_reals(&[vr], &[x])
}

#[test]
fn every_bad_input_is_answered_as_documented() {
    let mut t = Table::default();
    // every FMU of fmus.txt; `other` (the next row) provides the foreign GUID and bytes
    let names = integration_tests::fmu_names();
    for (k, &name) in names.iter().enumerate() {
        let l = lib(name);
        let other = lib(names[(k + 1) % names.len()]);
        let (reals, ints) = parameters(&l.model_description);
        assert!(!reals.is_empty());
        // --- parameters out of range, non-finite, absurd --------------------------------
        for (p, vr, min, max, excl) in &reals {
            let mut bad: Vec<(f64, Expect)> = vec![(f64::NAN, Expect::Rejected), (f64::INFINITY, Expect::Rejected), (f64::NEG_INFINITY, Expect::Rejected)];
            if *excl {
                bad.push((0.0, Expect::Rejected));
                bad.push((-1.0, Expect::Rejected));
            }
            if let Some(m) = min {
                bad.push((m - 1.0, Expect::Rejected));
                bad.push((m - 1e-9, Expect::Rejected));
            }
            if let Some(m) = max {
                bad.push((m + 0.5, Expect::Rejected));
            }
            if max.is_none() {
                bad.push((1e308, Expect::Either));
            }
            if *excl || min == &Some(0.0) {
                bad.push((5e-324, Expect::Either));
            }
            for (x, e) in bad {
                for phase in [Phase::Init, Phase::Instantiated] {
                    if phase == Phase::Instantiated && e == Expect::Either {
                        continue;
                    }
                    t.call(l, &format!("parameter `{p}` = {}", fmt_value(x)), "fmi2SetReal", phase, e, |s| set_real(s, *vr, x));
                }
            }
            // Fixed parameters cannot change after initialization (even to a valid value).
            let start = integration_tests::xml_start(&l.model_description, p).unwrap_or(1.0);
            t.call(l, &format!("parameter `{p}` = {} (its start value) after initialization", fmt_value(start)), "fmi2SetReal", Phase::StepComplete, Expect::Rejected, |s| {
                set_real(s, *vr, start)
            });
        }
        for (p, vr, min, max) in &ints {
            for x in [min.saturating_sub(1), max.saturating_add(1), i32::MIN, i32::MAX] {
                if (*min..=*max).contains(&x) {
                    continue;
                }
                t.call(l, &format!("parameter `{p}` = {x}"), "fmi2SetInteger", Phase::Init, Expect::Rejected, |s| unsafe {
                    (s.lib.api.fmi2SetInteger)(s.c, vr, 1, &x)
                });
            }
        }
        // --- inputs -------------------------------------------------------------------
        let inputs: Vec<(String, u32)> =
            integration_tests::vr::variables(name).iter().filter(|v| v.causality == "input").map(|v| (v.name.clone(), v.value_reference)).collect();
        for (i, vr) in &inputs {
            for x in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                t.call(l, &format!("input `{i}` = {}", fmt_value(x)), "fmi2SetReal", Phase::StepComplete, Expect::Rejected, |s| set_real(s, *vr, x));
            }
            for x in [1e200, f64::MAX] {
                t.then_step(l, &format!("input `{i}` = {x:e}"), "fmi2SetReal", Expect::Either, |s| set_real(s, *vr, x));
            }
        }
        let out = integration_tests::vr::variables(name).iter().find(|v| v.causality == "output").unwrap();
        t.call(l, &format!("output `{}` = 1", out.name), "fmi2SetReal", Phase::StepComplete, Expect::Rejected, |s| set_real(s, out.value_reference, 1.0));
        // --- unknown value references and wrong types ----------------------------------
        let n = integration_tests::vr::count(name) as u32;
        for bad in [n, u32::MAX] {
            t.call(l, &format!("unknown value reference {bad}"), "fmi2GetReal", Phase::StepComplete, Expect::Rejected, |s| {
                let mut y = [0.0];
                s.get_reals(&[bad], &mut y)
            });
            t.call(l, &format!("unknown value reference {bad}"), "fmi2SetReal", Phase::StepComplete, Expect::Rejected, |s| set_real(s, bad, 1.0));
            t.call(l, &format!("unknown value reference {bad}"), "fmi2GetInteger", Phase::StepComplete, Expect::Rejected, |s| unsafe {
                let mut y = 0;
                (s.lib.api.fmi2GetInteger)(s.c, &bad, 1, &mut y)
            });
            t.call(l, &format!("unknown value reference {bad}"), "fmi2SetBoolean", Phase::StepComplete, Expect::Rejected, |s| unsafe {
                (s.lib.api.fmi2SetBoolean)(s.c, &bad, 1, &1)
            });
            t.call(l, &format!("unknown value reference {bad}"), "fmi2GetString", Phase::StepComplete, Expect::Rejected, |s| unsafe {
                let mut y = null();
                (s.lib.api.fmi2GetString)(s.c, &bad, 1, &mut y)
            });
        }
        // a Real variable the next calls misuse: the first input, or for an FMU without
        // inputs (the road) the first Real output
        let (real_name, real_vr) = inputs.first().cloned().unwrap_or_else(|| {
            let v = integration_tests::vr::variables(name).iter().find(|v| v.causality == "output" && v.base_type == "Real").expect("a Real output");
            (v.name.clone(), v.value_reference)
        });
        t.call(l, &format!("Real `{real_name}` read as Integer"), "fmi2GetInteger", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            let mut y = 0;
            (s.lib.api.fmi2GetInteger)(s.c, &real_vr, 1, &mut y)
        });
        if let Some((p, vr, _, _)) = ints.first() {
            t.call(l, &format!("Integer `{p}` set as Real"), "fmi2SetReal", Phase::Init, Expect::Rejected, |s| set_real(s, *vr, 1.0));
        }
        t.call(l, "NULL value array with nvr = 1", "fmi2SetReal", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            (s.lib.api.fmi2SetReal)(s.c, &real_vr, 1, null())
        });
        // --- fmi2Instantiate -------------------------------------------------------------
        let guid = l.guid.as_bytes();
        let res = l.resource_uri.as_bytes();
        let nm: &[u8] = b"bad-instantiate";
        t.instantiate(l, "fmuGUID of the other FMU", Some(nm), fmi2CoSimulation, Some(other.guid.as_bytes()), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuGUID garbage", Some(nm), fmi2CoSimulation, Some(b"{not-a-guid}"), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuGUID empty", Some(nm), fmi2CoSimulation, Some(b""), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuGUID NULL", Some(nm), fmi2CoSimulation, None, Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuGUID of this FMU, last character cut", Some(nm), fmi2CoSimulation, Some(&guid[..guid.len() - 1]), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuType fmi2ModelExchange (0)", Some(nm), fmi2ModelExchange, Some(guid), Some(res), 0, Expect::Instance);
        t.instantiate(l, "fmuType 2", Some(nm), 2, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuType 0xFFFFFFFF", Some(nm), u32::MAX, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "fmuResourceLocation NULL", Some(nm), fmi2CoSimulation, Some(guid), None, 0, Expect::Instance);
        t.instantiate(l, "fmuResourceLocation empty", Some(nm), fmi2CoSimulation, Some(guid), Some(b""), 0, Expect::Instance);
        t.instantiate(l, "fmuResourceLocation of a nonexistent directory", Some(nm), fmi2CoSimulation, Some(guid), Some(b"file:///nonexistent/resources"), 0, Expect::Instance);
        t.instantiate(l, "fmuResourceLocation not a URI", Some(nm), fmi2CoSimulation, Some(guid), Some(b"C:\\no such\\place %s"), 0, Expect::Instance);
        t.instantiate(l, "fmuResourceLocation not UTF-8", Some(nm), fmi2CoSimulation, Some(guid), Some(&[0x66, 0xff, 0xfe]), 0, Expect::Instance);
        t.instantiate(l, "instanceName NULL", None, fmi2CoSimulation, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "instanceName not UTF-8", Some(&[0x61, 0xff]), fmi2CoSimulation, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "instanceName empty", Some(b""), fmi2CoSimulation, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "instanceName of blanks and a tab", Some(b"  \t "), fmi2CoSimulation, Some(guid), Some(res), 0, Expect::Null);
        t.instantiate(l, "functions NULL", Some(nm), fmi2CoSimulation, Some(guid), Some(res), 1, Expect::Null);
        t.instantiate(l, "functions->logger NULL", Some(nm), fmi2CoSimulation, Some(guid), Some(res), 2, Expect::Instance);
        // --- experiment, steps ----------------------------------------------------------------
        let setup = |tol_def: i32, tol: f64, start: f64, stop_def: i32, stop: f64| {
            move |s: &Slave| unsafe { (s.lib.api.fmi2SetupExperiment)(s.c, tol_def, tol, start, stop_def, stop) }
        };
        t.call(l, "startTime NaN", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(0, 0.0, f64::NAN, 0, 0.0));
        t.call(l, "startTime inf", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(0, 0.0, f64::INFINITY, 0, 0.0));
        t.call(l, "stopTime 1 < startTime 2", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(0, 0.0, 2.0, 1, 1.0));
        t.call(l, "stopTime NaN", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(0, 0.0, 0.0, 1, f64::NAN));
        t.call(l, "tolerance 0", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(1, 0.0, 0.0, 0, 0.0));
        t.call(l, "tolerance -1", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(1, -1.0, 0.0, 0, 0.0));
        t.call(l, "tolerance NaN", "fmi2SetupExperiment", Phase::Instantiated, Expect::Rejected, setup(1, f64::NAN, 0.0, 0, 0.0));
        for (what, cur, h) in [
            ("communicationStepSize 0", 1e-3, 0.0),
            ("communicationStepSize -1e-3", 1e-3, -1e-3),
            ("communicationStepSize NaN", 1e-3, f64::NAN),
            ("communicationStepSize inf", 1e-3, f64::INFINITY),
            ("currentCommunicationPoint 1 s ahead of the FMU", 1.001, 1e-3),
            ("currentCommunicationPoint 1 ms behind the FMU (a roll-back)", 0.0, 1e-3),
            ("currentCommunicationPoint NaN", f64::NAN, 1e-3),
        ] {
            t.call(l, what, "fmi2DoStep", Phase::StepComplete, Expect::Rejected, move |s| s.do_step(cur, h));
        }
        t.call(l, "communicationStepSize 5e-324 (the smallest double)", "fmi2DoStep", Phase::StepComplete, Expect::Either, |s| s.do_step(1e-3, 5e-324));
        t.call(l, "communicationStepSize 1e308", "fmi2DoStep", Phase::StepComplete, Expect::Either, |s| s.do_step(1e-3, 1e308));
        if name == "mr_damper" {
            // (the quarter car cannot step by 1e308: its state overflows first)
            t.call_after(
                l,
                "at t = 1e308, a step of 1e308 (its end overflows to inf; finding F1)",
                "fmi2DoStep",
                Phase::StepComplete,
                |s| s.ok(s.do_step(1e-3, 1e308), "a step to t = 1e308"),
                Expect::Rejected,
                |s| s.do_step(1e308, 1e308),
            );
        }
        t.call(l, "fmi2DoStep in Instantiated", "fmi2DoStep", Phase::Instantiated, Expect::Rejected, |s| s.do_step(0.0, 1e-3));
        t.call(l, "fmi2Terminate in InitializationMode", "fmi2Terminate", Phase::Init, Expect::Rejected, |s| s.terminate());
        // --- logging, derivatives, status, FMU states ----------------------------------------
        t.call(l, "unknown log category", "fmi2SetDebugLogging", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            let c = [c"logNoSuchCategory".as_ptr()];
            (s.lib.api.fmi2SetDebugLogging)(s.c, 1, 1, c.as_ptr())
        });
        t.call(l, "NULL category array with nCategories = 2", "fmi2SetDebugLogging", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            (s.lib.api.fmi2SetDebugLogging)(s.c, 1, 2, null())
        });
        for (what, order, x) in [("derivative order 0", 0, 1.0), ("derivative order 2", 2, 1.0), ("derivative value NaN", 1, f64::NAN)] {
            t.call(l, &format!("{what} of `{real_name}`"), "fmi2SetRealInputDerivatives", Phase::StepComplete, Expect::Rejected, move |s| unsafe {
                (s.lib.api.fmi2SetRealInputDerivatives)(s.c, &real_vr, 1, &order, &x)
            });
        }
        t.call(l, "NULL value pointer", "fmi2GetRealStatus", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            (s.lib.api.fmi2GetRealStatus)(s.c, fmi2LastSuccessfulTime, null_mut())
        });
        t.call(l, "a pointer that is no FMU state", "fmi2SetFMUstate", Phase::StepComplete, Expect::Rejected, |s| unsafe {
            (s.lib.api.fmi2SetFMUstate)(s.c, 0x1000 as fmi2FMUstate)
        });
        t.call(l, "NULL FMU state", "fmi2SetFMUstate", Phase::StepComplete, Expect::Rejected, |s| unsafe { (s.lib.api.fmi2SetFMUstate)(s.c, null_mut()) });
        let foreign = other_state(other);
        t.call(l, &format!("a serialized state of {}", other.name), "fmi2DeSerializeFMUstate", Phase::StepComplete, Expect::Rejected, |s| {
            let mut st = null_mut();
            s.deserialize(&foreign, &mut st)
        });
        let own = fresh(l, Phase::StepComplete).state_bytes();
        t.call(l, "a serialized state cut by one byte", "fmi2DeSerializeFMUstate", Phase::StepComplete, Expect::Rejected, |s| {
            let mut st = null_mut();
            s.deserialize(&own[..own.len() - 1], &mut st)
        });
        let mut flipped = own.clone();
        flipped[own.len() / 2] ^= 4;
        t.call(l, "a serialized state with one bit flipped", "fmi2DeSerializeFMUstate", Phase::StepComplete, Expect::Rejected, |s| {
            let mut st = null_mut();
            s.deserialize(&flipped, &mut st)
        });
        // this build writes version 2; version 1 (Co-Simulation only, before Model Exchange)
        // and a future version 3 are refused
        assert_eq!(own[8], 2, "{}: the format version this build writes", l.name);
        for version in [1u8, 3] {
            let mut other = own.clone();
            other[8] = version;
            t.call(l, &format!("a serialized state of format version {version}"), "fmi2DeSerializeFMUstate", Phase::StepComplete, Expect::Rejected, |s| {
                let mut st = null_mut();
                s.deserialize(&other, &mut st)
            });
        }
        t.call(l, "buffer one byte smaller than fmi2SerializedFMUstateSize", "fmi2SerializeFMUstate", Phase::StepComplete, Expect::Rejected, |s| {
            let st = s.get_state();
            let n = s.serialize(st).len();
            let mut b = vec![0u8; n];
            unsafe { (s.lib.api.fmi2SerializeFMUstate)(s.c, st, b.as_mut_ptr() as *mut fmi2Byte, n - 1) }
        });
    }
    // --- absurd parameters that make a step fail -------------------------------------------
    let car = lib("quarter_car");
    for (p, x) in [("m_b", 1e-300), ("k_t", 1e308)] {
        let vr = vr("quarter_car", p);
        t.call(car, &format!("parameter `{p}` = {x:e}, then initialize and step"), "fmi2SetReal + fmi2ExitInitializationMode + fmi2DoStep", Phase::Init, Expect::Either, |s| {
            let a = set_real(s, vr, x);
            if a != fmi2OK {
                return a;
            }
            let a = unsafe { (s.lib.api.fmi2ExitInitializationMode)(s.c) };
            if a != fmi2OK {
                return a;
            }
            s.do_step(0.0, 1e-3)
        });
    }
    let md = t.markdown();
    // BAD_INPUTS_TABLE=FILE: write the table there instead (the Windows build of this test
    // under Wine, tests/python/test_win64.py, which compares it with docs/bad-inputs.md).
    let path = match std::env::var_os("BAD_INPUTS_TABLE") {
        Some(f) if !f.is_empty() => std::path::PathBuf::from(f),
        _ => integration_tests::repo_root().join("docs").join("bad-inputs.md"),
    };
    if std::fs::read_to_string(&path).ok().as_deref() != Some(md.as_str()) {
        std::fs::write(&path, &md).unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
        figure(&format!("bad inputs: {} rewritten", path.display()));
    }
    let failed: Vec<String> =
        t.rows.iter().filter(|r| !r.ok).map(|r| format!("{}: {} / {}: {} ({}), {}", r.fmu, r.input, r.call, r.answer, r.message, r.after)).collect();
    figure(&format!("bad inputs: {} tried, {} answered as expected (table: docs/bad-inputs.md)", t.rows.len(), t.rows.len() - failed.len()));
    assert!(failed.is_empty(), "bad inputs not answered as expected:\n{}", failed.join("\n"));
}

fn other_state(l: &'static Lib) -> Vec<u8> {
    fresh(l, Phase::StepComplete).state_bytes()
}

/// Finding F1 (docs/reliability.md, fixed): a step whose end `currentCommunicationPoint +
/// communicationStepSize` overflows to infinity was accepted (fmi2OK, time = inf); afterwards
/// the communication-point check was void (any point accepted: the tolerance is infinite) and
/// a state taken then could not be deserialized.
#[test]
fn f1_a_step_to_a_non_finite_time_is_rejected() {
    let s = fresh(lib("mr_damper"), Phase::StepComplete);
    s.ok(s.do_step(1e-3, 1e308), "a step to t = 1e308 (finite)");
    let st = s.do_step(1e308, 1e308);
    assert_eq!(st, fmi2Error, "fmi2DoStep(1e308, 1e308) (end time inf) returned {}; the FMU's time is now {}", status_name(st), s.time());
}
