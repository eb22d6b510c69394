//! Full lifecycles through the `fmi` crate (0.8) as an independent importer: instantiate, setup,
//! initialization, inputs, 1000 steps, outputs, terminate, reset, an identical second run,
//! free; two instances side by side; the model description seen by the importer.

use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use integration_tests::importer::{self, instantiate, real, reals, set};
use integration_tests::vr::{car, damper};
use integration_tests::{assert_bits_eq, assert_rel, logcap};
use std::f64::consts::TAU;

const H: f64 = 1e-3;
const N: usize = 1000;

/// The damper's piston velocity schedule: 0.2 m/s amplitude at 2 Hz.
fn v_rel_at(t: f64) -> f64 {
    0.2 * (TAU * 2.0 * t).sin()
}

/// Initialize a damper with the given parameters (set in Initialization Mode).
fn init_damper(inst: &mut InstanceCS, params: &[(u32, f64)]) {
    Common::setup_experiment(inst, Some(1e-6), 0.0, Some(N as f64 * H)).expect("fmi2SetupExperiment");
    Common::enter_initialization_mode(inst).expect("fmi2EnterInitializationMode");
    for &(vr, v) in params {
        set(inst, &[vr], &[v]);
    }
    Common::exit_initialization_mode(inst).expect("fmi2ExitInitializationMode");
}

/// N steps of the velocity schedule at coil voltage `u`; returns [F, w, P_coil, E] after each.
fn run_damper(inst: &mut InstanceCS, u: f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(4 * N);
    for i in 0..N {
        let t = i as f64 * H;
        set(inst, &[damper::V_REL(), damper::U()], &[v_rel_at(t), u]);
        inst.do_step(t, H, true).unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}: {e}"));
        out.extend(reals(inst, &[damper::F(), damper::W(), damper::P_COIL(), damper::E_DISSIPATED()]));
    }
    out
}

#[test]
fn damper_full_lifecycle() {
    let (mut inst, name) = instantiate("mr_damper", "lifecycle-damper");
    assert_eq!(Common::get_version(&inst), "2.0");
    assert_eq!(Common::get_types_platform(&inst), "default");
    let params = [(damper::K_D(), 600.0), (damper::R_COIL(), 2.0), (damper::W_START(), -0.25)];
    init_damper(&mut inst, &params);
    // After initialization, before any step: w = w_start, no energy yet.
    assert_eq!(real(&mut inst, damper::W()), -0.25);
    assert_eq!(real(&mut inst, damper::E_DISSIPATED()), 0.0);
    let first = run_damper(&mut inst, 1.5);
    assert_rel(inst.last_successful_time().expect("fmi2GetRealStatus"), 1.0, 1e-12, "last successful time after 1000 x 1 ms");
    for (i, c) in first.chunks(4).enumerate() {
        let [f, w, p, _e] = [c[0], c[1], c[2], c[3]];
        assert!(f.is_finite() && w.is_finite(), "step {i}: F = {f}, w = {w}");
        assert!(w.abs() <= 1.0, "step {i}: |w| = {} > 1", w.abs());
        assert_eq!(p, 1.5 * 1.5 / 2.0, "step {i}: P_coil = u^2/R_coil");
    }
    // Two full cycles of a passive damper: positive dissipated energy, of the right order
    // (the viscous part alone dissipates k_d * integral v^2 = 600 * 0.02 = 12 J).
    let e_end = first[4 * N - 1];
    assert!(e_end > 12.0, "E_dissipated after 2 cycles = {e_end} J, expected > 12 J (viscous part alone)");
    Common::terminate(&mut inst).expect("fmi2Terminate");
    // Outputs stay readable after fmi2Terminate.
    assert_eq!(real(&mut inst, damper::E_DISSIPATED()).to_bits(), e_end.to_bits());
    Common::reset(&mut inst).expect("fmi2Reset");
    // After reset the start values are back (read in Initialization Mode).
    Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
    Common::enter_initialization_mode(&mut inst).unwrap();
    for (vr, var) in [(damper::K_D(), "k_d"), (damper::R_COIL(), "R_coil"), (damper::W_START(), "w_start")] {
        assert_eq!(real(&mut inst, vr), importer::start_value("mr_damper", var), "`{var}` after fmi2Reset is not its start value");
    }
    assert_eq!(real(&mut inst, damper::W()), importer::start_value("mr_damper", "w_start"), "w after fmi2Reset");
    Common::reset(&mut inst).expect("fmi2Reset from Initialization Mode");
    init_damper(&mut inst, &params);
    let second = run_damper(&mut inst, 1.5);
    assert_bits_eq(&first, &second, "damper: run after fmi2Reset vs first run");
    Common::terminate(&mut inst).unwrap();
    drop(inst); // fmi2FreeInstance
    let errors: Vec<_> = logcap::messages_for(&name).into_iter().filter(|m| m.level <= log::Level::Warn).collect();
    assert!(errors.is_empty(), "errors/warnings logged during a valid lifecycle:\n{}", logcap::render(&errors));
}

