//! Physics through the packaged binaries (raw importer), against independent references:
//! * damper: direct feed-through of `v_rel` and `u` to `F` and `P_coil` before any step; the
//!   exact solution of eq. (2) with inputs held over a step (own closed form); `|w| <= 1`;
//! * quarter car: one 0.5 s step equals 500 steps of 1 ms (the propagator is exact); an own RK4
//!   integration of `docs/contract.md`'s equations; direct feed-through of `F_d` to `a_b`;
//! * the two coupled as the contract prescribes.

use integration_tests::assert_rel;
use integration_tests::raw::{self, Inst};
use integration_tests::vr::{car, damper};

fn damper_inst(label: &str) -> Inst {
    Inst::new(raw::load("mr_damper"), label)
}
fn car_inst(label: &str) -> Inst {
    Inst::new(raw::load("quarter_car"), label)
}

/// Dahl parameters used below: k_d, k_wa, k_wb, rho, R_coil, w_start.
const P: [f64; 6] = [400.0, 700.0, 900.0, 25.0, 2.0, 0.4];

fn init_damper(i: &Inst) {
    i.init_with(0.0, None, |i| {
        i.set(&[damper::K_D(), damper::K_WA(), damper::K_WB(), damper::RHO(), damper::R_COIL(), damper::W_START()], &P);
    });
}

fn expected_force(v: f64, u: f64, w: f64) -> f64 {
    P[0] * v + (P[1] + P[2] * u) * w
}

#[test]
fn damper_direct_feed_through_before_any_step() {
    let i = damper_inst("feedthrough");
    // Already in Initialization Mode: outputs follow the inputs and w = w_start.
    i.log.expect_ok(i.setup(0.0, None), "setup");
    i.log.expect_ok(i.enter_init(), "enter");
    i.set(&[damper::K_D(), damper::K_WA(), damper::K_WB(), damper::RHO(), damper::R_COIL(), damper::W_START()], &P);
    i.set(&[damper::V_REL(), damper::U()], &[0.3, 1.2]);
    let [f, w, p, e] = i.reals(&[damper::F(), damper::W(), damper::P_COIL(), damper::E_DISSIPATED()])[..] else { unreachable!() };
    assert_eq!(w, P[5], "w = w_start in Initialization Mode");
    assert_rel(f, expected_force(0.3, 1.2, P[5]), 1e-12, "F in Initialization Mode");
    assert_rel(p, 1.2 * 1.2 / P[4], 1e-12, "P_coil = u^2/R_coil in Initialization Mode");
    assert_eq!(e, 0.0);
    i.log.expect_ok(i.exit_init(), "exit");
    // After initialization, before any fmi2DoStep: new inputs show up in F and P_coil at once.
    for (v, u) in [(0.3, 1.2), (-0.7, 0.0), (0.05, 2.5), (0.0, 3.0)] {
        i.set(&[damper::V_REL(), damper::U()], &[v, u]);
        let [f, w, p] = i.reals(&[damper::F(), damper::W(), damper::P_COIL()])[..] else { unreachable!() };
        assert_eq!(w, P[5], "w before any step");
        // F = k_d v + (k_wa + k_wb u) w_start
        assert_rel(f, expected_force(v, u, P[5]), 1e-12, &format!("F(v_rel = {v}, u = {u}) before any step"));
        assert_rel(p, u * u / P[4], 1e-12, &format!("P_coil(u = {u})"));
    }
    // And after steps, with the current w.
    i.set(&[damper::V_REL(), damper::U()], &[0.2, 1.0]);
    i.step(0.0, 0.01);
    let w = i.real(damper::W());
    i.set(&[damper::V_REL(), damper::U()], &[-0.4, 0.5]);
    assert_rel(i.real(damper::F()), expected_force(-0.4, 0.5, w), 1e-12, "F after a step, from the new inputs and the current w");
    assert_eq!(i.real(damper::W()), w, "setting inputs does not move w");
}

/// Own closed form of eq. (1)-(2) over a step with v, u held: (w(h), integral of F v dt).
fn dahl_step(v: f64, u: f64, w0: f64, h: f64) -> (f64, f64) {
    let kw = P[1] + P[2] * u;
    if v == 0.0 {
        return (w0, 0.0);
    }
    let s = v.signum();
    let a = P[3] * v.abs();
    let decay = (-a * h).exp_m1(); // e^{-a h} - 1
    let w1 = s + (w0 - s) * (1.0 + decay);
    let int_w = s * h - (w0 - s) * decay / a;
    (w1, v * (P[0] * v * h + kw * int_w))
}

