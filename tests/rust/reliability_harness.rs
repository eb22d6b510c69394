//! The call-sequence fuzzer's model: a [`Sequence`] of FMI 2.0 calls with hostile arguments,
//! the proptest strategies that generate them, and [`Harness`], which executes a sequence
//! against one FMU through the raw C API and checks, after every call:
//!
//! 1. the process is alive (no crash) and no panic was caught by the FMU's guard (a caught
//!    panic is logged as "internal error (panic: ...)" and counts as a failure here);
//! 2. the status is one this function may return (never fmi2Pending or fmi2Fatal; fmi2Discard
//!    only from the status functions) and it is the one the call must give: a call in a state
//!    the FMI 2.0 state machine does not allow (the specification's table, written out again
//!    here independently of fmi2-export/src/state.rs) returns fmi2Error and logs
//!    "<function>: not allowed in state <the state this oracle tracks>"; arguments that can be
//!    judged without the physics (NULL arrays, unknown value references, wrong types,
//!    non-finite values, invalid step sizes and communication points, FMU-state pointers the
//!    instance did not create, corrupted state bytes) must be rejected, valid ones accepted;
//! 3. every fmi2Error is logged at error level, under `logStatusError`, as
//!    "<function>: <reason>", and every call of the logger has the documented shape (`"%s"`,
//!    declared category, the instance's name); a call that returns OK logs no error;
//! 4. a rejected call leaves the instance unchanged: its whole simulation state (read as the
//!    serialized bytes of a probe FMU state before and after) is byte-identical; so do all
//!    query functions, whatever they return; output buffers are written completely on OK and
//!    not at all on error, and serialization never writes past the given size;
//! 5. a failed step puts the instance in the Error state, after which only the functions the
//!    specification allows in Error work, and fmi2Reset / fmi2SetFMUstate recover;
//! 6. at the end every live instance still works: fmi2Reset, initialization and a step
//!    succeed, then fmi2FreeInstance.
//!
//! Model Exchange instances (fmuType 0) go through the same checks with the ME state machine
//! (EventMode, ContinuousTimeMode), the ME functions (event iteration, time, continuous states,
//! derivatives, event indicators, nominals, with wrong lengths, NULL and non-finite
//! arguments) and an explicit-Euler integration macro; a function of the other interface must
//! be refused naming the interface. Every value handed out with fmi2OK must be finite; a
//! non-finite result must be an fmi2Error saying "not finite".
//!
//! Things that are suspicious but not a crash (a non-finite output returned with fmi2OK, see
//! [`Stats::findings`]) are counted and reported instead of failing.
#![allow(dead_code, non_upper_case_globals)]

use super::rcommon::{Lib, Recorder, SplitMix, callbacks, split_state_word};
use integration_tests::fmi2_export::types::*;
use proptest::prelude::*;
use proptest::strategy::Union;
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::collections::{BTreeMap, BTreeSet};
use std::ffi::CString;
use std::fmt;
use std::ptr::null_mut;

// --------------------------------------------------------------------------------------------
// The call language
// --------------------------------------------------------------------------------------------

/// An `f64` written as text in the corpus (`"nan"`, `"inf"`, `"-0.0"`, `"1e-300"`: exact).
#[derive(Clone, Copy, PartialEq)]
pub struct F(pub f64);

impl fmt::Debug for F {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&f64_text(self.0))
    }
}
fn f64_text(x: f64) -> String {
    if x.is_nan() {
        "nan".into()
    } else if x == f64::INFINITY {
        "inf".into()
    } else if x == f64::NEG_INFINITY {
        "-inf".into()
    } else {
        format!("{x:?}")
    }
}
impl Serialize for F {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(&f64_text(self.0))
    }
}
impl<'de> Deserialize<'de> for F {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<F, D::Error> {
        let s = String::deserialize(d)?;
        match s.as_str() {
            "nan" => Ok(F(f64::NAN)),
            "inf" => Ok(F(f64::INFINITY)),
            "-inf" => Ok(F(f64::NEG_INFINITY)),
            t => t.parse().map(F).map_err(serde::de::Error::custom),
        }
    }
}

/// NULL pointers passed with a non-zero length.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Null {
    No,
    Vr,
    Values,
    Both,
}
impl Null {
    fn vr(self) -> bool {
        matches!(self, Null::Vr | Null::Both)
    }
    fn values(self) -> bool {
        matches!(self, Null::Values | Null::Both)
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum NameArg {
    Ok,
    Null,
    Empty,
    NonUtf8,
    Percent,
    /// Blanks and a tab: no character that is not a white space (refused, FMI 2.0.4 2.1.5).
    Blank,
}
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum GuidArg {
    Ok,
    Null,
    Empty,
    OtherFmu,
    Garbage,
    Upper,
    Truncated,
}
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum ResArg {
    Ok,
    Null,
    Empty,
    Nonexistent,
    NotUri,
    NonUtf8,
}
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CbArg {
    Ok,
    Null,
    NoLogger,
}
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum CatArg {
    Known(u8),
    Unknown,
    Null,
    NonUtf8,
}
/// `currentCommunicationPoint`: the FMU's time, the time moved by `r * max(1, |t|)`, or any.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum TimeArg {
    Now,
    Rel(F),
    Abs(F),
}
/// The `FMUstate*` slot of fmi2GetFMUstate / fmi2DeSerializeFMUstate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum IntoArg {
    /// `*slot == NULL`: a new state.
    New,
    /// `*slot` = one of this instance's states: overwritten in place.
    Own(u8),
    /// `*slot` = a state of the other instance.
    Foreign,
    /// `*slot` = a pointer no instance created.
    Garbage,
    /// `slot == NULL`.
    NullPtr,
}
/// An `fmi2FMUstate` argument.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum StateRef {
    Own(u8),
    /// A state of the other instance.
    Other(u8),
    /// A state this instance created and freed.
    Freed(u8),
    Null,
    Garbage,
}
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum SizeArg {
    Exact,
    Larger(u8),
    Smaller(u8),
    Zero,
}
/// The bytes given to fmi2DeSerializeFMUstate: valid ones from the pool (states this FMU
/// serialized in this sequence, plus a seed), or corrupted ones.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Bytes {
    Pool(u8),
    Truncate { src: u8, keep: u16 },
    Flip { src: u8, pos: u16, bit: u8 },
    Mutate { src: u8, seed: u64, n: u8 },
    OtherFmu,
    Garbage { len: u16, seed: u64 },
    Empty,
    NullWithLen(u16),
}

/// One operation of a sequence. `s` is the instance slot (0 or 1). Macro operations (`Init`,
/// `Steps`) are several valid calls, each checked like any other.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "op")]
pub enum Call {
    Instantiate { s: u8, name: NameArg, kind: u32, guid: GuidArg, res: ResArg, cb: CbArg, visible: bool, logging: bool },
    FreeInstance { s: u8 },
    SetDebugLogging { s: u8, on: bool, cats: Vec<CatArg>, null_array: bool },
    Setup { s: u8, tol_defined: bool, tol: F, start: F, stop_defined: bool, stop: F },
    Enter { s: u8 },
    Exit { s: u8 },
    Terminate { s: u8 },
    Reset { s: u8 },
    Init { s: u8, start: F },
    GetReal { s: u8, vrs: Vec<u32>, null: Null },
    GetInteger { s: u8, vrs: Vec<u32>, null: Null },
    GetBoolean { s: u8, vrs: Vec<u32>, null: Null },
    GetString { s: u8, vrs: Vec<u32>, null: Null },
    SetReal { s: u8, items: Vec<(u32, F)>, null: Null },
    SetInteger { s: u8, items: Vec<(u32, i32)>, null: Null },
    SetBoolean { s: u8, items: Vec<(u32, i32)>, null: Null },
    SetString { s: u8, items: Vec<(u32, bool)>, null: Null },
    DoStep { s: u8, t: TimeArg, h: F, no_prior: bool },
    Steps { s: u8, n: u16, h: F, seed: u64 },
    CancelStep { s: u8 },
    Status { s: u8, which: u8, kind: u32, null_value: bool },
    GetState { s: u8, into: IntoArg },
    SetState { s: u8, st: StateRef },
    FreeState { s: u8, st: StateRef, null_ptr: bool },
    StateSize { s: u8, st: StateRef, null_size: bool },
    Serialize { s: u8, st: StateRef, size: SizeArg, null_bytes: bool },
    Deserialize { s: u8, bytes: Bytes, into: IntoArg },
    InputDerivatives { s: u8, items: Vec<(u32, i32, F)>, null: Null },
    OutputDerivatives { s: u8, items: Vec<(u32, i32)>, null: Null },
    Directional { s: u8, nu: u8, nz: u8, null: bool },
    // Model Exchange
    EnterEventMode { s: u8 },
    NewDiscreteStates { s: u8, null: bool },
    EnterContinuousTimeMode { s: u8 },
    CompletedIntegratorStep { s: u8, null: bool },
    SetTime { s: u8, t: TimeArg },
    /// `fmi2SetContinuousStates` with `nx = number of states + dn` values.
    SetStates { s: u8, dn: i8, values: Vec<F>, null: bool },
    /// `which`: 0 derivatives, 1 event indicators, 2 continuous states, 3 nominals; length
    /// the right one + `dn`.
    GetMe { s: u8, which: u8, dn: i8, null: bool },
    /// Event iteration if in Event Mode, then `n` explicit-Euler steps of `h` with random
    /// inputs, each: inputs, derivatives, time, states, completed integrator step.
    EulerSteps { s: u8, n: u16, h: F, seed: u64 },
}

/// A fuzz case: which FMU, the prelude (both slots instantiated with these debug-logging
/// flags; slot 0 initialized when `init0`), the calls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Sequence {
    pub fmu: String,
    pub logging: [bool; 2],
    pub init0: bool,
    /// Slot 1 is instantiated as Model Exchange in the prelude (absent in older corpus lines:
    /// Co-Simulation).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub me1: bool,
    pub calls: Vec<Call>,
}

impl Sequence {
    /// One call per line, so corpus diffs stay readable.
    pub fn to_json(&self) -> String {
        let calls: Vec<String> = self.calls.iter().map(|c| format!("    {}", serde_json::to_string(c).unwrap())).collect();
        format!(
            "{{\n  \"fmu\": {},\n  \"logging\": {},\n  \"init0\": {},{}\n  \"calls\": [\n{}\n  ]\n}}\n",
            serde_json::to_string(&self.fmu).unwrap(),
            serde_json::to_string(&self.logging).unwrap(),
            self.init0,
            if self.me1 { "\n  \"me1\": true," } else { "" },
            calls.join(",\n")
        )
    }
    pub fn from_json(s: &str) -> Result<Sequence, String> {
        serde_json::from_str(s).map_err(|e| e.to_string())
    }
}

/// The corpus: `*.json` files hold one sequence each (hand-kept regressions, minimized
/// failures), `<fmu>.jsonl` one sequence per line (grown by `FUZZ_UPDATE_CORPUS=1`). Sorted; the
/// path names the line for `.jsonl`.
pub fn corpus(dir: &std::path::Path) -> Vec<(std::path::PathBuf, Sequence)> {
    let mut files: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .map(|d| {
            d.filter_map(|e| e.ok().map(|e| e.path())).filter(|p| p.extension().is_some_and(|x| x == "json" || x == "jsonl")).collect()
        })
        .unwrap_or_default();
    files.sort();
    let mut out = Vec::new();
    for p in files {
        let text = std::fs::read_to_string(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
        if p.extension().is_some_and(|x| x == "jsonl") {
            for (i, line) in text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty()) {
                let seq = Sequence::from_json(line).unwrap_or_else(|e| panic!("{}:{}: not a fuzz sequence: {e}", p.display(), i + 1));
                out.push((std::path::PathBuf::from(format!("{}:{}", p.display(), i + 1)), seq));
            }
        } else {
            let seq = Sequence::from_json(&text).unwrap_or_else(|e| panic!("{}: not a fuzz sequence: {e}", p.display()));
            out.push((p, seq));
        }
    }
    out
}

// --------------------------------------------------------------------------------------------
// Strategies
// --------------------------------------------------------------------------------------------

const SPECIAL: &[f64] = &[
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    0.0,
    -0.0,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    -5e-324,
    1e-300,
    1.0,
    -1.0,
    0.5,
    2.0,
    1.5,
    1e-3,
    1e6,
    1e12,
    -1e12,
    1e200,
    -1e200,
];

/// Reals: special values, ordinary ones, any magnitude, any bit pattern.
pub fn real() -> impl Strategy<Value = F> + Clone {
    prop_oneof![
        3 => prop::sample::select(SPECIAL).prop_map(F),
        4 => (-10.0..10.0f64).prop_map(F),
        2 => (-300i32..300, any::<bool>(), 1.0..10.0f64).prop_map(|(e, neg, m)| F(if neg { -m } else { m } * 10f64.powi(e))),
        1 => any::<u64>().prop_map(|b| F(f64::from_bits(b))),
    ]
}

fn step_size() -> impl Strategy<Value = F> + Clone {
    prop_oneof![
        5 => prop::sample::select(&[1e-3, 1e-4, 5e-3, 1e-2, 0.1, 0.5][..]).prop_map(F),
        2 => real(),
    ]
}

fn integer() -> impl Strategy<Value = i32> + Clone {
    prop_oneof![
        3 => prop::sample::select(&[0, 1, 2, 3, 4, 7, -1, i32::MAX, i32::MIN][..]),
        1 => any::<i32>(),
    ]
}

fn vr(n_vars: u32) -> impl Strategy<Value = u32> + Clone {
    prop_oneof![
        8 => 0..n_vars,
        1 => n_vars..n_vars + 3,
        1 => prop::sample::select(vec![99u32, u32::MAX, 1 << 31, 1 << 16]),
    ]
}

fn null_arg() -> impl Strategy<Value = Null> + Clone {
    prop_oneof![12 => Just(Null::No), 1 => Just(Null::Vr), 1 => Just(Null::Values), 1 => Just(Null::Both)]
}