fn init_car(inst: &mut InstanceCS, reals_: &[(u32, f64)], road: i32) {
    Common::setup_experiment(inst, None, 0.0, Some(N as f64 * H)).expect("fmi2SetupExperiment");
    Common::enter_initialization_mode(inst).expect("fmi2EnterInitializationMode");
    for &(vr, v) in reals_ {
        set(inst, &[vr], &[v]);
    }
    Common::set_integer(inst, &[car::ROAD()], &[road]).expect("fmi2SetInteger(road)");
    Common::exit_initialization_mode(inst).expect("fmi2ExitInitializationMode");
}

/// N steps with F_d = f_d; returns every Real output after each step.
fn run_car(inst: &mut InstanceCS, f_d: impl Fn(f64) -> f64) -> Vec<f64> {
    let mut out = Vec::with_capacity(car::OUTPUTS().len() * N);
    for i in 0..N {
        let t = i as f64 * H;
        set(inst, &[car::F_D()], &[f_d(t)]);
        inst.do_step(t, H, true).unwrap_or_else(|e| panic!("fmi2DoStep at t = {t}: {e}"));
        out.extend(reals(inst, car::OUTPUTS()));
    }
    out
}

#[test]
fn quarter_car_full_lifecycle() {
    let (mut inst, name) = instantiate("quarter_car", "lifecycle-car");
    // Passive suspension, default square bump (0.05 m from 0.5 s to 1.0 s).
    let params = [
        (car::M_B(), 342.0),
        (car::M_W(), 38.0),
        (car::K(), 12500.0),
        (car::K_T(), 76000.0),
        (car::C_S(), 1500.0),
        (car::BUMP_START(), 0.5),
        (car::BUMP_WIDTH(), 0.5),
        (car::BUMP_HEIGHT(), 0.05),
    ];
    init_car(&mut inst, &params, car::ROAD_BUMP);
    for vr in car::STATES() {
        assert_eq!(real(&mut inst, *vr), 0.0, "state {vr} at the start (static equilibrium)");
    }
    let first = run_car(&mut inst, |_| 0.0);
    let n_out = car::OUTPUTS().len();
    let col = |vr: u32| car::OUTPUTS().iter().position(|&v| v == vr).unwrap();
    let mut z_b_max: f64 = 0.0;
    for (i, c) in first.chunks(n_out).enumerate() {
        let t = (i + 1) as f64 * H;
        assert!(c.iter().all(|x| x.is_finite()), "t = {t}: non-finite output {c:?}");
        let (z_b, z_w, v_b, v_w) = (c[col(car::Z_B())], c[col(car::Z_W())], c[col(car::V_B())], c[col(car::V_W())]);
        assert_eq!(c[col(car::X_REL())], z_b - z_w, "t = {t}: x_rel = z_b - z_w");
        assert_eq!(c[col(car::V_REL())], v_b - v_w, "t = {t}: v_rel = v_b - v_w");
        // The road, away from the edges (on an edge the communication point may sit a few ulps
        // either side).
        if (t - 0.5).abs() > 1e-9 && (t - 1.0).abs() > 1e-9 {
            let expected = if (0.5..1.0).contains(&t) { 0.05 } else { 0.0 };
            assert_eq!(c[col(car::Z_R_USED())], expected, "t = {t}: z_r_used");
            assert_rel(c[col(car::F_TYRE())], 76000.0 * (expected - z_w), 1e-12, &format!("t = {t}: F_tyre = k_t (z_r - z_w)"));
        }
        if t < 0.5 - 1e-9 {
            assert_eq!(z_b, 0.0, "t = {t}: the body moves before the bump");
        }
        z_b_max = z_b_max.max(z_b);
    }
    assert!(z_b_max > 0.02 && z_b_max < 0.1, "the bump of 0.05 m lifts the body by {z_b_max} m");
    Common::terminate(&mut inst).expect("fmi2Terminate");
    Common::reset(&mut inst).expect("fmi2Reset");
    init_car(&mut inst, &params, car::ROAD_BUMP);
    let second = run_car(&mut inst, |_| 0.0);
    assert_bits_eq(&first, &second, "quarter car: run after fmi2Reset vs first run");
    Common::terminate(&mut inst).unwrap();
    drop(inst);
    let errors: Vec<_> = logcap::messages_for(&name).into_iter().filter(|m| m.level <= log::Level::Warn).collect();
    assert!(errors.is_empty(), "errors/warnings logged during a valid lifecycle:\n{}", logcap::render(&errors));
}

