"""The command line of docs/spec/contract.md: ik, fk, statics, urdf; JSON output and errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pinflex.delta.robot import Delta


def test_ik_json(cli):
    """`pinflex ik --json` prints the sliders of the closed-form inverse kinematics to 1e-15 m."""
    status, out, err = cli("ik", "--pose", "0.01", "0", "-0.02", "--json")
    assert status == 0 and err == ""
    result = json.loads(out)
    assert result["pose"] == [0.01, 0.0, -0.02]
    sliders = Delta().kinematics.inverse([0.01, 0, -0.02])
    assert result["sliders"] == pytest.approx(sliders, abs=1e-15)


def test_fk_json_round_trip(cli):
    """`pinflex fk --json` of the IK sliders returns the pose to 1e-12 m."""
    sliders = Delta().kinematics.inverse([0.02, -0.01, 0.03])
    status, out, _ = cli("fk", "--sliders", *(str(float(s)) for s in sliders), "--json")
    assert status == 0
    assert json.loads(out)["pose"] == pytest.approx([0.02, -0.01, 0.03], abs=1e-12)


def test_statics_json(cli, tmp_path):
    """`pinflex statics --json` gives the hand-computed gravity share per slider to 1e-12."""
    robot = tmp_path / "r.toml"
    robot.write_text("[platform]\nmass = 0.5\n")
    status, out, _ = cli("statics", "--config", str(robot), "--pose", "0", "0", "0",
                         "--json")
    assert status == 0
    result = json.loads(out)
    assert set(result) >= {"pose", "slider_forces", "motor_currents", "motor_voltages"}
    share = 0.397 + 0.032 + (0.5 + 3 * 0.032) / 3
    assert result["slider_forces"] == pytest.approx([9.81 * share] * 3, rel=1e-12)
    assert np.all(np.array(result["motor_currents"]) > 0)


def test_human_output(cli):
    """`pinflex statics` prints the slider forces in plain text."""
    status, out, _ = cli("statics", "--pose", "0", "0", "0")
    assert status == 0 and "slider forces" in out and "[5.16006" in out


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["ik", "--pose", "0", "-0.3", "0"], "rods of chain 1 cannot reach"),
        (["statics", "--pose", "0", "-0.3", "0"], "rods of chain 1 cannot reach"),
        (["fk", "--sliders", "0", "0", "1"], "cannot meet"),
        (
            ["ik", "--config", "/nonexistent.toml", "--pose", "0", "0", "0"],
            "cannot read robot file",
        ),
    ],
)
def test_bad_input_exits_2_with_one_sentence(cli, argv, message):
    """Bad command lines exit 2 with a one-line message on stderr only."""
    status, out, err = cli(*argv)
    assert status == 2 and out == ""
    assert message in err and err.count("\n") == 1


def test_bad_key_exits_2(cli, tmp_path):
    """A misspelt robot-file key exits 2 naming the key."""
    robot = tmp_path / "r.toml"
    robot.write_text("[rod]\nmas = 0.1\n")
    status, _, err = cli("statics", "--config", str(robot), "--pose", "0", "0", "0")
    assert status == 2 and "unknown key 'rod.mas'" in err


def test_console_script_help():
    """`python -m pinflex.cli.main --help` lists the commands."""
    proc = subprocess.run(
        [sys.executable, "-m", "pinflex.cli.main", "--help"], capture_output=True, text=True,
        check=False,
    )
    assert proc.returncode == 0
    for command in ("ik", "fk", "statics", "urdf"):
        assert command in proc.stdout
