//! `fmu-master simulate`: co-simulate an `.ssp` or FMUs with a connection list, write CSV.
//! `fmu-master batch`: many such runs in one process (the sweep engine's path), each request
//! the arguments of a `simulate`, each answer the run's metrics (`--metric`) and, unless the
//! request says `--no-values`, its recorded columns as binary `f64`.
//! Run `fmu-master --help` for the options.

use fmu_master::fmu::Fmu;
use fmu_master::metrics::{self, Metric, NonFinite};
use fmu_master::system::{Interpolation, Options, Record, SystemBuilder, Trajectory};
use fmu_master::{Error, err, ssp, stderr_line};
use std::collections::HashMap;
use std::io::{Read, Seek, Write};
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;

const HELP: &str = "\
fmu-master: fixed-step FMI 2.0 Co-Simulation master (Jacobi)

USAGE:
  fmu-master simulate SYSTEM.ssp [OPTIONS]
  fmu-master simulate --fmu NAME=FILE.fmu ... (--connect FROM=TO ... | --connections FILE) [OPTIONS]

SYSTEM:
  SYSTEM.ssp              an SSP 1.0 archive: its FMUs, connections, parameter values (inline,
                          or an .ssv of the archive: ssd:ParameterBinding source=...) and
                          DefaultExperiment (as written by scripts/make_ssp.py)
  --fmu NAME=FILE         an FMU instance called NAME (repeatable)
  --connect FROM=TO       connect output FROM to input TO, both COMPONENT.VARIABLE (repeatable),
                          e.g. --connect car.v_rel=damper.v_rel --connect damper.F=car.F_d
  --connections FILE      connections, one `FROM TO` (or FROM=TO) per line, `#` comments

OPTIONS:
  --ssv FILE.ssv          apply an SSP 1.0 parameter value file (ssv:ParameterSet version 1.0)
                          to the whole system: its parameter names are COMP.VAR
                          (repeatable)
  --ssv COMP=FILE.ssv     the same, bound to component COMP: names are COMP's variables,
                          as in the sets of parameters/ (docs/parameter-sets.md), e.g.
                          --ssv damper=parameters/mr_damper/fitted.ssv
                          Every value is checked before anything runs: the component and
                          variable exist, the variable is a parameter, the type (ssv:Real,
                          Integer, Boolean) and a given unit are the modelDescription's, the
                          value is within its min/max; else the run is refused, naming the
                          file, the parameter and the value (exit code 2). Applied after the
                          SSP's own parameter values, in the order given, before --param.
  --param COMP.VAR=VALUE  set a parameter or an input's start value before initialization
                          (repeatable; applied after the SSP's own parameter values and the
                          --ssv files)
  --start T0              start time [s] (default: SSP/FMU DefaultExperiment, else 0)
  --stop T_END            stop time [s] (default: SSP DefaultExperiment, else the first FMU's)
  --step H                communication step [s] (default: the first FMU's DefaultExperiment stepSize)
  --interpolation MODE    zoh (default: inputs held over a step, exact zero-order hold) or
                          ramp (first-order extrapolation: each connected input gets the exact
                          derivative of its output, fmi2SetRealInputDerivatives)
  --record WHAT           all (default: every Real output and input), none, or a comma list
                          of COMP.VAR
  --every K               record every K-th communication point (default 1; the last always)
  --output FILE.csv       where to write the CSV (default: - = stdout)
  --metric NAME=KIND:COMP.VAR[:tolerance=X]
                          compute a metric of a recorded variable (repeatable; COMP.VAR must
                          be recorded): peak (max |x|), max, min, rms (sqrt of the mean of
                          x^2 over the recorded samples), final (the last value),
                          settling_time (the time from the start after which |x - x_final|
                          stays within X max|x - x_final|, X = 0.02 by default)
  --metrics FILE          write `rows N`, then either `non-finite COMP.VAR VALUE TIME` (the
                          first non-finite recorded value, by column, then time: no metric is
                          computed) or one `metric NAME VALUE` line per --metric, values in
                          shortest round-trip decimal (FILE `-`: stderr; without
                          --metrics and --quiet, the same lines go to stderr)
  --summary FILE.json     also write the run's summary (steps, wall time of the stepping loop,
                          simulated seconds per wall second) as JSON
  --fmu-cache DIR          extract each FMU once into DIR (keyed by the archive's content:
                          names, CRC-32 and sizes of its entries) and reuse the extraction in
                          later runs, instead of a temporary folder per run (for sweeps)
  --quiet                 no summary on stderr
  --verbose               also print the FMUs' info messages

BATCH (the sweep engine, scripts/sweeps/runner.py):
  fmu-master batch        read requests on stdin until EOF, answer each on stdout, in order.
    request:  u32 n (little-endian), then n bytes: the arguments of one `fmu-master simulate`
              (from `simulate` on) separated by NUL bytes
    answer:   b'K', u32 columns, u64 rows, u32 n, then n bytes: per column u32 length + UTF-8
              name; then the check: u32 0 if every recorded value is finite, else the index
              of the first column holding a non-finite value (time is 0), u64 its row, f64
              the value, f64 the time (zeros if finite); then f64 the CPU seconds of the
              run's stepping loop (its thread's, as --summary's cpu_s: what the sweep bench
              rates a sweep against); then u32 m and the m metrics (f64, in --metric order;
              none if a value is non-finite); then columns x rows f64
              (little-endian, column by column: all rows of the first column (time), then
              of the second, ...: the values the CSV would hold, exactly);
              or b'E', u32 length, UTF-8 text: what `simulate` would have printed on stderr
              (the FMUs' warnings and errors, then `fmu-master: error: ...`)
    --values FILE (in a request, batch only): write the run's values (columns x rows f64, as
              above) into FILE from its start instead (FILE must exist; it is opened once,
              grown as needed, never shrunk) and answer b'V' with the same header and no
              values: the sweep engine passes them through a shared file in RAM instead of
              the pipe (python/mrfmu/sweeps/runner.py)
    --no-values (in a request, batch only): answer b'M' with the same header, check and
              metrics, and no values (a run whose metrics are all the master's and whose
              series is not kept)
    Each FMU and SSP is loaded (unzipped, its library opened) once per process, by path; every
    run instantiates, sets up and initializes fresh instances of them, so a run starts from the
    state a new `simulate` process starts from (the FMUs keep no state outside their instances).
    The result and answer buffers are reused from run to run. --output is ignored (the answer
    is the output).