/// Two damper instances with different parameters, stepped alternately, each equal (bit for
/// bit) to a run of the same configuration alone.
#[test]
fn two_damper_instances_are_independent() {
    let pa = [(damper::K_D(), 500.0)];
    let pb = [(damper::K_D(), 1200.0), (damper::K_WA(), 300.0), (damper::RHO(), 40.0), (damper::W_START(), 0.3)];
    let (mut a, _) = instantiate("mr_damper", "side-a");
    let (mut b, _) = instantiate("mr_damper", "side-b");
    init_damper(&mut a, &pa);
    init_damper(&mut b, &pb);
    let mut ta = Vec::new();
    let mut tb = Vec::new();
    for i in 0..N {
        let t = i as f64 * H;
        set(&mut a, &[damper::V_REL(), damper::U()], &[v_rel_at(t), 0.5]);
        set(&mut b, &[damper::V_REL(), damper::U()], &[-0.5 * v_rel_at(t), 2.0]);
        a.do_step(t, H, true).unwrap();
        b.do_step(t, H, true).unwrap();
        ta.extend(reals(&mut a, &[damper::F(), damper::W(), damper::P_COIL(), damper::E_DISSIPATED()]));
        tb.extend(reals(&mut b, &[damper::F(), damper::W(), damper::P_COIL(), damper::E_DISSIPATED()]));
    }
    drop(b);
    drop(a);
    let alone = |p: &[(u32, f64)], scale: f64, u: f64| {
        let (mut x, _) = instantiate("mr_damper", "alone");
        init_damper(&mut x, p);
        let mut tr = Vec::new();
        for i in 0..N {
            let t = i as f64 * H;
            set(&mut x, &[damper::V_REL(), damper::U()], &[scale * v_rel_at(t), u]);
            x.do_step(t, H, true).unwrap();
            tr.extend(reals(&mut x, &[damper::F(), damper::W(), damper::P_COIL(), damper::E_DISSIPATED()]));
        }
        tr
    };
    assert_bits_eq(&ta, &alone(&pa, 1.0, 0.5), "instance A side by side vs alone");
    assert_bits_eq(&tb, &alone(&pb, -0.5, 2.0), "instance B side by side vs alone");
    assert!(ta != tb, "the two configurations should differ");
}