#[test]
fn damper_matches_the_closed_form_of_the_dahl_model() {
    let i = damper_inst("closed-form");
    init_damper(&i);
    let mut w = P[5];
    let mut e = 0.0;
    let mut t = 0.0;
    let schedule = [
        (0.1, 0.0, 1e-3),
        (0.1, 0.0, 0.01),
        (0.1, 1.5, 0.2),
        (-0.25, 1.5, 0.05),
        (0.0, 2.0, 0.1),
        (0.5, 0.3, 1e-3),
        (-0.05, 0.3, 0.5),
        (2.0, 0.0, 0.3),
        (-2.0, 3.0, 1e-4),
    ];
    for (k, &(v, u, h)) in schedule.iter().enumerate() {
        i.set(&[damper::V_REL(), damper::U()], &[v, u]);
        i.step(t, h);
        t += h;
        let (w1, de) = dahl_step(v, u, w, h);
        w = w1;
        e += de;
        let [fw, fe, ff] = i.reals(&[damper::W(), damper::E_DISSIPATED(), damper::F()])[..] else { unreachable!() };
        assert!((fw - w).abs() <= 1e-12 * w.abs().max(1e-3), "step {k} (v = {v}, u = {u}, h = {h}): w = {fw}, closed form {w}");
        assert_rel(fe, e, 1e-12, &format!("step {k}: E_dissipated"));
        assert_rel(ff, expected_force(v, u, fw), 1e-12, &format!("step {k}: F = k_d v + (k_wa + k_wb u) w"));
        assert!(fw.abs() <= 1.0, "step {k}: |w| = {} > 1", fw.abs());
    }
    // A saturating step: w reaches sign(v) and never overshoots.
    i.set(&[damper::V_REL()], &[10.0]);
    i.step(t, 100.0);
    let w = i.real(damper::W());
    assert!(w <= 1.0 && w > 1.0 - 1e-12, "w after saturation = {w}");
}

// --- the quarter car ------------------------------------------------------------------------

/// Initialize a car with a road and real parameters.
fn init_car(i: &Inst, road: i32, params: &[(u32, f64)]) {
    i.init_with(0.0, None, |i| {
        i.log.expect_ok(i.set_integer(&[car::ROAD()], &[road]), "road");
        for &(vr, x) in params {
            i.set(&[vr], &[x]);
        }
    });
}

