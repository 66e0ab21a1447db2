"""``pinflex sweep`` and ``pinflex montecarlo``: results, resume and errors."""

from __future__ import annotations

import json

import numpy as np
import pyarrow.parquet as pq
import pytest

from pinflex.delta.robot import Delta
from pinflex.params import DeltaParameters
from pinflex.sweep.montecarlo import draw_parameters


def test_montecarlo_command_writes_the_seeded_draws(cli, tmp_path):
    """`pinflex montecarlo` writes the seeded draws with their modes; a rerun resumes all."""
    out = tmp_path / "mc.parquet"
    argv = ["montecarlo", "--dist", "rod.mass", "normal", 0.032, 0.002, "--draws", 3,
            "--seed", 5, "--pose", 0.01, 0, 0, "--modes", 2, "--out", out, "--workers", 1,
            "--json", "--no-progress"]
    status, text, err = cli(*argv)
    assert status == 0, err
    summary = json.loads(text)
    table = pq.read_table(out)
    spec = {"rod.mass": ("normal", 0.032, 0.002)}
    draws = draw_parameters(DeltaParameters(), spec, 3, 5)
    assert table["rod.mass"].to_pylist() == [d["rod.mass"] for d in draws]
    ref = Delta(DeltaParameters().with_values(**draws[2])).modes(np.array([0.01, 0, 0]), 2)
    np.testing.assert_allclose([table["f1"][2].as_py(), table["f2"][2].as_py()],
                               ref.frequencies_hz, rtol=1e-13)
    assert summary["rows"] == 3 and summary["f1_hz"]["min"] == min(table["f1"].to_pylist())
    status, text, _ = cli(*argv)
    assert status == 0 and json.loads(text)["resumed"] == 3


def test_sweep_command_runs_the_product(cli, tmp_path):
    """`pinflex sweep` runs the Cartesian product of the --set values."""
    out = tmp_path / "sw.parquet"
    status, text, err = cli("sweep", "--set", "slider.mass", 0.3, 0.5, "--set",
                            "rod.modes_per_plane", 1, 2, "--modes", 1, "--out", out,
                            "--workers", 1)
    assert status == 0, err
    assert text.startswith("4 robots ->") and "f1 min" in text
    table = pq.read_table(out)
    assert table["slider.mass"].to_pylist() == [0.3, 0.3, 0.5, 0.5]
    assert table["rod.modes_per_plane"].to_pylist() == [1, 2, 1, 2]


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["sweep", "--set", "control.kpv", "1", "2"], "is a controller gain"),
        (["sweep", "--set", "rod.mass", "0.03", "--set", "rod.mass", "0.04"], "given twice"),
        (["sweep", "--set", "rod.mass", "heavy"], "'heavy' is not a number"),
        (["sweep", "--set", "rod.mass"], "give at least one value"),
        (["montecarlo", "--dist", "rod.mass", "normal", "x", "1", "--draws", "2"],
         "A and B must be numbers"),
        (["montecarlo", "--dist", "rod.mass", "beta", "1", "1", "--draws", "2"],
         "unknown kind 'beta'"),
        (["montecarlo", "--dist", "rod.mass", "normal", "0.03", "0.001", "--draws", "0"],
         "draws = 0"),
    ],
)
def test_bad_input_exits_2(cli, tmp_path, argv, message):
    """Bad sweep or Monte Carlo arguments exit 2 with their message."""
    status, out, err = cli(*argv, "--out", tmp_path / "s.parquet", "--workers", 1)
    assert status == 2 and out == "" and message in err, err
