"""The sweep engine: results, any executor, incremental writing, resume after interruption."""

from __future__ import annotations

import concurrent.futures as cf
import math

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from sweep_helpers import assert_tables_identical

from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters
from pinflex.sweep.engine import (
    RunOptions,
    SweepProgress,
    Task,
    default_chunk_size,
    fingerprint,
    process_pool,
    run_sweep,
)
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.store import parts_dir

ROBOT = DeltaParameters().to_toml()
POSES = [
    (0.0, 0.0, 0.0),
    (0.02, -0.01, 0.0),
    (-0.03, 0.02, 0.01),
    (0.0, 0.05, -0.02),
    (0.01, 0.01, 0.03),
    (-0.02, -0.03, 0.0),
    (0.0, -0.3, 0.0),
    (0.04, 0.0, 0.0),
]
"""Reachable poses [m] and one far outside the workspace, (0, -0.3, 0)."""


def tasks(n: int = len(POSES)) -> list[Task]:
    """The first n sweep tasks over POSES, each with two extra columns."""
    return [Task(i, ROBOT, POSES[i % len(POSES)], (("n", i), ("tag", f"t{i}"))) for i in range(n)]


class Interrupt(RuntimeError):
    """Raised by the test hook to stop a sweep midway."""


def stop_after(chunks: int):
    """A progress callback that interrupts the sweep after ``chunks`` chunks were stored."""
    seen = []

    def hook(p: SweepProgress) -> None:
        seen.append(p.done)
        if len(seen) > chunks:  # the first call reports the start
            raise Interrupt(f"stopped after {chunks} chunks")

    return hook


def test_rows_equal_delta_modes_on_a_thread_pool():
    """Sweep rows on a thread pool equal the Delta's own modes; unreachable points are kept."""
    ev = ModesEvaluator(modes=4)
    with cf.ThreadPoolExecutor(2) as ex:
        res = run_sweep(tasks(), ev, RunOptions(executor=ex, workers=2, chunk_size=3))
    t = res.table
    assert t["id"].to_pylist() == list(range(len(POSES)))
    assert t["n"].to_pylist() == list(range(len(POSES)))
    assert t["tag"].to_pylist() == [f"t{i}" for i in range(len(POSES))]
    assert res.computed == len(POSES) and res.resumed == 0 and res.path is None
    delta = Delta()
    for i, pose in enumerate(POSES):
        if i == 6:
            assert t["status"][i].as_py() == "unreachable" and not t["reachable"][i].as_py()
            assert all(math.isnan(t[f"f{k}"][i].as_py()) for k in range(1, 5))
            continue
        ref = delta.modes(np.array(pose), 4)
        got = [t[f"f{k}"][i].as_py() for k in range(1, 5)]
        np.testing.assert_allclose(got, ref.frequencies_hz, rtol=1e-13, atol=0)
        assert t["label1"][i].as_py() == ref.labels[0]
        assert t["status"][i].as_py() == "ok" and t["reachable"][i].as_py()


def test_interrupted_run_resumes_to_the_identical_file(tmp_path):
    """An interrupted sweep resumes from its parts to a file identical to an uninterrupted run."""
    ev = ModesEvaluator(modes=3)
    whole = tmp_path / "whole.parquet"
    first = run_sweep(tasks(24), ev, RunOptions(out=whole, workers=2, chunk_size=2))
    assert first.computed == 24 and not parts_dir(whole).exists()

    out = tmp_path / "resumed.parquet"
    with pytest.raises(Interrupt):
        run_sweep(
            tasks(24), ev, RunOptions(out=out, workers=2, chunk_size=2, progress=stop_after(3))
        )
    assert not out.exists()
    stored = sorted(parts_dir(out).glob("part-*.parquet"))
    assert len(stored) >= 3
    done = pa.concat_tables([pq.read_table(p) for p in stored])["id"].to_pylist()
    assert len(done) == len(set(done)) < 24

    again = run_sweep(tasks(24), ev, RunOptions(out=out, workers=2, chunk_size=2))
    assert again.resumed == len(done) and again.computed == 24 - len(done)
    assert out.read_bytes() == whole.read_bytes()
    ids = pq.read_table(out)["id"].to_pylist()
    assert ids == list(range(24))  # no lost, no duplicated rows
    assert not parts_dir(out).exists()

    third = run_sweep(tasks(24), ev, RunOptions(out=out, workers=2))  # finished: nothing left to do
    assert third.computed == 0 and third.resumed == 24
    assert_tables_identical(third.table, first.table)


def test_a_different_sweep_is_refused_on_the_same_output(tmp_path):
    """Resuming into an output that holds a different sweep is refused."""
    out = tmp_path / "s.parquet"
    with cf.ThreadPoolExecutor(1) as ex:
        run_sweep(tasks(3), ModesEvaluator(2), RunOptions(out=out, executor=ex))
        with pytest.raises(ConfigError, match="holds a different sweep"):
            run_sweep(tasks(3), ModesEvaluator(3), RunOptions(out=out, executor=ex))
        with pytest.raises(Interrupt):
            run_sweep(
                tasks(4),
                ModesEvaluator(2),
                RunOptions(
                    out=tmp_path / "p.parquet", executor=ex, chunk_size=1, progress=stop_after(1)
                ),
            )
        with pytest.raises(ConfigError, match="parts of a different sweep"):
            run_sweep(
                tasks(5), ModesEvaluator(2), RunOptions(out=tmp_path / "p.parquet", executor=ex)
            )