/// [z_b, v_b, z_w, v_w] and the other outputs.
fn compared() -> [(u32, &'static str); 9] {
    [
        (car::Z_B(), "z_b"),
        (car::V_B(), "v_b"),
        (car::Z_W(), "z_w"),
        (car::V_W(), "v_w"),
        (car::X_REL(), "x_rel"),
        (car::V_REL(), "v_rel"),
        (car::A_B(), "a_b"),
        (car::Z_R_USED(), "z_r_used"),
        (car::F_TYRE(), "F_tyre"),
    ]
}

fn one_step_equals_many(label: &str, road: i32, params: &[(u32, f64)], f_d: f64) {
    let one = car_inst("one-step");
    let many = car_inst("many-steps");
    init_car(&one, road, params);
    init_car(&many, road, params);
    one.set(&[car::F_D()], &[f_d]);
    many.set(&[car::F_D()], &[f_d]);
    one.step(0.0, 0.5);
    for k in 0..500 {
        many.step(k as f64 * 1e-3, 1e-3);
    }
    let a = one.reals(&compared().map(|c| c.0));
    let b = many.reals(&compared().map(|c| c.0));
    let worst = a.iter().zip(&b).map(|(x, y)| if x == y { 0.0 } else { (x - y).abs() / x.abs().max(y.abs()) }).fold(0.0, f64::max);
    eprintln!("{label}: largest relative difference {worst:e}");
    for ((_, name), (x, y)) in compared().iter().zip(a.iter().zip(&b)) {
        assert!(x.abs() > 1e-9 || y.abs() > 1e-9 || *name == "z_r_used", "{label}: {name} = {x} is too close to 0 for a relative check");
        // 1e-12 relative, with a floor at 1e-12 of the state's own scale for values crossing 0.
        let scale = x.abs().max(y.abs());
        assert!(
            (x - y).abs() <= 1e-12 * scale,
            "{label}: {name}: one 0.5 s step {x:e} vs 500 x 1 ms {y:e}, relative {:e} > 1e-12",
            (x - y).abs() / scale
        );
    }
}

#[test]
fn quarter_car_one_long_step_equals_many_short_ones() {
    // The square bump rises and falls inside the 0.5 s step (both edges).
    one_step_equals_many("bump 0.1..0.35 s, F_d = 0", car::ROAD_BUMP, &[(car::BUMP_START(), 0.1), (car::BUMP_WIDTH(), 0.25)], 0.0);
    // Edges on 1 ms grid points of the short steps.
    one_step_equals_many("bump 0.125..0.375 s, F_d = 0", car::ROAD_BUMP, &[(car::BUMP_START(), 0.125), (car::BUMP_WIDTH(), 0.25)], 0.0);
    // A step road, a constant damper force and the passive damper.
    one_step_equals_many("step at 0.2 s, F_d = 150, c_s = 800", car::ROAD_STEP, &[(car::BUMP_START(), 0.2), (car::C_S(), 800.0)], 150.0);
    // A sine road switched on inside the step.
    one_step_equals_many(
        "sine 2 Hz from 0.05 s",
        car::ROAD_SINE,
        &[(car::BUMP_START(), 0.05), (car::ROAD_FREQUENCY(), 2.0), (car::BUMP_HEIGHT(), 0.02)],
        0.0,
    );
}

/// `docs/contract.md`: m_b a_b = -k x_rel - c_s v_rel - F_d, m_w a_w = k x_rel + c_s v_rel + F_d - k_t (z_w - z_r).
fn rhs(p: &[f64; 5], x: [f64; 4], f_d: f64, z_r: f64) -> [f64; 4] {
    let [m_b, m_w, k, k_t, c_s] = *p;
    let [z_b, v_b, z_w, v_w] = x;
    let (x_rel, v_rel) = (z_b - z_w, v_b - v_w);
    [v_b, (-k * x_rel - c_s * v_rel - f_d) / m_b, v_w, (k * x_rel + c_s * v_rel + f_d - k_t * (z_w - z_r)) / m_w]
}

fn rk4(p: &[f64; 5], mut x: [f64; 4], f_d: f64, z_r: f64, t_end: f64, n: usize) -> [f64; 4] {
    let h = t_end / n as f64;
    let add = |a: [f64; 4], b: [f64; 4], s: f64| [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2], a[3] + s * b[3]];
    for _ in 0..n {
        let k1 = rhs(p, x, f_d, z_r);
        let k2 = rhs(p, add(x, k1, h / 2.0), f_d, z_r);
        let k3 = rhs(p, add(x, k2, h / 2.0), f_d, z_r);
        let k4 = rhs(p, add(x, k3, h), f_d, z_r);
        for j in 0..4 {
            x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        }
    }
    x
}

#[test]
fn quarter_car_matches_an_independent_integration_of_the_contract_equations() {
    // Step road of 0.05 m at t = 0 (right-continuous: already up at t = 0), a constant damper
    // force and a passive damper, non-default masses and stiffnesses.
    let p = [300.0, 45.0, 15000.0, 90000.0, 1200.0];
    let f_d = 250.0;
    let i = car_inst("rk4");
    init_car(
        &i,
        car::ROAD_STEP,
        &[
            (car::M_B(), p[0]),
            (car::M_W(), p[1]),
            (car::K(), p[2]),
            (car::K_T(), p[3]),
            (car::C_S(), p[4]),
            (car::BUMP_START(), 0.0),
            (car::BUMP_HEIGHT(), 0.05),
        ],
    );
    i.set(&[car::F_D()], &[f_d]);
    assert_eq!(i.real(car::Z_R_USED()), 0.05, "the step road is up at t = bump_start");
    let mut t = 0.0;
    for checkpoint in [0.05, 0.2, 0.5] {
        i.step(t, checkpoint - t);
        t = checkpoint;
        let x = rk4(&p, [0.0; 4], f_d, 0.05, checkpoint, 200_000);
        let got = i.reals(&[car::Z_B(), car::V_B(), car::Z_W(), car::V_W()]);
        for (j, name) in ["z_b", "v_b", "z_w", "v_w"].iter().enumerate() {
            assert!(
                (got[j] - x[j]).abs() <= 1e-9,
                "t = {checkpoint}: {name} = {} but RK4 of the contract equations gives {} (diff {:e})",
                got[j],
                x[j],
                got[j] - x[j]
            );
        }
        // a_b from the contract.
        let a_b = rhs(&p, [got[0], got[1], got[2], got[3]], f_d, 0.05)[1];
        assert_rel(i.real(car::A_B()), a_b, 1e-9, &format!("t = {checkpoint}: a_b"));
    }
}