/// Two quarter cars (different masses and roads) side by side, each equal to a run alone.
#[test]
fn two_quarter_car_instances_are_independent() {
    let pa: [(u32, f64); 1] = [(car::C_S(), 1000.0)];
    let pb: [(u32, f64); 4] = [(car::M_B(), 250.0), (car::K(), 20000.0), (car::BUMP_START(), 0.1), (car::BUMP_HEIGHT(), -0.03)];
    let (mut a, _) = instantiate("quarter_car", "side-car-a");
    let (mut b, _) = instantiate("quarter_car", "side-car-b");
    init_car(&mut a, &pa, car::ROAD_BUMP);
    init_car(&mut b, &pb, car::ROAD_STEP);
    let (mut ta, mut tb) = (Vec::new(), Vec::new());
    for i in 0..N {
        let t = i as f64 * H;
        set(&mut a, &[car::F_D()], &[0.0]);
        set(&mut b, &[car::F_D()], &[50.0 * (TAU * t).sin()]);
        a.do_step(t, H, true).unwrap();
        b.do_step(t, H, true).unwrap();
        ta.extend(reals(&mut a, car::OUTPUTS()));
        tb.extend(reals(&mut b, car::OUTPUTS()));
    }
    drop((a, b));
    let alone = |p: &[(u32, f64)], road: i32, f: &dyn Fn(f64) -> f64| {
        let (mut x, _) = instantiate("quarter_car", "alone-car");
        init_car(&mut x, p, road);
        run_car(&mut x, f)
    };
    assert_bits_eq(&ta, &alone(&pa, car::ROAD_BUMP, &|_| 0.0), "car A side by side vs alone");
    assert_bits_eq(&tb, &alone(&pb, car::ROAD_STEP, &|t| 50.0 * (TAU * t).sin()), "car B side by side vs alone");
}

/// The packaged XML as the `fmi` crate reads it: every variable of `docs/contract.md` with its
/// causality, value reference = row index (the rule of the variable tables), unique names, no
/// inputs or outputs beyond the contract (extra parameters are allowed), the capabilities the
/// runtime implements, the log categories.
#[test]
fn model_descriptions_match_the_contract() {
    for (name, table) in [("mr_damper", damper::ALL), ("quarter_car", car::ALL)] {
        let md = importer::import(name).model_description();
        assert_eq!(md.fmi_version, "2.0");
        let cs = md.co_simulation.as_ref().unwrap_or_else(|| panic!("{name}: no CoSimulation element"));
        assert_eq!(cs.model_identifier, name);
        let me = md.model_exchange.as_ref().unwrap_or_else(|| panic!("{name}: no ModelExchange element"));
        assert_eq!(me.model_identifier, name, "{name}: one library for both interfaces");
        let vars = &md.model_variables.variables;
        for (row, v) in vars.iter().enumerate() {
            assert_eq!(v.value_reference as usize, row, "{name}: `{}` has value reference {} but is row {row}", v.name, v.value_reference);
            assert_eq!(vars.iter().filter(|w| w.name == v.name).count(), 1, "{name}: `{}` declared twice", v.name);
            let c = v.causality.to_string();
            if c == "input" || c == "output" {
                assert!(table.iter().any(|(n, _)| *n == v.name), "{name}: {c} `{}` is not in docs/contract.md", v.name);
            }
        }
        for &(var, causality) in table {
            let sv = md.model_variable_by_name(var).unwrap_or_else(|e| panic!("{name}: no variable `{var}`: {e}"));
            assert_eq!(sv.causality.to_string(), causality, "{name}: causality of `{var}`");
            // The common lookup (used by every test) agrees with the fmi crate's parse.
            assert_eq!(integration_tests::vr::vr(name, var), sv.value_reference, "{name}: value reference of `{var}`");
        }
        let cats: Vec<&str> =
            md.log_categories.as_ref().map(|c| c.categories.iter().map(|c| c.name.as_str()).collect()).unwrap_or_default();
        assert_eq!(cats, ["logStatusError", "logStatusWarning", "logEvents", "logCalls"], "{name}: log categories");
    }
}

