"""``pinflex frf --no-mechanics`` against the hand derivation, and its error paths."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from servo_hand import PAPER_KPP_SET, PAPER_VELOCITY_SETS, hand_loop, paper_parameters

from pinflex.cli import main as cli_main
from pinflex.coupled.linearization import frf_linear_model
from pinflex.params import DeltaParameters

DONE_MAG_REL = 0.005
"""The issue's acceptance bound on magnitude [relative]."""

DONE_PHASE_DEG = 0.5
"""The issue's acceptance bound on phase [deg]."""

EXACT_REL = 1e-9
"""What the exact computation actually achieves (both sides are exact formulas)."""

FREQS = np.geomspace(1.0, 1000.0, 121)


@pytest.fixture
def run(capsys):
    """Run the command line; return (status, stdout, stderr)."""

    def _run(*argv: str) -> tuple[int, str, str]:
        status = cli_main.main(list(argv))
        out, err = capsys.readouterr()
        return status, out, err

    return _run


def _config(tmp_path, kpv, tiv, kpp):
    path = tmp_path / f"robot_{kpv}_{kpp}.toml"
    path.write_text(f"[control]\nkpv = {kpv}\ntiv = {tiv}\nkpp = {kpp}\n")
    return str(path)


def test_frf_and_codegen_are_registered():
    """The frf and codegen commands are in the command table with their modules."""
    assert cli_main.COMMANDS["frf"].module == "frf"
    assert cli_main.COMMANDS["codegen"].module == "codegen"


@pytest.mark.parametrize("kpv,tiv", PAPER_VELOCITY_SETS)
@pytest.mark.parametrize("kpp", PAPER_KPP_SET)
def test_done_when_nine_gain_sets_match_hand_derivation(run, tmp_path, kpv, tiv, kpp):
    """`pinflex frf` equals the hand-derived loop responses for the paper's nine gain sets."""
    cfg = _config(tmp_path, kpv, tiv, kpp)
    hand_p = paper_parameters(kpv, tiv, kpp)
    cases = [("position", "position_ref_1", "slider_1", "slider"),
             ("position", "position_ref_2", "motor_speed_2", "motor_speed"),
             ("velocity", "speed_ref_3", "motor_speed_3", "motor_speed"),
             ("velocity", "speed_ref_1", "slider_1", "slider"),
             ("open", "motor_voltage_1", "motor_speed_1", "motor_speed")]
    for loop, inp, out, kind in cases:
        status, stdout, stderr = run(
            "frf", "--config", cfg, "--pose", "0", "0", "0", "--input", inp, "--output", out,
            "--freqs", *(repr(float(f)) for f in FREQS), "--loop", loop, "--no-mechanics", "--json")
        assert status == 0, stderr
        data = json.loads(stdout)
        assert data["freqs_hz"] == pytest.approx(list(FREQS), rel=0, abs=0)
        h = hand_loop(hand_p, loop).response(FREQS, "command", kind)
        mag = np.asarray(data["magnitude"])
        phase = np.asarray(data["phase_deg"])
        hand_phase = np.degrees(np.unwrap(np.angle(h)))
        mag_err = np.abs(mag / np.abs(h) - 1.0).max()
        phase_err = np.abs(phase - hand_phase).max()
        assert mag_err < DONE_MAG_REL and phase_err < DONE_PHASE_DEG
        assert mag_err < EXACT_REL and phase_err < EXACT_REL * 360.0, (loop, inp, out)


def test_phase_is_unwrapped_even_for_sparse_frequencies(run):
    """The phase is unwrapped along frequency, in the given order, to 1e-6 deg of the hand loop."""
    status, stdout, _ = run("frf", "--input", "position_ref_1", "--output", "slider_1",
                            "--freqs", "1000", "1", "--no-mechanics", "--json")
    assert status == 0
    data = json.loads(stdout)
    h = hand_loop(DeltaParameters(), "position").response(np.geomspace(1, 1000, 2000),
                                                          "command", "slider")
    hand = np.degrees(np.unwrap(np.angle(h)))
    # given order kept; 1 kHz lies past the -180 deg crossing, so wrapping would give +91.5
    assert data["phase_deg"][0] == pytest.approx(hand[-1], abs=1e-6)
    assert data["phase_deg"][1] == pytest.approx(hand[0], abs=1e-6)
    assert data["phase_deg"][0] < -180.0


