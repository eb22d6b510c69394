//! The sweep metrics the master computes itself (`fmu-master simulate --metric`), from the
//! recorded trajectory of a run: the only implementation of `peak`, `max`, `min`, `rms`,
//! `final` and `settling_time` (python/mrfmu/sweeps/metrics.py declares them; its other
//! metrics, the ride study's, are numpy's). Computing them here, where the values are, means a
//! sweep run whose series is not kept sends back a few numbers instead of its columns.
//!
//! Every metric is a deterministic function of its recorded column (and the time column), so a
//! run gives the same bits on the batch path and in a `simulate` process of its own.
//! `rms` sums the squares as numpy's `add.reduce` does (pairwise, blocks of 128 with eight
//! accumulators, tests/python/test_sweep.py checks the bits against numpy).
//!
//! Before any metric, [`check`] finds the first non-finite recorded value (by column, then
//! by time): a run with one fails, whatever its metrics.

use crate::system::Trajectory;
use crate::{Error, err};

/// What a metric computes from its column `x` (over the recorded samples).
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// max |x|
    Peak,
    /// max x
    Max,
    /// min x
    Min,
    /// sqrt(mean(x^2)) of the samples (on a uniform grid: the time RMS)
    Rms,
    /// x at the stop time (the last sample)
    Final,
    /// the time from the start after which |x - x_final| stays within
    /// `tolerance * max|x - x_final|`: 0 if x never leaves that band; the time of the sample
    /// after the last one outside it (the stop time minus the start if that is the last one)
    SettlingTime { tolerance: f64 },
}

/// One `--metric NAME=KIND:COLUMN[:OPTION=VALUE]...`.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    pub name: String,
    pub kind: Kind,
    pub column: String,
}

/// The kinds, for messages.
pub const KINDS: &str = "peak, max, min, rms, final, settling_time";

impl std::str::FromStr for Metric {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        let bad = |why: String| err(format!("--metric `{s}`: {why} (expected NAME=KIND:COMP.VAR[:OPTION=VALUE], kinds {KINDS})"));
        let (name, rest) = s.split_once('=').ok_or_else(|| bad("no `=`".into()))?;
        let (kind, mut column) = rest.split_once(':').ok_or_else(|| bad("no column".into()))?;
        // the options are the trailing `:KEY=VALUE`s (a variable name may hold a `:`)
        let mut options = Vec::new();
        while let Some((head, last)) = column.rsplit_once(':') {
            if !last.contains('=') {
                break;
            }
            options.insert(0, last);
            column = head;
        }
        if name.is_empty() || column.is_empty() {
            return Err(bad("an empty name or column".into()));
        }
        let mut tolerance = None;
        for opt in options {
            match opt.split_once('=') {
                Some(("tolerance", v)) if kind == "settling_time" => {
                    let t: f64 = v.parse().map_err(|_| bad(format!("tolerance `{v}` is not a number")))?;
                    if !t.is_finite() {
                        return Err(bad(format!("tolerance {v} is not finite")));
                    }
                    tolerance = Some(t);
                }
                _ => return Err(bad(format!("unknown option `{opt}` of {kind}"))),
            }
        }
        let kind = match kind {
            "peak" => Kind::Peak,
            "max" => Kind::Max,
            "min" => Kind::Min,
            "rms" => Kind::Rms,
            "final" => Kind::Final,
            "settling_time" => Kind::SettlingTime { tolerance: tolerance.unwrap_or(0.02) },
            k => return Err(bad(format!("unknown kind `{k}`"))),
        };
        Ok(Metric { name: name.to_string(), kind, column: column.to_string() })
    }
}

/// The first non-finite recorded value: column `column` (an index into the trajectory's
/// columns, never 0 = time), at row `row`, its `value` and the `time` of that row.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonFinite {
    pub column: usize,
    pub row: usize,
    pub value: f64,
    pub time: f64,
}

/// The first non-finite value of the recorded columns after `time`, column by column (the
/// first bad column, then its first bad row); `None` if every value is finite.
pub fn check(traj: &Trajectory) -> Option<NonFinite> {
    let w = traj.columns.len();
    if w < 2 || all_finite(&traj.data) {
        return None;
    }
    (1..w).find_map(|j| {
        traj.data.chunks_exact(w).enumerate().find(|(_, r)| !r[j].is_finite()).map(|(row, r)| NonFinite { column: j, row, value: r[j], time: r[0] })
    })
}

/// Every value finite: `x - x` is +0 for a finite `x` and NaN for an infinity or a NaN, so the
/// sum of them all is 0 exactly when every value is finite (no sum of zeros can overflow).
/// Eight independent sums, which the compiler vectorises (`all(is_finite)` is a branch per
/// value: 7 instructions per value against about 1.5, callgrind).
fn all_finite(xs: &[f64]) -> bool {
    let mut acc = [0.0f64; 8];
    let chunks = xs.chunks_exact(8);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..8 {
            acc[k] += c[k] - c[k];
        }
    }
    let tail: f64 = rest.iter().map(|x| x - x).sum();
    acc.iter().sum::<f64>() + tail == 0.0
}