fn slot() -> impl Strategy<Value = u8> + Clone {
    prop_oneof![4 => Just(0u8), 1 => Just(1u8)]
}

fn into_arg() -> impl Strategy<Value = IntoArg> + Clone {
    prop_oneof![
        5 => Just(IntoArg::New),
        3 => any::<u8>().prop_map(IntoArg::Own),
        1 => Just(IntoArg::Foreign),
        1 => Just(IntoArg::Garbage),
        1 => Just(IntoArg::NullPtr),
    ]
}

fn state_ref() -> impl Strategy<Value = StateRef> + Clone {
    prop_oneof![
        8 => any::<u8>().prop_map(StateRef::Own),
        1 => any::<u8>().prop_map(StateRef::Other),
        1 => any::<u8>().prop_map(StateRef::Freed),
        1 => Just(StateRef::Null),
        1 => Just(StateRef::Garbage),
    ]
}

fn bytes_arg() -> impl Strategy<Value = Bytes> + Clone {
    prop_oneof![
        4 => any::<u8>().prop_map(Bytes::Pool),
        2 => (any::<u8>(), any::<u16>()).prop_map(|(src, keep)| Bytes::Truncate { src, keep }),
        3 => (any::<u8>(), any::<u16>(), 0u8..8).prop_map(|(src, pos, bit)| Bytes::Flip { src, pos, bit }),
        2 => (any::<u8>(), any::<u64>(), 1u8..8).prop_map(|(src, seed, n)| Bytes::Mutate { src, seed, n }),
        1 => Just(Bytes::OtherFmu),
        1 => (0u16..600, any::<u64>()).prop_map(|(len, seed)| Bytes::Garbage { len, seed }),
        1 => Just(Bytes::Empty),
        1 => (1u16..64).prop_map(Bytes::NullWithLen),
    ]
}

/// The calls for an FMU with `n_vars` variables.
pub fn call(n_vars: u32) -> BoxedStrategy<Call> {
    let v = vr(n_vars);
    let arms: Vec<(u32, BoxedStrategy<Call>)> = vec![
        (
            2,
            (
                slot(),
                prop_oneof![6 => Just(NameArg::Ok), 1 => Just(NameArg::Null), 1 => Just(NameArg::Empty), 1 => Just(NameArg::NonUtf8), 1 => Just(NameArg::Percent), 1 => Just(NameArg::Blank)],
                prop_oneof![6 => Just(1u32), 4 => Just(0u32), 1 => prop::sample::select(vec![2u32, 7, u32::MAX])],
                prop_oneof![
                    8 => Just(GuidArg::Ok),
                    1 => Just(GuidArg::Null),
                    1 => Just(GuidArg::Empty),
                    1 => Just(GuidArg::OtherFmu),
                    1 => Just(GuidArg::Garbage),
                    1 => Just(GuidArg::Upper),
                    1 => Just(GuidArg::Truncated)
                ],
                prop_oneof![
                    4 => Just(ResArg::Ok),
                    1 => Just(ResArg::Null),
                    1 => Just(ResArg::Empty),
                    1 => Just(ResArg::Nonexistent),
                    1 => Just(ResArg::NotUri),
                    1 => Just(ResArg::NonUtf8)
                ],
                prop_oneof![8 => Just(CbArg::Ok), 1 => Just(CbArg::Null), 1 => Just(CbArg::NoLogger)],
                any::<bool>(),
                any::<bool>(),
            )
                .prop_map(|(s, name, kind, guid, res, cb, visible, logging)| Call::Instantiate { s, name, kind, guid, res, cb, visible, logging })
                .boxed(),
        ),
        (1, slot().prop_map(|s| Call::FreeInstance { s }).boxed()),
        (
            2,
            (
                slot(),
                any::<bool>(),
                prop::collection::vec(
                    prop_oneof![8 => (0u8..4).prop_map(CatArg::Known), 1 => Just(CatArg::Unknown), 1 => Just(CatArg::Null), 1 => Just(CatArg::NonUtf8)],
                    0..4,
                ),
                prop_oneof![9 => Just(false), 1 => Just(true)],
            )
                .prop_map(|(s, on, cats, null_array)| Call::SetDebugLogging { s, on, cats, null_array })
                .boxed(),
        ),
        (
            3,
            (
                slot(),
                any::<bool>(),
                prop_oneof![3 => Just(F(1e-6)), 1 => real()],
                prop_oneof![4 => Just(F(0.0)), 1 => Just(F(10.0)), 2 => real()],
                any::<bool>(),
                prop_oneof![3 => Just(F(1e6)), 1 => Just(F(1.0)), 2 => real()],
            )
                .prop_map(|(s, tol_defined, tol, start, stop_defined, stop)| Call::Setup { s, tol_defined, tol, start, stop_defined, stop })
                .boxed(),
        ),
        (3, slot().prop_map(|s| Call::Enter { s }).boxed()),
        (3, slot().prop_map(|s| Call::Exit { s }).boxed()),
        (2, slot().prop_map(|s| Call::Terminate { s }).boxed()),
        (2, slot().prop_map(|s| Call::Reset { s }).boxed()),
        (3, (slot(), prop_oneof![4 => Just(F(0.0)), 1 => (-100.0..100.0f64).prop_map(F)]).prop_map(|(s, start)| Call::Init { s, start }).boxed()),
        (6, (slot(), prop::collection::vec(v.clone(), 0..6), null_arg()).prop_map(|(s, vrs, null)| Call::GetReal { s, vrs, null }).boxed()),
        (2, (slot(), prop::collection::vec(v.clone(), 0..4), null_arg()).prop_map(|(s, vrs, null)| Call::GetInteger { s, vrs, null }).boxed()),
        (1, (slot(), prop::collection::vec(v.clone(), 0..3), null_arg()).prop_map(|(s, vrs, null)| Call::GetBoolean { s, vrs, null }).boxed()),
        (1, (slot(), prop::collection::vec(v.clone(), 0..3), null_arg()).prop_map(|(s, vrs, null)| Call::GetString { s, vrs, null }).boxed()),
        (8, (slot(), prop::collection::vec((v.clone(), real()), 0..5), null_arg()).prop_map(|(s, items, null)| Call::SetReal { s, items, null }).boxed()),
        (3, (slot(), prop::collection::vec((v.clone(), integer()), 0..4), null_arg()).prop_map(|(s, items, null)| Call::SetInteger { s, items, null }).boxed()),
        (1, (slot(), prop::collection::vec((v.clone(), integer()), 0..3), null_arg()).prop_map(|(s, items, null)| Call::SetBoolean { s, items, null }).boxed()),
        (1, (slot(), prop::collection::vec((v.clone(), any::<bool>()), 0..3), null_arg()).prop_map(|(s, items, null)| Call::SetString { s, items, null }).boxed()),
        (
            8,
            (
                slot(),
                prop_oneof![
                    7 => Just(TimeArg::Now),
                    2 => prop::sample::select(&[1e-12, -1e-12, 1e-10, -1e-10, 2e-9, -2e-9, 1e-6, -1e-3, 1.0, -1.0][..]).prop_map(|r| TimeArg::Rel(F(r))),
                    1 => real().prop_map(TimeArg::Abs)
                ],
                step_size(),
                any::<bool>(),
            )
                .prop_map(|(s, t, h, no_prior)| Call::DoStep { s, t, h, no_prior })
                .boxed(),
        ),
        (
            6,
            (slot(), 1u16..60, prop_oneof![6 => prop::sample::select(&[1e-3, 1e-4, 2e-3, 1e-2][..]).prop_map(F), 1 => step_size()], any::<u64>())
                .prop_map(|(s, n, h, seed)| Call::Steps { s, n, h, seed })
                .boxed(),
        ),
        (1, slot().prop_map(|s| Call::CancelStep { s }).boxed()),
        (
            3,
            (slot(), 0u8..5, prop_oneof![6 => 0u32..4, 1 => Just(4u32), 1 => Just(u32::MAX)], prop_oneof![8 => Just(false), 1 => Just(true)])
                .prop_map(|(s, which, kind, null_value)| Call::Status { s, which, kind, null_value })
                .boxed(),
        ),
        (4, (slot(), into_arg()).prop_map(|(s, into)| Call::GetState { s, into }).boxed()),
        (4, (slot(), state_ref()).prop_map(|(s, st)| Call::SetState { s, st }).boxed()),
        (3, (slot(), state_ref(), prop_oneof![8 => Just(false), 1 => Just(true)]).prop_map(|(s, st, null_ptr)| Call::FreeState { s, st, null_ptr }).boxed()),
        (2, (slot(), state_ref(), prop_oneof![8 => Just(false), 1 => Just(true)]).prop_map(|(s, st, null_size)| Call::StateSize { s, st, null_size }).boxed()),
        (
            3,
            (
                slot(),
                state_ref(),
                prop_oneof![5 => Just(SizeArg::Exact), 1 => any::<u8>().prop_map(SizeArg::Larger), 1 => any::<u8>().prop_map(SizeArg::Smaller), 1 => Just(SizeArg::Zero)],
                prop_oneof![8 => Just(false), 1 => Just(true)],
            )
                .prop_map(|(s, st, size, null_bytes)| Call::Serialize { s, st, size, null_bytes })
                .boxed(),
        ),
        (6, (slot(), bytes_arg(), into_arg()).prop_map(|(s, bytes, into)| Call::Deserialize { s, bytes, into }).boxed()),
        (
            3,
            (slot(), prop::collection::vec((v.clone(), prop_oneof![4 => Just(1i32), 1 => integer()], real()), 0..4), null_arg())
                .prop_map(|(s, items, null)| Call::InputDerivatives { s, items, null })
                .boxed(),
        ),
        (
            3,
            (slot(), prop::collection::vec((v.clone(), prop_oneof![4 => Just(1i32), 1 => integer()]), 0..4), null_arg())
                .prop_map(|(s, items, null)| Call::OutputDerivatives { s, items, null })
                .boxed(),
        ),
        (1, (slot(), 0u8..3, 0u8..3, any::<bool>()).prop_map(|(s, nu, nz, null)| Call::Directional { s, nu, nz, null }).boxed()),
        (3, slot().prop_map(|s| Call::EnterEventMode { s }).boxed()),
        (3, (slot(), prop_oneof![9 => Just(false), 1 => Just(true)]).prop_map(|(s, null)| Call::NewDiscreteStates { s, null }).boxed()),
        (3, slot().prop_map(|s| Call::EnterContinuousTimeMode { s }).boxed()),
        (2, (slot(), prop_oneof![9 => Just(false), 1 => Just(true)]).prop_map(|(s, null)| Call::CompletedIntegratorStep { s, null }).boxed()),
        (
            3,
            (
                slot(),
                prop_oneof![
                    2 => Just(TimeArg::Now),
                    4 => prop::sample::select(&[1e-3, 1e-12, -1e-12, -1e-3, 0.5, -1.0, 2e-9, -2e-9][..]).prop_map(|r| TimeArg::Rel(F(r))),
                    1 => real().prop_map(TimeArg::Abs)
                ],
            )
                .prop_map(|(s, t)| Call::SetTime { s, t })
                .boxed(),
        ),
        (
            4,
            (slot(), prop_oneof![8 => Just(0i8), 1 => Just(-1i8), 1 => Just(1i8)], prop::collection::vec(prop_oneof![4 => (-1.0..1.0f64).prop_map(F), 1 => real()], 0..6), prop_oneof![9 => Just(false), 1 => Just(true)])
                .prop_map(|(s, dn, values, null)| Call::SetStates { s, dn, values, null })
                .boxed(),
        ),
        (
            5,
            (slot(), 0u8..4, prop_oneof![8 => Just(0i8), 1 => Just(-1i8), 1 => Just(1i8)], prop_oneof![9 => Just(false), 1 => Just(true)])
                .prop_map(|(s, which, dn, null)| Call::GetMe { s, which, dn, null })
                .boxed(),
        ),
        (
            4,
            (slot(), 1u16..60, prop_oneof![6 => prop::sample::select(&[1e-4, 1e-5, 5e-4][..]).prop_map(F), 1 => step_size()], any::<u64>())
                .prop_map(|(s, n, h, seed)| Call::EulerSteps { s, n, h, seed })
                .boxed(),
        ),
    ];
    Union::new_weighted(arms).boxed()
}

/// Whole sequences for the FMU `fmu` with `n_vars` variables, up to `max_len` operations.
pub fn sequence(fmu: &str, n_vars: u32, max_len: usize) -> impl Strategy<Value = Sequence> {
    let fmu = fmu.to_string();
    (any::<[bool; 2]>(), prop_oneof![2 => Just(true), 1 => Just(false)], any::<bool>(), prop::collection::vec(call(n_vars), 1..max_len))
        .prop_map(move |(logging, init0, me1, calls)| Sequence { fmu: fmu.clone(), logging, init0, me1, calls })
}

// --------------------------------------------------------------------------------------------
// The state machine of the specification (FMI 2.0.4, section 4.2.4, Co-Simulation)
// --------------------------------------------------------------------------------------------

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum St {
    Instantiated,
    Init,
    StepComplete,
    StepFailed,
    StepCanceled,
    Terminated,
    Error,
    Fatal,
    /// Model Exchange
    Event,
    Continuous,
}

impl St {
    /// The name the FMU uses in its messages.
    pub fn name(self) -> &'static str {
        match self {
            St::Instantiated => "Instantiated",
            St::Init => "InitializationMode",
            St::StepComplete => "StepComplete",
            St::StepFailed => "StepFailed",
            St::StepCanceled => "StepCanceled",
            St::Terminated => "Terminated",
            St::Error => "Error",
            St::Fatal => "Fatal",
            St::Event => "EventMode",
            St::Continuous => "ContinuousTimeMode",
        }
    }
}

