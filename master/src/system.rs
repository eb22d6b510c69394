//! A fixed-step co-simulation master over any number of FMI 2.0 Co-Simulation FMUs.
//!
//! # Algorithm (Jacobi, documented in docs/performance.md)
//!
//! Communication points `t_n = t0 + n h`, `n = 0..N`, `N = round((t_end - t0)/h)` when that is
//! an integer to 1e-9 (then every step is exactly `h`, so the FMUs' per-step-size caches always
//! hit), else `ceil` with one shorter last step ending on `t_end`. At every `t_n`:
//!
//! 1. **values**: for every connection `A.y -> B.u`, in an order where an output with direct
//!    feed-through (`<ModelStructure>` dependencies) is read only after the inputs it depends
//!    on are set: `B.u := A.y(t_n)`;
//! 2. **derivatives** (`Interpolation::Ramp` only): for every connection, in the same order,
//!    `B.u' := A.y'(t_n)` (`fmi2GetRealOutputDerivatives` / `fmi2SetRealInputDerivatives`,
//!    order 1), where `A` provides output derivatives and `B` can interpolate inputs; other
//!    connections stay zero-order hold. The FMU then integrates `u(t_n) + u'(t_n)(t - t_n)`;
//! 3. record the requested variables;
//! 4. `fmi2DoStep(t_n, h_n)` for every FMU. All use inputs from `t_n` only (Jacobi), so their
//!    order does not matter.
//!
//! With `Zoh` this is the scheme of `scripts/cosim.py` (`run_master`, `scheme='jacobi'`): first
//! order in `h`. `Ramp` (first-order extrapolation of every coupling signal) makes the local
//! coupling error `O(h^3)`, i.e. second order.
//!
//! An algebraic loop (a cycle of feed-through connections) is rejected.
//!
//! Components that are not connected (directly or through others) form independent clusters
//! (e.g. a fleet of car + damper pairs). Within each communication point the master runs
//! steps 1-4 cluster by cluster, so an instance's data is touched once per step while it is
//! in cache; the result is identical to doing each step for all clusters at once.

use crate::fmu::{Fmu, Slave};
use crate::md::VarType;
use crate::{Error, err};
use std::io::Write;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// How coupling signals are held over a communication step.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Interpolation {
    /// Zero-order hold: inputs constant over the step (no derivatives set).
    Zoh,
    /// First-order extrapolation: inputs `u(t_n) + u'(t_n) (t - t_n)` from the connected
    /// outputs' exact derivatives.
    Ramp,
}

impl std::str::FromStr for Interpolation {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "zoh" | "none" => Ok(Interpolation::Zoh),
            "ramp" | "linear" | "extrapolate" => Ok(Interpolation::Ramp),
            _ => Err(err(format!("unknown interpolation `{s}` (zoh or ramp)"))),
        }
    }
}

/// One FMU instance in the system.
pub struct Component {
    pub name: String,
    pub slave: Slave,
}

/// A resolved connection `from.y -> to.u`, with value references.
#[derive(Clone, Debug)]
pub struct Link {
    pub from: usize,
    pub from_vr: u32,
    pub to: usize,
    pub to_vr: u32,
    pub label: String,
    /// `from` provides the output derivative and `to` can interpolate inputs.
    pub ramp_capable: bool,
}

/// What to record.
#[derive(Clone, Debug)]
pub enum Record {
    /// Nothing (pure stepping, for throughput measurements).
    None,
    /// Every Real output, then every Real input, of every component (as `scripts/cosim.py`).
    All,
    /// These `component.variable` names.
    Vars(Vec<String>),
}

#[derive(Clone, Debug)]
pub struct Options {
    pub t0: f64,
    pub t_end: f64,
    pub h: f64,
    pub interpolation: Interpolation,
    pub record: Record,
    /// Record every `every`-th communication point (and always the last).
    pub every: usize,
}

/// Recorded results: `columns[0] == "time"`, `data` row-major.
#[derive(Clone, Debug, Default)]
pub struct Trajectory {
    pub columns: Vec<String>,
    pub data: Vec<f64>,
    pub steps: usize,
    /// Wall time of the stepping loop (exchange, record, doStep) [s].
    pub wall: f64,
    /// CPU time of this thread in the stepping loop [s] (excludes waiting on a busy machine).
    pub cpu: f64,
}

