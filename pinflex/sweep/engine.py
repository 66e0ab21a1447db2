"""The sweep engine: many independent modal analyses on any ``concurrent.futures.Executor``.

A sweep is a list of :class:`Task` (an id, a robot file as TOML text, a platform
pose and a few input values echoed into the result) and an *evaluator*, a
picklable object that turns one robot and one pose into one result row (see
:class:`~pinflex.sweep.modes.ModesEvaluator`). :func:`run_sweep` cuts the pending
tasks into chunks, submits each chunk to the executor as a call of the
module-level :func:`evaluate_chunk` (which builds each robot once per worker
process or thread, cached by its TOML text), and streams the chunks' rows to a
:class:`~pinflex.sweep.store.PartStore` as they complete, so that an interrupted
sweep resumes where it stopped.

The executor is a local process pool by default; Dask's
``Client.get_executor()`` (see :func:`dask_executor`) runs the same sweep on a
cluster. The library returns data; progress goes to an optional callback.
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import hashlib
import json
import logging
import math
import multiprocessing
import os
import socket
import threading
import time
import tomllib
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Protocol

import pyarrow as pa

from pinflex._checks import whole_number
from pinflex._display import short_repr
from pinflex.exceptions import ConfigError
from pinflex.fileio import output_lock
from pinflex.results import SweepFile, column_units
from pinflex.robot_file import RobotFile, robot_file_from_dict
from pinflex.sweep import lifeline
from pinflex.sweep.defaults import SCHEDULER_TIMEOUT_S
from pinflex.sweep.store import PartStore, read_result

log = logging.getLogger(__name__)

MAX_CHUNK = 64
"""Largest number of tasks per submitted chunk."""

CHUNKS_PER_WORKER = 8
"""Chunks aimed at per worker: enough for load balance and fine-grained resume."""

CONTEXT_CACHE_SIZE = 4
"""Robots kept built per worker thread (a map uses one; Monte Carlo draws differ)."""

MAX_TASKS = 1_000_000
"""Most tasks of one sweep (grid points, robots, draws): about an hour on 8 cores."""

FORMAT_VERSION = 1
"""Version of the result layout, part of every sweep's fingerprint."""


@dataclass(frozen=True)
class Task:
    """One evaluation of a sweep.

    Attributes:
        id: unique non-negative integer; the result rows are sorted by it.
        robot: the robot file as TOML text (:meth:`DeltaParameters.to_toml`).
        pose: platform position [m].
        inputs: ``(name, value)`` pairs written into the row as they are (grid
            indices, drawn parameter values, ...).
    """

    id: int
    robot: str
    pose: tuple[float, float, float]
    inputs: tuple[tuple[str, Any], ...] = ()


class Evaluator(Protocol):
    """What :func:`run_sweep` needs from an evaluator (picklable, immutable)."""

    def fields(self) -> list[pa.Field]:
        """The result columns it fills, always the same for every task."""
        ...

    def build(self, params: RobotFile) -> Any:
        """Build the (expensive, reusable) model of one robot."""
        ...

    def evaluate(self, context: Any, pose: tuple[float, float, float]) -> dict[str, Any]:
        """One result row (column name to value) for one pose [m]."""
        ...


@dataclass(frozen=True)
class SweepProgress:
    """Where a sweep stands, given to the progress callback after every chunk."""

    done: int  # tasks finished, those resumed from an earlier run included
    total: int
    resumed: int  # tasks read back from an earlier run
    elapsed_s: float  # [s] since this run started

    @property
    def rate_per_s(self) -> float:
        """Tasks evaluated per second in this run [1/s] (0 before the first chunk)."""
        computed = self.done - self.resumed
        return computed / self.elapsed_s if computed and self.elapsed_s > 0 else 0.0

    @property
    def eta_s(self) -> float:
        """Estimated time left [s] at the current rate (``inf`` before the first chunk)."""
        rate = self.rate_per_s
        return (self.total - self.done) / rate if rate > 0 else math.inf