/// The interface a function belongs to: `Some(true)` Model Exchange only, `Some(false)`
/// Co-Simulation only, `None` both (FMI 2.0.4 sections 3.2.3 and 4.2.4).
pub fn me_only(func: &str) -> Option<bool> {
    match func {
        "fmi2EnterEventMode" | "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" | "fmi2CompletedIntegratorStep" | "fmi2SetTime"
        | "fmi2SetContinuousStates" | "fmi2GetDerivatives" | "fmi2GetEventIndicators" | "fmi2GetContinuousStates"
        | "fmi2GetNominalsOfContinuousStates" => Some(true),
        "fmi2SetRealInputDerivatives" | "fmi2GetRealOutputDerivatives" | "fmi2DoStep" | "fmi2CancelStep" | "fmi2GetStatus" | "fmi2GetRealStatus"
        | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" | "fmi2GetStringStatus" => Some(false),
        _ => None,
    }
}

/// Whether the specification allows `func` in state `st` (the tables of sections 3.2.3 and
/// 4.2.4; the StepInProgress column never applies: fmi2DoStep is synchronous here). The CS and
/// ME states are disjoint except the shared ones, so one row serves both interfaces.
pub fn allowed(func: &str, st: St) -> bool {
    use St::*;
    let states: &[St] = match func {
        "fmi2SetDebugLogging" | "fmi2FreeInstance" | "fmi2Reset" | "fmi2GetFMUstate" | "fmi2SetFMUstate" | "fmi2FreeFMUstate"
        | "fmi2SerializedFMUstateSize" | "fmi2SerializeFMUstate" | "fmi2DeSerializeFMUstate" => {
            &[Instantiated, Init, StepComplete, StepFailed, StepCanceled, Event, Continuous, Terminated, Error]
        }
        "fmi2SetupExperiment" | "fmi2EnterInitializationMode" => &[Instantiated],
        "fmi2ExitInitializationMode" => &[Init],
        "fmi2Terminate" => &[StepComplete, StepFailed, Event, Continuous],
        "fmi2GetReal" | "fmi2GetInteger" | "fmi2GetBoolean" | "fmi2GetString" | "fmi2GetDirectionalDerivative" => {
            &[Init, StepComplete, StepFailed, StepCanceled, Event, Continuous, Terminated, Error]
        }
        "fmi2SetReal" => &[Instantiated, Init, StepComplete, Event, Continuous],
        "fmi2SetInteger" | "fmi2SetBoolean" | "fmi2SetString" => &[Instantiated, Init, StepComplete, Event],
        "fmi2SetRealInputDerivatives" => &[Instantiated, Init, StepComplete],
        "fmi2EnterEventMode" => &[Event, Continuous],
        "fmi2NewDiscreteStates" | "fmi2EnterContinuousTimeMode" => &[Event],
        "fmi2CompletedIntegratorStep" | "fmi2SetContinuousStates" => &[Continuous],
        "fmi2SetTime" => &[Event, Continuous],
        "fmi2GetEventIndicators" | "fmi2GetContinuousStates" => &[Init, Event, Continuous, Terminated, Error],
        "fmi2GetDerivatives" => &[Event, Continuous, Terminated, Error],
        "fmi2GetNominalsOfContinuousStates" => &[Instantiated, Event, Continuous, Terminated, Error],
        "fmi2GetRealOutputDerivatives" => &[StepComplete, StepFailed, StepCanceled, Terminated, Error],
        "fmi2DoStep" => &[StepComplete],
        // Only in StepInProgress, which never occurs; the FMU answers fmi2Error everywhere.
        "fmi2CancelStep" => &[],
        "fmi2GetStatus" | "fmi2GetRealStatus" | "fmi2GetIntegerStatus" | "fmi2GetBooleanStatus" | "fmi2GetStringStatus" => {
            &[StepComplete, StepFailed, Terminated]
        }
        other => panic!("no state-machine row for {other}"),
    };
    states.contains(&st)
}

/// The state an instance in `st` is in after a call returned fmi2Error (FMI 2.0.4 sections
/// 3.2.3 and 4.2.4, the state-machine figures: "a function call for this instance returns
/// fmi2Error" leads from modelUnderEvaluation / slaveUnderEvaluation, i.e. every state but
/// Terminated, Error and Fatal, to Error), written here independently of fmi2-export.
pub fn after_error(st: St) -> St {
    match st {
        St::Terminated | St::Error | St::Fatal => st,
        _ => St::Error,
    }
}

/// The discriminant of `st` in the FMU-state bytes (the order of `FmuState`, appended-only
/// because it is part of the byte format).
pub fn state_word(st: St) -> u32 {
    match st {
        St::Instantiated => 0,
        St::Init => 1,
        St::StepComplete => 2,
        St::StepFailed => 3,
        St::StepCanceled => 4,
        St::Terminated => 5,
        St::Error => 6,
        St::Fatal => 7,
        St::Event => 8,
        St::Continuous => 9,
    }
}

/// The statuses a function may return at all (FMI 2.0 section 2.1.3 and the descriptions of
/// the functions; fmi2Pending only from an asynchronous fmi2DoStep, which this FMU has not).
fn status_ok_for(func: &str, s: fmi2Status) -> bool {
    match s {
        fmi2OK | fmi2Error => true,
        fmi2Warning => true,
        fmi2Discard => func.starts_with("fmi2Get") && func.ends_with("Status") || func == "fmi2DoStep",
        _ => false,
    }
}

// --------------------------------------------------------------------------------------------
// The executor
// --------------------------------------------------------------------------------------------

/// What the oracle knows about an FMU state handle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Snap {
    st: St,
    time: f64,
    stop: Option<f64>,
    /// Taken from a Model Exchange instance (restores only into one).
    me: bool,
    event_time: f64,
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Base {
    Real,
    Integer,
    Boolean,
    String,
}

struct VarInfo {
    base: Base,
    causality: String,
}

/// Per-FMU facts the executor needs, computed once.
pub struct Ctx {
    pub lib: &'static Lib,
    pub other_guid: String,
    vars: Vec<VarInfo>,
    /// Real inputs (value reference, typical magnitude).
    inputs: Vec<(u32, f64)>,
    /// A valid serialized state of this FMU (StepComplete) and what it holds.
    seed: (Vec<u8>, Snap),
    /// A valid serialized state of a Model Exchange instance (Continuous-Time Mode).
    me_seed: (Vec<u8>, Snap),
    /// A valid serialized state of the other FMU.
    other_bytes: Vec<u8>,
    /// Number of continuous states (rows `der(..)`) and of event indicators.
    n_states: usize,
    n_indicators: usize,
}

impl Ctx {
    /// `other` is the other FMU (its GUID and a state of it are hostile inputs).
    pub fn new(lib: &'static Lib, other: &'static Lib) -> Ctx {
        let vars = integration_tests::vr::variables(&lib.name)
            .iter()
            .enumerate()
            .map(|(i, v)| {
                assert_eq!(v.value_reference as usize, i, "{}: value reference = row index", lib.name);
                let base = match v.base_type.as_str() {
                    "Real" => Base::Real,
                    "Integer" | "Enumeration" => Base::Integer,
                    "Boolean" => Base::Boolean,
                    _ => Base::String,
                };
                VarInfo { base, causality: v.causality.clone() }
            })
            .collect::<Vec<_>>();
        let scale = |name: &str| match name {
            "v_rel" => 0.5,
            "u" => 2.0,
            "F_d" | "F" => 800.0,
            "z_r" | "x_rel" => 0.05,
            _ => 1.0,
        };
        let inputs = integration_tests::vr::variables(&lib.name)
            .iter()
            .filter(|v| v.causality == "input" && v.base_type == "Real")
            .map(|v| (v.value_reference, scale(&v.name)))
            .collect::<Vec<_>>();
        let seed_of = |l: &'static Lib, inputs: &[(u32, f64)]| {
            let sl = super::rcommon::Slave::new(l, "fuzz-seed", false);
            sl.init(0.0);
            let mut t = 0.0;
            for i in 0..20 {
                for &(vr, a) in inputs {
                    sl.set(&[vr], &[a * (0.3 * i as f64).sin()]);
                }
                sl.ok(sl.do_step(t, 1e-3), "seed step");
                t += 1e-3;
            }
            (sl.state_bytes(), t)
        };
        let (seed_bytes, t_seed) = seed_of(lib, &inputs);
        let other_inputs: Vec<(u32, f64)> = integration_tests::vr::variables(&other.name)
            .iter()
            .filter(|v| v.causality == "input" && v.base_type == "Real")
            .map(|v| (v.value_reference, scale(&v.name)))
            .collect();
        let (other_bytes, _) = seed_of(other, &other_inputs);
        let me_seed = {
            let sl = super::rcommon::Slave::of_type(lib, "fuzz-me-seed", fmi2ModelExchange, false);
            sl.init(0.0);
            let api = &lib.api;
            let mut info = fmi2EventInfo::default();
            sl.ok(unsafe { (api.fmi2NewDiscreteStates)(sl.c, &mut info) }, "seed event iteration");
            sl.ok(unsafe { (api.fmi2EnterContinuousTimeMode)(sl.c) }, "seed CT mode");
            sl.ok(unsafe { (api.fmi2SetTime)(sl.c, 0.01) }, "seed time");
            (sl.state_bytes(), Snap { st: St::Continuous, time: 0.01, stop: None, me: true, event_time: 0.0 })
        };
        let n_states = integration_tests::vr::variables(&lib.name).iter().filter(|v| v.name.starts_with("der(")).count();
        let n_indicators = integration_tests::xml_attr(&lib.model_description, "fmiModelDescription", "numberOfEventIndicators")
            .and_then(|n| n.parse().ok())
            .expect("numberOfEventIndicators");
        Ctx {
            n_states,
            n_indicators,
            lib,
            other_guid: other.guid.clone(),
            vars,
            inputs,
            seed: (seed_bytes, Snap { st: St::StepComplete, time: t_seed, stop: None, me: false, event_time: 0.0 }),
            me_seed,
            other_bytes,
        }
    }
    pub fn n_vars(&self) -> u32 {
        self.vars.len() as u32
    }
    fn base(&self, vr: u32) -> Option<Base> {
        self.vars.get(vr as usize).map(|v| v.base)
    }
    fn settable_kind(&self, vr: u32) -> bool {
        self.vars.get(vr as usize).is_some_and(|v| v.causality == "input" || v.causality == "parameter")
    }
}

/// Figures of a fuzz run.
#[derive(Default, Debug)]
pub struct Stats {
    pub sequences: u64,
    /// FMI calls made by the operations of the sequences (macros count their calls).
    pub calls: u64,
    /// Extra calls of the checks (probe states, read-backs, final recovery).
    pub check_calls: u64,
    pub by_status: BTreeMap<String, u64>,
    pub errors_logged: u64,
    /// Calls given a NULL instance (after a failed fmi2Instantiate or fmi2FreeInstance).
    pub null_calls: u64,
    pub refused_by_state: u64,
    pub step_failures: u64,
    pub corrupted_states: u64,
    pub instantiations: u64,
    /// (function, state, status, kind of reason) seen.
    pub coverage: BTreeSet<String>,
    /// Suspicious answers that are not failures (first few examples per kind).
    pub findings: BTreeMap<String, (u64, Vec<String>)>,
}

impl Stats {
    fn finding(&mut self, kind: &str, example: String) {
        let e = self.findings.entry(kind.to_string()).or_default();
        e.0 += 1;
        if e.1.len() < 3 {
            e.1.push(example);
        }
    }
    pub fn summary(&self) -> String {
        let st: Vec<String> = self.by_status.iter().map(|(k, v)| format!("{k} {v}")).collect();
        format!(
            "{} sequences, {} FMI calls fuzzed ({}), {} fmi2Error answers of an instance, each checked for its logged reason ({} refused by the state machine, {} failed steps), {} calls with a NULL instance, {} corrupted states fed to fmi2DeSerializeFMUstate, {} instantiations, {} further calls by the checks, {} distinct (function, state, status, reason) outcomes",
            self.sequences,
            self.calls,
            st.join(", "),
            self.errors_logged,
            self.refused_by_state,
            self.step_failures,
            self.null_calls,
            self.corrupted_states,
            self.instantiations,
            self.check_calls,
            self.coverage.len()
        )
    }
    pub fn merge(&mut self, o: Stats) {
        self.sequences += o.sequences;
        self.calls += o.calls;
        self.check_calls += o.check_calls;
        for (k, v) in o.by_status {
            *self.by_status.entry(k).or_default() += v;
        }
        self.errors_logged += o.errors_logged;
        self.null_calls += o.null_calls;
        self.refused_by_state += o.refused_by_state;
        self.step_failures += o.step_failures;
        self.corrupted_states += o.corrupted_states;
        self.instantiations += o.instantiations;
        self.coverage.extend(o.coverage);
        for (k, (n, ex)) in o.findings {
            let e = self.findings.entry(k).or_default();
            e.0 += n;
            for x in ex {
                if e.1.len() < 3 {
                    e.1.push(x);
                }
            }
        }
    }
}

/// One instance slot and what the oracle knows about it.
struct Slot {
    c: fmi2Component,
    rec: Option<Box<Recorder>>,
    cb: Option<Box<fmi2CallbackFunctions>>,
    name: Option<CString>,
    /// The logger is present (checks on the log apply).
    logs: bool,
    st: St,
    time: f64,
    stop: Option<f64>,
    /// A Model Exchange instance, and the time of its latest event (fmi2SetTime may not go
    /// back before it).
    me: bool,
    event_time: f64,
    handles: Vec<(usize, Snap)>,
    freed: Vec<usize>,
    probe: fmi2FMUstate,
}

impl Slot {
    fn empty() -> Slot {
        Slot {
            c: null_mut(),
            rec: None,
            cb: None,
            name: None,
            logs: false,
            st: St::Instantiated,
            time: 0.0,
            stop: None,
            me: false,
            event_time: 0.0,
            handles: Vec::new(),
            freed: Vec::new(),
            probe: null_mut(),
        }
    }
    fn snap(&self) -> Snap {
        Snap { st: self.st, time: self.time, stop: self.stop, me: self.me, event_time: self.event_time }
    }
    fn rec_len(&self) -> usize {
        self.rec.as_ref().map_or(0, |r| r.len())
    }
}