#[test]
fn quarter_car_feed_through_and_sign_conventions() {
    let i = car_inst("car-feedthrough");
    init_car(&i, car::ROAD_EXTERNAL, &[(car::M_B(), 342.0), (car::K_T(), 76000.0), (car::C_S(), 0.0)]);
    // At rest, F_d > 0 (resisting extension) pushes the body down: a_b = -F_d / m_b at once.
    i.set(&[car::F_D()], &[342.0]);
    assert_rel(i.real(car::A_B()), -1.0, 1e-12, "a_b = -F_d/m_b before any step");
    i.set(&[car::F_D()], &[-171.0]);
    assert_rel(i.real(car::A_B()), 0.5, 1e-12, "a_b = -F_d/m_b after changing F_d");
    // The external road: z_r_used and F_tyre = k_t (z_r - z_w) follow z_r at once.
    i.set(&[car::Z_R()], &[0.01]);
    assert_eq!(i.real(car::Z_R_USED()), 0.01);
    assert_rel(i.real(car::F_TYRE()), 76000.0 * 0.01, 1e-12, "F_tyre = k_t (z_r - z_w)");
    // F_d > 0 held: the body goes down, the wheel goes up (force -F_d on the body, +F_d on the wheel).
    i.set(&[car::Z_R()], &[0.0]);
    i.set(&[car::F_D()], &[500.0]);
    i.step(0.0, 0.01);
    let [z_b, z_w, x_rel] = i.reals(&[car::Z_B(), car::Z_W(), car::X_REL()])[..] else { unreachable!() };
    assert!(z_b < 0.0 && z_w > 0.0 && x_rel < 0.0, "F_d > 0 must compress the suspension: z_b = {z_b}, z_w = {z_w}, x_rel = {x_rel}");
}

/// Damper and car coupled as `docs/contract.md` prescribes (car v_rel -> damper v_rel, damper F
/// -> car F_d): energy flows into the damper and the body settles after the bump (0.5 s to
/// 1.0 s): 2.5 s later below 20 % of its peak (damping ratio of the viscous part alone ~0.24).
#[test]
fn damper_and_car_coupled() {
    let d = damper_inst("coupled-damper");
    let c = car_inst("coupled-car");
    d.init_with(0.0, None, |d| {
        d.set(&[damper::K_D(), damper::K_WA(), damper::K_WB(), damper::RHO()], &[1000.0, 800.0, 800.0, 10.0]);
    });
    init_car(&c, car::ROAD_BUMP, &[(car::BUMP_START(), 0.5), (car::BUMP_WIDTH(), 0.5), (car::BUMP_HEIGHT(), 0.05)]);
    let h = 1e-3;
    let mut z_b_max: f64 = 0.0;
    let mut late_max: f64 = 0.0;
    for k in 0..4000 {
        let t = k as f64 * h;
        let v = c.real(car::V_REL());
        d.set(&[damper::V_REL(), damper::U()], &[v, 1.0]);
        let f = d.real(damper::F());
        c.set(&[car::F_D()], &[f]);
        d.step(t, h);
        c.step(t, h);
        let z_b = c.real(car::Z_B());
        z_b_max = z_b_max.max(z_b.abs());
        if t > 3.5 {
            late_max = late_max.max(z_b.abs());
        }
    }
    let e = d.real(damper::E_DISSIPATED());
    assert!(e > 0.0, "the damper dissipated {e} J");
    assert!(z_b_max > 0.02, "the bump moved the body by {z_b_max} m");
    assert!(late_max < 0.2 * z_b_max, "the body has not settled 2.5 s after the bump: {late_max} m vs peak {z_b_max} m");
}

/// Car parameters of the energy test (the contract's values), set explicitly.
fn energy_car() -> [(u32, f64); 8] {
    [
        (car::M_B(), 342.0),
        (car::M_W(), 38.0),
        (car::K(), 12500.0),
        (car::K_T(), 76000.0),
        (car::C_S(), 0.0),
        (car::BUMP_START(), 0.5),
        (car::BUMP_WIDTH(), 0.5),
        (car::BUMP_HEIGHT(), 0.05),
    ]
}

/// Mechanical energy of [`energy_car`] with the road at 0.
fn car_energy(i: &Inst) -> f64 {
    let [z_b, v_b, z_w, v_w] = i.reals(&[car::Z_B(), car::V_B(), car::Z_W(), car::V_W()])[..] else { unreachable!() };
    assert_eq!(i.real(car::Z_R_USED()), 0.0);
    0.5 * 342.0 * v_b * v_b + 0.5 * 38.0 * v_w * v_w + 0.5 * 12500.0 * (z_b - z_w).powi(2) + 0.5 * 76000.0 * z_w * z_w
}