@dataclass(frozen=True)
class SweepResult:
    """All rows of a finished sweep, sorted by task id."""

    table: pa.Table
    path: Path | None  # the consolidated output file, if one was written
    computed: int  # tasks evaluated in this run
    resumed: int  # tasks read back from an earlier, interrupted or finished run
    elapsed_s: float  # [s] wall time of this run

    @property
    def rate_per_s(self) -> float:
        """Tasks evaluated per second of this run [1/s]."""
        return self.computed / self.elapsed_s if self.elapsed_s > 0 else 0.0

    def to_pandas(self) -> Any:
        """The rows as a pandas DataFrame (``pip install 'pinflex[pandas]'``)."""
        return self._file().to_pandas()

    def _file(self) -> SweepFile:
        return SweepFile(self.table, self.path or Path("(not written)"), {},
                         column_units(self.table))

    def __repr__(self) -> str:
        return short_repr("SweepResult", rows=self.table.num_rows, columns=self.table.num_columns,
                          computed=self.computed, resumed=self.resumed,
                          elapsed=f"{self.elapsed_s:.3g} s", path=str(self.path))

    def _repr_html_(self) -> str:
        return self._file()._repr_html_()


# ------------------------------------------------------------------ worker side
_LOCAL = threading.local()


def _context(evaluator: Evaluator, robot: str) -> Any:
    """The evaluator's model of ``robot``, built once per thread (LRU cache)."""
    cache: OrderedDict[tuple[Evaluator, str], Any] | None = getattr(_LOCAL, "cache", None)
    if cache is None:
        cache = _LOCAL.cache = OrderedDict()
    key = (evaluator, robot)
    if key in cache:
        cache.move_to_end(key)
        return cache[key]
    context = evaluator.build(robot_file_from_dict(tomllib.loads(robot)))
    cache[key] = context
    while len(cache) > CONTEXT_CACHE_SIZE:
        cache.popitem(last=False)
    return context


def evaluate_chunk(evaluator: Evaluator, tasks: Sequence[Task]) -> dict[str, list[Any]]:
    """Evaluate a chunk of tasks; the rows as columns (``id``, inputs, then the evaluator's).

    Module-level so that every executor can pickle it by reference.
    """
    columns: dict[str, list[Any]] = {"id": []}
    for task in tasks:
        lifeline.check_parent()
        row = evaluator.evaluate(_context(evaluator, task.robot), task.pose)
        columns["id"].append(task.id)
        for name, value in (*task.inputs, *row.items()):
            columns.setdefault(name, []).append(value)
    return columns


# ------------------------------------------------------------------ driver side
def fingerprint(tasks: Sequence[Task], evaluator: Evaluator) -> str:
    """SHA-256 of the evaluator and every task: equal exactly when two sweeps are the same."""
    digest = hashlib.sha256(f"pinflex-sweep/{FORMAT_VERSION}/{evaluator!r}".encode())
    robots: dict[str, str] = {}
    for t in tasks:
        rid = robots.setdefault(t.robot, hashlib.sha256(t.robot.encode()).hexdigest())
        digest.update(json.dumps([t.id, rid, list(t.pose), list(t.inputs)]).encode())
    return digest.hexdigest()


def schema(tasks: Sequence[Task], evaluator: Evaluator) -> pa.Schema:
    """Columns of a sweep's result: ``id``, the inputs (typed by the first task), the results."""
    inputs = [pa.field(name, _arrow_type(name, value)) for name, value in tasks[0].inputs]
    return pa.schema([pa.field("id", pa.int64()), *inputs, *evaluator.fields()])


def _arrow_type(name: str, value: Any) -> pa.DataType:
    if isinstance(value, bool):
        return pa.bool_()
    if isinstance(value, int):
        return pa.int64()
    if isinstance(value, float):
        return pa.float64()
    if isinstance(value, str):
        return pa.string()
    raise ConfigError(f"task input '{name}' = {value!r}: must be a bool, int, float or str")