impl Trajectory {
    pub fn rows(&self) -> usize {
        self.data.len() / self.columns.len().max(1)
    }
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let j = self.columns.iter().position(|c| c == name)?;
        let w = self.columns.len();
        Some(self.data.chunks(w).map(|r| r[j]).collect())
    }
    /// Write as CSV (header line, then one line per row; shortest round-trip decimal).
    pub fn write_csv(&self, out: &mut dyn Write) -> std::io::Result<()> {
        let mut w = std::io::BufWriter::new(out);
        writeln!(w, "{}", self.columns.join(","))?;
        for row in self.data.chunks(self.columns.len().max(1)) {
            let mut first = true;
            for x in row {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{x:?}")?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }
    pub fn save_csv(&self, path: &Path) -> Result<(), Error> {
        if path.as_os_str() == "-" {
            return self.write_csv(&mut std::io::stdout().lock()).map_err(|e| err(format!("stdout: {e}")));
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(|e| err(format!("cannot create {}: {e}", dir.display())))?;
        }
        let mut f = std::fs::File::create(path).map_err(|e| err(format!("cannot write {}: {e}", path.display())))?;
        self.write_csv(&mut f).map_err(|e| err(format!("cannot write {}: {e}", path.display())))
    }
}

/// The communication grid: number of steps and whether all steps are exactly `h`.
pub fn grid(t0: f64, t_end: f64, h: f64) -> Result<(usize, bool), Error> {
    if !(h.is_finite() && h > 0.0) {
        return Err(err(format!("communication step must be finite and > 0, got {h}")));
    }
    if !(t_end > t0) {
        return Err(err(format!("stop time {t_end} must be > start time {t0}")));
    }
    let ratio = (t_end - t0) / h;
    let n = ratio.round();
    if n >= 1.0 && (n - ratio).abs() <= 1e-9 * ratio.max(1.0) {
        Ok((n as usize, true))
    } else {
        Ok((ratio.ceil() as usize, false))
    }
}

/// Components and connections, before instantiation. A clone shares the loaded FMUs (their
/// libraries and extractions): `fmu-master batch` builds every run's fresh instances from a
/// clone of the builder it loaded once.
#[derive(Default, Clone)]
pub struct SystemBuilder {
    fmus: Vec<(String, Arc<Fmu>)>,
    connections: Vec<(String, String)>,
    /// `(component.variable, value, origin)`: origin names the `.ssv` file a value came from.
    params: Vec<(String, String, Option<String>)>,
    keep: Vec<Arc<tempfile::TempDir>>,
}

fn split(name: &str) -> Result<(&str, &str), Error> {
    name.split_once('.').ok_or_else(|| err(format!("`{name}` is not `component.variable`")))
}

impl SystemBuilder {
    pub fn new() -> Self {
        Self::default()
    }
    /// Add an FMU instance called `name`.
    pub fn fmu(mut self, name: &str, path: impl AsRef<Path>) -> Result<Self, Error> {
        if self.fmus.iter().any(|(n, _)| n == name) {
            return Err(err(format!("component `{name}` given twice")));
        }
        self.fmus.push((name.to_string(), Fmu::load(path)?));
        Ok(self)
    }
    /// Add an instance called `name` of an already loaded FMU (many instances, one library).
    pub fn instance(mut self, name: &str, fmu: &Arc<Fmu>) -> Result<Self, Error> {
        if self.fmus.iter().any(|(n, _)| n == name) {
            return Err(err(format!("component `{name}` given twice")));
        }
        self.fmus.push((name.to_string(), fmu.clone()));
        Ok(self)
    }
    /// Connect output `from` (`component.variable`) to input `to`.
    pub fn connect(mut self, from: &str, to: &str) -> Self {
        self.connections.push((from.to_string(), to.to_string()));
        self
    }
    /// Set `component.variable` to `value` before initialization (parameters, input starts).
    pub fn param(mut self, name: &str, value: &str) -> Self {
        self.params.push((name.to_string(), value.to_string(), None));
        self
    }
    /// Apply the parameter set `set` read from `file` (see [`crate::ssv`]: `scope` = the
    /// component it is bound to, or `None` for `component.variable` names; `prefix` prepended
    /// to its names). Every parameter is checked against the modelDescriptions now, before
    /// anything is instantiated; a value the FMU itself rejects at `build` is reported with
    /// `file` and the parameter.
    pub fn ssv_set(mut self, set: &crate::ssv::ParameterSet, file: &str, scope: Option<&str>, prefix: &str) -> Result<Self, Error> {
        for (name, value) in crate::ssv::resolve(set, file, scope, prefix, &self.fmus)? {
            self.params.push((name, value, Some(file.to_string())));
        }
        Ok(self)
    }
    /// Read the `.ssv` at `path` and apply it as [`Self::ssv_set`].
    pub fn ssv(self, path: &Path, scope: Option<&str>) -> Result<Self, Error> {
        let set = crate::ssv::read(path)?;
        self.ssv_set(&set, &path.display().to_string(), scope, "")
    }
    /// Keep a directory alive as long as the system (the extracted SSP).
    pub fn keep_dir(mut self, d: tempfile::TempDir) -> Self {
        self.keep.push(Arc::new(d));
        self
    }
    pub fn fmus(&self) -> &[(String, Arc<Fmu>)] {
        &self.fmus
    }

    /// Instantiate, set up the experiment `[t0, stop]`, apply the parameters, initialize.
    pub fn build(self, t0: f64, stop: Option<f64>) -> Result<System, Error> {
        let mut components = Vec::new();
        for (name, fmu) in &self.fmus {
            let slave = Slave::instantiate(fmu, name)?;
            slave.setup_experiment(t0, stop)?;
            components.push(Component { name: name.clone(), slave });
        }
        let find = |c: &str| components.iter().position(|x| x.name == c).ok_or_else(|| err(format!("no component `{c}`")));
        for (name, value, origin) in &self.params {
            let (c, v) = split(name)?;
            let set = find(c).and_then(|i| components[i].slave.set_by_name(v, value));
            if let (Err(e), Some(file)) = (&set, origin) {
                return Err(err(format!("{file}: parameter `{name}` = {value}: refused by the FMU: {e}")));
            }
            set?;
        }
        let mut links = Vec::new();
        for (from, to) in &self.connections {
            let (fc, fv) = split(from)?;
            let (tc, tv) = split(to)?;
            let (fi, ti) = (find(fc)?, find(tc)?);
            let fvar = components[fi].slave.md().variable(fv).map_err(|e| err(format!("{from}: {e}")))?.clone();
            let tvar = components[ti].slave.md().variable(tv).map_err(|e| err(format!("{to}: {e}")))?.clone();
            if fvar.var_type != VarType::Real || tvar.var_type != VarType::Real {
                return Err(err(format!("{from} -> {to}: only Real connections are supported")));
            }
            if fvar.causality != "output" {
                return Err(err(format!("{from} is not an output (causality {})", fvar.causality)));
            }
            if tvar.causality != "input" {
                return Err(err(format!("{to} is not an input (causality {})", tvar.causality)));
            }
            let ramp_capable = components[fi].slave.md().max_output_derivative_order >= 1 && components[ti].slave.md().can_interpolate_inputs;
            links.push(Link { from: fi, from_vr: fvar.value_reference, to: ti, to_vr: tvar.value_reference, label: format!("{from} -> {to}"), ramp_capable });
        }
        let links = order_links(&components, &self.connections, links)?;
        for c in &components {
            c.slave.enter_initialization_mode()?;
            c.slave.exit_initialization_mode()?;
        }
        let clusters = clusters(components.len(), &links);
        Ok(System { components, links, clusters, _keep: self.keep })
    }
}

/// Order the links so that a feed-through output is read after the inputs it depends on are
/// set (Kahn's algorithm on "link a sets an input that link b's output depends on").
fn order_links(components: &[Component], names: &[(String, String)], links: Vec<Link>) -> Result<Vec<Link>, Error> {
    let n = links.len();
    let mut indeg = vec![0usize; n];
    let mut succ = vec![Vec::new(); n];
    for a in 0..n {
        for b in 0..n {
            if links[b].from != links[a].to {
                continue;
            }
            let md = components[links[b].from].slave.md();
            let out = split(&names[b].0).map(|x| x.1).unwrap_or_default();
            let inp = split(&names[a].1).map(|x| x.1).unwrap_or_default();
            if md.feeds_through(out, inp) {
                succ[a].push(b);
                indeg[b] += 1;
            }
        }
    }
    let mut ready: Vec<usize> = (0..n).filter(|&i| indeg[i] == 0).rev().collect();
    let mut order = Vec::with_capacity(n);
    while let Some(i) = ready.pop() {
        order.push(i);
        for &j in succ[i].iter().rev() {
            indeg[j] -= 1;
            if indeg[j] == 0 {
                ready.push(j);
            }
        }
    }
    if order.len() < n {
        let cyc: Vec<_> = (0..n).filter(|i| !order.contains(i)).map(|i| links[i].label.clone()).collect();
        return Err(err(format!("algebraic loop (direct feed-through cycle) through: {}", cyc.join(", "))));
    }
    let mut links: Vec<Option<Link>> = links.into_iter().map(Some).collect();
    Ok(order.into_iter().map(|i| links[i].take().expect("each once")).collect())
}

/// Instantiated, initialized components and their ordered connections.
pub struct System {
    pub components: Vec<Component>,
    pub links: Vec<Link>,
    /// Independent subsystems: (components, indices into `links` in exchange order).
    clusters: Vec<(Vec<usize>, Vec<usize>)>,
    _keep: Vec<Arc<tempfile::TempDir>>,
}

/// Weakly connected components of the coupling graph, each with its links in `links` order.
fn clusters(n_components: usize, links: &[Link]) -> Vec<(Vec<usize>, Vec<usize>)> {
    let mut parent: Vec<usize> = (0..n_components).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for l in links {
        let (a, b) = (root(&mut parent, l.from), root(&mut parent, l.to));
        if a != b {
            parent[a.max(b)] = a.min(b);
        }
    }
    let mut out: Vec<(Vec<usize>, Vec<usize>)> = Vec::new();
    let mut slot = vec![usize::MAX; n_components];
    for c in 0..n_components {
        let r = root(&mut parent, c);
        if slot[r] == usize::MAX {
            slot[r] = out.len();
            out.push((Vec::new(), Vec::new()));
        }
        out[slot[r]].0.push(c);
    }
    for (i, l) in links.iter().enumerate() {
        let r = root(&mut parent, l.from);
        out[slot[r]].1.push(i);
    }
    out
}

struct RecordGroup {
    comp: usize,
    vrs: Vec<u32>,
    cols: Vec<usize>,
    buf: Vec<f64>,
}

impl System {
    fn record_groups(&self, record: &Record) -> Result<(Vec<String>, Vec<RecordGroup>), Error> {
        let mut columns = vec!["time".to_string()];
        let mut groups: Vec<RecordGroup> = Vec::new();
        let mut add = |columns: &mut Vec<String>, comp: usize, vr: u32, label: String| {
            columns.push(label);
            let col = columns.len() - 1;
            match groups.iter_mut().find(|g| g.comp == comp) {
                Some(g) => {
                    g.vrs.push(vr);
                    g.cols.push(col);
                }
                None => groups.push(RecordGroup { comp, vrs: vec![vr], cols: vec![col], buf: Vec::new() }),
            }
        };
        match record {
            Record::None => {}
            Record::All => {
                for (i, c) in self.components.iter().enumerate() {
                    let md = c.slave.md();
                    for v in md.reals("output").chain(md.reals("input")) {
                        add(&mut columns, i, v.value_reference, format!("{}.{}", c.name, v.name));
                    }
                }
            }
            Record::Vars(names) => {
                for name in names {
                    let (cn, vn) = split(name)?;
                    let i = self.components.iter().position(|c| c.name == cn).ok_or_else(|| err(format!("record {name}: no component `{cn}`")))?;
                    let v = self.components[i].slave.md().variable(vn)?;
                    if v.var_type != VarType::Real {
                        return Err(err(format!("record {name}: only Real variables can be recorded")));
                    }
                    add(&mut columns, i, v.value_reference, name.clone());
                }
            }
        }
        for g in &mut groups {
            g.buf = vec![0.0; g.vrs.len()];
        }
        Ok((columns, groups))
    }

    /// Links that will not be interpolated in `Ramp` mode (the FMUs cannot), for a warning.
    pub fn zoh_only_links(&self) -> Vec<&str> {
        self.links.iter().filter(|l| !l.ramp_capable).map(|l| l.label.as_str()).collect()
    }

    /// Run the master (see the module documentation) and return what was recorded.
    pub fn simulate(&mut self, o: &Options) -> Result<Trajectory, Error> {
        self.simulate_into(o, Vec::new())
    }

    /// [`System::simulate`], recording into `buffer` (cleared first; its allocation becomes
    /// the trajectory's `data`): a caller running many systems one after another (`fmu-master
    /// batch`) hands back the previous run's `data` and allocates, and the kernel maps, no
    /// fresh memory per run. The same values as `simulate`.
    pub fn simulate_into(&mut self, o: &Options, buffer: Vec<f64>) -> Result<Trajectory, Error> {
        let (n_steps, exact) = grid(o.t0, o.t_end, o.h)?;
        let (columns, mut groups) = self.record_groups(&o.record)?;
        let every = o.every.max(1);
        let width = columns.len();
        let recording = width > 1;
        let mut data = buffer;
        data.clear();
        data.reserve(if recording { (n_steps / every + 2) * width } else { 0 });
        let ramp = o.interpolation == Interpolation::Ramp;
        let mut value = [0.0f64];
        let order = [1i32];
        // the record groups (one fmi2GetReal of all recorded variables per component) of
        // each cluster, in component order
        let groups_of: Vec<Vec<usize>> = self.clusters.iter().map(|(comps, _)| (0..groups.len()).filter(|&g| comps.contains(&groups[g].comp)).collect()).collect();
        // Sequential rows: when the groups, visited cluster by cluster as the loop does, hold
        // the columns 1, 2, ... in order (the usual case: one component's outputs), each row is
        // appended in place (time, then each group's values written by its fmi2GetReal straight
        // into the buffer's reserved end) instead of zero-filled and scattered into: no memset
        // call and no copy per row. The same values in the same places either way.
        let sequential = recording && groups_of.iter().flatten().flat_map(|&g| groups[g].cols.iter().copied()).eq(1..width);
        let wall = Instant::now();
        let cpu = crate::bench::thread_cpu_s();
        for n in 0..=n_steps {
            let t = if n == n_steps { o.t_end } else { o.t0 + n as f64 * o.h };
            let record_now = recording && (n % every == 0 || n == n_steps);
            let row = data.len();
            if record_now {
                if sequential {
                    data.reserve(width);
                    data.push(t);
                } else {
                    data.resize(row + width, 0.0);
                    data[row] = t;
                }
            }
            let h = if exact || n + 1 < n_steps { o.h } else { o.t_end - t };
            for (k, (comps, links)) in self.clusters.iter().enumerate() {
                for &li in links {
                    let l = &self.links[li];
                    self.components[l.from].slave.get_real(&[l.from_vr], &mut value).map_err(|e| at(e, t))?;
                    self.components[l.to].slave.set_real(&[l.to_vr], &value).map_err(|e| at(e, t))?;
                }
                if ramp {
                    for &li in links {
                        let l = &self.links[li];
                        if l.ramp_capable {
                            self.components[l.from].slave.get_real_output_derivatives(&[l.from_vr], &order, &mut value).map_err(|e| at(e, t))?;
                            self.components[l.to].slave.set_real_input_derivatives(&[l.to_vr], &order, &value).map_err(|e| at(e, t))?;
                        }
                    }
                }
                if record_now && sequential {
                    for &gi in &groups_of[k] {
                        let g = &groups[gi];
                        let len = data.len();
                        debug_assert!(data.capacity() - len >= g.vrs.len(), "reserved for the row");
                        // SAFETY: `reserve(width)` at the row's start left room for the row's
                        // remaining values, of which this group's are next; the FMU writes all
                        // `vrs.len()` of them before it returns OK, and only then are they
                        // counted as part of `data`.
                        unsafe {
                            self.components[g.comp].slave.get_real_into(&g.vrs, data.as_mut_ptr().add(len)).map_err(|e| at(e, t))?;
                            data.set_len(len + g.vrs.len());
                        }
                    }
                } else if record_now {
                    let dst = &mut data[row..row + width];
                    for &gi in &groups_of[k] {
                        let g = &mut groups[gi];
                        self.components[g.comp].slave.get_real(&g.vrs, &mut g.buf).map_err(|e| at(e, t))?;
                        for (&c, &x) in g.cols.iter().zip(&g.buf) {
                            dst[c] = x;
                        }
                    }
                }
                if n < n_steps {
                    for &c in comps {
                        self.components[c].slave.do_step(t, h).map_err(|e| at(e, t))?;
                    }
                }
            }
        }
        let wall = wall.elapsed().as_secs_f64();
        let cpu = crate::bench::thread_cpu_s() - cpu;
        Ok(Trajectory { columns, data, steps: n_steps, wall, cpu })
    }
}

fn at(e: Error, t: f64) -> Error {
    err(format!("at t = {t}: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_exact_when_the_step_divides_the_span() {
        assert_eq!(grid(0.0, 4.5, 1e-3).unwrap(), (4500, true));
        assert_eq!(grid(0.0, 4.5, 1e-4).unwrap(), (45000, true));
        assert_eq!(grid(0.0, 1.0, 0.3).unwrap(), (4, false)); // 3 steps of 0.3 and one of 0.1
        assert!(grid(0.0, 1.0, 0.0).is_err());
        assert!(grid(0.0, 1.0, f64::NAN).is_err());
        assert!(grid(1.0, 1.0, 0.1).is_err());
    }

    fn link(from: usize, to: usize) -> Link {
        Link { from, from_vr: 0, to, to_vr: 0, label: format!("{from}->{to}"), ramp_capable: true }
    }

    /// Pairs (0,1), (2,3) and a lone component 4 are three clusters, each with its own links
    /// in their original order.
    #[test]
    fn independent_subsystems_are_separate_clusters() {
        let links = vec![link(0, 1), link(2, 3), link(1, 0), link(3, 2)];
        let c = clusters(5, &links);
        assert_eq!(c, vec![(vec![0, 1], vec![0, 2]), (vec![2, 3], vec![1, 3]), (vec![4], vec![])]);
        // a chain 0 -> 1 -> 2 is one cluster
        assert_eq!(clusters(3, &[link(1, 2), link(0, 1)]), vec![(vec![0, 1, 2], vec![0, 1])]);
    }

    #[test]
    fn interpolation_names() {
        assert_eq!("zoh".parse::<Interpolation>().unwrap(), Interpolation::Zoh);
        assert_eq!("ramp".parse::<Interpolation>().unwrap(), Interpolation::Ramp);
        assert!("cubic".parse::<Interpolation>().unwrap_err().0.contains("cubic"));
    }

    #[test]
    fn csv_has_a_header_and_round_trip_numbers() {
        let t = Trajectory { columns: vec!["time".into(), "a.x".into()], data: vec![0.0, 0.1, 1e-3, -1.0 / 3.0], steps: 1, wall: 0.0, cpu: 0.0 };
        let mut out = Vec::new();
        t.write_csv(&mut out).unwrap();
        let s = String::from_utf8(out).unwrap();
        let lines: Vec<&str> = s.lines().collect();
        assert_eq!(lines[0], "time,a.x");
        let x: f64 = lines[2].split(',').nth(1).unwrap().parse().unwrap();
        assert_eq!(x, -1.0 / 3.0);
        assert_eq!(t.column("a.x").unwrap(), vec![0.1, -1.0 / 3.0]);
    }
}
