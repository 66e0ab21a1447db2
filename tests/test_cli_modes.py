"""``pinflex modes`` (mechanical and --coupled) and ``pinflex frf`` with the mechanism."""

import json

import numpy as np
import pytest

from pinflex.cli.main import main


def _run(capsys, *argv):
    code = main(list(argv))
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_modes_mechanical(capsys):
    """`pinflex modes --json` prints four sorted mechanical modes, the first a rod bending mode."""
    code, out, _ = _run(capsys, "modes", "--pose", "0", "0", "0", "--count", "4", "--json")
    assert code == 0
    data = json.loads(out)
    assert set(data) >= {"pose", "frequencies_hz", "damping_ratios", "labels"}
    f = np.array(data["frequencies_hz"])
    assert f.size == 4 and np.all(np.diff(f) >= 0) and f[0] > 1.0
    assert "bending" in data["labels"][0]


def test_modes_coupled(capsys):
    """`pinflex modes --coupled` gives sorted, damped modes and stable real poles."""
    code, out, _ = _run(capsys, "modes", "--coupled", "--json")
    assert code == 0
    data = json.loads(out)
    f = np.array(data["frequencies_hz"])
    zeta = np.array(data["damping_ratios"])
    assert np.all(np.diff(f) >= -1e-9) and np.all((zeta > 0) & (zeta < 1))
    assert len(data["labels"]) == f.size
    assert all(r < 0 for r in data["real_poles"])  # position loop: stable, no free drift


def test_modes_bad_count(capsys):
    """`--count 0` exits 2 naming the value."""
    code, _, err = _run(capsys, "modes", "--count", "0")
    assert code == 2 and "--count 0" in err


@pytest.mark.parametrize("loop, inp", [("open", "motor_voltage_1"), ("velocity", "speed_ref_2"),
                                       ("position", "position_ref_3")])
def test_frf_with_mechanism(capsys, loop, inp):
    """`pinflex frf` with the mechanism gives a positive magnitude at each frequency."""
    code, out, _ = _run(capsys, "frf", "--loop", loop, "--input", inp, "--output",
                        "platform_z", "--freqs", "1", "100", "600", "--json")
    assert code == 0
    data = json.loads(out)
    assert data["mechanics"] is True and len(data["magnitude"]) == 3
    assert all(m > 0 for m in data["magnitude"])


def test_frf_unknown_input_for_loop(capsys):
    """An input the loop lacks exits 2 naming the input."""
    code, _, err = _run(capsys, "frf", "--loop", "open", "--input", "position_ref_1",
                        "--output", "platform_z", "--freqs", "10")
    assert code == 2 and "position_ref_1" in err