def check_task_count(count: int, what: str, key: str) -> None:
    """Raise ConfigError when a sweep of ``count`` tasks exceeds :data:`MAX_TASKS`."""
    if count > MAX_TASKS:
        raise ConfigError(f"{key}: {count} {what}, more than the limit of {MAX_TASKS} per "
                          "sweep", key=key)


def check_tasks(tasks: Sequence[Task]) -> None:
    """Raise ConfigError unless the tasks are non-empty, with unique ids and matching inputs."""
    if not tasks:
        raise ConfigError("a sweep needs at least one task")
    names = [n for n, _ in tasks[0].inputs]
    seen: set[int] = set()
    for t in tasks:
        whole_number("task id", t.id, minimum=0)
        if t.id in seen:
            raise ConfigError(f"task id {t.id} appears twice: ids must be unique")
        seen.add(t.id)
        if [n for n, _ in t.inputs] != names:
            raise ConfigError(f"task {t.id} has inputs {[n for n, _ in t.inputs]}, the first "
                              f"task {names}: every task must have the same inputs")


@dataclass(frozen=True)
class RunOptions:
    """How a sweep runs: where its result goes and on what it is evaluated.

    Attributes:
        out: the Parquet file for the result. While running, each finished chunk is
            a part file in ``<out>.parts/``; at the end the parts are consolidated
            into ``out`` (sorted by id, written atomically) and removed. Rerunning
            the same sweep with the same ``out`` evaluates only the tasks not done.
            ``None``: keep the result in memory only (no resume).
        executor: where to run the chunks (any ``concurrent.futures.Executor``,
            e.g. Dask's ``Client.get_executor()``); default: :func:`process_pool`
            with ``workers`` processes, shut down at the end.
        workers: processes of the default pool (default: one per core); also
            sizes the chunks for a given executor.
        chunk_size: tasks per chunk (default: :func:`default_chunk_size`).
        progress: called with a :class:`SweepProgress` at the start and after each chunk.
    """

    out: str | Path | None = None
    executor: cf.Executor | None = None
    workers: int | None = None
    chunk_size: int | None = None
    progress: Callable[[SweepProgress], None] | None = None

    def __post_init__(self) -> None:
        if self.workers is not None:
            whole_number("workers", self.workers, minimum=1)
        if self.chunk_size is not None:
            whole_number("chunk_size", self.chunk_size, minimum=1)


def default_chunk_size(pending: int, parallelism: int) -> int:
    """Tasks per chunk: about CHUNKS_PER_WORKER chunks per worker, at most MAX_CHUNK."""
    return max(1, min(MAX_CHUNK, math.ceil(pending / (CHUNKS_PER_WORKER * max(1, parallelism)))))


def process_pool(
    workers: int | None = None, preload: Sequence[str] = ()
) -> cf.ProcessPoolExecutor:
    """A local process pool of ``workers`` processes (default: one per core).

    Workers start from a fork server that has imported pinflex and the robot
    kinds once (:data:`~pinflex.flexible.robot.KINDS_MODULE`: the URDF writer
    and its mesh libraries, ~2 s that every worker would otherwise import for
    its first robot), so each starts fast without forking a process that runs
    threads (spawned where there is no fork server). The fork server and the workers end with this
    process, also when it is killed (:mod:`pinflex.sweep.lifeline`); workers
    ignore SIGINT, which this process handles. As with any such
    pool, a script that runs a sweep must guard its top level with
    ``if __name__ == "__main__":``.

    Args:
        workers: processes (default: one per core).
        preload: modules the fork server imports once besides pinflex (the
            evaluator's module, so that every worker starts with it loaded).
    """
    if workers is not None:
        whole_number("workers", workers, minimum=1)
    from pinflex.flexible.robot import KINDS_MODULE

    ctx: multiprocessing.context.BaseContext
    if "forkserver" in multiprocessing.get_all_start_methods():
        server = multiprocessing.get_context("forkserver")
        # the fork server dies with this process (pinflex.sweep.lifeline)
        os.environ[lifeline.PARENT_ENV] = str(os.getpid())
        server.set_forkserver_preload(["pinflex.sweep._forkserver", "pinflex", KINDS_MODULE,
                                       *preload])
        ctx = server
    else:  # pragma: no cover - Windows
        ctx = multiprocessing.get_context("spawn")
    return cf.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1, mp_context=ctx,
                                  initializer=lifeline.worker_initializer,
                                  initargs=(os.getpid(),))


