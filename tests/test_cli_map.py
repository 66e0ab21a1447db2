"""``pinflex map``: output, agreement with ``pinflex modes``, a killed run resumed, errors."""

from __future__ import annotations

import concurrent.futures as cf
import io
import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow.parquet as pq
import pytest

from pinflex.cli.progress import ProgressBar
from pinflex.params import DeltaParameters
from pinflex.sweep.engine import RunOptions, SweepProgress
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.store import parts_dir
from pinflex.sweep.workspace_map import make_grid, workspace_map


def test_map_writes_the_table_and_the_figure(cli, tmp_path):
    """`pinflex map` writes the Parquet table, the PNG and the progress bar on stderr."""
    out = tmp_path / "m.parquet"
    status, text, err = cli("map", "--grid", 4, 3, 2, "--out", out, "--workers", 1,
                            "--modes", 3)
    assert status == 0, err
    assert "24 points" in text and "lowest   f1 =" in text
    assert "24/24 points 100%" in err  # the progress bar, on stderr only
    table = pq.read_table(out)
    assert table.num_rows == 24
    assert {"x", "y", "z", "reachable", "status", "f1", "f3", "label1"} <= set(table.column_names)
    assert (tmp_path / "m.png").read_bytes()[:4] == b"\x89PNG"
    status, text, err = cli("map", "--grid", 4, 3, 2, "--out", out, "--workers", 1,
                            "--modes", 3, "--json", "--no-progress", "--no-figure")
    summary = json.loads(text)
    assert status == 0 and err == ""
    assert summary["resumed"] == 24 and summary["computed"] == 0 and summary["figure"] is None
    assert summary["points"] == 24 and 0 < summary["reachable"] < 24
    assert summary["min_f1_hz"] == pytest.approx(np.nanmin(table["f1"].to_numpy()), rel=0)


def test_map_file_reads_in_pandas(cli, tmp_path):
    """The map file reads in pandas, f1 missing exactly where unreachable."""
    pd = pytest.importorskip("pandas", reason="pandas is not a dependency of pinflex")
    out = tmp_path / "m.parquet"
    assert cli("map", "--grid", 3, 2, 1, "--out", out, "--workers", 1, "--no-figure",
               "--no-progress")[0] == 0
    frame = pd.read_parquet(out)
    assert len(frame) == 6 and frame["reachable"].dtype == bool
    assert frame["f1"].isna().tolist() == (~frame["reachable"]).tolist()


def test_map_equals_pinflex_modes_at_grid_points(cli, tmp_path):
    """Map rows equal `pinflex modes --json` at the same grid points."""
    out = tmp_path / "m.parquet"
    bounds = [-0.03, 0.03, -0.02, 0.04, -0.01, 0.01]
    status, _, err = cli("map", "--grid", 3, 2, 2, "--bounds", *bounds, "--out", out,
                         "--workers", 1, "--modes", 4, "--no-figure", "--no-progress")
    assert status == 0, err
    table = pq.read_table(out).to_pylist()
    for row in (table[0], table[5], table[10]):
        status, text, _ = cli("modes", "--pose", row["x"], row["y"], row["z"],
                              "--count", 4, "--json")
        ref = json.loads(text)
        assert status == 0
        np.testing.assert_allclose([row[f"f{k}"] for k in range(1, 5)], ref["frequencies_hz"],
                                   rtol=1e-13)
        assert row["label1"] == ref["labels"][0]


def test_a_killed_map_run_resumes_to_the_uninterrupted_file(cli, tmp_path):
    """A killed `pinflex map` process resumes to the same file as an uninterrupted map."""
    params = DeltaParameters()
    grid = make_grid(params, (20, 20, 1))
    whole = tmp_path / "whole.parquet"
    with cf.ThreadPoolExecutor(2) as ex:
        workspace_map(params, grid, ModesEvaluator(2), RunOptions(out=whole, executor=ex))
    out = tmp_path / "killed.parquet"
    argv = ["map", "--grid", "20", "20", "1", "--modes", "2", "--out", str(out),
            "--workers", "1", "--chunk-size", "1", "--no-figure", "--no-progress"]
    proc = subprocess.Popen([sys.executable, "-m", "pinflex.cli.main", *argv],
                            start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 60
        while len(list(parts_dir(out).glob("part-*.parquet"))) < 3:
            assert proc.poll() is None and time.monotonic() < deadline, "no parts appeared"
            time.sleep(0.01)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)  # the command, its fork server and its worker
        proc.wait(timeout=30)
    assert not out.exists(), "the run finished before it could be killed"
    stored = len(list(parts_dir(out).glob("part-*.parquet")))
    status, text, err = cli(*argv[:-2], "--json", "--no-progress")
    summary = json.loads(text)
    assert status == 0, err
    assert summary["resumed"] >= stored >= 3 and summary["computed"] + summary["resumed"] == 400
    assert out.read_bytes() == whole.read_bytes()