/// `ModelStructure/Outputs` lists every output once, with the direct feed-through of
/// `docs/contract.md` (F <- v_rel, u; P_coil <- u; a_b <- F_d; z_r_used, F_tyre <- z_r), and the
/// binary behaves accordingly: changing an input before any step changes exactly the outputs
/// that declare a dependency on it. Besides inputs, the dependencies list only continuous
/// states (the knowns of Model Exchange; a `der(<name>)` variable exists for each).
#[test]
fn declared_feed_through_matches_the_contract_and_the_binary() {
    /// (output, the inputs it depends on directly).
    type FeedThrough = &'static [(&'static str, &'static [&'static str])];
    let contract: [(&str, FeedThrough); 2] = [
        ("mr_damper", &[("F", &["v_rel", "u"]), ("w", &[]), ("P_coil", &["u"]), ("E_dissipated", &[])]),
        (
            "quarter_car",
            &[
                ("z_b", &[]),
                ("z_w", &[]),
                ("v_b", &[]),
                ("v_w", &[]),
                ("x_rel", &[]),
                ("v_rel", &[]),
                ("a_b", &["F_d"]),
                ("z_r_used", &["z_r"]),
                ("F_tyre", &["z_r"]),
            ],
        ),
    ];
    for (name, outputs) in contract {
        let md = importer::import(name).model_description();
        let vars = &md.model_variables.variables;
        let by_index = |i: u32| vars[(i - 1) as usize].name.as_str();
        let declared: Vec<(&str, Vec<&str>)> = md
            .model_structure
            .outputs
            .unknowns
            .iter()
            .map(|u| {
                let deps: Vec<&str> = u.dependencies.iter().map(|&d| by_index(d)).collect();
                for d in &deps {
                    let is_input = vars.iter().any(|v| v.name == *d && v.causality.to_string() == "input");
                    let is_state = vars.iter().any(|v| v.name == format!("der({d})"));
                    assert!(is_input || is_state, "{name}: output `{}` depends on `{d}`, neither an input nor a state", by_index(u.index));
                }
                let inputs = deps.into_iter().filter(|d| vars.iter().any(|v| v.name == *d && v.causality.to_string() == "input")).collect();
                (by_index(u.index), inputs)
            })
            .collect();
        let expected: Vec<(&str, Vec<&str>)> = outputs.iter().map(|(o, d)| (*o, d.to_vec())).collect();
        assert_eq!(declared, expected, "{name}: ModelStructure/Outputs");

        // The binary: perturb each input in StepComplete before any step.
        let (mut inst, _) = instantiate(name, "feed-through");
        Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
        Common::enter_initialization_mode(&mut inst).unwrap();
        if name == "quarter_car" {
            Common::set_integer(&mut inst, &[car::ROAD()], &[car::ROAD_EXTERNAL]).unwrap();
        } else {
            set(&mut inst, &[damper::W_START()], &[0.5]);
        }
        Common::exit_initialization_mode(&mut inst).unwrap();
        let inputs: Vec<(&str, u32)> =
            vars.iter().filter(|v| v.causality.to_string() == "input").map(|v| (v.name.as_str(), v.value_reference)).collect();
        let out_vrs: Vec<u32> = outputs.iter().map(|(o, _)| md.model_variable_by_name(o).unwrap().value_reference).collect();
        for (input, ivr) in &inputs {
            let before = reals(&mut inst, &out_vrs);
            let x0 = real(&mut inst, *ivr);
            set(&mut inst, &[*ivr], &[x0 + 0.125]);
            let after = reals(&mut inst, &out_vrs);
            set(&mut inst, &[*ivr], &[x0]);
            for (k, (o, deps)) in outputs.iter().enumerate() {
                let changed = before[k].to_bits() != after[k].to_bits();
                assert_eq!(
                    changed,
                    deps.contains(input),
                    "{name}: output `{o}` {} when `{input}` changes (declared dependencies {deps:?})",
                    if changed { "changes" } else { "does not change" }
                );
            }
        }
    }
}

