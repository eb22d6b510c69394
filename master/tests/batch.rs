//! `fmu-master batch` (the sweep engine's path, python/mrfmu/sweeps/runner.py): its answers are
//! the values `fmu-master simulate` writes as CSV, column by column, through the pipe (`K`) or
//! into a `--values` file (`V`), or only the metrics (`M`, the `--metrics` file of
//! `simulate`); a reused result buffer changes no bit.
//!
//! Needs the packaged FMUs and SSPs of `dist/` (`./scripts/build`).

use fmu_master::bench::{car_damper_bump, dist};
use fmu_master::fmu::Fmu;
use fmu_master::system::{Interpolation, Options, Record};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

fn master() -> PathBuf {
    PathBuf::from(env!("CARGO_BIN_EXE_fmu-master"))
}

fn ssp() -> PathBuf {
    let p = dist().join("quarter_car_mr_damper.ssp");
    assert!(p.is_file(), "{} is missing: ./scripts/build", p.display());
    p
}

/// The arguments of one 0.3 s run of the car + MR damper SSP with 3 recorded columns.
fn run_args(u: &str) -> Vec<String> {
    ["simulate", ssp().to_str().unwrap(), "--stop", "0.3", "--step", "1e-3", "--param", "car.road=1", "--param"]
        .iter()
        .map(|s| s.to_string())
        .chain([format!("damper.u={u}"), "--record".into(), "car.z_b,car.a_b,damper.F".into(), "--quiet".into()])
        .collect()
}

fn request(args: &[String]) -> Vec<u8> {
    let body = args.join("\0");
    let mut r = (body.len() as u32).to_le_bytes().to_vec();
    r.extend_from_slice(body.as_bytes());
    r
}

/// The CSV of `fmu-master simulate` for the same run, as (header, rows of f64).
fn csv_of(args: &[String]) -> (Vec<String>, Vec<Vec<f64>>) {
    let out = Command::new(master()).args(args).output().expect("fmu-master simulate");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8(out.stdout).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(str::to_string).collect();
    let rows = lines.map(|l| l.split(',').map(|x| x.parse::<f64>().unwrap()).collect()).collect();
    (header, rows)
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn take(&mut self, n: usize) -> &[u8] {
        let (a, b) = self.0.split_at(n);
        self.0 = b;
        a
    }
    fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.take(4).try_into().unwrap())
    }
    fn u64(&mut self) -> u64 {
        u64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    fn f64(&mut self) -> f64 {
        f64::from_le_bytes(self.take(8).try_into().unwrap())
    }
    /// A `K`/`V`/`M` header: (tag, names, rows); the check must say "all finite".
    fn header(&mut self) -> (u8, Vec<String>, usize) {
        let (tag, names, rows, metrics) = self.header_and_metrics();
        assert!(metrics.is_empty());
        (tag, names, rows)
    }
    /// A `K`/`V`/`M` header with its metrics: (tag, names, rows, metrics).
    fn header_and_metrics(&mut self) -> (u8, Vec<String>, usize, Vec<f64>) {
        let tag = self.take(1)[0];
        let (ncols, nrows, n) = (self.u32() as usize, self.u64() as usize, self.u32() as usize);
        let mut names = Reader(self.take(n));
        let cols = (0..ncols)
            .map(|_| {
                let k = names.u32() as usize;
                String::from_utf8(names.take(k).to_vec()).unwrap()
            })
            .collect();
        assert!(names.0.is_empty(), "the names block has {} bytes left", names.0.len());
        let (bad, row, value, time) = (self.u32(), self.u64(), self.f64(), self.f64());
        assert_eq!((bad, row, value, time), (0, 0, 0.0, 0.0), "every value finite");
        let cpu = self.f64();
        assert!(cpu > 0.0 && cpu < 60.0, "the stepping loop's CPU time: {cpu} s");
        let m = self.u32() as usize;
        let metrics = (0..m).map(|_| self.f64()).collect();
        (tag, cols, nrows, metrics)
    }
}

fn values(bytes: &[u8]) -> Vec<f64> {
    bytes.chunks_exact(8).map(|b| f64::from_le_bytes(b.try_into().unwrap())).collect()
}