";

/// Where a run's FMUs and SSPs come from: loaded for this run (`simulate`), or, in `batch`,
/// loaded on first use and shared by the later runs (their builders cloned, the libraries
/// and extractions kept).
#[derive(Default)]
struct Loader {
    batch: bool,
    fmus: HashMap<PathBuf, Arc<Fmu>>,
    ssps: HashMap<PathBuf, (ssp::Ssd, SystemBuilder)>,
    /// the previous run's result buffer (`batch`), recorded into again by the next run
    spare: Vec<f64>,
}

impl Loader {
    fn ssp(&mut self, p: &PathBuf) -> Result<(ssp::Ssd, SystemBuilder), Error> {
        if !self.batch {
            return ssp::load(p);
        }
        if !self.ssps.contains_key(p) {
            let loaded = ssp::load(p)?;
            self.ssps.insert(p.clone(), loaded);
        }
        Ok(self.ssps[p].clone())
    }
    fn fmu(&mut self, b: SystemBuilder, name: &str, p: &PathBuf) -> Result<SystemBuilder, Error> {
        if !self.batch || b.fmus().iter().any(|(n, _)| n == name) {
            return b.fmu(name, p); // (the same message for a name given twice)
        }
        if !self.fmus.contains_key(p) {
            let f = Fmu::load(p)?;
            self.fmus.insert(p.clone(), f);
        }
        b.instance(name, &self.fmus[p])
    }
}

fn parse_args(args: &[String]) -> Result<(), Error> {
    simulate(args, &mut Loader::default()).map(|_| ())
}

/// A finished run: what was recorded, its first non-finite value, its metrics (none if there
/// is a non-finite value).
struct Run {
    traj: Trajectory,
    bad: Option<NonFinite>,
    metrics: Vec<f64>,
}