def test_unreadable_part_and_stale_temporary_are_redone(tmp_path):
    """An unreadable part file and a stale temporary are computed again on resume."""
    out = tmp_path / "s.parquet"
    ev = ModesEvaluator(2)
    with cf.ThreadPoolExecutor(1) as ex:
        with pytest.raises(Interrupt):
            run_sweep(
                tasks(4), ev, RunOptions(out=out, executor=ex, chunk_size=1, progress=stop_after(2))
            )
        parts = sorted(parts_dir(out).glob("part-*.parquet"))
        assert len(parts) == 2
        parts[0].write_bytes(b"not parquet")
        (parts_dir(out) / ".part-x.parquet.tmp").write_bytes(b"half")
        res = run_sweep(tasks(4), ev, RunOptions(out=out, executor=ex, chunk_size=1))
    assert res.resumed == 1 and res.computed == 3
    assert pq.read_table(out)["id"].to_pylist() == [0, 1, 2, 3]


def test_dask_local_cluster_gives_the_process_pool_result(tmp_path):
    """A Dask local cluster gives the same table as the process pool."""
    distributed = pytest.importorskip("distributed", reason="Dask is the pinflex[dask] extra")
    ev = ModesEvaluator(modes=4)
    pool = run_sweep(
        tasks(16), ev, RunOptions(out=tmp_path / "pool.parquet", workers=2, chunk_size=3)
    )
    # in-process workers, two threads: each thread builds its own robot (thread-local cache);
    # tests/test_cli_map.py runs a two-process cluster through --scheduler
    with distributed.LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        with distributed.Client(cluster) as client:
            dask = run_sweep(
                tasks(16),
                ev,
                RunOptions(
                    out=tmp_path / "dask.parquet",
                    executor=client.get_executor(),
                    workers=2,
                    chunk_size=3,
                ),
            )
    assert_tables_identical(dask.table, pool.table)
    assert (tmp_path / "dask.parquet").read_bytes() == (tmp_path / "pool.parquet").read_bytes()


def test_progress_reports_counts_rate_and_eta():
    """Progress reports count done chunks, rate and time left."""
    seen: list[SweepProgress] = []
    with cf.ThreadPoolExecutor(1) as ex:
        run_sweep(
            tasks(4), ModesEvaluator(1), RunOptions(executor=ex, chunk_size=2, progress=seen.append)
        )
    assert [p.done for p in seen] == [0, 2, 4]
    assert all(p.total == 4 and p.resumed == 0 for p in seen)
    assert seen[0].rate_per_s == 0.0 and seen[0].eta_s == math.inf
    assert seen[-1].eta_s == 0.0 and seen[-1].rate_per_s > 0
    p = SweepProgress(done=30, total=50, resumed=10, elapsed_s=4.0)
    assert p.rate_per_s == 5.0 and p.eta_s == 4.0


def test_chunk_size_and_fingerprint():
    """Default chunk sizes, and fingerprints that change with the evaluator or the tasks."""
    assert default_chunk_size(2000, 2) == 64
    assert default_chunk_size(100, 2) == 7
    assert default_chunk_size(3, 8) == 1
    ev = ModesEvaluator(2)
    assert fingerprint(tasks(3), ev) == fingerprint(tasks(3), ModesEvaluator(2))
    assert fingerprint(tasks(3), ev) != fingerprint(tasks(3), ModesEvaluator(2, loop="open"))
    moved = [Task(0, ROBOT, (0.0, 0.0, 1e-9))] + tasks(3)[1:]
    assert fingerprint(moved, ev) != fingerprint(tasks(3), ev)


@pytest.mark.parametrize(
    ("bad", "kwargs", "message"),
    [
        ([], {}, "at least one task"),
        ([Task(0, ROBOT, (0, 0, 0)), Task(0, ROBOT, (0, 0, 0))], {}, "appears twice"),
        ([Task(-1, ROBOT, (0, 0, 0))], {}, "task id = -1: must be a whole number >= 0"),
        (
            [Task(0, ROBOT, (0, 0, 0), (("a", 1),)), Task(1, ROBOT, (0, 0, 0))],
            {},
            "must have the same inputs",
        ),
        ([Task(0, ROBOT, (0, 0, 0), (("a", [1]),))], {}, "must be a bool, int, float or str"),
        ([Task(0, ROBOT, (0, 0, 0))], {"chunk_size": 0}, "chunk_size = 0"),
    ],
)
def test_bad_sweeps_are_refused(bad, kwargs, message):
    """Bad task lists and options are refused with their messages."""
    with cf.ThreadPoolExecutor(1) as ex, pytest.raises(ConfigError, match=message):
        run_sweep(bad, ModesEvaluator(1), RunOptions(executor=ex, **kwargs))


def test_bad_workers_and_evaluators_are_refused():
    """Zero workers, zero modes and an unknown loop are refused."""
    with pytest.raises(ConfigError, match="workers = 0"):
        process_pool(0)
    with pytest.raises(ConfigError, match="modes = 0"):
        ModesEvaluator(0)
    with pytest.raises(ConfigError, match="loop = 'closed'"):
        ModesEvaluator(2, coupled=True, loop="closed")


def test_missing_output_directory_is_refused(tmp_path):
    """An output path in a missing folder is refused."""
    with cf.ThreadPoolExecutor(1) as ex, pytest.raises(ConfigError, match="does not exist"):
        run_sweep(
            tasks(1), ModesEvaluator(1), RunOptions(out=tmp_path / "no" / "s.parquet", executor=ex)
        )