#[test]
fn batch_answers_are_the_csv_values_column_by_column_through_the_pipe_or_a_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("values.bin");
    std::fs::write(&file, b"").unwrap();
    let (a, b) = (run_args("2"), run_args("0.5"));
    let mut with_file = b.clone();
    with_file.extend(["--values".to_string(), file.to_str().unwrap().to_string()]);
    let mut bad = a.clone();
    bad.extend(["--param".to_string(), "damper.rho=-1".to_string()]);
    // a pipe answer, a file answer, a refused run, then the first run again (reused buffers)
    let input: Vec<u8> = [&a, &with_file, &bad, &a].iter().flat_map(|r| request(r)).collect();
    let mut child = Command::new(master()).arg("batch").stdin(Stdio::piped()).stdout(Stdio::piped()).spawn().unwrap();
    child.stdin.take().unwrap().write_all(&input).unwrap();
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success());
    let mut r = Reader(&out.stdout);
    let mut pipe_answers = Vec::new();
    for (k, args) in [(0, &a), (1, &b), (2, &bad), (3, &a)] {
        if k == 2 {
            assert_eq!(r.take(1), b"E");
            let n = r.u32() as usize;
            let text = String::from_utf8(r.take(n).to_vec()).unwrap();
            assert!(text.contains("rho") && text.contains("-1") && text.contains("fmu-master: error:"), "{text}");
            continue;
        }
        let (tag, names, nrows) = r.header();
        let (header, rows) = csv_of(args);
        assert_eq!(names, header);
        assert_eq!(nrows, rows.len());
        let got = if k == 1 {
            assert_eq!(tag, b'V');
            let v = values(&std::fs::read(&file).unwrap());
            assert_eq!(v.len(), nrows * names.len(), "the file holds exactly this run's values");
            v
        } else {
            assert_eq!(tag, b'K');
            let v = values(r.take(8 * nrows * names.len()));
            pipe_answers.push(v.clone());
            v
        };
        for (j, _) in names.iter().enumerate() {
            for (i, row) in rows.iter().enumerate() {
                assert_eq!(got[j * nrows + i].to_bits(), row[j].to_bits(), "run {k}, column {j}, row {i}");
            }
        }
    }
    assert!(r.0.is_empty());
    assert_eq!(pipe_answers[0], pipe_answers[1], "the same run again, on reused buffers");
}

#[test]
fn a_values_option_without_a_file_or_with_a_missing_one_stops_the_batch_naming_it() {
    let mut args = run_args("1");
    args.push("--values".into());
    let out = Command::new(master()).arg("batch").stdin(Stdio::piped()).output_with(&request(&args));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--values needs a file"));
    args.push("/nonexistent/values.bin".into());
    let out = Command::new(master()).arg("batch").stdin(Stdio::piped()).output_with(&request(&args));
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("--values /nonexistent/values.bin"));
}

trait OutputWith {
    fn output_with(&mut self, input: &[u8]) -> std::process::Output;
}

impl OutputWith for Command {
    fn output_with(&mut self, input: &[u8]) -> std::process::Output {
        let mut child = self.stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        child.stdin.take().unwrap().write_all(input).unwrap();
        child.wait_with_output().unwrap()
    }
}

#[test]
fn simulate_into_a_used_buffer_gives_the_bits_of_simulate() {
    let car = Fmu::load(&dist().join("quarter_car.fmu")).unwrap();
    let damper = Fmu::load(&dist().join("mr_damper.fmu")).unwrap();
    let o = Options {
        t0: 0.0,
        t_end: 0.5,
        h: 1e-3,
        interpolation: Interpolation::Zoh,
        record: Record::Vars(vec!["car.z_b".into(), "car.a_b".into(), "damper.F".into()]),
        every: 1,
    };
    let fresh = car_damper_bump(&car, &damper, 0.5).simulate(&o).unwrap();
    let dirty = vec![f64::NAN; 3 * fresh.data.len()]; // larger, and full of other values
    let reused = car_damper_bump(&car, &damper, 0.5).simulate_into(&o, dirty).unwrap();
    assert_eq!(reused.columns, fresh.columns);
    assert_eq!(reused.data.len(), fresh.data.len());
    assert!(reused.data.iter().zip(&fresh.data).all(|(a, b)| a.to_bits() == b.to_bits()));
}

/// Recording every `every`-th step, and a component's columns split by another's, index the
/// rows and columns right: the same bits as picking those rows (steps 0, every, 2 every, ...
/// and the last) and columns out of a full recording in component order. A 0.5005 s run at 1
/// ms has 501 steps, the last one short; every 1, 7 (501 = 7 x 71 + 4: the last row extra) and
/// 501 (the first and the last row only).
#[test]
fn every_nth_step_and_interleaved_columns_pick_the_full_recordings_rows() {
    let car = Fmu::load(&dist().join("quarter_car.fmu")).unwrap();
    let damper = Fmu::load(&dist().join("mr_damper.fmu")).unwrap();
    let options = |record: Vec<&str>, every: usize| Options {
        t0: 0.0,
        t_end: 0.5005,
        h: 1e-3,
        interpolation: Interpolation::Zoh,
        record: Record::Vars(record.into_iter().map(String::from).collect()),
        every,
    };
    let full = car_damper_bump(&car, &damper, 0.5005).simulate(&options(vec!["car.z_b", "car.a_b", "damper.F"], 1)).unwrap();
    assert_eq!(full.steps, 501);
    assert_eq!(full.rows(), 502);
    // `full` is recorded in place (its groups hold the columns in order: car 1-2, damper 3); so
    // is every K-th step of it ...
    for every in [7, 501] {
        let tr = car_damper_bump(&car, &damper, 0.5005).simulate(&options(vec!["car.z_b", "car.a_b", "damper.F"], every)).unwrap();
        let picked: Vec<usize> = (0..=501).filter(|n| n % every == 0 || *n == 501).collect();
        let want: Vec<u64> = picked.iter().flat_map(|&n| full.data[n * 4..n * 4 + 4].to_vec()).map(f64::to_bits).collect();
        assert_eq!(tr.data.iter().map(|x| x.to_bits()).collect::<Vec<_>>(), want, "every {every}");
    }
    // ... and car, damper, car is scattered into zeroed rows (the car's group has columns 1, 3)
    let names = vec!["car.a_b", "damper.F", "car.z_b"];
    for every in [1, 7, 501] {
        let tr = car_damper_bump(&car, &damper, 0.5005).simulate(&options(names.clone(), every)).unwrap();
        let picked: Vec<usize> = (0..=501).filter(|n| n % every == 0 || *n == 501).collect();
        assert_eq!(tr.rows(), picked.len(), "every {every}");
        assert_eq!(tr.columns, ["time", "car.a_b", "damper.F", "car.z_b"]);
        for (r, &n) in picked.iter().enumerate() {
            let want = [full.data[n * 4], full.data[n * 4 + 2], full.data[n * 4 + 3], full.data[n * 4 + 1]];
            let got = &tr.data[r * 4..r * 4 + 4];
            assert!(got.iter().zip(&want).all(|(a, b)| a.to_bits() == b.to_bits()), "every {every}, row {r} (step {n}): {got:?} vs {want:?}");
        }
    }
}