/// Without damping (c_s = 0, F_d = 0) and after the bump, the mechanical energy is an
/// invariant of the exact solution: it must hold over 100 s of 1 ms steps (1e-10 relative) and
/// over single steps of up to 10^4 s (1e-9 relative).
#[test]
fn undamped_quarter_car_conserves_energy_over_long_horizons() {
    let after_bump = |label: &str| {
        let i = car_inst(label);
        init_car(&i, car::ROAD_BUMP, &energy_car());
        for k in 0..1500 {
            i.step(k as f64 * 1e-3, 1e-3);
        }
        i
    };
    let a = after_bump("energy-many");
    let e0 = car_energy(&a);
    assert!(e0 > 1.0, "the bump should leave the car oscillating (E = {e0} J)");
    let t0 = a.time();
    for k in 0..100_000 {
        a.step(t0 + k as f64 * 1e-3, 1e-3);
    }
    assert_rel(car_energy(&a), e0, 1e-10, "energy after 1e5 steps of 1 ms");
    for h in [1.0, 100.0, 1e4] {
        let b = after_bump("energy-long-step");
        b.step(b.time(), h);
        assert_rel(car_energy(&b), e0, 1e-9, &format!("energy after one step of {h} s"));
    }
}

/// A master accumulating `t += h` lands a few ulps off the bump edges; the FMU must neither
/// delay an edge by a step nor insert a micro-step: same result as a master computing `t = k h`.
#[test]
fn quarter_car_bump_edges_are_robust_to_master_clock_rounding() {
    let exact = car_inst("clock-exact");
    let drift = car_inst("clock-drift");
    init_car(&exact, car::ROAD_BUMP, &[(car::BUMP_START(), 0.3), (car::BUMP_WIDTH(), 0.4)]);
    init_car(&drift, car::ROAD_BUMP, &[(car::BUMP_START(), 0.3), (car::BUMP_WIDTH(), 0.4)]);
    let h = 1e-3;
    let mut t = 0.0;
    for k in 0..1000 {
        exact.step(k as f64 * h, h);
        drift.step(t, h);
        t += h;
    }
    assert!((t - 1.0).abs() > 0.0, "the accumulated clock is expected to drift");
    let a = exact.reals(&[car::Z_B(), car::V_B(), car::Z_W(), car::V_W()]);
    let b = drift.reals(&[car::Z_B(), car::V_B(), car::Z_W(), car::V_W()]);
    for (j, name) in ["z_b", "v_b", "z_w", "v_w"].iter().enumerate() {
        // A one-step (1 ms) delay of a 0.05 m edge would show at the 1e-3 level.
        assert_rel(a[j], b[j], 1e-9, &format!("{name} at t = 1 s, exact clock vs accumulated clock"));
    }
}

/// The road is a function of absolute time: with startTime = 2 s and bump_start = 2.2 s the bump
/// is up in [2.2, 2.7) and the car is at rest before.
#[test]
fn quarter_car_with_a_nonzero_start_time() {
    let i = car_inst("start-time");
    i.init_with(2.0, Some(3.0), |i| {
        i.set(&[car::BUMP_START(), car::BUMP_WIDTH(), car::BUMP_HEIGHT()], &[2.2, 0.5, 0.05]);
    });
    assert_eq!(i.time(), 2.0);
    let h = 1e-3;
    for k in 0..1000 {
        let t = 2.0 + k as f64 * h;
        i.step(t, h);
        let tn = t + h;
        let z_r = i.real(car::Z_R_USED());
        if (tn - 2.2).abs() > 1e-9 && (tn - 2.7).abs() > 1e-9 {
            let expected = if (2.2..2.7).contains(&tn) { 0.05 } else { 0.0 };
            assert_eq!(z_r, expected, "z_r_used at t = {tn}");
        }
        if tn < 2.2 - 1e-9 {
            assert_eq!(i.real(car::Z_B()), 0.0, "the body moves before the bump (t = {tn})");
        }
    }
    // Same run as one starting at 0 with the bump at 0.2 s, shifted by 2 s (exact propagator:
    // only rounding of the shifted times differs).
    let j = car_inst("start-time-0");
    j.init_with(0.0, Some(1.0), |j| j.set(&[car::BUMP_START(), car::BUMP_WIDTH(), car::BUMP_HEIGHT()], &[0.2, 0.5, 0.05]));
    for k in 0..1000 {
        j.step(k as f64 * h, h);
    }
    for (vr, name) in [(car::Z_B(), "z_b"), (car::Z_W(), "z_w")] {
        assert_rel(i.real(vr), j.real(vr), 1e-9, &format!("{name}: start at 2 s vs start at 0 s, shifted"));
    }
}