/// One `simulate` (or `--help`: `None`); writes the CSV unless in a batch, where the caller
/// sends the run.
fn simulate(args: &[String], loader: &mut Loader) -> Result<Option<Run>, Error> {
    if args.is_empty() || args[0] == "--help" || args[0] == "-h" || args[0] == "help" {
        print!("{HELP}");
        return Ok(None);
    }
    if args[0] != "simulate" {
        return Err(err(format!("unknown command `{}` (try --help)", args[0])));
    }
    let mut ssp_path: Option<PathBuf> = None;
    let mut fmus: Vec<(String, PathBuf)> = Vec::new();
    let mut connections: Vec<(String, String)> = Vec::new();
    let mut params: Vec<(String, String)> = Vec::new();
    let mut ssvs: Vec<(Option<String>, PathBuf)> = Vec::new();
    let (mut start, mut stop, mut step) = (None::<f64>, None::<f64>, None::<f64>);
    let mut interpolation = Interpolation::Zoh;
    let mut record = Record::All;
    let mut every = 1usize;
    let mut output = PathBuf::from("-");
    let mut summary: Option<PathBuf> = None;
    let mut metric_list: Vec<Metric> = Vec::new();
    let mut metrics_file: Option<PathBuf> = None;
    let (mut quiet, mut verbose) = (false, false);
    let mut i = 1;
    let next = |i: &mut usize, flag: &str| -> Result<String, Error> {
        *i += 1;
        args.get(*i).cloned().ok_or_else(|| err(format!("{flag} needs a value")))
    };
    let num = |s: String, flag: &str| s.parse::<f64>().map_err(|_| err(format!("{flag}: `{s}` is not a number")));
    let pair = |s: &str, flag: &str| -> Result<(String, String), Error> {
        let (a, b) = s.split_once('=').ok_or_else(|| err(format!("{flag}: `{s}` is not A=B")))?;
        Ok((a.trim().to_string(), b.trim().to_string()))
    };
    while i < args.len() {
        let a = args[i].as_str();
        match a {
            "--fmu" => {
                let (n, p) = pair(&next(&mut i, a)?, a)?;
                fmus.push((n, PathBuf::from(p)));
            }
            "--connect" => connections.push(pair(&next(&mut i, a)?, a)?),
            "--connections" => {
                let f = next(&mut i, a)?;
                let text = std::fs::read_to_string(&f).map_err(|e| err(format!("--connections {f}: {e}")))?;
                for (k, line) in text.lines().enumerate() {
                    let line = line.split('#').next().unwrap_or("").trim();
                    if line.is_empty() {
                        continue;
                    }
                    let parts: Vec<&str> = line.split(|c: char| c.is_whitespace() || c == '=').filter(|s| !s.is_empty()).collect();
                    if parts.len() != 2 {
                        return Err(err(format!("{f}:{}: expected `FROM TO`, got `{line}`", k + 1)));
                    }
                    connections.push((parts[0].to_string(), parts[1].to_string()));
                }
            }
            "--param" => params.push(pair(&next(&mut i, a)?, a)?),
            "--ssv" => ssvs.push(ssv_arg(&next(&mut i, a)?)),
            "--start" => start = Some(num(next(&mut i, a)?, a)?),
            "--stop" => stop = Some(num(next(&mut i, a)?, a)?),
            "--step" => step = Some(num(next(&mut i, a)?, a)?),
            "--interpolation" => interpolation = next(&mut i, a)?.parse()?,
            "--record" => {
                record = match next(&mut i, a)?.as_str() {
                    "all" => Record::All,
                    "none" => Record::None,
                    list => Record::Vars(list.split(',').map(|s| s.trim().to_string()).filter(|s| !s.is_empty()).collect()),
                }
            }
            "--every" => every = next(&mut i, a)?.parse().map_err(|_| err("--every needs a positive integer"))?,
            "--output" | "-o" => output = PathBuf::from(next(&mut i, a)?),
            "--summary" => summary = Some(PathBuf::from(next(&mut i, a)?)),
            "--metric" => metric_list.push(next(&mut i, a)?.parse()?),
            "--metrics" => metrics_file = Some(PathBuf::from(next(&mut i, a)?)),
            "--fmu-cache" => fmu_master::fmu::set_extraction_cache(PathBuf::from(next(&mut i, a)?)),
            "--quiet" | "-q" => quiet = true,
            "--verbose" | "-v" => verbose = true,
            s if s.starts_with('-') => return Err(err(format!("unknown option {s} (try --help)"))),
            s => {
                if ssp_path.is_some() {
                    return Err(err(format!("unexpected argument `{s}`")));
                }
                ssp_path = Some(PathBuf::from(s));
            }
        }
        i += 1;
    }
    fmu_master::init_logging(verbose);

    let (mut builder, ssd_start, ssd_stop) = match &ssp_path {
        Some(p) => {
            if !fmus.is_empty() {
                return Err(err("give either an .ssp or --fmu/--connect, not both"));
            }
            let (ssd, b) = loader.ssp(p)?;
            let b = connections.iter().fold(b, |b, (f, t)| b.connect(f, t));
            (b, ssd.start_time, ssd.stop_time)
        }
        None => {
            if fmus.is_empty() {
                return Err(err("nothing to simulate: give an .ssp or --fmu NAME=FILE (try --help)"));
            }
            let mut b = SystemBuilder::new();
            for (n, p) in &fmus {
                b = loader.fmu(b, n, p)?;
            }
            let b = connections.iter().fold(b, |b, (f, t)| b.connect(f, t));
            (b, None, None)
        }
    };
    for (scope, path) in &ssvs {
        builder = builder.ssv(path, scope.as_deref())?;
    }
    for (n, v) in &params {
        builder = builder.param(n, v);
    }
    let de = builder.fmus().first().map(|(_, f)| f.md.default_experiment).unwrap_or_default();
    let t0 = start.or(ssd_start).or(de.start_time).unwrap_or(0.0);
    let t_end = stop.or(ssd_stop).or(de.stop_time).ok_or_else(|| err("no stop time: give --stop"))?;
    let h = step.or(de.step_size).ok_or_else(|| err("no communication step: give --step"))?;
    let mut system = builder.build(t0, Some(t_end))?;
    if interpolation == Interpolation::Ramp && !quiet {
        for l in system.zoh_only_links() {
            stderr_line(&format!("fmu-master: {l}: zero-order hold (the FMUs provide no output derivative / cannot interpolate inputs)"));
        }
    }
    let opts = Options { t0, t_end, h, interpolation, record, every };
    let traj = system.simulate_into(&opts, std::mem::take(&mut loader.spare))?;
    if !loader.batch {
        traj.save_csv(&output)?;
    }
    let bad = metrics::check(&traj);
    let mut values = Vec::with_capacity(metric_list.len());
    if bad.is_none() {
        metrics::evaluate(&traj, &metric_list, &mut values)?;
    }
    match &metrics_file {
        Some(p) => write_metrics(p, &traj, bad, &metric_list, &values)?,
        // metrics asked for but no file: shown with the summary (a sweep passes --metrics)
        None if !metric_list.is_empty() && !quiet && !loader.batch => write_metrics(&PathBuf::from("-"), &traj, bad, &metric_list, &values)?,
        None => {}
    }
    let sim = t_end - t0;
    if let Some(p) = &summary {
        use fmu_master::bench::Json;
        let j = Json::obj(vec![
            ("steps", traj.steps.into()),
            ("h", h.into()),
            ("t0", t0.into()),
            ("t_end", t_end.into()),
            ("interpolation", format!("{interpolation:?}").to_lowercase().as_str().into()),
            ("components", system.components.len().into()),
            ("connections", system.links.len().into()),
            ("rows", traj.rows().into()),
            ("wall_s", traj.wall.into()),
            ("cpu_s", traj.cpu.into()),
            ("sim_per_wall", (sim / traj.wall).into()),
        ]);
        std::fs::write(p, j.render() + "\n").map_err(|e| err(format!("cannot write {}: {e}", p.display())))?;
    }
    if !quiet {
        stderr_line(&format!(
            "fmu-master: {} steps of {h} s ({:?}), {} components, {} connections: {:.3} s wall for {sim} s simulated = {:.4e} simulated s per wall s; {} rows -> {}",
            traj.steps,
            interpolation,
            system.components.len(),
            system.links.len(),
            traj.wall,
            sim / traj.wall,
            traj.rows(),
            if loader.batch { "batch answer".into() } else { output.display().to_string() }
        ));
    }
    Ok(Some(Run { traj, bad, metrics: values }))
}