const SENTINEL: u64 = 0x7ff4_dead_beef_0001; // a signalling NaN nobody writes
const CANARY: u8 = 0xa5;
const GARBAGE_STATE: usize = 0x1000;

/// The outcome of one checked call.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Out {
    /// Refused by the state machine (fmi2Error, nothing changed).
    Refused,
    Ok(fmi2Status),
    /// Rejected, nothing changed.
    Rejected,
    /// Failed, the instance is now in the Error state.
    Broken,
    /// Called with a NULL instance.
    NoInstance,
}

/// What a call must answer (besides the state-machine check, which comes first).
#[derive(Clone, Copy, Debug, PartialEq)]
enum Want {
    Any,
    Ok,
    /// OK or a failure that may leave the Error state (a step).
    OkOrBroken,
    Reject,
    Discard,
}

pub struct Harness<'a> {
    ctx: &'a Ctx,
    slots: [Slot; 2],
    pool: Vec<(Vec<u8>, Snap)>,
    pub stats: Stats,
    /// Where a violation happened: the call index, for the message.
    at: usize,
    pub trace: bool,
    /// fmi2Error answers that moved an instance to Error so far (3 of 4 are undone, `checked`).
    to_error: usize,
}

type R<T> = Result<T, String>;

fn cstr_ptr(c: &Option<CString>) -> fmi2String {
    c.as_ref().map_or(std::ptr::null(), |c| c.as_ptr())
}

impl<'a> Harness<'a> {
    pub fn new(ctx: &'a Ctx) -> Harness<'a> {
        Harness { ctx, slots: [Slot::empty(), Slot::empty()], pool: vec![ctx.seed.clone(), ctx.me_seed.clone()], stats: Stats::default(), at: 0, trace: false, to_error: 0 }
    }

    fn api(&self) -> &'static integration_tests::raw::Api {
        &self.ctx.lib.api
    }

    fn fail<T>(&self, msg: impl Into<String>) -> R<T> {
        Err(format!("call #{}: {}", self.at, msg.into()))
    }

    // ---- probes --------------------------------------------------------------------------

    /// The serialized simulation state of slot `s` (None when empty).
    fn probe(&mut self, s: usize) -> R<Option<Vec<u8>>> {
        if self.slots[s].c.is_null() {
            return Ok(None);
        }
        let api = self.api();
        let c = self.slots[s].c;
        let from = self.slots[s].rec_len();
        let mut p = self.slots[s].probe;
        let st = unsafe { (api.fmi2GetFMUstate)(c, &mut p) };
        if st != fmi2OK {
            return self.fail(format!("probe: fmi2GetFMUstate returned {} in state {}: {:?}", status_name(st), self.slots[s].st.name(), self.errors(s, from)));
        }
        if self.slots[s].probe.is_null() {
            self.slots[s].probe = p;
            self.slots[s].freed.retain(|&a| a != p as usize);
        } else if p != self.slots[s].probe {
            return self.fail("probe: fmi2GetFMUstate into an existing state returned another pointer");
        }
        let mut n = 0usize;
        let st = unsafe { (api.fmi2SerializedFMUstateSize)(c, p, &mut n) };
        if st != fmi2OK {
            return self.fail(format!("probe: fmi2SerializedFMUstateSize returned {}", status_name(st)));
        }
        let mut b = vec![0u8; n];
        let st = unsafe { (api.fmi2SerializeFMUstate)(c, p, b.as_mut_ptr() as *mut fmi2Byte, n) };
        if st != fmi2OK {
            return self.fail(format!("probe: fmi2SerializeFMUstate returned {}", status_name(st)));
        }
        self.stats.check_calls += 3;
        Ok(Some(b))
    }

    fn errors(&self, s: usize, from: usize) -> Vec<String> {
        self.slots[s].rec.as_ref().map_or(Vec::new(), |r| r.errors_since(from))
    }

    // ---- the generic check ---------------------------------------------------------------

    /// Run `f` (an FMI call on slot `s`) with every generic check; `want` is the answer the
    /// arguments call for when the state machine allows the call; `pure`: the call must not
    /// change the simulation state whatever it returns.
    fn checked(&mut self, s: usize, func: &'static str, want: Want, pure: bool, f: impl FnOnce(fmi2Component) -> fmi2Status) -> R<Out> {
        self.stats.calls += 1;
        let c = self.slots[s].c;
        if c.is_null() {
            let st = f(c);
            self.stats.null_calls += 1;
            self.count(func, "NoInstance", st, "NULL instance");
            if st != fmi2Error {
                return self.fail(format!("{func} with a NULL instance returned {}", status_name(st)));
            }
            return Ok(Out::NoInstance);
        }
        let before = self.probe(s)?;
        let st0 = self.slots[s].st;
        let from = self.slots[s].rec_len();
        let status = f(c);
        if self.trace {
            eprintln!("    -> {}", status_name(status));
        }
        if !status_ok_for(func, status) {
            return self.fail(format!("{func} returned {} ({status}), which it may never return", status_name(status)));
        }
        let new = self.slots[s].rec.as_ref().map_or(Vec::new(), |r| r.since(from));
        let errors: Vec<&String> = new.iter().filter(|r| r.status == fmi2Error || r.status == fmi2Fatal).map(|r| &r.message).collect();
        if let Some(p) = new.iter().find(|r| r.message.contains("(panic")) {
            return self.fail(format!("{func}: a panic was caught inside the FMU: {}", p.message));
        }
        let logs = self.slots[s].logs;
        let first_reason = errors.first().map(|m| m.to_string()).unwrap_or_default();
        self.count(func, st0.name(), status, &first_reason);
        if status == fmi2Error {
            if logs {
                self.stats.errors_logged += 1;
                let Some(m) = errors.first() else {
                    return self.fail(format!("{func} returned fmi2Error in state {} without logging an error", st0.name()));
                };
                let prefix = format!("{func}: ");
                if !m.starts_with(&prefix) || m.len() < prefix.len() + 8 {
                    return self.fail(format!("{func}: error message without the function name and a reason: {m:?}"));
                }
            }
        } else if !errors.is_empty() {
            return self.fail(format!("{func} returned {} but logged errors: {errors:?}", status_name(status)));
        }
        let out = if func == "fmi2CancelStep" {
            // Allowed in no state that occurs; the FMU may answer with the state-machine message
            // or with why there is nothing to cancel: either is an error with a reason.
            if status != fmi2Error {
                return self.fail(format!("fmi2CancelStep returned {}", status_name(status)));
            }
            self.stats.refused_by_state += 1;
            Out::Refused
        } else if let Some(me) = me_only(func).filter(|&me| me != self.slots[s].me) {
            if status != fmi2Error {
                return self.fail(format!("{func} on an instance of the other interface returned {}", status_name(status)));
            }
            if logs {
                let want_msg = format!("{func}: is a {} function", if me { "Model Exchange" } else { "Co-Simulation" });
                if !first_reason.starts_with(&want_msg) {
                    return self.fail(format!("{func} on the other interface: expected a message starting {want_msg:?}, got {first_reason:?}"));
                }
            }
            self.stats.refused_by_state += 1;
            Out::Refused
        } else if !allowed(func, st0) {
            if status != fmi2Error {
                return self.fail(format!("{func} is not allowed in state {} but returned {}", st0.name(), status_name(status)));
            }
            if logs {
                let want_msg = format!("{func}: not allowed in state {}", st0.name());
                if !first_reason.starts_with(&want_msg) {
                    return self.fail(format!("{func} in state {}: expected a message starting {want_msg:?}, got {first_reason:?}", st0.name()));
                }
            }
            self.stats.refused_by_state += 1;
            Out::Refused
        } else if status == fmi2Error {
            // Rejected (nothing but the state-machine state changed) or Broken (a failed step
            // changed the simulation state too): the probe below decides.
            Out::Rejected
        } else {
            Out::Ok(status)
        };
        let after = self.probe(s)?;
        let mut out = out;
        if status == fmi2Error {
            // Every fmi2Error moves the instance to Error (from Terminated and Error it stays)
            // and says so; apart from that state word a refused or rejected call changed nothing.
            let to = after_error(st0);
            let (b, _) = split_state_word(before.as_deref().unwrap_or_default());
            let (a, word) = split_state_word(after.as_deref().unwrap_or_default());
            if word != state_word(to) {
                return self.fail(format!("{func} returned fmi2Error in state {}: the instance must be in state {} afterwards, its state word is {word}", st0.name(), to.name()));
            }
            if logs && to != st0 && !first_reason.contains("the instance is now in the Error state") {
                return self.fail(format!("{func} moved the instance from {} to Error without saying so: {first_reason:?}", st0.name()));
            }
            if a != b {
                if out == Out::Refused {
                    return self.fail(format!("{func} was refused ({first_reason:?}) but changed the instance's state"));
                }
                out = Out::Broken;
            } else if out == Out::Rejected && want == Want::OkOrBroken {
                // a failed step that left the simulation state as it was: Broken when it says
                // so (the step's own failure message); a logger-less instance cannot tell
                if logs && !first_reason.contains(" failed: ") {
                    return self.fail(format!("{func} in state {}: a valid call was rejected: {first_reason:?}", st0.name()));
                }
                out = Out::Broken;
            }
            self.slots[s].st = to;
        }
        // The answer the arguments call for.
        if out != Out::Refused {
            let bad = match (want, out) {
                (Want::Any, _) => false,
                (Want::Ok, Out::Ok(fmi2OK)) => false,
                (Want::OkOrBroken, Out::Ok(fmi2OK) | Out::Broken) => false,
                (Want::Reject, Out::Rejected) => false,
                (Want::Discard, Out::Ok(fmi2Discard)) => false,
                _ => true,
            };
            if bad {
                return self.fail(format!("{func} in state {}: expected {want:?}, got {out:?} ({:?})", st0.name(), first_reason));
            }
        }
        match out {
            Out::Broken => {
                if pure {
                    return self.fail(format!("{func} (a query) changed the simulation state: {first_reason}"));
                }
                self.stats.step_failures += 1;
            }
            Out::Ok(_) if pure => {
                if after != before {
                    return self.fail(format!("{func} (a query) changed the instance's state"));
                }
            }
            _ => {}
        }
        let v = self.slots[s].rec.as_ref().map_or(Vec::new(), |r| r.take_violations());
        if !v.is_empty() {
            return self.fail(format!("{func}: logger contract violated: {v:?}"));
        }
        // Every fmi2Error moved the instance to Error. Three of four such answers are undone at
        // once (the state before the call, deserialized and set: fmi2SetFMUstate is allowed in
        // Error and must restore), so the sequences still reach deep into the simulation; the
        // fourth leaves the instance in Error for the calls that follow.
        if status == fmi2Error && self.slots[s].st != st0 {
            self.to_error += 1;
            if self.to_error % 4 != 0 {
                self.restore_bytes(s, before.as_deref().unwrap_or_default(), st0)?;
            }
        }
        Ok(out)
    }

    /// Put slot `s` back into the simulation state `bytes` (state-machine state `st`).
    fn restore_bytes(&mut self, s: usize, bytes: &[u8], st: St) -> R<()> {
        let api = self.api();
        let c = self.slots[s].c;
        let mut p: fmi2FMUstate = std::ptr::null_mut();
        self.stats.check_calls += 3;
        unsafe {
            if (api.fmi2DeSerializeFMUstate)(c, bytes.as_ptr() as *const fmi2Byte, bytes.len(), &mut p) != fmi2OK {
                // the state before holds values a deserialization refuses (a state restored from
                // crafted bytes, say): no undo, the instance stays in Error
                return Ok(());
            }
            let r = (api.fmi2SetFMUstate)(c, p);
            (api.fmi2FreeFMUstate)(c, &mut p);
            if r != fmi2OK {
                return self.fail(format!("undo: fmi2SetFMUstate in Error returned {}", status_name(r)));
            }
        }
        self.slots[s].st = st;
        Ok(())
    }

    fn count(&mut self, func: &str, state: &str, status: fmi2Status, reason: &str) {
        *self.stats.by_status.entry(status_name(status).to_string()).or_default() += 1;
        self.stats.coverage.insert(format!("{func} | {state} | {} | {}", status_name(status), reason_class(reason)));
    }

    // ---- slots ---------------------------------------------------------------------------

