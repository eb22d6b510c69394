//! Master throughput: simulated seconds per wall second of the Rust master on the bump
//! scenario (car road = 1, bump 0.5..2.5 s, t_end = 4.5 s, u = 2 V), at h = 1 ms and 0.1 ms,
//! zero-order hold and ramp, recording every output each step or nothing.
//! `cargo bench -p fmu-master --bench throughput [-- --out FILE] [--quick]`.
//!
//! Wall time = the stepping loop of `System::simulate` (exchange, record, doStep); loading and
//! instantiation are excluded. Each configuration runs `reps` times on fresh instances
//! (round-robin over configurations), median and best reported.

use fmu_master::bench::{Json, dist, emit, load_average, quick};
use fmu_master::fmu::Fmu;
use fmu_master::system::{Interpolation, Options, Record, SystemBuilder};
use std::sync::Arc;

fn main() {
    fmu_master::init_logging(false);
    let reps = if quick() { 3 } else { 15 };
    let car = Fmu::load(dist().join("quarter_car.fmu")).expect("dist/quarter_car.fmu (run ./scripts/build)");
    let damper = Fmu::load(dist().join("mr_damper.fmu")).expect("dist/mr_damper.fmu");
    let t_end = 4.5;
    let mut configs = Vec::new();
    for h in [1e-3, 1e-4] {
        for interp in [Interpolation::Zoh, Interpolation::Ramp] {
            for rec in ["none", "all"] {
                configs.push((h, interp, rec, Vec::<f64>::new()));
            }
        }
    }
    let load0 = load_average();
    for _ in 0..reps {
        for (h, interp, rec, walls) in configs.iter_mut() {
            let mut sys = build(&car, &damper);
            let record = if *rec == "all" { Record::All } else { Record::None };
            let o = Options { t0: 0.0, t_end, h: *h, interpolation: *interp, record, every: 1 };
            let tr = sys.simulate(&o).expect("simulate");
            walls.push(tr.wall);
        }
    }
    let mut rows = Vec::new();
    for (h, interp, rec, mut walls) in configs {
        walls.sort_by(f64::total_cmp);
        let (med, best) = (walls[walls.len() / 2], walls[0]);
        let steps = (t_end / h).round();
        eprintln!(
            "h = {h:e} s, {interp:?}, record {rec}: {:.2} ms wall (best {:.2}), {:.0} ns/step, {:.3e} simulated s per wall s (best {:.3e})",
            med * 1e3,
            best * 1e3,
            med / steps * 1e9,
            t_end / med,
            t_end / best
        );
        rows.push(Json::obj(vec![
            ("h", h.into()),
            ("interpolation", format!("{interp:?}").to_lowercase().as_str().into()),
            ("record", rec.into()),
            ("steps", steps.into()),
            ("wall_median_s", med.into()),
            ("wall_best_s", best.into()),
            ("ns_per_step_median", (med / steps * 1e9).into()),
            ("sim_per_wall_median", (t_end / med).into()),
            ("sim_per_wall_best", (t_end / best).into()),
        ]));
    }
    emit(&Json::obj(vec![("t_end", t_end.into()), ("reps", reps.into()), ("load_average", Json::Arr(vec![load0.into(), load_average().into()])), ("rows", Json::Arr(rows))]));
}

fn build(car: &Arc<Fmu>, damper: &Arc<Fmu>) -> fmu_master::system::System {
    SystemBuilder::new()
        .instance("car", car)
        .and_then(|b| b.instance("damper", damper))
        .expect("instances")
        .connect("car.v_rel", "damper.v_rel")
        .connect("damper.F", "car.F_d")
        .param("car.road", "1")
        .param("damper.u", "2")
        .build(0.0, Some(4.5))
        .expect("build")
}