/// `--metrics FILE` (see HELP).
fn write_metrics(p: &PathBuf, traj: &Trajectory, bad: Option<NonFinite>, list: &[Metric], values: &[f64]) -> Result<(), Error> {
    let mut text = format!("rows {}\n", traj.rows());
    match bad {
        Some(b) => text.push_str(&format!("non-finite {} {:?} {:?}\n", traj.columns[b.column], b.value, b.time)),
        None => {
            for (m, v) in list.iter().zip(values) {
                text.push_str(&format!("metric {} {v:?}\n", m.name));
            }
        }
    }
    if p.as_os_str() == "-" {
        for line in text.lines() {
            stderr_line(line);
        }
        return Ok(());
    }
    std::fs::write(p, text).map_err(|e| err(format!("--metrics {}: {e}", p.display())))
}

/// `--ssv [COMP=]FILE`: `COMP=` when the text before the first `=` names no path (no `/`,
/// `\` or `.`); `./a=b.ssv` is the file `a=b.ssv`.
fn ssv_arg(s: &str) -> (Option<String>, PathBuf) {
    match s.split_once('=') {
        Some((c, f)) if !c.is_empty() && !c.contains(['/', '\\', '.']) => (Some(c.trim().to_string()), PathBuf::from(f.trim())),
        _ => (None, PathBuf::from(s)),
    }
}