    fn instantiate(&mut self, s: usize, name: NameArg, kind: u32, guid: GuidArg, res: ResArg, cb: CbArg, visible: bool, logging: bool) -> R<()> {
        if !self.slots[s].c.is_null() {
            self.free_instance(s)?;
        }
        self.stats.calls += 1;
        self.stats.instantiations += 1;
        let name_c: Option<CString> = match name {
            NameArg::Ok => Some(CString::new(format!("fuzz-{s}")).unwrap()),
            NameArg::Null => None,
            NameArg::Empty => Some(CString::new("").unwrap()),
            NameArg::NonUtf8 => Some(CString::new(vec![0x66u8, 0xff, 0xfe, 0x80]).unwrap()),
            NameArg::Percent => Some(CString::new("%s%n%d%%").unwrap()),
            NameArg::Blank => Some(CString::new("  \t ").unwrap()),
        };
        let logged_name = match name {
            NameArg::Null | NameArg::NonUtf8 => "(unnamed)".to_string(),
            _ => name_c.as_ref().unwrap().to_str().unwrap().to_string(),
        };
        let guid_s = match guid {
            GuidArg::Ok => Some(self.ctx.lib.guid.clone()),
            GuidArg::Null => None,
            GuidArg::Empty => Some(String::new()),
            GuidArg::OtherFmu => Some(self.ctx.other_guid.clone()),
            GuidArg::Garbage => Some("{00000000-%s-%n-0000}".into()),
            GuidArg::Upper => Some(self.ctx.lib.guid.to_uppercase()),
            GuidArg::Truncated => Some(self.ctx.lib.guid[..self.ctx.lib.guid.len() - 1].to_string()),
        };
        // An uppercase GUID equal to the real one (no letters) is the right GUID.
        let guid_right = guid_s.as_deref() == Some(self.ctx.lib.guid.as_str());
        let guid_c = guid_s.map(|g| CString::new(g).unwrap());
        let res_c: Option<CString> = match res {
            ResArg::Ok => Some(self.ctx.lib.resource_uri.clone()),
            ResArg::Null => None,
            ResArg::Empty => Some(CString::new("").unwrap()),
            ResArg::Nonexistent => Some(CString::new("file:///nonexistent/dir/resources").unwrap()),
            ResArg::NotUri => Some(CString::new("not a URI at all %s").unwrap()),
            ResArg::NonUtf8 => Some(CString::new(vec![0x66u8, 0x69, 0xff, 0x3a]).unwrap()),
        };
        let rec = Recorder::new(Some(&logged_name));
        let mut cbs = callbacks(&rec);
        if cb == CbArg::NoLogger {
            cbs.logger = None;
        }
        let api = self.api();
        let c = unsafe {
            (api.fmi2Instantiate)(
                cstr_ptr(&name_c),
                kind,
                cstr_ptr(&guid_c),
                cstr_ptr(&res_c),
                if cb == CbArg::Null { std::ptr::null() } else { &*cbs },
                visible as fmi2Boolean,
                logging as fmi2Boolean,
            )
        };
        // instanceName must be non-empty with a character that is not a white space
        let should = name_c.is_some() && !matches!(name, NameArg::NonUtf8 | NameArg::Empty | NameArg::Blank) && (kind == fmi2CoSimulation || kind == fmi2ModelExchange) && guid_right && cb != CbArg::Null;
        let recs = rec.all();
        let errors: Vec<&Record> = recs.iter().filter(|r| r.status == fmi2Error).collect();
        let v = rec.take_violations();
        if !v.is_empty() {
            return self.fail(format!("fmi2Instantiate: logger contract violated: {v:?}"));
        }
        let reason = errors.first().map(|r| r.message.clone()).unwrap_or_default();
        *self.stats.by_status.entry(if c.is_null() { "NULL instance".into() } else { "instance".into() }).or_default() += 1;
        self.stats.coverage.insert(format!("fmi2Instantiate | - | {} | {}", if c.is_null() { "NULL" } else { "instance" }, reason_class(&reason)));
        if c.is_null() {
            if should {
                return self.fail(format!("fmi2Instantiate({name:?}, type {kind}, {guid:?}, {res:?}, {cb:?}) returned NULL: {recs:?}"));
            }
            if cb == CbArg::Ok {
                self.stats.errors_logged += 1;
                if !reason.starts_with("fmi2Instantiate: ") || reason.len() < 30 {
                    return self.fail(format!("fmi2Instantiate failed without an error message naming it and a reason: {recs:?}"));
                }
            }
            return Ok(());
        }
        if !should {
            return self.fail(format!("fmi2Instantiate({name:?}, type {kind}, {guid:?}, {res:?}, {cb:?}) returned an instance"));
        }
        if !errors.is_empty() {
            return self.fail(format!("fmi2Instantiate succeeded but logged errors: {errors:?}"));
        }
        let slot = &mut self.slots[s];
        *slot = Slot::empty();
        slot.c = c;
        slot.me = kind == fmi2ModelExchange;
        slot.logs = cb == CbArg::Ok;
        slot.rec = Some(rec);
        slot.cb = Some(cbs);
        slot.name = name_c;
        Ok(())
    }

    fn free_instance(&mut self, s: usize) -> R<()> {
        let api = self.api();
        let from = self.slots[s].rec_len();
        let c = self.slots[s].c;
        self.stats.calls += 1;
        unsafe { (api.fmi2FreeInstance)(c) };
        if c.is_null() {
            return Ok(());
        }
        let errs = self.errors(s, from);
        if !errs.is_empty() {
            return self.fail(format!("fmi2FreeInstance logged errors: {errs:?}"));
        }
        if let Some(r) = &self.slots[s].rec {
            let v = r.take_violations();
            if !v.is_empty() {
                return self.fail(format!("logger contract violated: {v:?}"));
            }
        }
        self.slots[s] = Slot::empty(); // the recorder outlived the instance
        Ok(())
    }

    fn prelude(&mut self, seq: &Sequence) -> R<()> {
        for s in 0..2 {
            let kind = if s == 1 && seq.me1 { fmi2ModelExchange } else { fmi2CoSimulation };
            self.instantiate(s, NameArg::Ok, kind, GuidArg::Ok, ResArg::Ok, CbArg::Ok, false, seq.logging[s])?;
        }
        if seq.init0 {
            self.init(0, 0.0)?;
        }
        Ok(())
    }

    // ---- FMU-state references ------------------------------------------------------------

    fn all_live(&self) -> Vec<usize> {
        let mut v = Vec::new();
        for sl in &self.slots {
            v.extend(sl.handles.iter().map(|h| h.0));
            if !sl.probe.is_null() {
                v.push(sl.probe as usize);
            }
        }
        v
    }

    /// Resolve a state reference: (pointer, Some(index into handles) when it is one of this
    /// instance's states).
    fn resolve(&self, s: usize, r: StateRef) -> (fmi2FMUstate, Option<usize>) {
        let sl = &self.slots[s];
        match r {
            StateRef::Own(k) if !sl.handles.is_empty() => {
                let i = k as usize % sl.handles.len();
                (sl.handles[i].0 as fmi2FMUstate, Some(i))
            }
            StateRef::Other(k) if !self.slots[1 - s].handles.is_empty() => {
                let h = &self.slots[1 - s].handles;
                (h[k as usize % h.len()].0 as fmi2FMUstate, None)
            }
            StateRef::Freed(k) if !sl.freed.is_empty() => (sl.freed[k as usize % sl.freed.len()] as fmi2FMUstate, None),
            StateRef::Garbage => (GARBAGE_STATE as fmi2FMUstate, None),
            _ => (null_mut(), None),
        }
    }

    /// The value to put in `*slot` for an [`Into`]: (value, Some(index) when own).
    fn resolve_into(&self, s: usize, i: IntoArg) -> (Option<fmi2FMUstate>, Option<usize>) {
        let sl = &self.slots[s];
        match i {
            IntoArg::NullPtr => (None, None),
            IntoArg::Own(k) if !sl.handles.is_empty() => {
                let j = k as usize % sl.handles.len();
                (Some(sl.handles[j].0 as fmi2FMUstate), Some(j))
            }
            IntoArg::Foreign if !self.slots[1 - s].handles.is_empty() => (Some(self.slots[1 - s].handles[0].0 as fmi2FMUstate), None),
            IntoArg::Garbage => (Some(GARBAGE_STATE as fmi2FMUstate), None),
            _ => (Some(null_mut()), None),
        }
    }

    fn new_handle(&mut self, s: usize, p: fmi2FMUstate, snap: Snap) -> R<()> {
        if p.is_null() {
            return self.fail("a new FMU state is NULL");
        }
        if self.all_live().contains(&(p as usize)) {
            return self.fail(format!("a new FMU state {p:p} has the address of a live state"));
        }
        let sl = &mut self.slots[s];
        sl.freed.retain(|&a| a != p as usize);
        sl.handles.push((p as usize, snap));
        Ok(())
    }

    // ---- operations ----------------------------------------------------------------------

    pub fn run(&mut self, seq: &Sequence) -> R<()> {
        self.stats.sequences += 1;
        self.at = 0;
        self.prelude(seq)?;
        for (i, c) in seq.calls.iter().enumerate() {
            self.at = i;
            if self.trace {
                eprintln!("  #{i} {c:?}  [slot states {:?} {:?}]", self.slots[0].st, self.slots[1].st);
            }
            self.op(c)?;
        }
        self.at = seq.calls.len();
        self.finish()
    }

    /// Every live instance still works, then it is freed.
    fn finish(&mut self) -> R<()> {
        for s in 0..2 {
            if self.slots[s].c.is_null() {
                continue;
            }
            let api = self.api();
            self.stats.check_calls += 1;
            let st = unsafe { (api.fmi2Reset)(self.slots[s].c) };
            if st != fmi2OK {
                return self.fail(format!("final fmi2Reset returned {} in state {}", status_name(st), self.slots[s].st.name()));
            }
            self.slots[s].st = St::Instantiated;
            self.slots[s].time = 0.0;
            self.slots[s].stop = None;
            self.slots[s].event_time = 0.0;
            // Parameters may have been left at extreme values: only the state machine and a
            // step of a model at its start values are required to work.
            let c = self.slots[s].c;
            let from = self.slots[s].rec_len();
            let mut ok = unsafe { (api.fmi2SetupExperiment)(c, 0, 0.0, 0.0, 0, 0.0) } == fmi2OK;
            ok &= unsafe { (api.fmi2EnterInitializationMode)(c) } == fmi2OK;
            ok &= unsafe { (api.fmi2ExitInitializationMode)(c) } == fmi2OK;
            if self.slots[s].me {
                ok &= unsafe { (api.fmi2EnterContinuousTimeMode)(c) } == fmi2OK;
                ok &= unsafe { (api.fmi2SetTime)(c, 1e-3) } == fmi2OK;
                self.stats.check_calls += 1;
            } else {
                ok &= unsafe { (api.fmi2DoStep)(c, 0.0, 1e-3, 1) } == fmi2OK;
            }
            self.stats.check_calls += 4;
            if !ok {
                return self.fail(format!("after fmi2Reset the instance does not initialize and step: {:?}", self.errors(s, from)));
            }
            self.free_instance(s)?;
        }
        Ok(())
    }

    fn op(&mut self, call: &Call) -> R<()> {
        match call.clone() {
            Call::Instantiate { s, name, kind, guid, res, cb, visible, logging } => self.instantiate(s as usize & 1, name, kind, guid, res, cb, visible, logging),
            Call::FreeInstance { s } => self.free_instance(s as usize & 1),
            Call::SetDebugLogging { s, on, cats, null_array } => self.set_debug_logging(s as usize & 1, on, &cats, null_array),
            Call::Setup { s, tol_defined, tol, start, stop_defined, stop } => self.setup(s as usize & 1, tol_defined, tol.0, start.0, stop_defined, stop.0),
            Call::Enter { s } => self.simple(s as usize & 1, "fmi2EnterInitializationMode"),
            Call::Exit { s } => self.simple(s as usize & 1, "fmi2ExitInitializationMode"),
            Call::Terminate { s } => self.simple(s as usize & 1, "fmi2Terminate"),
            Call::Reset { s } => self.simple(s as usize & 1, "fmi2Reset"),
            Call::Init { s, start } => self.init(s as usize & 1, start.0),
            Call::GetReal { s, vrs, null } => self.get_values(s as usize & 1, "fmi2GetReal", Base::Real, &vrs, null),
            Call::GetInteger { s, vrs, null } => self.get_values(s as usize & 1, "fmi2GetInteger", Base::Integer, &vrs, null),
            Call::GetBoolean { s, vrs, null } => self.get_values(s as usize & 1, "fmi2GetBoolean", Base::Boolean, &vrs, null),
            Call::GetString { s, vrs, null } => self.get_values(s as usize & 1, "fmi2GetString", Base::String, &vrs, null),
            Call::SetReal { s, items, null } => self.set_real(s as usize & 1, &items, null),
            Call::SetInteger { s, items, null } => self.set_int(s as usize & 1, "fmi2SetInteger", Base::Integer, &items, null),
            Call::SetBoolean { s, items, null } => self.set_int(s as usize & 1, "fmi2SetBoolean", Base::Boolean, &items, null),
            Call::SetString { s, items, null } => self.set_string(s as usize & 1, &items, null),
            Call::DoStep { s, t, h, no_prior } => self.do_step(s as usize & 1, t, h.0, no_prior).map(|_| ()),
            Call::Steps { s, n, h, seed } => self.steps(s as usize & 1, n, h.0, seed),
            Call::CancelStep { s } => {
                let api = self.api();
                self.checked(s as usize & 1, "fmi2CancelStep", Want::Reject, true, |c| unsafe { (api.fmi2CancelStep)(c) }).map(|_| ())
            }
            Call::Status { s, which, kind, null_value } => self.status(s as usize & 1, which, kind, null_value),
            Call::GetState { s, into } => self.get_state(s as usize & 1, into),
            Call::SetState { s, st } => self.set_state(s as usize & 1, st),
            Call::FreeState { s, st, null_ptr } => self.free_state(s as usize & 1, st, null_ptr),
            Call::StateSize { s, st, null_size } => self.state_size(s as usize & 1, st, null_size).map(|_| ()),
            Call::Serialize { s, st, size, null_bytes } => self.serialize(s as usize & 1, st, size, null_bytes),
            Call::Deserialize { s, bytes, into } => self.deserialize(s as usize & 1, bytes, into),
            Call::InputDerivatives { s, items, null } => self.input_derivatives(s as usize & 1, &items, null),
            Call::OutputDerivatives { s, items, null } => self.output_derivatives(s as usize & 1, &items, null),
            Call::Directional { s, nu, nz, null } => self.directional(s as usize & 1, nu, nz, null),
            Call::EnterEventMode { s } => self.me_mode(s as usize & 1, "fmi2EnterEventMode"),
            Call::EnterContinuousTimeMode { s } => self.me_mode(s as usize & 1, "fmi2EnterContinuousTimeMode"),
            Call::NewDiscreteStates { s, null } => self.new_discrete_states(s as usize & 1, null).map(|_| ()),
            Call::CompletedIntegratorStep { s, null } => self.completed_integrator_step(s as usize & 1, null),
            Call::SetTime { s, t } => self.set_time(s as usize & 1, t).map(|_| ()),
            Call::SetStates { s, dn, values, null } => {
                let n = (self.ctx.n_states as i64 + dn as i64).max(0) as usize;
                let x: Vec<f64> = (0..n).map(|i| if values.is_empty() { 0.0 } else { values[i % values.len()].0 }).collect();
                self.set_states(s as usize & 1, &x, null).map(|_| ())
            }
            Call::GetMe { s, which, dn, null } => self.get_me(s as usize & 1, which, dn, null).map(|_| ()),
            Call::EulerSteps { s, n, h, seed } => self.euler_steps(s as usize & 1, n, h.0, seed),
        }
    }