def test_logspace_and_text_output(run):
    """--logspace gives log-spaced frequencies; the text output has a header and a row each."""
    status, stdout, _ = run("frf", "--input", "speed_ref_1", "--output", "motor_speed_1",
                            "--loop", "velocity", "--logspace", "1", "100", "3",
                            "--no-mechanics", "--json")
    assert status == 0
    assert json.loads(stdout)["freqs_hz"] == pytest.approx([1.0, 10.0, 100.0], rel=1e-14)
    status, stdout, _ = run("frf", "--input", "speed_ref_1", "--output", "motor_speed_1",
                            "--loop", "velocity", "--freqs", "10", "--no-mechanics")
    assert status == 0
    assert "motor_speed_1 / speed_ref_1 (loop velocity)" in stdout
    assert len(stdout.strip().splitlines()) == 3


def test_plot_writes_a_png_atomically(run, tmp_path):
    """--plot writes only the PNG; a missing folder exits 2."""
    target = tmp_path / "bode.png"
    status, _, err = run("frf", "--input", "position_ref_1", "--output", "slider_1",
                         "--logspace", "1", "1000", "50", "--no-mechanics", "--plot",
                         str(target), "--json")
    assert status == 0, err
    assert target.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["bode.png"]
    status, _, err = run("frf", "--input", "position_ref_1", "--output", "slider_1",
                         "--freqs", "1", "--no-mechanics", "--plot",
                         str(tmp_path / "missing" / "b.png"))
    assert status == 2 and "does not exist" in err


def test_mechanism_path_is_the_coupled_linear_model(run):
    """With the mechanism, `pinflex frf` equals frf_linear_model's response to 1e-12."""
    pose = [0.01, 0.0, -0.02]
    status, stdout, err = run("frf", "--pose", *map(str, pose), "--input", "platform_force_z",
                              "--output", "platform_z", "--freqs", "50", "400",
                              "--loop", "velocity", "--json")
    assert status == 0, err
    model = frf_linear_model(DeltaParameters(), np.asarray(pose), "velocity")
    h = model.frequency_response(np.array([50.0, 400.0]), "platform_force_z", "platform_z")
    np.testing.assert_allclose(json.loads(stdout)["magnitude"], np.abs(h), rtol=1e-12)


@pytest.mark.parametrize(
    "argv,message",
    [
        (["--input", "platform_force_z", "--output", "slider_1", "--freqs", "1"],
         "input 'platform_force_z' needs the mechanism"),
        (["--input", "position_ref_1", "--output", "platform_z", "--freqs", "1"],
         "output 'platform_z' needs the mechanism"),
        (["--input", "speed_ref_1", "--output", "slider_1", "--freqs", "1"],
         "unknown input 'speed_ref_1' for loop 'position'"),
        (["--input", "position_ref_1", "--output", "slider_9", "--freqs", "1"],
         "unknown output 'slider_9'"),
        (["--input", "position_ref_1", "--output", "slider_1", "--freqs", "1", "-5"],
         "--freqs -5: frequencies must be positive"),
        (["--input", "position_ref_1", "--output", "slider_1", "--logspace", "1", "10", "1.5"],
         "--logspace N = 1.5: must be a whole number >= 2"),
        (["--input", "position_ref_1", "--output", "slider_1", "--logspace", "10", "1", "5"],
         "--logspace 10 1: need 0 < FMIN < FMAX"),
    ],
)
def test_bad_input_exits_2_with_a_clear_message(run, argv, message):
    """Bad frf arguments exit 2 with their message and print nothing."""
    status, stdout, err = run("frf", "--no-mechanics", *argv, "--json")
    assert status == 2 and stdout == ""
    assert message in err


def test_bad_robot_file_exits_2(run, tmp_path):
    """An invalid robot-file value exits 2 naming key, value and rule."""
    cfg = tmp_path / "bad.toml"
    cfg.write_text("[control]\ntiv = 0.0\n")
    status, _, err = run("frf", "--config", str(cfg), "--no-mechanics", "--input",
                         "position_ref_1", "--output", "slider_1", "--freqs", "1")
    assert status == 2 and "control.tiv = 0.0: must be positive" in err


def test_frequencies_are_required(run):
    """An frf call without --freqs or --logspace exits 2 with one line."""
    status, out, err = run("frf", "--no-mechanics", "--input", "position_ref_1", "--output",
                           "slider_1")
    assert status == 2 and out == "" and len(err.strip().splitlines()) == 1
    assert "one of the arguments --freqs --logspace is required" in err



def test_installed_entry_point_runs_frf():
    """The real command line (every registered command) in a fresh interpreter."""
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-m", "pinflex.cli.main", "frf", "--no-mechanics", "--input",
         "speed_ref_2", "--output", "motor_speed_2", "--loop", "velocity", "--freqs", "50",
         "--json"], capture_output=True, text=True, env=env, timeout=120, check=False)
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    h = hand_loop(DeltaParameters(), "velocity").response(np.array([50.0]), "command",
                                                          "motor_speed")
    assert data["magnitude"][0] == pytest.approx(abs(h[0]), rel=EXACT_REL)