/// `fmu-master batch` (see HELP). A failing run is an `E` answer and the loop goes on; only
/// unreadable input or a closed stdout ends it with an error. `FMU_MASTER_BATCH_TEST_ABORT=K`
/// (tests/python/test_sweep.py only) aborts the process when the K-th request arrives, as a
/// crash inside an FMU would, so the engine's recovery is tested deterministically.
fn batch(args: &[String]) -> Result<(), Error> {
    if let Some(a) = args.first() {
        return Err(err(format!("batch takes no arguments, got `{a}` (requests come on stdin; try --help)")));
    }
    let abort_at: Option<u64> = match std::env::var("FMU_MASTER_BATCH_TEST_ABORT") {
        Ok(v) => Some(v.parse().map_err(|_| err(format!("FMU_MASTER_BATCH_TEST_ABORT=`{v}` is not a request number")))?),
        Err(_) => None,
    };
    fmu_master::init_logging(false);
    let mut loader = Loader { batch: true, ..Loader::default() };
    let mut input = std::io::BufReader::new(std::io::stdin().lock());
    let io = |e: std::io::Error| err(format!("batch: {e}"));
    let mut out = raw_stdout().map_err(io)?;
    // the answer's header and column-major values, reused (grown, never shrunk: no zeroing,
    // allocation or first touch of fresh pages per run)
    let (mut head, mut body) = (Vec::<u8>::new(), Vec::<u8>::new());
    let mut values_files: HashMap<String, std::fs::File> = HashMap::new();
    let mut k = 0u64;
    loop {
        let mut len = [0u8; 4];
        match input.read_exact(&mut len) {
            Ok(()) => {}
            Err(e) if e.kind() == std::io::ErrorKind::UnexpectedEof => return Ok(()),
            Err(e) => return Err(io(e)),
        }
        let mut req = vec![0u8; u32::from_le_bytes(len) as usize];
        input.read_exact(&mut req).map_err(io)?;
        k += 1;
        if abort_at == Some(k) {
            std::process::abort();
        }
        let mut args: Vec<String> = match String::from_utf8(req) {
            Ok(s) => s.split('\0').map(str::to_string).collect(),
            Err(e) => return Err(err(format!("batch: request {k} is not UTF-8: {e}"))),
        };
        let no_values = match args.iter().position(|a| a == "--no-values") {
            Some(i) => {
                args.remove(i);
                true
            }
            None => false,
        };
        let values = match args.iter().position(|a| a == "--values") {
            Some(i) if i + 1 < args.len() => Some(args.drain(i..i + 2).nth(1).unwrap_or_default()),
            Some(_) => return Err(err(format!("batch: request {k}: --values needs a file"))),
            None => None,
        };
        fmu_master::capture_stderr(true);
        let result = match args.first().map(String::as_str) {
            Some("simulate") => simulate(&args, &mut loader),
            _ => Err(err(format!("batch: request {k} does not start with `simulate`"))),
        };
        let mut text = fmu_master::capture_stderr(false);
        match result {
            Ok(Some(run)) => {
                let n = encode_run(&run, !no_values, &mut head, &mut body);
                match values {
                    _ if no_values => {
                        head[0] = b'M';
                        out.write_all(&head).map_err(io)?;
                    }
                    None => {
                        out.write_all(&head).map_err(io)?;
                        out.write_all(&body[..n]).map_err(io)?;
                    }
                    Some(path) => {
                        let values_err = |e: std::io::Error| err(format!("batch: request {k}: --values {path}: {e}"));
                        if !values_files.contains_key(&path) {
                            let f = std::fs::OpenOptions::new().write(true).open(&path).map_err(values_err)?;
                            values_files.insert(path.clone(), f);
                        }
                        let f = values_files.get_mut(&path).expect("opened above");
                        f.seek(std::io::SeekFrom::Start(0)).map_err(values_err)?;
                        f.write_all(&body[..n]).map_err(values_err)?;
                        head[0] = b'V';
                        out.write_all(&head).map_err(io)?;
                    }
                }
                loader.spare = run.traj.data;
            }
            Ok(None) => unreachable!("a request starting with `simulate` is a run"),
            Err(e) => {
                text.push_str(&format!("fmu-master: error: {e}\n"));
                head.clear();
                head.push(b'E');
                head.extend_from_slice(&(text.len() as u32).to_le_bytes());
                head.extend_from_slice(text.as_bytes());
                out.write_all(&head).map_err(io)?;
            }
        }
    }
}