    fn set_debug_logging(&mut self, s: usize, on: bool, cats: &[CatArg], null_array: bool) -> R<()> {
        let owned: Vec<Option<CString>> = cats
            .iter()
            .map(|c| match *c {
                CatArg::Known(k) => Some(CString::new(super::rcommon::CATEGORIES[k as usize % 4]).unwrap()),
                CatArg::Unknown => Some(CString::new("logNoSuchCategory").unwrap()),
                CatArg::Null => None,
                CatArg::NonUtf8 => Some(CString::new(vec![0x6cu8, 0xff]).unwrap()),
            })
            .collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(cstr_ptr).collect();
        let valid = !(null_array && !cats.is_empty()) && cats.iter().all(|c| matches!(c, CatArg::Known(_)));
        let api = self.api();
        let arr = if null_array { std::ptr::null() } else { ptrs.as_ptr() };
        let n = ptrs.len();
        self.checked(s, "fmi2SetDebugLogging", if valid { Want::Ok } else { Want::Reject }, true, |c| unsafe {
            (api.fmi2SetDebugLogging)(c, on as fmi2Boolean, n, arr)
        })?;
        Ok(())
    }

    fn setup(&mut self, s: usize, tol_defined: bool, tol: f64, start: f64, stop_defined: bool, stop: f64) -> R<()> {
        let bad = !start.is_finite() || (tol_defined && !(tol.is_finite() && tol > 0.0)) || (stop_defined && (!stop.is_finite() || stop < start));
        let api = self.api();
        let out = self.checked(s, "fmi2SetupExperiment", if bad { Want::Reject } else { Want::Ok }, false, |c| unsafe {
            (api.fmi2SetupExperiment)(c, tol_defined as fmi2Boolean, tol, start, stop_defined as fmi2Boolean, stop)
        })?;
        if out == Out::Ok(fmi2OK) {
            self.slots[s].time = start;
            self.slots[s].stop = if stop_defined { Some(stop) } else { None };
        }
        Ok(())
    }

    fn simple(&mut self, s: usize, func: &'static str) -> R<()> {
        let api = self.api();
        let f = match func {
            "fmi2EnterInitializationMode" => api.fmi2EnterInitializationMode,
            "fmi2ExitInitializationMode" => api.fmi2ExitInitializationMode,
            "fmi2Terminate" => api.fmi2Terminate,
            _ => api.fmi2Reset,
        };
        // Exit runs the model's cross-variable checks: it may reject.
        let want = if func == "fmi2ExitInitializationMode" { Want::Any } else { Want::Ok };
        let out = self.checked(s, func, want, false, |c| unsafe { f(c) })?;
        if out == Out::Ok(fmi2OK) {
            let sl = &mut self.slots[s];
            match func {
                "fmi2EnterInitializationMode" => sl.st = St::Init,
                "fmi2ExitInitializationMode" if sl.me => {
                    sl.st = St::Event;
                    sl.event_time = sl.time;
                }
                "fmi2ExitInitializationMode" => sl.st = St::StepComplete,
                "fmi2Terminate" => sl.st = St::Terminated,
                _ => {
                    sl.st = St::Instantiated;
                    sl.time = 0.0;
                    sl.stop = None;
                    sl.event_time = 0.0;
                }
            }
        }
        if out == Out::Rejected && func != "fmi2ExitInitializationMode" {
            return self.fail(format!("{func} rejected in an allowed state"));
        }
        Ok(())
    }

    fn init(&mut self, s: usize, start: f64) -> R<()> {
        if self.slots[s].st != St::Instantiated || self.slots[s].c.is_null() {
            return Ok(());
        }
        self.setup(s, false, 0.0, start, false, 0.0)?;
        self.simple(s, "fmi2EnterInitializationMode")?;
        self.simple(s, "fmi2ExitInitializationMode")
    }

    fn get_values(&mut self, s: usize, func: &'static str, base: Base, vrs: &[u32], null: Null) -> R<()> {
        let n = vrs.len();
        let valid = n == 0 || (!null.vr() && !null.values() && base != Base::String && vrs.iter().all(|&r| self.ctx.base(r) == Some(base)));
        let vr_p = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let api = self.api();
        let want = if valid { Want::Ok } else { Want::Reject };
        match base {
            Base::Real => {
                let mut buf = vec![f64::from_bits(SENTINEL); n];
                let p = if null.values() { null_mut() } else { buf.as_mut_ptr() };
                // A valid read of a derived value that is not finite (hostile inputs or
                // states) is an fmi2Error saying so, never a value with fmi2OK.
                let from = self.slots[s].rec_len();
                let out = self.checked(s, func, if valid { Want::Any } else { want }, true, |c| unsafe { (api.fmi2GetReal)(c, vr_p, n, p) })?;
                self.check_buffer(func, out, buf.iter().map(|x| x.to_bits() == SENTINEL))?;
                self.finite_or_said_so(s, func, valid, out, from, &buf)?;
            }
            Base::Integer | Base::Boolean => {
                let mut buf = vec![i32::MIN + 7; n];
                let p = if null.values() { null_mut() } else { buf.as_mut_ptr() };
                let f = if base == Base::Integer { api.fmi2GetInteger } else { api.fmi2GetBoolean };
                let out = self.checked(s, func, want, true, |c| unsafe { f(c, vr_p, n, p) })?;
                self.check_buffer(func, out, buf.iter().map(|&x| x == i32::MIN + 7))?;
            }
            Base::String => {
                let mut buf = vec![GARBAGE_STATE as fmi2String; n];
                let p = if null.values() { null_mut() } else { buf.as_mut_ptr() };
                let out = self.checked(s, func, want, true, |c| unsafe { (api.fmi2GetString)(c, vr_p, n, p) })?;
                self.check_buffer(func, out, buf.iter().map(|&x| x as usize == GARBAGE_STATE))?;
            }
        }
        Ok(())
    }

    /// A valid call that handed out values: all finite on OK; rejected only with a reason
    /// saying "not finite" (when the instance logs).
    fn finite_or_said_so(&mut self, s: usize, func: &str, valid: bool, out: Out, from: usize, buf: &[f64]) -> R<()> {
        match out {
            Out::Ok(fmi2OK) => {
                if let Some(x) = buf.iter().find(|x| !x.is_finite()) {
                    return self.fail(format!("{func} returned {x} with fmi2OK in state {}", self.slots[s].st.name()));
                }
            }
            Out::Rejected if valid && self.slots[s].logs => {
                let errs = self.errors(s, from);
                if !errs.first().is_some_and(|m| m.contains("not finite")) {
                    return self.fail(format!("{func}: a valid call was rejected: {errs:?}"));
                }
            }
            Out::Ok(st) if st != fmi2OK => return self.fail(format!("{func} returned {}", status_name(st))),
            _ => {}
        }
        Ok(())
    }

    /// Output buffers: every element written on OK, none on a failure.
    fn check_buffer(&self, func: &str, out: Out, untouched: impl Iterator<Item = bool>) -> R<()> {
        let u: Vec<bool> = untouched.collect();
        match out {
            Out::Ok(fmi2OK) if u.iter().any(|&x| x) => self.fail(format!("{func} returned OK but left output elements unwritten: {u:?}")),
            Out::Refused | Out::Rejected | Out::Broken | Out::NoInstance if !u.iter().all(|&x| x) => {
                self.fail(format!("{func} failed but wrote into the output buffer"))
            }
            _ => Ok(()),
        }
    }

    /// A set that must be rejected whatever the ranges say.
    fn set_must_fail(&self, vrs: &[u32], base: Base, null: Null, nonfinite: bool) -> bool {
        !vrs.is_empty() && (null.vr() || null.values() || nonfinite || vrs.iter().any(|&r| self.ctx.base(r) != Some(base) || !self.ctx.settable_kind(r)))
    }

    /// Read back value references after an accepted set, when the state allows reads.
    fn readable(&self, s: usize) -> bool {
        allowed("fmi2GetReal", self.slots[s].st) && !self.slots[s].c.is_null()
    }

    fn set_real(&mut self, s: usize, items: &[(u32, F)], null: Null) -> R<()> {
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let xs: Vec<f64> = items.iter().map(|i| i.1.0).collect();
        let ct_bad = self.slots[s].st == St::Continuous && vrs.iter().any(|&r| self.ctx.vars.get(r as usize).is_none_or(|v| v.causality != "input"));
        let must_fail = self.set_must_fail(&vrs, Base::Real, null, xs.iter().any(|x| !x.is_finite())) || ct_bad;
        let api = self.api();
        let n = vrs.len();
        let vp = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let xp = if null.values() { std::ptr::null() } else { xs.as_ptr() };
        let out = self.checked(s, "fmi2SetReal", if must_fail { Want::Reject } else if n == 0 { Want::Ok } else { Want::Any }, false, |c| unsafe {
            (api.fmi2SetReal)(c, vp, n, xp)
        })?;
        if out == Out::Ok(fmi2OK) && n > 0 && self.readable(s) {
            // The last occurrence of a value reference wins.
            let mut last: BTreeMap<u32, f64> = BTreeMap::new();
            for (&r, &x) in vrs.iter().zip(&xs) {
                last.insert(r, x);
            }
            let rv: Vec<u32> = last.keys().copied().collect();
            let mut back = vec![f64::NAN; rv.len()];
            self.stats.check_calls += 1;
            let st = unsafe { (api.fmi2GetReal)(self.slots[s].c, rv.as_ptr(), rv.len(), back.as_mut_ptr()) };
            if st != fmi2OK {
                return self.fail(format!("fmi2GetReal of just-set variables returned {}", status_name(st)));
            }
            for ((r, x), y) in last.iter().zip(&back) {
                if x.to_bits() != y.to_bits() {
                    return self.fail(format!("fmi2SetReal(vr {r} = {x:e}) accepted but fmi2GetReal reads {y:e}"));
                }
            }
        }
        Ok(())
    }

    fn set_int(&mut self, s: usize, func: &'static str, base: Base, items: &[(u32, i32)], null: Null) -> R<()> {
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let xs: Vec<i32> = items.iter().map(|i| i.1).collect();
        let must_fail = self.set_must_fail(&vrs, base, null, false);
        let api = self.api();
        let n = vrs.len();
        let vp = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let xp = if null.values() { std::ptr::null() } else { xs.as_ptr() };
        let f = if base == Base::Integer { api.fmi2SetInteger } else { api.fmi2SetBoolean };
        let out = self.checked(s, func, if must_fail { Want::Reject } else if n == 0 { Want::Ok } else { Want::Any }, false, |c| unsafe { f(c, vp, n, xp) })?;
        if out == Out::Ok(fmi2OK) && n > 0 && self.readable(s) && base == Base::Integer {
            let mut last: BTreeMap<u32, i32> = BTreeMap::new();
            for (&r, &x) in vrs.iter().zip(&xs) {
                last.insert(r, x);
            }
            let rv: Vec<u32> = last.keys().copied().collect();
            let mut back = vec![0; rv.len()];
            self.stats.check_calls += 1;
            let st = unsafe { (api.fmi2GetInteger)(self.slots[s].c, rv.as_ptr(), rv.len(), back.as_mut_ptr()) };
            if st != fmi2OK || last.values().copied().collect::<Vec<_>>() != back {
                return self.fail(format!("fmi2SetInteger({last:?}) accepted but fmi2GetInteger reads {back:?} ({})", status_name(st)));
            }
        }
        Ok(())
    }

    fn set_string(&mut self, s: usize, items: &[(u32, bool)], null: Null) -> R<()> {
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let owned: Vec<Option<CString>> = items.iter().map(|i| if i.1 { Some(CString::new("text %s").unwrap()) } else { None }).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(cstr_ptr).collect();
        let api = self.api();
        let n = vrs.len();
        let vp = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let xp = if null.values() { std::ptr::null() } else { ptrs.as_ptr() };
        // No String variables: any non-empty set fails.
        self.checked(s, "fmi2SetString", if n == 0 { Want::Ok } else { Want::Reject }, false, |c| unsafe { (api.fmi2SetString)(c, vp, n, xp) })?;
        Ok(())
    }

    fn do_step(&mut self, s: usize, t: TimeArg, h: f64, no_prior: bool) -> R<Out> {
        let time = self.slots[s].time;
        let current = match t {
            TimeArg::Now => time,
            TimeArg::Rel(r) => time + r.0 * time.abs().max(1.0),
            TimeArg::Abs(a) => a.0,
        };
        let slack = |a: f64, b: f64| 1e-9 * a.abs().max(b.abs()).max(1.0);
        let end = current + h;
        let reject = !current.is_finite()
            || !(h.is_finite() && h > 0.0)
            || (current - time).abs() > slack(current, time)
            || self.slots[s].stop.is_some_and(|stop| end > stop + slack(end, stop));
        // A step whose end time is not finite is refused too (finding F1, fixed).
        let overflow = !reject && !end.is_finite();
        let api = self.api();
        let want = if reject || overflow { Want::Reject } else { Want::OkOrBroken };
        let out = self.checked(s, "fmi2DoStep", want, false, |c| unsafe { (api.fmi2DoStep)(c, current, h, no_prior as fmi2Boolean) })?;
        if out == Out::Ok(fmi2OK) {
            if current < time - slack(current, time) || !time.is_finite() {
                self.stats.finding(
                    "fmi2DoStep accepted a communication point away from the FMU's time",
                    format!("FMU at t = {time:e}, fmi2DoStep({current:e}, {h:e}) -> fmi2OK"),
                );
            }
            self.slots[s].time = end;
            // The FMU's time is exactly current + h.
            let mut t = f64::NAN;
            self.stats.check_calls += 1;
            let st = unsafe { (api.fmi2GetRealStatus)(self.slots[s].c, fmi2LastSuccessfulTime, &mut t) };
            if st != fmi2OK || t.to_bits() != end.to_bits() {
                return self.fail(format!("after fmi2DoStep({current:e}, {h:e}) the FMU's time is {t:e} ({}), expected {end:e}", status_name(st)));
            }
        }
        Ok(out)
    }