/// One recorded column of a row-major trajectory, read in place.
#[derive(Clone, Copy)]
struct Column<'a> {
    data: &'a [f64],
    width: usize,
    j: usize,
    len: usize,
}

impl Column<'_> {
    #[inline]
    fn at(&self, i: usize) -> f64 {
        self.data[i * self.width + self.j]
    }
    fn values(&self) -> impl Iterator<Item = f64> + '_ {
        self.data.chunks_exact(self.width).map(|r| r[self.j])
    }
}

/// The value of every metric, in order, into `out` (cleared first). Call after [`check`]
/// found every value finite. A metric whose column is not recorded, or a trajectory without
/// rows, is an error.
pub fn evaluate(traj: &Trajectory, metrics: &[Metric], out: &mut Vec<f64>) -> Result<(), Error> {
    out.clear();
    let (width, len) = (traj.columns.len(), traj.rows());
    if metrics.is_empty() {
        return Ok(());
    }
    if len == 0 {
        return Err(err("--metric: nothing was recorded"));
    }
    let col = |name: &str| -> Result<Column<'_>, Error> {
        let j = traj.columns.iter().position(|c| c == name).ok_or_else(|| err(format!("--metric: column {name} is not recorded (--record)")))?;
        Ok(Column { data: &traj.data, width, j, len })
    };
    let time = col("time")?;
    for m in metrics {
        let x = col(&m.column)?;
        out.push(match m.kind {
            Kind::Peak => x.values().fold(0.0f64, |a, v| if v.abs() > a { v.abs() } else { a }),
            Kind::Max => x.values().fold(f64::NEG_INFINITY, |a, v| if v > a { v } else { a }),
            Kind::Min => x.values().fold(f64::INFINITY, |a, v| if v < a { v } else { a }),
            Kind::Rms => (pairwise_sum_of_squares(&x, 0, len) / len as f64).sqrt(),
            Kind::Final => x.at(len - 1),
            Kind::SettlingTime { tolerance } => settling_time(&time, &x, tolerance),
        });
    }
    Ok(())
}

/// `sum x[i]^2` over `lo..lo + n` in numpy's order (`pairwise_sum` of numpy's
/// `loops_utils.h.src`): fewer than 8 terms in a row; up to 128 with eight interleaved
/// accumulators combined as a tree, then the rest; more: the two halves (the first a multiple
/// of 8 long), each summed so.
fn pairwise_sum_of_squares(x: &Column, lo: usize, n: usize) -> f64 {
    let sq = |i: usize| {
        let v = x.at(i);
        v * v
    };
    if n < 8 {
        (lo..lo + n).fold(-0.0, |s, i| s + sq(i))
    } else if n <= 128 {
        let mut r = [0.0f64; 8];
        for (k, r) in r.iter_mut().enumerate() {
            *r = sq(lo + k);
        }
        let full = n - n % 8;
        let mut i = 8;
        while i < full {
            for (k, r) in r.iter_mut().enumerate() {
                *r += sq(lo + i + k);
            }
            i += 8;
        }
        let mut s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
        for i in lo + full..lo + n {
            s += sq(i);
        }
        s
    } else {
        let half = n / 2 - (n / 2) % 8;
        pairwise_sum_of_squares(x, lo, half) + pairwise_sum_of_squares(x, lo + half, n - half)
    }
}