/// stdout as an unbuffered file (a duplicate of its descriptor): each answer goes out in two
/// writes, past `Stdout`'s line buffering (which searches binary data for newlines and splits
/// the writes at them).
fn raw_stdout() -> std::io::Result<std::fs::File> {
    #[cfg(unix)]
    {
        use std::os::fd::AsFd;
        Ok(std::io::stdout().as_fd().try_clone_to_owned()?.into())
    }
    #[cfg(windows)]
    {
        use std::os::windows::io::AsHandle;
        Ok(std::io::stdout().as_handle().try_clone_to_owned()?.into())
    }
}

/// A `K` answer (see HELP): its header, check and metrics into `head`, and (if `with_values`)
/// its values column by column into `body[..n]` (grown if needed, never shrunk); returns `n`
/// (0 without values).
fn encode_run(run: &Run, with_values: bool, head: &mut Vec<u8>, body: &mut Vec<u8>) -> usize {
    let traj = &run.traj;
    let (width, rows) = (traj.columns.len(), traj.rows());
    head.clear();
    head.push(b'K');
    head.extend_from_slice(&(width as u32).to_le_bytes());
    head.extend_from_slice(&(rows as u64).to_le_bytes());
    let names: usize = traj.columns.iter().map(|c| 4 + c.len()).sum();
    head.extend_from_slice(&(names as u32).to_le_bytes());
    for c in &traj.columns {
        head.extend_from_slice(&(c.len() as u32).to_le_bytes());
        head.extend_from_slice(c.as_bytes());
    }
    let b = run.bad.unwrap_or(NonFinite { column: 0, row: 0, value: 0.0, time: 0.0 });
    head.extend_from_slice(&(b.column as u32).to_le_bytes());
    head.extend_from_slice(&(b.row as u64).to_le_bytes());
    head.extend_from_slice(&b.value.to_le_bytes());
    head.extend_from_slice(&b.time.to_le_bytes());
    head.extend_from_slice(&traj.cpu.to_le_bytes());
    head.extend_from_slice(&(run.metrics.len() as u32).to_le_bytes());
    for v in &run.metrics {
        head.extend_from_slice(&v.to_le_bytes());
    }
    if !with_values {
        return 0;
    }
    let n = 8 * rows * width;
    if body.len() < n {
        body.resize(n, 0);
    }
    if rows > 0 {
        // column j = element j of every row (rows as slices: a `step_by` gather over the data
        // cost 25 more instructions per recorded step of the sweep's 5 columns, callgrind)
        for (j, column) in body[..n].chunks_exact_mut(8 * rows).enumerate() {
            for (dst, row) in column.chunks_exact_mut(8).zip(traj.data.chunks_exact(width)) {
                dst.copy_from_slice(&row[j].to_le_bytes());
            }
        }
    }
    n
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let result = if args.first().map(String::as_str) == Some("batch") { batch(&args[1..]) } else { parse_args(&args) };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-master: error: {e}");
            ExitCode::from(2)
        }
    }
}