    fn steps(&mut self, s: usize, n: u16, h: f64, seed: u64) -> R<()> {
        let mut rng = SplitMix(seed);
        for _ in 0..n {
            if self.slots[s].st != St::StepComplete || self.slots[s].c.is_null() {
                return Ok(());
            }
            let inputs = self.ctx.inputs.clone();
            let vrs: Vec<u32> = inputs.iter().map(|i| i.0).collect();
            let xs: Vec<f64> = inputs.iter().map(|i| i.1 * rng.range(-1.0, 1.0)).collect();
            let api = self.api();
            let c = self.slots[s].c;
            let out = self.checked(s, "fmi2SetReal", Want::Ok, false, |c2| unsafe {
                debug_assert_eq!(c, c2);
                (api.fmi2SetReal)(c2, vrs.as_ptr(), vrs.len(), xs.as_ptr())
            })?;
            let _ = out;
            if self.do_step(s, TimeArg::Now, h, true)? != Out::Ok(fmi2OK) {
                return Ok(());
            }
        }
        Ok(())
    }

    fn status(&mut self, s: usize, which: u8, kind: u32, null_value: bool) -> R<()> {
        let api = self.api();
        let want = if null_value {
            Want::Reject
        } else if (which == 1 && kind == fmi2LastSuccessfulTime) || (which == 3 && kind == fmi2Terminated) {
            Want::Ok
        } else {
            Want::Discard
        };
        let time = self.slots[s].time;
        match which % 5 {
            0 => {
                let mut v: fmi2Status = 77;
                let p = if null_value { null_mut() } else { &mut v as *mut _ };
                let out = self.checked(s, "fmi2GetStatus", want, true, |c| unsafe { (api.fmi2GetStatus)(c, kind, p) })?;
                let _ = out;
            }
            1 => {
                let mut v = f64::from_bits(SENTINEL);
                let p = if null_value { null_mut() } else { &mut v as *mut _ };
                let out = self.checked(s, "fmi2GetRealStatus", want, true, |c| unsafe { (api.fmi2GetRealStatus)(c, kind, p) })?;
                if out == Out::Ok(fmi2OK) && v.to_bits() != time.to_bits() {
                    return self.fail(format!("fmi2LastSuccessfulTime = {v:e}, the oracle's time is {time:e}"));
                }
            }
            2 => {
                let mut v: fmi2Integer = 77;
                let p = if null_value { null_mut() } else { &mut v as *mut _ };
                self.checked(s, "fmi2GetIntegerStatus", want, true, |c| unsafe { (api.fmi2GetIntegerStatus)(c, kind, p) })?;
            }
            3 => {
                let mut v: fmi2Boolean = 77;
                let p = if null_value { null_mut() } else { &mut v as *mut _ };
                let out = self.checked(s, "fmi2GetBooleanStatus", want, true, |c| unsafe { (api.fmi2GetBooleanStatus)(c, kind, p) })?;
                if out == Out::Ok(fmi2OK) && v != fmi2False {
                    return self.fail(format!("fmi2Terminated = {v}, expected fmi2False"));
                }
            }
            _ => {
                let mut v: fmi2String = std::ptr::null();
                let p = if null_value { null_mut() } else { &mut v as *mut _ };
                self.checked(s, "fmi2GetStringStatus", want, true, |c| unsafe { (api.fmi2GetStringStatus)(c, kind, p) })?;
            }
        }
        Ok(())
    }

    fn get_state(&mut self, s: usize, into: IntoArg) -> R<()> {
        let (slot_val, own) = self.resolve_into(s, into);
        let api = self.api();
        let want = match (slot_val, own) {
            (None, _) => Want::Reject,
            (Some(p), _) if p.is_null() => Want::Ok,
            (Some(_), Some(_)) => Want::Ok,
            _ => Want::Reject,
        };
        let mut v = slot_val.unwrap_or(null_mut());
        let before = v;
        let pv: *mut fmi2FMUstate = if slot_val.is_none() { null_mut() } else { &mut v };
        let snap = self.slots[s].snap();
        let out = self.checked(s, "fmi2GetFMUstate", want, true, |c| unsafe { (api.fmi2GetFMUstate)(c, pv) })?;
        match out {
            Out::Ok(_) => {
                if let Some(j) = own {
                    if v != before {
                        return self.fail("fmi2GetFMUstate into an existing state replaced the pointer");
                    }
                    self.slots[s].handles[j].1 = snap;
                } else {
                    self.new_handle(s, v, snap)?;
                }
            }
            _ => {
                if v != before {
                    return self.fail("a failed fmi2GetFMUstate changed *FMUstate");
                }
            }
        }
        Ok(())
    }

    fn set_state(&mut self, s: usize, r: StateRef) -> R<()> {
        let (p, own) = self.resolve(s, r);
        let api = self.api();
        let out = self.checked(s, "fmi2SetFMUstate", if own.is_some() { Want::Ok } else { Want::Reject }, false, |c| unsafe { (api.fmi2SetFMUstate)(c, p) })?;
        if let (Out::Ok(_), Some(j)) = (out, own) {
            let snap = self.slots[s].handles[j].1;
            let sl = &mut self.slots[s];
            sl.st = snap.st;
            sl.time = snap.time;
            sl.stop = snap.stop;
            sl.event_time = snap.event_time;
        }
        Ok(())
    }

    fn free_state(&mut self, s: usize, r: StateRef, null_ptr: bool) -> R<()> {
        let (p, own) = self.resolve(s, r);
        let api = self.api();
        let mut v = p;
        let pv: *mut fmi2FMUstate = if null_ptr { null_mut() } else { &mut v };
        let want = if null_ptr || p.is_null() || own.is_some() { Want::Ok } else { Want::Reject };
        let out = self.checked(s, "fmi2FreeFMUstate", want, true, |c| unsafe { (api.fmi2FreeFMUstate)(c, pv) })?;
        match (out, own) {
            (Out::Ok(_), Some(j)) if !null_ptr => {
                if !v.is_null() {
                    return self.fail("fmi2FreeFMUstate did not set *FMUstate = NULL");
                }
                let (addr, _) = self.slots[s].handles.remove(j);
                self.slots[s].freed.push(addr);
            }
            (Out::Ok(_), _) => {}
            _ => {
                if v != p {
                    return self.fail("a failed fmi2FreeFMUstate changed *FMUstate");
                }
            }
        }
        Ok(())
    }

    fn state_size(&mut self, s: usize, r: StateRef, null_size: bool) -> R<Option<usize>> {
        let (p, own) = self.resolve(s, r);
        let api = self.api();
        let mut n = usize::MAX;
        let pn: *mut usize = if null_size { null_mut() } else { &mut n };
        let want = if own.is_some() && !null_size { Want::Ok } else { Want::Reject };
        let out = self.checked(s, "fmi2SerializedFMUstateSize", want, true, |c| unsafe { (api.fmi2SerializedFMUstateSize)(c, p, pn) })?;
        if out == Out::Ok(fmi2OK) {
            if !(24..1 << 20).contains(&n) {
                return self.fail(format!("fmi2SerializedFMUstateSize = {n}"));
            }
            return Ok(Some(n));
        }
        if !null_size && n != usize::MAX {
            return self.fail("a failed fmi2SerializedFMUstateSize wrote the size");
        }
        Ok(None)
    }

    fn serialize(&mut self, s: usize, r: StateRef, size: SizeArg, null_bytes: bool) -> R<()> {
        let need = self.state_size(s, r, false)?;
        let (p, own) = self.resolve(s, r);
        let base = need.unwrap_or(64);
        let given = match size {
            SizeArg::Exact => base,
            SizeArg::Larger(k) => base + k as usize,
            SizeArg::Smaller(k) => base.saturating_sub(1 + k as usize),
            SizeArg::Zero => 0,
        };
        let mut buf = vec![CANARY; given + 32];
        let bp = if null_bytes { null_mut() } else { buf.as_mut_ptr() as *mut fmi2Byte };
        let valid = own.is_some() && need.is_some_and(|n| given >= n) && !null_bytes;
        let api = self.api();
        let out = self.checked(s, "fmi2SerializeFMUstate", if valid { Want::Ok } else { Want::Reject }, true, |c| unsafe {
            (api.fmi2SerializeFMUstate)(c, p, bp, given)
        })?;
        if buf[given..].iter().any(|&b| b != CANARY) {
            return self.fail(format!("fmi2SerializeFMUstate wrote past the {given} bytes it was given"));
        }
        match out {
            Out::Ok(_) => {
                let n = need.unwrap();
                if buf[n..].iter().any(|&b| b != CANARY) {
                    return self.fail("fmi2SerializeFMUstate wrote more than fmi2SerializedFMUstateSize bytes");
                }
                let snap = self.slots[s].handles[own.unwrap()].1;
                if self.pool.len() < 32 {
                    self.pool.push((buf[..n].to_vec(), snap));
                }
            }
            _ => {
                if buf.iter().any(|&b| b != CANARY) {
                    return self.fail("a failed fmi2SerializeFMUstate wrote into the buffer");
                }
            }
        }
        Ok(())
    }

    fn deserialize(&mut self, s: usize, b: Bytes, into: IntoArg) -> R<()> {
        let pool_at = |k: u8| k as usize % self.pool.len();
        // (bytes, the snapshot when they are valid, NULL pointer)
        let (bytes, valid, null_ptr): (Vec<u8>, Option<Snap>, bool) = match b {
            Bytes::Pool(k) => {
                let (b, sn) = &self.pool[pool_at(k)];
                (b.clone(), Some(*sn), false)
            }
            Bytes::Truncate { src, keep } => {
                let (b, sn) = &self.pool[pool_at(src)];
                let keep = keep as usize % (b.len() + 1);
                (b[..keep].to_vec(), if keep == b.len() { Some(*sn) } else { None }, false)
            }
            Bytes::Flip { src, pos, bit } => {
                let (b, _) = &self.pool[pool_at(src)];
                let mut c = b.clone();
                let i = pos as usize % c.len();
                c[i] ^= 1 << (bit % 8);
                (c, None, false)
            }
            Bytes::Mutate { src, seed, n } => {
                let (b, sn) = &self.pool[pool_at(src)];
                let mut c = b.clone();
                let mut rng = SplitMix(seed);
                for _ in 0..n.max(1) {
                    let i = rng.below(c.len());
                    c[i] = rng.next_u64() as u8;
                }
                let same = c == *b;
                (c, if same { Some(*sn) } else { None }, false)
            }
            Bytes::OtherFmu => (self.ctx.other_bytes.clone(), None, false),
            Bytes::Garbage { len, seed } => {
                let mut rng = SplitMix(seed);
                let mut c: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
                if c.len() > 12 && seed % 2 == 0 {
                    // A right header prefix, garbage after it.
                    c[..8].copy_from_slice(b"RSFMU2ST");
                    c[8..12].copy_from_slice(&2u32.to_le_bytes());
                }
                (c, None, false)
            }
            Bytes::Empty => (Vec::new(), None, false),
            Bytes::NullWithLen(n) => (vec![0; n as usize], None, true),
        };
        if valid.is_none() {
            self.stats.corrupted_states += 1;
        }
        let (slot_val, own) = self.resolve_into(s, into);
        let slot_ok = matches!(slot_val, Some(p) if p.is_null()) || own.is_some();
        // A state taken at a non-finite time (see the fmi2DoStep finding) is refused by the
        // FMU's content check: tolerated here, and reported.
        // A state of the other interface (a CS state into an ME instance or back) is refused.
        let valid = valid.filter(|sn| sn.me == self.slots[s].me);
        let odd_time = valid.is_some_and(|sn| !sn.time.is_finite());
        let want = if odd_time && slot_ok {
            Want::Any
        } else if valid.is_some() && slot_ok {
            Want::Ok
        } else {
            Want::Reject
        };
        let mut v = slot_val.unwrap_or(null_mut());
        let before = v;
        let pv: *mut fmi2FMUstate = if slot_val.is_none() { null_mut() } else { &mut v };
        let bp = if null_ptr { std::ptr::null() } else { bytes.as_ptr() as *const fmi2Byte };
        let n = bytes.len();
        let api = self.api();
        let out = self.checked(s, "fmi2DeSerializeFMUstate", want, true, |c| unsafe { (api.fmi2DeSerializeFMUstate)(c, bp, n, pv) })?;
        if odd_time && out == Out::Rejected {
            self.stats.finding(
                "fmi2DeSerializeFMUstate rejects a state this FMU serialized (its time is not finite)",
                format!("state at t = {}", valid.unwrap().time),
            );
        }
        match out {
            Out::Ok(_) => {
                let snap = valid.unwrap();
                if let Some(j) = own {
                    if v != before {
                        return self.fail("fmi2DeSerializeFMUstate into an existing state replaced the pointer");
                    }
                    self.slots[s].handles[j].1 = snap;
                } else {
                    self.new_handle(s, v, snap)?;
                }
            }
            _ => {
                if v != before {
                    return self.fail("a failed fmi2DeSerializeFMUstate changed *FMUstate");
                }
            }
        }
        Ok(())
    }

    // ---- Model Exchange ------------------------------------------------------------------

    /// `fmi2EnterEventMode` / `fmi2EnterContinuousTimeMode`: always accepted where allowed.
    fn me_mode(&mut self, s: usize, func: &'static str) -> R<()> {
        let api = self.api();
        let f = if func == "fmi2EnterEventMode" { api.fmi2EnterEventMode } else { api.fmi2EnterContinuousTimeMode };
        let out = self.checked(s, func, Want::Ok, false, |c| unsafe { f(c) })?;
        if out == Out::Ok(fmi2OK) {
            let sl = &mut self.slots[s];
            if func == "fmi2EnterEventMode" {
                sl.st = St::Event;
                sl.event_time = sl.time;
            } else {
                sl.st = St::Continuous;
            }
        }
        Ok(())
    }

