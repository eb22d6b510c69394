"""Run a validated sweep: serially in this process, on a Dask ``LocalCluster`` or on the Dask
scheduler at an address; a progress bar (runs done, rate, time left); results saved per
finished task so an interrupted sweep resumes where it stopped.

The runs are cut into chunks of ``chunk`` consecutive run ids; one Dask task executes one chunk
(:func:`runner.execute_chunk`) and returns its rows, which this process (the client) writes
to the store as tasks complete. Dask reschedules the tasks of a worker that dies; the client
receives one result per task, and the store refuses a run written twice, so nothing is lost
or duplicated. The mrfmu package is sent to the workers as a zip (a worker plugin, not ``Client.upload_file``, which also loads it into the scheduler: this process for a LocalCluster), so a
remote cluster needs only the same Python packages, the ``fmu-master`` binary and the system
files at the same paths (a shared file system).

SIGINT (Ctrl-C) at any moment gives one of two outcomes, never a half-written file: a finished
sweep (``results.parquet`` in place, exit 0), or an interrupted one (``KeyboardInterrupt``, the
CLI's exit 130) with every finished run saved in ``parts/`` for ``--resume`` and no
``results.parquet``. :class:`_Interrupts` holds a SIGINT that arrives while a finished task is
being saved (its part file and the counts) or while ``results.parquet`` is renamed into place
until that step is complete; once the results are in place the sweep is finished and a later
SIGINT is dropped. Every file is written under a temporary name and renamed.
"""
from __future__ import annotations

import contextlib
import json
import logging
import os
import pickle
import signal
import sys
import threading
import tempfile
import time
import uuid
import zipfile
from pathlib import Path

from tqdm import tqdm

from . import runner
from .store import Store, warm_up

#: the mrfmu package (this file is mrfmu/sweeps/engine.py); the whole package goes to the
#: workers (the sweeps import mrfmu.paper.ride_metrics)
PACKAGE = Path(__file__).resolve().parents[1]


def _chunks(todo: list[tuple[int, dict]], size: int):
    for k in range(0, len(todo), size):
        yield todo[k:k + size]


def _package_zip(tmp: Path) -> Path:
    z = tmp / "mrfmu.zip"
    with zipfile.ZipFile(z, "w") as f:
        for p in sorted(PACKAGE.rglob("*.py")):
            f.write(p, f"mrfmu/{p.relative_to(PACKAGE).as_posix()}")
    return z


def _upload_to_workers(client, zip_path: Path) -> None:
    """The package zip to every worker, present and future (a worker plugin), and to nobody
    else: ``Client.upload_file`` also installs it on the scheduler, which for a LocalCluster
    lives in this very process, so this process's ``mrfmu`` would be replaced by the zip's
    copy, whose folder is deleted with the cluster (a later ``import mrfmu.api`` then fails)."""
    from distributed.diagnostics.plugin import UploadFile
    client.register_plugin(UploadFile(str(zip_path), load=True), name=f"mrfmu-upload-{uuid.uuid4()}")


@contextlib.contextmanager
def dask_client(workers: int | None, scheduler: str | None):
    """A client of ``scheduler``, else of a new LocalCluster with ``workers`` single-threaded
    worker processes (default: one per core), without a dashboard and so without the workers'
    statistical profiler, which only feeds the dashboard: it samples every worker thread's
    stack every 10 ms, 3 % of a worker's CPU in a sweep of 60 s runs (docs/performance.md
    section 7). A cluster of ``scheduler`` keeps its own configuration."""
    import dask
    from distributed import Client, LocalCluster
    if scheduler:
        with Client(scheduler) as c:
            yield c
        return
    n = workers or os.cpu_count() or 1
    # the workers (spawned by their nannies) take the configuration current at their start
    with dask.config.set({"distributed.worker.profile.enabled": False}), \
            LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                         silence_logs=logging.ERROR) as cluster, Client(cluster) as c:
        yield c


