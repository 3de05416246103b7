"""Running a search: the runners (this process, or Dask), resuming, the result."""

from __future__ import annotations

import contextlib
import hashlib
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from pmwm_pin.exceptions import InvalidInput
from pmwm_pin.tasks.optimize import methods
from pmwm_pin.tasks.optimize.evaluation import evaluate_candidate
from pmwm_pin.tasks.optimize.front import pareto
from pmwm_pin.tasks.optimize.results import ResultsFile, order, stored_search
from pmwm_pin.tasks.optimize.space import OBJECTIVES, SearchConfig

Runner = Callable[[list[tuple[str, dict]], Callable[[dict], None]], None]


def serial_runner(config: SearchConfig) -> Runner:
    """Evaluate candidates one after the other in this process."""
    def run(candidates, done):
        for cid, params in candidates:
            done(evaluate_candidate(cid, params, config.base, config.task))
    return run


def dask_runner(config: SearchConfig, client, *, batched: bool = True) -> Runner:
    """Evaluate candidates on a ``distributed.Client``; records arrive as their task completes.

    Candidates go in batches (:func:`batches`: guided self-scheduling, large tasks first and
    single candidates last, so that a generation's tail stays one candidate long while the
    scheduler's cost a task is shared), or one a task when not ``batched``. Tasks are keyed
    by their candidates' ids and allowed retries, so that the scheduler runs a dead worker's
    candidates again.
    """
    from distributed import as_completed

    tag = hashlib.sha1(config.fingerprint().encode()).hexdigest()[:12]

    def run(candidates, done):
        workers = max(1, len(client.scheduler_info().get("workers", {})))
        groups = batches(candidates, workers) if batched else [[c] for c in candidates]
        futures = client.map(evaluate_batch, groups, base=config.base, task=config.task,
                             key=[f"pmwm-candidates-{tag}-{g[0][0]}-{len(g)}" for g in groups],
                             pure=False, retries=3)
        for fut in as_completed(futures):
            for rec in fut.result():
                done(rec)
    return run


def batches(candidates: list, workers: int) -> list[list]:
    """Candidates in tasks by guided self-scheduling.

    Each task takes the remaining count over twice the workers (at least one), so that tasks
    shrink from large to single candidates.
    """
    out, k = [], 0
    while k < len(candidates):
        size = max(1, (len(candidates) - k) // (2 * workers))
        out.append(candidates[k:k + size])
        k += size
    return out


def evaluate_batch(group: list[tuple[str, dict]], *, base, task) -> list[dict]:
    """The records of a task's candidates, in order (a Dask task)."""
    return [evaluate_candidate(cid, params, base, task) for cid, params in group]


#: glibc's malloc in the workers: memory freed is kept (trimmed above 256 MiB) and blocks up
#: to 32 MiB come from the heap. Dask's own default (MALLOC_TRIM_THRESHOLD_=65536) also turns
#: glibc's adaptive thresholds off, so every numpy temporary over 128 KiB is a fresh mmap
#: whose pages fault in: a third more time a candidate (0.39 s against 0.29 s, measured).
WORKER_MALLOC = {"MALLOC_TRIM_THRESHOLD_": str(256 << 20), "MALLOC_MMAP_THRESHOLD_": str(32 << 20)}
#: one thread a worker: coal's batches, OpenMP and OpenBLAS
WORKER_THREADS = {"PMWM_THREADS": "1", "OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1"}
#: the local workers log only what stops them: a candidate's failure is in its record, and
#: a stopped search's workers would otherwise report their lost scheduler and cancelled
#: tasks (the nannies, in this process, still log a worker that dies)
WORKER_LOGGING = {"DASK_LOGGING__DISTRIBUTED": "critical"}
#: Dask's diagnostics for its dashboard, which the local cluster does not start: the
#: workers' statistical profiler (a stack sample every 10 ms), the GIL monitor and the 20 ms
#: event-loop tick. Off, a candidate takes ~2-3 % less time in a worker (measured).
QUIET_DIAGNOSTICS = {"distributed.worker.profile.enabled": False,
                     "distributed.admin.system-monitor.gil.enabled": False,
                     "distributed.admin.tick.interval": "1s"}


def local_client(workers: int = 2):
    """A ``distributed.Client`` on a local cluster of ``workers`` single-threaded processes.

    The workers' environment (:data:`WORKER_THREADS`, :data:`WORKER_MALLOC`) is set before
    they spawn (Dask's ``pre-spawn-environ``): glibc reads its malloc settings at start.
    Dask's dashboard diagnostics are off (:data:`QUIET_DIAGNOSTICS`).
    """
    import dask
    from distributed import Client, LocalCluster

    environ = {**dask.config.get("distributed.nanny.pre-spawn-environ", {}),
               **WORKER_THREADS, **WORKER_MALLOC, **WORKER_LOGGING}
    with dask.config.set({"distributed.nanny.pre-spawn-environ": environ, **QUIET_DIAGNOSTICS}):
        # the nannies' own copy of the whole configuration (merge copies the nested dicts):
        # a worker they restart gets it too, after this block has restored Dask's settings
        config = dask.config.merge(dask.config.config)
        with _workers_ignore_ctrl_c():
            # no dashboard; the scheduler's HTTP server (health, metrics) on a free port,
            # not Dask's default 8787 (another cluster there made it warn through --quiet)
            cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                   dashboard_address=None, config=config,
                                   scheduler_kwargs={"dashboard_address": ":0"})
    return Client(cluster)