    /// `fmi2NewDiscreteStates`: converges at once, the next time event lies ahead.
    fn new_discrete_states(&mut self, s: usize, null: bool) -> R<Out> {
        let api = self.api();
        let mut info = fmi2EventInfo {
            newDiscreteStatesNeeded: 77,
            terminateSimulation: 77,
            nominalsOfContinuousStatesChanged: 77,
            valuesOfContinuousStatesChanged: 77,
            nextEventTimeDefined: 77,
            nextEventTime: f64::from_bits(SENTINEL),
        };
        let p: *mut fmi2EventInfo = if null { null_mut() } else { &mut info };
        let out = self.checked(s, "fmi2NewDiscreteStates", if null { Want::Reject } else { Want::Ok }, false, |c| unsafe { (api.fmi2NewDiscreteStates)(c, p) })?;
        let time = self.slots[s].time;
        if out == Out::Ok(fmi2OK) {
            let flags = [info.newDiscreteStatesNeeded, info.terminateSimulation, info.nominalsOfContinuousStatesChanged, info.valuesOfContinuousStatesChanged];
            let next_ok = match info.nextEventTimeDefined {
                fmi2False => true,
                fmi2True => info.nextEventTime.is_finite() && info.nextEventTime > time,
                _ => false,
            };
            if flags != [fmi2False; 4] || !next_ok {
                return self.fail(format!("fmi2NewDiscreteStates at t = {time:e} answered {info:?}"));
            }
        } else if info.nextEventTimeDefined != 77 || info.nextEventTime.to_bits() != SENTINEL {
            return self.fail("a failed fmi2NewDiscreteStates wrote into fmi2EventInfo");
        }
        Ok(out)
    }

    /// `fmi2CompletedIntegratorStep`: no step event, no termination, nothing changes.
    fn completed_integrator_step(&mut self, s: usize, null: bool) -> R<()> {
        let api = self.api();
        let (mut enter, mut term) = (77, 77);
        let (pe, pt): (*mut fmi2Boolean, *mut fmi2Boolean) = if null { (null_mut(), null_mut()) } else { (&mut enter, &mut term) };
        let out = self.checked(s, "fmi2CompletedIntegratorStep", if null { Want::Reject } else { Want::Ok }, true, |c| unsafe {
            (api.fmi2CompletedIntegratorStep)(c, fmi2True, pe, pt)
        })?;
        if out == Out::Ok(fmi2OK) && (enter, term) != (fmi2False, fmi2False) {
            return self.fail(format!("fmi2CompletedIntegratorStep answered enterEventMode = {enter}, terminateSimulation = {term}"));
        }
        Ok(())
    }

    /// `fmi2SetTime`: finite and not before the latest event (relative slack 1e-9).
    fn set_time(&mut self, s: usize, t: TimeArg) -> R<Out> {
        let time = self.slots[s].time;
        let target = match t {
            TimeArg::Now => time,
            TimeArg::Rel(r) => time + r.0 * time.abs().max(1.0),
            TimeArg::Abs(a) => a.0,
        };
        let ev = self.slots[s].event_time;
        let slack = 1e-9 * target.abs().max(ev.abs()).max(1.0);
        let reject = !target.is_finite() || target < ev - slack;
        let api = self.api();
        let out = self.checked(s, "fmi2SetTime", if reject { Want::Reject } else { Want::Ok }, false, |c| unsafe { (api.fmi2SetTime)(c, target) })?;
        if out == Out::Ok(fmi2OK) {
            self.slots[s].time = target;
        }
        Ok(out)
    }

    /// `fmi2SetContinuousStates` with `x.len()` values.
    fn set_states(&mut self, s: usize, x: &[f64], null: bool) -> R<Out> {
        let n = x.len();
        let reject = n != self.ctx.n_states || (null && n > 0) || x.iter().any(|v| !v.is_finite());
        let api = self.api();
        let p = if null { std::ptr::null() } else { x.as_ptr() };
        self.checked(s, "fmi2SetContinuousStates", if reject { Want::Reject } else { Want::Ok }, false, |c| unsafe { (api.fmi2SetContinuousStates)(c, p, n) })
    }

    /// One of the ME getters (0 derivatives, 1 event indicators, 2 states, 3 nominals) with
    /// the right length + `dn`; the values when it answered OK.
    fn get_me(&mut self, s: usize, which: u8, dn: i8, null: bool) -> R<Option<Vec<f64>>> {
        let api = self.api();
        let (func, f, expected) = match which % 4 {
            0 => ("fmi2GetDerivatives", api.fmi2GetDerivatives, self.ctx.n_states),
            1 => ("fmi2GetEventIndicators", api.fmi2GetEventIndicators, self.ctx.n_indicators),
            2 => ("fmi2GetContinuousStates", api.fmi2GetContinuousStates, self.ctx.n_states),
            _ => ("fmi2GetNominalsOfContinuousStates", api.fmi2GetNominalsOfContinuousStates, self.ctx.n_states),
        };
        let n = (expected as i64 + dn as i64).max(0) as usize;
        let valid = n == expected && !(null && n > 0);
        // Derivatives and event indicators of hostile states/inputs may overflow: then an
        // error saying "not finite"; states and nominals are always finite.
        let want = if !valid {
            Want::Reject
        } else if which % 4 < 2 {
            Want::Any
        } else {
            Want::Ok
        };
        let mut buf = vec![f64::from_bits(SENTINEL); n];
        let p = if null { null_mut() } else { buf.as_mut_ptr() };
        let from = self.slots[s].rec_len();
        let out = self.checked(s, func, want, true, |c| unsafe { f(c, p, n) })?;
        self.check_buffer(func, out, buf.iter().map(|x| x.to_bits() == SENTINEL))?;
        self.finite_or_said_so(s, func, valid, out, from, &buf)?;
        if out == Out::Ok(fmi2OK) && which % 4 == 3 && buf.iter().any(|&x| x <= 0.0) {
            return self.fail(format!("{func}: nominal values must be > 0: {buf:?}"));
        }
        Ok((out == Out::Ok(fmi2OK)).then_some(buf))
    }

    /// The integrator's loop, explicit Euler: event iteration first when in Event Mode.
    fn euler_steps(&mut self, s: usize, n: u16, h: f64, seed: u64) -> R<()> {
        if self.slots[s].c.is_null() || !self.slots[s].me {
            return Ok(());
        }
        if self.slots[s].st == St::Event {
            if self.new_discrete_states(s, false)? != Out::Ok(fmi2OK) {
                return Ok(());
            }
            self.me_mode(s, "fmi2EnterContinuousTimeMode")?;
        }
        let mut rng = SplitMix(seed);
        for _ in 0..n {
            if self.slots[s].st != St::Continuous {
                return Ok(());
            }
            let inputs = self.ctx.inputs.clone();
            let vrs: Vec<u32> = inputs.iter().map(|i| i.0).collect();
            let xs: Vec<f64> = inputs.iter().map(|i| i.1 * rng.range(-1.0, 1.0)).collect();
            let api = self.api();
            self.checked(s, "fmi2SetReal", Want::Ok, false, |c| unsafe { (api.fmi2SetReal)(c, vrs.as_ptr(), vrs.len(), xs.as_ptr()) })?;
            let Some(dx) = self.get_me(s, 0, 0, false)? else { return Ok(()) };
            let Some(x) = self.get_me(s, 2, 0, false)? else { return Ok(()) };
            let xn: Vec<f64> = x.iter().zip(&dx).map(|(a, b)| a + h * b).collect();
            let t = self.slots[s].time;
            if self.set_time(s, TimeArg::Abs(F(t + h)))? != Out::Ok(fmi2OK) {
                return Ok(());
            }
            if self.set_states(s, &xn, false)? != Out::Ok(fmi2OK) {
                return Ok(());
            }
            self.completed_integrator_step(s, false)?;
        }
        Ok(())
    }

    fn input_derivatives(&mut self, s: usize, items: &[(u32, i32, F)], null: Null) -> R<()> {
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let orders: Vec<i32> = items.iter().map(|i| i.1).collect();
        let xs: Vec<f64> = items.iter().map(|i| i.2.0).collect();
        let n = vrs.len();
        let must_fail = n > 0
            && (null.vr()
                || null.values()
                || xs.iter().any(|x| !x.is_finite())
                || orders.iter().any(|&o| o < 1)
                || vrs.iter().any(|&r| self.ctx.base(r) != Some(Base::Real) || self.ctx.vars[r as usize].causality != "input"));
        let vp = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let xp = if null.values() { std::ptr::null() } else { xs.as_ptr() };
        let api = self.api();
        self.checked(s, "fmi2SetRealInputDerivatives", if must_fail { Want::Reject } else if n == 0 { Want::Ok } else { Want::Any }, false, |c| unsafe {
            (api.fmi2SetRealInputDerivatives)(c, vp, n, orders.as_ptr(), xp)
        })?;
        Ok(())
    }

    fn output_derivatives(&mut self, s: usize, items: &[(u32, i32)], null: Null) -> R<()> {
        let vrs: Vec<u32> = items.iter().map(|i| i.0).collect();
        let orders: Vec<i32> = items.iter().map(|i| i.1).collect();
        let n = vrs.len();
        let must_fail = n > 0
            && (null.vr()
                || null.values()
                || orders.iter().any(|&o| o < 1)
                || vrs.iter().any(|&r| self.ctx.base(r) != Some(Base::Real) || self.ctx.vars[r as usize].causality != "output"));
        let mut buf = vec![f64::from_bits(SENTINEL); n];
        let vp = if null.vr() { std::ptr::null() } else { vrs.as_ptr() };
        let bp = if null.values() { null_mut() } else { buf.as_mut_ptr() };
        let api = self.api();
        let from = self.slots[s].rec_len();
        let out = self.checked(s, "fmi2GetRealOutputDerivatives", if must_fail { Want::Reject } else if n == 0 { Want::Ok } else { Want::Any }, true, |c| unsafe {
            (api.fmi2GetRealOutputDerivatives)(c, vp, n, orders.as_ptr(), bp)
        })?;
        self.check_buffer("fmi2GetRealOutputDerivatives", out, buf.iter().map(|x| x.to_bits() == SENTINEL))?;
        // never a non-finite value with fmi2OK (rejections have other reasons too: orders)
        self.finite_or_said_so(s, "fmi2GetRealOutputDerivatives", false, out, from, &buf)?;
        Ok(())
    }

    fn directional(&mut self, s: usize, nu: u8, nz: u8, null: bool) -> R<()> {
        // The first Real input of the FMU: never an unknown, always a valid known (in
        // Co-Simulation and Model Exchange).
        // An FMU without a Real input (the road): its first Real output, a valid unknown and
        // never a known.
        let (var, want) = match self.ctx.inputs.first() {
            // Any unknown (here an input), or a NULL array with a nonzero length, is rejected;
            // only knowns alone pass.
            Some(&(input, _)) => (input, if nu > 0 || (null && nz > 0) { Want::Reject } else { Want::Ok }),
            None => {
                let output = self.ctx.vars.iter().position(|v| v.base == Base::Real && v.causality == "output").expect("a Real output") as u32;
                (output, if nz > 0 || (null && nu > 0) { Want::Reject } else { Want::Ok })
            }
        };
        let u = vec![var; nu as usize];
        let z = vec![var; nz as usize];
        let dv = vec![1.0; nz as usize];
        let mut dz = vec![f64::from_bits(SENTINEL); nu as usize];
        let api = self.api();
        let (up, zp) = if null { (std::ptr::null(), std::ptr::null()) } else { (u.as_ptr(), z.as_ptr()) };
        let out = self.checked(s, "fmi2GetDirectionalDerivative", want, true, |c| unsafe {
            (api.fmi2GetDirectionalDerivative)(c, up, nu as usize, zp, nz as usize, dv.as_ptr(), dz.as_mut_ptr())
        })?;
        if out != Out::Ok(fmi2OK) || nu == 0 {
            self.check_buffer("fmi2GetDirectionalDerivative", Out::Rejected, dz.iter().map(|x| x.to_bits() == SENTINEL))?;
        }
        Ok(())
    }
}

impl Drop for Harness<'_> {
    fn drop(&mut self) {
        // A failed sequence leaves instances behind: free them (recorders outlive them).
        for s in 0..2 {
            if !self.slots[s].c.is_null() {
                unsafe { (self.ctx.lib.api.fmi2FreeInstance)(self.slots[s].c) };
                self.slots[s].c = null_mut();
            }
        }
    }
}

use super::rcommon::Record;

/// A message reduced to its kind: the words before the first value, names and numbers
/// replaced, so `variable `k_d` (vr 6): value -1 rejected` and the same for `rho` map together.
pub fn reason_class(msg: &str) -> String {
    let body = msg.split_once(": ").map_or(msg, |(_, b)| b);
    // Pointers and GUIDs are values too.
    let body: String = body
        .split(' ')
        .map(|w| if w.starts_with("0x") || w.starts_with('{') || w.starts_with("`0x") { "P" } else { w })
        .collect::<Vec<_>>()
        .join(" ");
    let body = body.as_str();
    let mut out = String::new();
    let mut in_tick = false;
    for ch in body.chars() {
        if ch == '`' {
            in_tick = !in_tick;
            if !in_tick {
                out.push_str("`x`");
            }
            continue;
        }
        if in_tick {
            continue;
        }
        if ch.is_ascii_digit() || ch == '.' || ch == '-' || ch == '+' {
            if !out.ends_with('N') {
                out.push('N');
            }
            continue;
        }
        out.push(ch);
    }
    out.split_whitespace().take(7).collect::<Vec<_>>().join(" ")
}