class _Interrupts:
    """SIGINT during :func:`run` (a no-op outside the main thread, which receives no signal, or
    when SIGINT is not Python's default handler, e.g. ignored). Outside :meth:`held` a SIGINT
    raises ``KeyboardInterrupt`` as the default handler does; inside, it is kept until the
    block ends; after :meth:`finish` it is dropped (nothing is left to stop)."""

    def __init__(self):
        self.depth = 0
        self.pending = False
        self.finished = False
        self.previous = None

    def __enter__(self):
        if (threading.current_thread() is threading.main_thread()
                and signal.getsignal(signal.SIGINT) is signal.default_int_handler):
            self.previous = signal.signal(signal.SIGINT, self._handler)
        return self

    def __exit__(self, *exc):
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)
        return False

    def _handler(self, signum, frame):
        if self.finished:
            return
        if self.depth:
            self.pending = True
            return
        raise KeyboardInterrupt

    @contextlib.contextmanager
    def held(self):
        self.depth += 1
        try:
            yield
        finally:
            self.depth -= 1
        if not self.depth and self.pending and not self.finished:
            self.pending = False
            raise KeyboardInterrupt

    def finish(self):
        self.finished = True


def run(spec, out: Path, **kw) -> dict:
    """Execute every unfinished run of ``spec`` and assemble ``OUT/results.parquet``; returns
    the session's summary (also written to ``OUT/sweep.json``). Keywords: ``master`` (the
    fmu-master binary), ``serial``, ``workers``, ``scheduler``, ``client`` (where the runs
    execute), ``resume``, ``chunk`` (runs per task, or ``"auto"``: :func:`auto_chunk`), ``progress``, ``log``, ``per_process`` (one
    ``fmu-master simulate`` per run instead of the batch path: the reference), and ``hook``.

    ``hook(event, saved)``, for tests (tests/python/test_sweep.py, through python/mrfmu/sweeps/__main__.py's
    ``SWEEP_TEST_SIGINT``), is called in this process at the moments a SIGINT is hardest to
    handle: ``"saved"`` when a finished task's part file is written but not yet counted
    (``saved`` = the runs saved in this session with it), ``"assembling"`` when
    ``results.parquet`` is complete under its temporary name, ``"assembled"`` right after it
    is renamed into place."""
    with _Interrupts() as guard:
        return _run(spec, out, guard=guard, **kw)