SCHEDULER_SCHEMES = ("tcp", "tls")
"""Address schemes of a Dask scheduler that pinflex connects to."""


def parse_scheduler_address(address: str) -> tuple[str, str, int]:
    """``(scheme, host, port)`` of a Dask scheduler address such as ``tcp://10.0.0.5:8786``.

    Raises:
        ConfigError: not ``tcp://`` or ``tls://`` with a host and a port in 1..65535.
    """
    rule = f"write {' or '.join(s + '://HOST:PORT' for s in SCHEDULER_SCHEMES)}"
    scheme, sep, rest = str(address).partition("://")
    host, colon, port = rest.rpartition(":")
    host = host[1:-1] if host.startswith("[") and host.endswith("]") else host
    if (not sep or scheme not in SCHEDULER_SCHEMES or not colon or not host
            or not port.isdigit() or not 1 <= int(port) <= 65535 or "/" in rest):
        raise ConfigError(f"--scheduler {address!r}: not a Dask scheduler address; {rule}",
                          key="--scheduler")
    return scheme, host, int(port)


def probe_scheduler(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S) -> None:
    """Check within ``timeout_s`` [s] that a Dask scheduler listens at ``address``.

    A plain ``tcp://`` scheduler greets a new connection at once (its handshake), so
    a server that accepts and stays silent, or waits for a request (HTTP), is
    refused here instead of hanging the client; ``tls://`` is checked for reach.

    Raises:
        ConfigError: a malformed address, or nothing (or no Dask scheduler) there.
    """
    scheme, host, port = parse_scheduler_address(address)
    try:
        with socket.create_connection((host, port), timeout=timeout_s) as sock:
            if scheme == "tcp":
                sock.settimeout(timeout_s)
                if not sock.recv(8):
                    raise ConfigError(f"--scheduler {address}: the server closed the "
                                      "connection; no Dask scheduler there", key="--scheduler")
    except TimeoutError:
        raise ConfigError(f"--scheduler {address}: no answer of a Dask scheduler within "
                          f"{timeout_s:g} s", key="--scheduler") from None
    except OSError as exc:
        raise ConfigError(f"--scheduler {address}: cannot reach it "
                          f"({exc.strerror or exc})", key="--scheduler") from None


@contextlib.contextmanager
def dask_executor(address: str, timeout_s: float = SCHEDULER_TIMEOUT_S,
                  security: Any = None) -> Iterator[cf.Executor]:
    """A ``concurrent.futures`` executor on the Dask scheduler at ``address`` (``tcp://...``).

    The client connects for the duration of the ``with`` block. Needs the
    ``pinflex[dask]`` extra; the workers need pinflex installed. A Dask client
    unpickles what the scheduler sends: connect only to a scheduler you trust.
    For ``tls://`` addresses the TLS files come from ``security`` (a
    ``distributed.Security``) or Dask's configuration (see the README).

    Args:
        address: ``tcp://HOST:PORT`` or ``tls://HOST:PORT``.
        timeout_s: time allowed to reach the scheduler and connect [s].
        security: TLS settings (default: Dask's configuration).

    Raises:
        ConfigError: ``distributed`` is not installed, the address is malformed, or no
            scheduler answers there within ``timeout_s``.
    """
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
        raise ConfigError(f"scheduler timeout = {timeout_s!r}: must be a positive number [s]",
                          key="--scheduler-timeout")
    try:
        from distributed import Client
    except ImportError as exc:
        raise ConfigError(
            "a Dask scheduler needs dask.distributed: pip install 'pinflex[dask]'"
        ) from exc
    probe_scheduler(address, timeout_s)
    try:
        client = Client(address, timeout=timeout_s, security=security)
    except (OSError, TimeoutError, ValueError, MemoryError) as exc:
        raise ConfigError(f"--scheduler {address}: cannot connect ({type(exc).__name__}: "
                          f"{exc})", key="--scheduler") from None
    with client:
        yield client.get_executor()