@contextlib.contextmanager
def _workers_ignore_ctrl_c():
    """Start processes that ignore SIGINT (inherited through spawn): Ctrl-C is this one's.

    The terminal sends SIGINT to the whole process group; the workers would each print a
    traceback. This process alone handles it and closes the cluster.
    """
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def close_client(client, *, stopped: bool, own_cluster: bool) -> None:
    """Close ``client`` (and its local cluster when ``own_cluster``).

    ``stopped``: the search was interrupted, so this process's Dask notes on the tasks
    cancelled now are noise: silenced (the local workers log only what stops them,
    :data:`WORKER_LOGGING`).
    """
    import logging

    from pmwm_pin.support.processes import signals_deferred

    cluster = client.cluster
    with signals_deferred():  # a close cut in the middle hangs Dask's exit hook
        if stopped:
            logging.getLogger("distributed").setLevel(logging.CRITICAL)
        client.close()
        if cluster is not None and own_cluster:
            cluster.close()


def _start_environ() -> dict[str, str]:
    """The environment this process started with (what glibc read), as far as it is known."""
    import os

    try:
        with open("/proc/self/environ", "rb") as f:
            items = f.read().split(b"\0")
    except OSError:  # no /proc: the environment as it is now
        return dict(os.environ)
    return dict(i.decode(errors="replace").split("=", 1) for i in items if b"=" in i)


def workers_without_malloc(client) -> list[str]:
    """The addresses of ``client``'s workers that started without :data:`WORKER_MALLOC`.

    Read from each worker's start-up environment (``/proc/self/environ``): a variable set
    after the worker started (Dask's ``distributed.nanny.environ``) does not reach glibc.
    """
    environs = client.run(_start_environ)
    return sorted(addr for addr, env in environs.items()
                  if any(env.get(k) != v for k, v in WORKER_MALLOC.items()))


@dataclass
class SearchResult:
    """The outcome of a search.

    Attributes:
        records: every record, in evaluation order.
        best: the successful record best by the config's objective, or None.
        front: the Pareto-optimal records (every objective), by id.
    """

    records: list[dict]
    best: dict | None
    front: list[dict]

    @property
    def failures(self) -> list[dict]:
        """The failed candidates with their reasons."""
        return [r for r in self.records if r["status"] != "ok"]

    @property
    def seconds_per_candidate(self) -> float:
        """Mean evaluation time of a candidate on one core [s]."""
        times = [r["seconds"] for r in self.records if "seconds" in r]
        return sum(times) / len(times) if times else 0.0


def score(config: SearchConfig, record: dict) -> float:
    """The ranking key of a successful record by the config's objective (smaller is better)."""
    value = record["objectives"][config.objective]
    return -value if OBJECTIVES[config.objective] == "max" else value


def continuing(config: SearchConfig, results_path: Path) -> SearchConfig:
    """The config that continues the NSGA-II search stored in ``results_path``.

    Without ``population`` the population follows the budget (evaluations / 10, within 20 to
    100), so more ``--evaluations`` would make another search: when the stored search is
    this one with another default population, that population is kept and the search goes
    on. Any other config is returned as it is (and checked against the file later).
    """
    import dataclasses
    import json

    stored = stored_search(results_path)
    if config.method != "nsga2" or config.population is not None or stored is None:
        return config
    try:
        candidate = dataclasses.replace(config, population=int(stored["population"]))
    except (ValueError, KeyError, TypeError, InvalidInput):
        return config  # not a search pmwm can continue: the check says so
    return candidate if candidate.fingerprint() == json.dumps(stored, sort_keys=True) \
        else config


def search(config: SearchConfig, results_path: Path, runner: Runner,
           progress: Callable[[dict], None] | None = None) -> SearchResult:
    """Run (or resume) the search, writing every record to ``results_path``.

    ``progress`` is called with each record: first those of an interrupted run, then each
    new one as it arrives. An NSGA-II search given more evaluations than its results file
    holds continues it; given fewer, it reports the records of its own budget.

    Raises:
        InvalidInput: the results file belongs to another search, or holds a record whose
            parameters are not those the search asks for under that id.
    """
    store = ResultsFile(results_path, config.fingerprint())

    def done(rec):
        store.add(rec)
        if progress:
            progress(rec)

    if progress:
        for rec in sorted(store.records.values(), key=order)[:config.evaluations]:
            progress(rec)

    asked: list[str] = []  # this search's candidates (the file may hold a longer search's)

    def evaluate(candidates):
        asked.extend(cid for cid, _ in candidates)
        for cid, params in candidates:
            kept = store.records.get(cid)
            if kept is not None and kept["params"] != params:
                raise InvalidInput("results", f"{results_path}: {cid} was evaluated with other "
                                   f"parameters than this search asks for; use another "
                                   f"output folder")
        pending = [(cid, p) for cid, p in candidates if cid not in store.records]
        if pending:
            runner(pending, done)
        return [store.records[cid] for cid, _ in candidates]

    methods.run(config, evaluate)
    records = sorted((store.records[cid] for cid in asked), key=order)
    ok = [r for r in records if r["status"] == "ok"]
    best = min(ok, key=lambda r: (score(config, r), order(r))) if ok else None
    return SearchResult(records, best, pareto(records))