def _run(spec, out: Path, *, guard: _Interrupts, master: Path, serial: bool = False, workers: int | None = None,
         scheduler: str | None = None, client=None, resume: bool = False, chunk: int = 1,
         progress: bool = True, log=print, hook=None, per_process: bool = False) -> dict:
    if chunk != "auto" and chunk < 1:
        raise ValueError("chunk must be >= 1 or 'auto'")
    if not Path(master).is_file():
        raise FileNotFoundError(f"fmu-master not found at {master}: cargo build --release -p fmu-master")
    store = Store(out, spec, resume)
    # Arrow's first table and Parquet write of this process, while the workers start (not at the
    # end, where it would keep them idle: store.warm_up)
    warming = threading.Thread(target=warm_up, args=(min(spec.n_runs, 50_000), len(spec.metrics) + len(spec.axes())),
                               daemon=True, name="sweep-arrow-warm-up")
    warming.start()
    params = dict(spec.runs())
    done = store.finished()
    todo = [(i, p) for i, p in params.items() if i not in done]
    job = runner.Job.from_spec(spec, str(Path(master).resolve()), batch=not per_process)
    if chunk == "auto":
        chunk = auto_chunk(len(todo))
    tasks = list(_chunks(todo, chunk))
    mode = "serial" if serial else (f"scheduler {scheduler}" if scheduler else ("client" if client else f"LocalCluster"))
    log(f"sweep {spec.name}: {spec.n_runs} runs, {len(done)} already finished, {len(todo)} to run "
        f"({len(tasks)} tasks of <= {chunk}), {mode}")
    bar = tqdm(total=len(todo), unit="run", desc=spec.name, file=sys.stderr, disable=not progress, mininterval=0.5,
               smoothing=0.1)
    stats = {"executed": 0, "failed": 0, "run_s": 0.0, "lost": 0, "retried": 0}
    n_workers = 1
    hook = hook or (lambda event, saved: None)

    def save(rows):
        with guard.held():   # the part files and the counts agree wherever a SIGINT lands
            store.write(rows)
            hook("saved", stats["executed"] + len(rows))
            stats["executed"] += len(rows)
            stats["failed"] += sum(r["status"] != "ok" for r in rows)
            stats["run_s"] += sum(r.get("wall_s", 0.0) for r in rows)
            retried = [r["run"] for r in rows if r.get("retried")]
            stats["retried"] += len(retried)
        if retried:
            log(f"runs {retried[0]}..{retried[-1]}: the batch master stopped ({rows[-1]['retried']}); "
                f"{len(retried)} runs retried one per process")
        bar.update(len(rows))

    def publish(rename):
        hook("assembling", stats["executed"])
        with guard.held():
            rename()
            guard.finish()   # results.parquet is in place: the sweep is finished
        hook("assembled", stats["executed"])

    t0 = time.perf_counter()
    startup = 0.0
    interrupted = False
    results = None
    try:
        if serial:
            for c in tasks:
                save(runner.execute_chunk(job, c))
        elif tasks:
            with contextlib.ExitStack() as stack:
                if client is None:
                    client = stack.enter_context(dask_client(workers, scheduler))
                with tempfile.TemporaryDirectory() as tmp:
                    _upload_to_workers(client, _package_zip(Path(tmp)))
                startup = time.perf_counter() - t0
                t0 += startup  # the rate and the overhead per run count from here
                n_workers = max(1, len(client.scheduler_info(n_workers=-1)["workers"]))
                n_workers = _total_threads(client) or n_workers
                from distributed import as_completed
                digest = spec.digest()  # hashes the system files: once, not per task
                futures = [client.submit(_packed_chunk, job, c, key=f"sweep-{digest}-{c[0][0]}", retries=0)
                           for c in tasks]
                try:
                    for f in as_completed(futures):
                        try:
                            rows = pickle.loads(f.result())
                        except Exception as e:  # the engine lost the task (e.g. KilledWorker too often)
                            stats["lost"] += 1
                            log(f"task {f.key} lost: {type(e).__name__}: {e} (its runs are retried on --resume)")
                        else:
                            save(rows)
                        f.release()
                except BaseException:
                    client.cancel(futures)
                    raise
        if not stats["lost"]:
            bar.close()
            warming.join()
            results = store.assemble(params, publish=publish)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    summary = {"name": spec.name, "runs": spec.n_runs, "finished_before": len(done), "executed": stats["executed"],
               "failed": stats["failed"], "lost_tasks": stats["lost"], "mode": mode if not serial else "serial",
               "workers": 1 if serial else n_workers, "chunk": chunk,
               "path": "per-process" if per_process else "batch", "retried_per_process": stats["retried"],
               "startup_s": startup, "wall_s": wall,
               "runs_per_s": stats["executed"] / wall if wall > 0 and stats["executed"] else None,
               "mean_run_s": stats["run_s"] / stats["executed"] if stats["executed"] else None,
               # worker-seconds per run beyond the run itself: scheduling, transfer, idle workers
               "engine_overhead_s_per_run": ((wall * (1 if serial else n_workers) - stats["run_s"]) / stats["executed"]
                                             if stats["executed"] else None),
               "interrupted": interrupted}
    if results is None:
        log(f"sweep {spec.name}: stopped with {len(done) + stats['executed']} of {spec.n_runs} runs saved in {out}: "
            f"run again with --resume to finish")
    else:
        summary["results"] = str(results)
        log(f"sweep {spec.name}: {stats['executed']} runs in {wall:.1f} s ({summary['runs_per_s'] or 0:.1f} runs/s), "
            f"{stats['failed']} failed -> {summary['results']}")
    with guard.held():   # a second SIGINT is raised once sweep.json is complete
        store.write_summary(json.dumps(summary, indent=1) + "\n")
    if interrupted:
        raise KeyboardInterrupt
    return summary


def auto_chunk(n_todo: int) -> int:
    """Runs per task when none is given (the CLI's default): about 64 tasks, 8 to 250 runs each.
    A task costs the scheduler, the client and the worker about a millisecond, several runs of
    the batch path; 64 tasks still balance over a few dozen workers, and a chunk is what an
    interruption or a crashed batch master can cost."""
    return max(8, min(250, -(-n_todo // 64)))


def _total_threads(client) -> int:
    info = client.scheduler_info(n_workers=-1)["workers"]
    return sum(w.get("nthreads", 1) for w in info.values())


def _packed_chunk(job, runs) -> bytes:
    """A Dask task: :func:`runner.execute_chunk`'s rows, pickled here into one ``bytes``. Dask
    sends bytes as they are; a list of row dicts it would walk object by object (msgpack with
    a pickle fallback) on both sides, which took about half of a worker's event-loop CPU and
    a third of the client's in a sweep of 2 s runs (docs/sweeps.md, "Throughput")."""
    return pickle.dumps(runner.execute_chunk(job, runs), protocol=5)