/// `--metric`s of a run: the same bits in a batch answer without values (`M`) as in the
/// `--metrics` file of `simulate`, and their definitions on the CSV's values (peak = max |x|,
/// max, min, final; rms and settling_time's arithmetic: src/metrics.rs and
/// tests/python/test_sweep.py against numpy).
#[test]
fn metrics_come_without_values_and_equal_simulates_metrics_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("metrics.txt");
    let mut args = run_args("1.5");
    args.extend(["--stop".to_string(), "1.5".to_string()]); // past the bump
    for m in ["zp=peak:car.z_b", "amax=max:car.a_b", "amin=min:car.a_b", "fin=final:damper.F", "frms=rms:damper.F", "zs=settling_time:damper.F:tolerance=0.05"] {
        args.extend(["--metric".to_string(), m.to_string()]);
    }
    let mut simulate = args.clone();
    simulate.extend(["--metrics".to_string(), file.to_str().unwrap().to_string()]);
    let (header, rows) = csv_of(&simulate);
    let text = std::fs::read_to_string(&file).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next().unwrap(), format!("rows {}", rows.len()));
    let from_file: Vec<(String, f64)> = lines
        .map(|l| {
            let f: Vec<&str> = l.split(' ').collect();
            assert_eq!((f.len(), f[0]), (3, "metric"), "{l}");
            (f[1].to_string(), f[2].parse().unwrap())
        })
        .collect();
    assert_eq!(from_file.iter().map(|(n, _)| n.as_str()).collect::<Vec<_>>(), ["zp", "amax", "amin", "fin", "frms", "zs"]);
    let col = |name: &str| -> Vec<f64> {
        let j = header.iter().position(|h| h == name).unwrap();
        rows.iter().map(|r| r[j]).collect()
    };
    let (z, a, f) = (col("car.z_b"), col("car.a_b"), col("damper.F"));
    assert_eq!(from_file[0].1, z.iter().fold(0.0f64, |m, v| m.max(v.abs())));
    assert_eq!(from_file[1].1, a.iter().cloned().fold(f64::MIN, f64::max));
    assert_eq!(from_file[2].1, a.iter().cloned().fold(f64::MAX, f64::min));
    assert_eq!(from_file[3].1, *f.last().unwrap());
    let mean_sq = f.iter().map(|v| v * v).sum::<f64>() / f.len() as f64;
    assert!((from_file[4].1 - mean_sq.sqrt()).abs() <= 1e-12 * mean_sq.sqrt(), "rms {} vs {}", from_file[4].1, mean_sq.sqrt());
    // settling_time by its definition, one sample at a time
    let t = col("time");
    let dev: Vec<f64> = f.iter().map(|v| (v - f[f.len() - 1]).abs()).collect();
    let band = 0.05 * dev.iter().cloned().fold(0.0, f64::max);
    let settled = match (0..dev.len()).filter(|&i| dev[i] > band).last() {
        None => 0.0,
        Some(i) => t[(i + 1).min(t.len() - 1)] - t[0],
    };
    assert!(settled > 0.0, "a column that moves");
    assert_eq!(from_file[5].1, settled);

    let mut batch = args.clone();
    batch.push("--no-values".to_string());
    let out = Command::new(master()).arg("batch").stdin(Stdio::piped()).output_with(&[request(&batch), request(&args)].concat());
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let mut r = Reader(&out.stdout);
    let (tag, names, nrows, metrics) = r.header_and_metrics();
    assert_eq!((tag, &names, nrows), (b'M', &header, rows.len()));
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(&metrics), bits(&from_file.iter().map(|(_, v)| *v).collect::<Vec<_>>()));
    let (tag, _, _, again) = r.header_and_metrics(); // with values: the same metrics, then the columns
    assert_eq!((tag, bits(&again)), (b'K', bits(&metrics)));
    assert_eq!(r.take(8 * nrows * names.len()).len(), 8 * nrows * names.len());
    assert!(r.0.is_empty());
}