def run_sweep(
    tasks: Sequence[Task],
    evaluator: Evaluator,
    options: RunOptions | None = None,
    metadata: Mapping[str, str] | None = None,
) -> SweepResult:
    """Evaluate every task, in parallel, writing the results incrementally.

    Args:
        tasks: the tasks (unique ids, the same input names in each).
        evaluator: builds a robot's model and evaluates a pose (see :class:`Evaluator`).
        options: output, executor, workers, chunks and progress (:class:`RunOptions`).
        metadata: extra key/value strings stored in the output file's schema metadata.

    Raises:
        ConfigError: bad tasks or options, ``out`` (or a part file in its folder) holds
            a different sweep, or another process is writing ``out`` (its lock, see
            :func:`pinflex.fileio.output_lock`, is held).
    """
    opts = options if options is not None else RunOptions()
    start = time.perf_counter()
    check_tasks(tasks)
    fp = fingerprint(tasks, evaluator)
    meta = {"pinflex.fingerprint": fp, "pinflex.evaluator": repr(evaluator), **(metadata or {})}
    sch = schema(tasks, evaluator).with_metadata(meta)
    with contextlib.ExitStack() as stack:
        if opts.out is not None:
            stack.enter_context(output_lock(opts.out))
        return _run_locked(tasks, evaluator, opts, fp, sch, start)


def _run_locked(tasks: Sequence[Task], evaluator: Evaluator, opts: RunOptions, fp: str,
                sch: pa.Schema, start: float) -> SweepResult:
    """The body of :func:`run_sweep`, run while holding the output's lock."""
    out, executor, workers, progress = opts.out, opts.executor, opts.workers, opts.progress
    if out is not None:
        finished = read_result(out, fp)
        if finished is not None:
            _report(progress, len(tasks), len(tasks), len(tasks), start)
            return SweepResult(finished, Path(out), 0, len(tasks), time.perf_counter() - start)
    store = PartStore(out, sch, fp, len(tasks))
    done = store.done_ids()
    pending = [t for t in tasks if t.id not in done]
    resumed = len(tasks) - len(pending)
    log.info("sweep of %d tasks: %d done earlier, %d to run", len(tasks), resumed, len(pending))
    _report(progress, resumed, len(tasks), resumed, start)
    if pending:
        parallelism = workers or os.cpu_count() or 1
        size = opts.chunk_size or default_chunk_size(len(pending), parallelism)
        chunks = [pending[i:i + size] for i in range(0, len(pending), size)]
        own = executor is None
        pool: cf.Executor = (
            executor if executor is not None
            else process_pool(workers, (type(evaluator).__module__,))
        )
        futures: list[cf.Future] = []
        try:
            futures = [pool.submit(evaluate_chunk, evaluator, chunk) for chunk in chunks]
            count = resumed
            for future in cf.as_completed(futures):
                columns = future.result()
                store.write(columns)
                count += len(columns["id"])
                _report(progress, count, len(tasks), resumed, start)
        finally:
            for future in futures:
                future.cancel()
            if own:
                pool.shutdown(wait=True, cancel_futures=True)
    table = store.consolidate(t.id for t in tasks)
    return SweepResult(table, store.path, len(pending), resumed, time.perf_counter() - start)


def _report(progress: Callable[[SweepProgress], None] | None, done: int, total: int,
            resumed: int, start: float) -> None:
    if progress is not None:
        progress(SweepProgress(done, total, resumed, time.perf_counter() - start))


__all__ = [
    "RunOptions",
    "Evaluator",
    "SweepProgress",
    "SweepResult",
    "Task",
    "dask_executor",
    "default_chunk_size",
    "check_task_count",
    "evaluate_chunk",
    "fingerprint",
    "process_pool",
    "run_sweep",
]