fn settling_time(t: &Column, x: &Column, tolerance: f64) -> f64 {
    let last = x.at(x.len - 1);
    let dev_max = x.values().fold(0.0f64, |a, v| if (v - last).abs() > a { (v - last).abs() } else { a });
    let band = tolerance * dev_max;
    match (0..x.len).rev().find(|&i| (x.at(i) - last).abs() > band) {
        None => 0.0,
        Some(i) => t.at((i + 1).min(x.len - 1)) - t.at(0),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn traj(x: &[f64]) -> Trajectory {
        let data = x.iter().enumerate().flat_map(|(i, &v)| [i as f64 * 0.5, v]).collect();
        Trajectory { columns: vec!["time".into(), "a.x".into()], data, steps: x.len(), wall: 0.0, cpu: 0.0 }
    }

    fn eval(x: &[f64], spec: &str) -> f64 {
        let (kind, opts) = spec.split_once(':').map_or((spec, String::new()), |(k, o)| (k, format!(":{o}")));
        let m: Metric = format!("m={kind}:a.x{opts}").parse().unwrap();
        let mut out = Vec::new();
        evaluate(&traj(x), &[m], &mut out).unwrap();
        out[0]
    }

    #[test]
    fn the_simple_metrics_are_their_definitions() {
        let x = [0.5, -3.0, 2.0, 3.0, -1.0];
        assert_eq!(eval(&x, "peak"), 3.0);
        assert_eq!(eval(&x, "max"), 3.0);
        assert_eq!(eval(&x, "min"), -3.0);
        assert_eq!(eval(&x, "final"), -1.0);
        assert_eq!(eval(&x, "rms"), ((0.25f64 + 9.0 + 4.0 + 9.0 + 1.0) / 5.0).sqrt());
        // signed zeros: |x| is +0, so is the peak
        assert_eq!(eval(&[-0.0, -0.0], "peak").to_bits(), 0.0f64.to_bits());
        assert_eq!(eval(&[1.5], "rms"), 1.5);
    }

    #[test]
    fn rms_sums_in_numpys_pairwise_order() {
        // 1e16 + 1 + ... loses the ones in a running sum; the pairwise order keeps a known
        // part of them: check against the order written out by hand for n = 9 (8 accumulators,
        // then the ninth term) and for n = 300 (halves of 144 and 156).
        let mut x = vec![1.0f64; 9];
        x[0] = 1e8; // square 1e16
        let s: f64 = ((1e16 + 1.0) + (1.0 + 1.0)) + ((1.0 + 1.0) + (1.0 + 1.0)) + 1.0;
        assert_eq!(eval(&x, "rms"), (s / 9.0).sqrt());
        let x: Vec<f64> = (0..300).map(|i| ((i * 7919) % 1000) as f64 * 1e-3 + if i == 0 { 1e8 } else { 0.0 }).collect();
        let block = |v: &[f64]| -> f64 {
            let sq: Vec<f64> = v.iter().map(|a| a * a).collect();
            let n = sq.len();
            let mut r: [f64; 8] = sq[..8].try_into().unwrap();
            let full = n - n % 8;
            for c in sq[8..full].chunks(8) {
                for k in 0..8 {
                    r[k] += c[k];
                }
            }
            let mut s = ((r[0] + r[1]) + (r[2] + r[3])) + ((r[4] + r[5]) + (r[6] + r[7]));
            for v in &sq[full..] {
                s += v;
            }
            s
        };
        // 300 -> 144 (-> 72 + 72) + 156 (-> 72 + 84)
        let s = (block(&x[..72]) + block(&x[72..144])) + (block(&x[144..216]) + block(&x[216..]));
        assert_eq!(eval(&x, "rms"), (s / 300.0).sqrt());
    }

    #[test]
    fn settling_time_is_the_sample_after_the_last_one_outside_the_band() {
        // deviation from the final 0: 4, 2, 0.1, 0 -> band 5 % of 4 = 0.2: last outside is
        // sample 1 (t = 0.5), so settled at sample 2 (t = 1.0)
        assert_eq!(eval(&[4.0, -2.0, 0.1, 0.0], "settling_time:tolerance=0.05"), 1.0);
        assert_eq!(eval(&[1.0, 1.0, 1.0], "settling_time"), 0.0); // never leaves the band
        assert_eq!(eval(&[0.0, 0.0, 1.0], "settling_time"), 1.0); // outside until the end
        assert_eq!(eval(&[2.0], "settling_time"), 0.0);
    }

    #[test]
    fn the_first_non_finite_value_is_found_by_column_then_time() {
        let t = Trajectory {
            columns: vec!["time".into(), "a.x".into(), "a.y".into()],
            data: vec![0.0, 1.0, 1.0, 0.5, 2.0, f64::INFINITY, 1.0, f64::NAN, f64::NAN],
            steps: 2,
            wall: 0.0,
            cpu: 0.0,
        };
        let bad = check(&t).unwrap();
        assert_eq!((bad.column, bad.row, bad.time), (1, 2, 1.0));
        assert!(bad.value.is_nan());
        assert_eq!(check(&traj(&[1e308, -1e308])), None); // huge but finite
        // every position of a bad value in and after the blocks of 8
        for n in [1usize, 7, 8, 9, 16, 17, 40] {
            for k in 0..n {
                for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                    let mut x = vec![f64::MAX; n];
                    x[k] = bad;
                    assert!(!all_finite(&x), "n {n}, bad at {k}");
                }
            }
            assert!(all_finite(&vec![-f64::MAX; n]) && all_finite(&vec![5e-324; n]));
        }
    }

    #[test]
    fn bad_metric_arguments_are_errors_naming_them() {
        for (s, why) in [
            ("m", "no `=`"),
            ("m=peak", "no column"),
            ("m=median:a.x", "unknown kind `median`"),
            ("m=peak:a.x:tolerance=1", "unknown option `tolerance=1` of peak"),
            ("m=settling_time:a.x:tolerance=x", "tolerance `x` is not a number"),
            ("m=settling_time:a.x:tolerance=inf", "not finite"),
        ] {
            let e = s.parse::<Metric>().unwrap_err().0;
            assert!(e.contains(why) && e.contains(s), "{s}: {e}");
        }
        let m: Metric = "s=settling_time:car.z_b:tolerance=0.05".parse().unwrap();
        assert_eq!(m, Metric { name: "s".into(), kind: Kind::SettlingTime { tolerance: 0.05 }, column: "car.z_b".into() });
        let m: Metric = "p=peak:a.b:c".parse().unwrap(); // a `:` in the variable's name
        assert_eq!((m.kind, m.column.as_str()), (Kind::Peak, "a.b:c"));
        let mut out = vec![];
        let e = evaluate(&traj(&[1.0]), &["m=peak:b.y".parse().unwrap()], &mut out).unwrap_err().0;
        assert!(e.contains("b.y is not recorded"), "{e}");
    }
}