def test_map_on_a_dask_scheduler_equals_the_local_map(cli, tmp_path):
    """A map on a Dask scheduler is byte-identical to the process-pool map."""
    distributed = pytest.importorskip("distributed", reason="Dask is the pinflex[dask] extra")
    common = ["map", "--grid", 5, 4, 1, "--modes", 2, "--no-figure", "--no-progress"]
    assert cli(*common, "--out", tmp_path / "pool.parquet", "--workers", 2)[0] == 0
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        status, _, err = cli(*common, "--out", tmp_path / "dask.parquet",
                             "--scheduler", cluster.scheduler_address)
    assert status == 0, err
    assert (tmp_path / "dask.parquet").read_bytes() == (tmp_path / "pool.parquet").read_bytes()


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--grid", "0", "2", "2"], r"grid = \[0, 2, 2\]: must be three whole numbers >= 1"),
        (["--grid", "2", "2", "2", "--bounds", "0.1", "-0.1", "0", "0.01", "0", "0.01"],
         r"bounds for x = \(0.1, -0.1\)"),
        (["--grid", "2", "2", "2", "--workers", "0"], "--workers 0: must be at least 1"),
        (["--grid", "2", "2", "2", "--modes", "0"], "modes = 0"),
        (["--grid", "2", "2", "2", "--margin", "0.3"], "margin = 0.3"),
    ],
)
def test_bad_input_exits_2(cli, tmp_path, extra, message):
    """Bad map arguments exit 2 with one `pinflex map:` line."""
    status, out, err = cli("map", "--out", tmp_path / "m.parquet", *extra)
    assert status == 2 and out == ""
    assert err.startswith("pinflex map: ") and len(err.strip().splitlines()) == 1
    assert __import__("re").search(message, err), err


def test_another_map_on_the_same_output_exits_2(cli, tmp_path):
    """A different map onto an existing output exits 2."""
    out = tmp_path / "m.parquet"
    common = ["map", "--out", out, "--workers", 1, "--no-figure", "--no-progress"]
    assert cli(*common, "--grid", 3, 1, 1)[0] == 0
    status, _, err = cli(*common, "--grid", 4, 1, 1)
    assert status == 2 and "holds a different sweep" in err


def test_a_map_without_reachable_points_succeeds_without_figure(cli, tmp_path):
    """A map with no reachable point succeeds, says so and writes no figure."""
    out = tmp_path / "m.parquet"
    status, text, err = cli("map", "--out", out, "--grid", 2, 1, 1, "--bounds", 0.5,
                            0.6, 0, 0, 0, 0, "--workers", 1, "--no-progress", "--json")
    assert status == 0 and "no figure" in err
    summary = json.loads(text)
    assert summary["reachable"] == 0 and summary["min_f1_hz"] is None
    assert summary["figure"] is None and not (tmp_path / "m.png").exists()
    assert pq.read_table(out)["status"].to_pylist() == ["unreachable"] * 2


def test_progress_bar_line():
    """The progress bar line shows counts, percentage, resumed points, rate and times."""
    stream = io.StringIO()
    bar = ProgressBar("points", stream)
    bar(SweepProgress(0, 200, 0, 0.0))
    bar(SweepProgress(200, 200, 50, 3.0))
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("[------------------------] 0/200 points   0%")
    assert lines[0].endswith("ETA ?")
    assert "200/200 points 100%, 50 resumed  50 points/s  elapsed 0:03  ETA 0:00" in lines[1]