/// fmi2SetDebugLogging through the fmi crate (both traits define it: called by path).
#[test]
fn debug_logging_through_the_fmi_crate() {
    use fmi::fmi2::Fmi2Error;
    use fmi::traits::FmiInstance;
    let (mut inst, name) = instantiate("mr_damper", "fmi-debug-logging");
    Common::set_debug_logging(&mut inst, true, &["logEvents", "logCalls"]).expect("declared categories");
    Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
    let calls = logcap::messages_for(&name);
    assert!(
        calls.iter().any(|m| m.level == log::Level::Info && m.message.contains("fmi2SetupExperiment(")),
        "logCalls is on but fmi2SetupExperiment was not logged:\n{}",
        logcap::render(&calls)
    );
    let r = FmiInstance::set_debug_logging(&mut inst, true, &["logNope"]);
    assert!(matches!(r, Err(Fmi2Error::Error)), "unknown category accepted: {r:?}");
    let msgs = logcap::messages_for(&name);
    assert!(
        msgs.iter().any(|m| m.level == log::Level::Error && m.message.contains("fmi2SetDebugLogging") && m.message.contains("logNope")),
        "no error naming fmi2SetDebugLogging and logNope:\n{}",
        logcap::render(&msgs)
    );
    // the refusal put the instance in the Error state (FMI 2.0.4 4.2.4); fmi2Reset continues
    Common::reset(&mut inst).expect("fmi2Reset in Error");
    Common::set_debug_logging(&mut inst, false, &[]).expect("all off");
    let n = logcap::messages_for(&name).len();
    Common::enter_initialization_mode(&mut inst).unwrap();
    Common::exit_initialization_mode(&mut inst).unwrap();
    assert_eq!(logcap::messages_for(&name).len(), n, "messages logged with debug logging off");
}

/// Every parameter and input reads its declared start value (modelDescription.xml) after
/// fmi2Instantiate and again after fmi2Reset, whatever was set before the reset.
#[test]
fn start_values_after_instantiate_and_after_reset() {
    for (name, table) in [("mr_damper", damper::ALL), ("quarter_car", car::ALL)] {
        let settable: Vec<(&str, u32)> =
            table.iter().filter(|(_, c)| *c != "output").map(|(n, _)| (*n, integration_tests::vr::vr(name, n))).collect();
        let (mut inst, _) = instantiate(name, "start-values");
        for round in 0..2 {
            Common::setup_experiment(&mut inst, None, 0.0, None).unwrap();
            Common::enter_initialization_mode(&mut inst).unwrap();
            for &(var, vr) in &settable {
                let start = importer::start_value(name, var);
                let got = if var == "road" {
                    let mut v = [0];
                    Common::get_integer(&mut inst, &[vr], &mut v).unwrap();
                    v[0] as f64
                } else {
                    real(&mut inst, vr)
                };
                assert_eq!(
                    got,
                    start,
                    "{name}: `{var}` = {got}, its start value is {start} (round {round}: {})",
                    if round == 0 { "after fmi2Instantiate" } else { "after fmi2Reset" }
                );
                // Move it away from the start value (valid for every range of the tables).
                if var == "road" {
                    Common::set_integer(&mut inst, &[vr], &[if got == 0.0 { 2 } else { 0 }]).unwrap();
                } else if var == "w_start" {
                    set(&mut inst, &[vr], &[if got == 0.5 { -0.5 } else { 0.5 }]);
                } else {
                    set(&mut inst, &[vr], &[got * 1.5 + 0.25]);
                }
            }
            Common::exit_initialization_mode(&mut inst).unwrap();
            inst.do_step(0.0, 1e-3, true).unwrap();
            Common::reset(&mut inst).unwrap();
        }
    }
}
