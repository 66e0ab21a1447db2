"""``tune`` on robots other than the linear Delta: the rotary Delta and a ``[robot] urdf`` robot.

The new code paths against independent references: the loops fed by the motor encoder
(the rotary Delta's ``measure``) against the coupled system's own closed loop, the
gradients against central differences, the tuned gains re-checked on the coupled
closed loop built from the written robot file, the generic URDF path against the kind.
"""

from __future__ import annotations

import json
from types import SimpleNamespace

import numpy as np
import pytest
from cli_helpers import rotary_and_urdf, run_cli
from tuning_checks import gradients_checked

from pinflex.cli.main import main
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.linear.analysis import bandwidth_hz, modal_summary
from pinflex.linear.model import LinearModel
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import UrdfRobotFile, load_robot_file
from pinflex.robots import build_robot
from pinflex.tuning.loops import GainLoop, measured_rows
from pinflex.tuning.optimize import (
    GainBounds,
    TuningLimits,
    TuningProblem,
    position_unit,
    tune,
    z_reference_weights,
)

HOME = np.array([0.0, 0.0, -0.55])
"""The rotary Delta's home pose [m] (0, 0, -L_b)."""

POSE = np.array([0.06, -0.04, -0.58])
"""An off-centre pose (the chains differ)."""

GAINS = np.log([6000.0, 0.5, 0.008])
"""Log gains (k_pp [(rad/s)/rad], k_pv, T_iv) away from the defaults."""

MODEL_REL = 1e-5
"""GainLoop vs the CoupledSystem's closed loop: two assemblies of one model, compared on
FRFs computed modally (as in tests/test_tuning.py)."""

FD_STEP = 1e-5
"""Central-difference step in log gain."""

FD_REL, FD_ABS = 1e-5, 2e-6
"""Gradient vs central differences (as in tests/test_tuning.py: truncation ~h^2, eigenvalue
round-off over 2h)."""

LIMIT_TOL = 1e-6
"""Relative tolerance of the independent re-check of a limit."""

KPP_RANGE = ("--kpp-range", "1000", "6000")
"""A k_pp box [(rad/s)/rad] about the rotary Delta's own 4000 (lean tests of the wiring).

It holds the optimum inside (k_pp 3680 with rigid arms, 2251 with flexible ones, both
set by the cascade order, never by the box) and clips the two extra starts (40 000 and
12 000, :data:`~pinflex.tuning.optimize.START_FACTORS`) to one start at 6000 that
reaches the same optimum in 4 iterations (to 1e-12: the box changes SLSQP's steps).
Above k_pp ~ 11 700 a resonance dip of the objective's response reaches the -3 dB
level, so the bandwidth jumps (71 to 161 Hz) and SLSQP creeps along the jump for ~40
iterations, and at 40 000 it stalls infeasible: a minute of the run, which tests the
optimiser far from the optimum, not the command's wiring.
"""

FIXED = ("--kpv-range", "0.38", "0.38", "--tiv-range", "0.0102", "0.0102", *KPP_RANGE)
"""The command-line tuning of k_pp alone (one dimension: lean tests of the wiring)."""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """A rotary Delta robot file, its URDF (``pinflex urdf``) and a ``[robot] urdf`` file."""
    return rotary_and_urdf(tmp_path_factory.mktemp("rotary_tune"))


@pytest.fixture(scope="module")
def plant():
    """The default rotary Delta's open-loop coupled linear model at POSE."""
    return coupled_linear_model(CoupledSystem(RotaryDeltaParameters(), "open"), POSE)


@pytest.fixture(scope="module")
def problem():
    """The default rotary Delta tuning problem (default limits and bounds) at POSE."""
    return TuningProblem(RotaryDeltaParameters(), [POSE])


def test_loops_measure_the_motor_encoder(plant):
    """The rotary position loops feed back n theta_m (motor encoder), not the arm angle.

    Against the coupled system's own closed loop (which measures what the extension
    says); the same loop fed by the arm angle instead differs (the gearbox spring).
    """
    kpp, kpv, tiv = np.exp(GAINS)
    params = RotaryDeltaParameters().with_values(**{"control.kpp": kpp, "control.kpv": kpv,
                                                    "control.tiv": tiv})
    system = CoupledSystem(params, "position")
    ref = coupled_linear_model(system, POSE)
    rows = measured_rows(plant, [a.measure for a in system.robot.robot.actuated], "arm",
                         [d.speed_to_slider for d in system.drives])
    mine = GainLoop(plant, stem="arm", measured=rows).linear_model(GAINS)
    joint = GainLoop(plant, stem="arm").linear_model(GAINS)
    f = np.geomspace(0.1, 2000.0, 400)
    for i, o in (("position_ref_1", "arm_1"), ("position_ref_2", "arm_3"),
                 ("position_ref_3", "platform_z"), ("platform_force_z", "platform_z")):
        a, b = ref.frequency_response(f, i, o), mine.frequency_response(f, i, o)
        assert np.max(np.abs(a - b)) <= MODEL_REL * np.max(np.abs(a)), (i, o)
    a = ref.frequency_response(f, "platform_force_z", "platform_z")
    b = joint.frequency_response(f, "platform_force_z", "platform_z")
    assert np.max(np.abs(a - b)) > 100 * MODEL_REL * np.max(np.abs(a))
    lam_a = np.sort_complex(np.linalg.eigvals(ref.A))
    lam_b = np.sort_complex(np.linalg.eigvals(mine.A))
    assert np.max(np.abs(lam_a - lam_b)) <= 1e-8 * np.max(np.abs(lam_a))


def test_references_move_the_end_effector_along_z(problem):
    """The objective's references: w delta moves the platform by delta in z at DC.

    The weights are the closed-form actuator rates; checked against central differences
    of the general Newton assembly (no closed form), and on the closed loop's DC gain.
    """
    robot = build_robot(RotaryDeltaParameters())
    w = z_reference_weights(robot, POSE)
    h = 1e-6
    up, down = (robot.assemble_pose(POSE + [0.0, 0.0, s]).q for s in (h, -h))
    fd = (up - down)[robot.robot.actuated_q] / (2 * h)
    assert np.max(np.abs(w - fd)) <= 1e-6 * np.max(np.abs(w))
    pm = problem.poses[0]
    ss = pm.closed.linear_model(GAINS)
    dc = -ss.C @ np.linalg.solve(ss.A, ss.B @ pm.refs) + ss.D @ pm.refs
    out = list(ss.output_names)
    assert dc[out.index("platform_z")] == pytest.approx(1.0, rel=1e-4)  # first order in h
    assert abs(dc[out.index("platform_x")]) < 1e-4


def test_gradients_match_central_differences(problem):
    """Exact gradients on the rotary Delta (encoder-fed loops, weighted references)."""
    checked = gradients_checked(problem, GAINS, FD_STEP, FD_REL, FD_ABS)
    assert {"min_damping", "max_peak_ratio", "velocity_phase_margin_deg",
            "position_phase_margin_deg", "position_gain_margin_db", "cascade_ratio",
            "velocity_sensitivity_peak", "position_sensitivity_peak"} <= checked


def test_tuned_rotary_gains_meet_the_limits_independently():
    """Tune k_pp at the home pose (rad units); re-check on the coupled closed loop.

    Stability and damping from the coupled closed loop's eigenvalues, the bandwidth from
    its FRF, the cascade order and sensitivity peaks from the broken loops on a dense
    grid, the step's voltage kick in closed form (1 mrad step, 300 V supply).
    """
    prob = TuningProblem(RotaryDeltaParameters(), [HOME],
                         bounds=GainBounds(kpv=(0.38, 0.38), tiv=(0.0102, 0.0102)))
    assert prob.unit == "rad" and prob.supply_voltage == 300.0
    res = tune(prob, starts=[prob.start_gains])
    assert res.tuned.feasible, res.limiting
    assert res.paper == () and res.paper_best is None
    # at k_pv 0.38 the robot file's k_pp 4000 inverts the cascade order: the tuning lowers
    # k_pp until the order binds
    assert not res.start.feasible and res.limiting.startswith("cascade_ratio")
    gains = res.tuned.gains
    params = RotaryDeltaParameters().with_values(
        **{f"control.{k}": v for k, v in gains.items()})
    lm = coupled_linear_model(CoupledSystem(params, "position"), HOME)
    modes = modal_summary(lm)
    lim = TuningLimits()
    assert np.all(modes.real_poles < 0.0)
    assert np.min(modes.damping_ratios) >= lim.min_damping * (1 - LIMIT_TOL)
    w = z_reference_weights(build_robot(params), HOME)
    refs = [lm.input_index(f"position_ref_{i}") for i in (1, 2, 3)]
    along_z = LinearModel(lm.A, lm.B[:, refs] @ w[:, None],
                          lm.C[[lm.output_index("platform_z")]], np.zeros((1, 1)))
    assert bandwidth_hz(along_z) == pytest.approx(res.tuned.bandwidth_hz, rel=1e-6)
    g = np.log([gains["kpp"], gains["kpv"], gains["tiv"]])
    f = np.geomspace(1.0, 3e3, 30001)  # 0.027 % spacing
    pm = prob.poses[0]
    for vel, pos in zip(pm.velocity, pm.position, strict=True):
        hv, hp = (c.linear_model(g).frequency_response(f).ravel() for c in (vel, pos))
        fp = f[np.argmax(np.abs(hp) < 1.0)]  # the position loop's lowest crossover
        fv = f[np.argmax(np.abs(hv) < 1.0)]
        # the order binds: twice, to the grid's spacing (and the crossovers' refinement)
        assert fv / fp == pytest.approx(lim.cascade_ratio, rel=2e-3), (fv, fp)
        for h in (hv, hp):
            assert np.max(1.0 / np.abs(1.0 + h)) <= lim.max_sensitivity * (1 + 1e-6)
    assert gains["kpv"] * gains["kpp"] * lim.step_m <= 300.0 * (1 + 1e-9)


def _tune_json(config, out) -> tuple[int, dict]:
    """Run ``pinflex tune --json`` on ``config``: (status, result)."""
    status, text, _ = run_cli("tune", "--config", config, "--out", out, "--worst", "0",
                              *FIXED, "--json")
    return status, (json.loads(text) if status == 0 else {})


@pytest.fixture(scope="module")
def tuned_cli(files, tmp_path_factory):
    """``pinflex tune`` on the rotary kind and on its URDF: ((status, result, file)) each."""
    d = tmp_path_factory.mktemp("tuned")
    return tuple((*_tune_json(config, d / f"{k}.toml"), d / f"{k}.toml")
                 for k, config in enumerate(files))


def test_cli_tunes_the_rotary_delta_and_writes_its_control_table(tuned_cli):
    """Exit 0; the gains land in the rotary file's own [control]; no paper comparison."""
    status, result, out = tuned_cli[0]
    assert status == 0
    assert result["tuned"]["feasible"] and result["paper_best"] is None
    assert result["paper_sets"] == [] and result["position_unit"] == "rad"
    assert result["design_pose"] == pytest.approx(HOME.tolist(), abs=1e-15)
    # the optimum lies inside KPP_RANGE: the cascade order sets it, not the box
    assert result["bounds"]["kpp"] == [1000.0, 6000.0] and result["active_bounds"] == []
    assert result["limiting"] == "cascade_ratio"
    written = load_robot_file(out)
    assert isinstance(written, RotaryDeltaParameters)
    assert written.control.kpp == pytest.approx(result["tuned"]["gains"]["kpp"], rel=1e-12)
    assert written.control.kpv == pytest.approx(0.38, rel=1e-12)
    assert written.geometry == RotaryDeltaParameters().geometry


def test_cli_tunes_a_urdf_robot_as_its_kind(tuned_cli):
    """The rotary Delta through ``[robot] urdf``: the same tuned k_pp, written as an override.

    (The generic path gives the kind's models to ~1e-15: the optimiser lands on the same
    gains to its own tolerance.)
    """
    (_, kind, _), (status, result, out) = tuned_cli
    assert status == 0
    written = load_robot_file(out)
    assert isinstance(written, UrdfRobotFile)
    assert written.control["kpp"] == pytest.approx(result["tuned"]["gains"]["kpp"], rel=1e-12)
    assert result["tuned"]["gains"]["kpp"] == pytest.approx(kind["tuned"]["gains"]["kpp"],
                                                            rel=1e-6)


def test_cli_urdf_robot_needs_map_bounds_for_worst_poses(files, tmp_path, capsys):
    """No workspace box of its own: --worst without --map-bounds exits 2 naming both."""
    _, generic = files
    out = tmp_path / "never.toml"
    status = main(["tune", "--config", str(generic), "--out", str(out), "--worst", "1"])
    err = capsys.readouterr().err
    assert status == 2
    assert "--worst 1" in err and "--map-bounds" in err
    assert not out.exists()


def test_mixed_actuator_kinds_are_refused():
    """One gain set cannot serve prismatic and revolute actuators: the rule names both."""
    fake = SimpleNamespace(robot=SimpleNamespace(actuated=[SimpleNamespace(kind="prismatic"),
                                                           SimpleNamespace(kind="revolute")]))
    with pytest.raises(ConfigError, match="mixes prismatic and revolute") as exc:
        position_unit(fake)
    assert exc.value.key == "actuator"
    one = SimpleNamespace(robot=SimpleNamespace(actuated=[SimpleNamespace(kind="revolute")]))
    assert position_unit(one) == "rad"


def test_urdf_with_values_checks_the_key_and_the_value(files):
    """A URDF robot file's with_values sets a control key, refuses an unknown key or bad value."""
    spec = load_robot_file(files[1])
    assert spec.with_values(**{"control.kpp": 123.0}).control == {"kpp": 123.0}
    with pytest.raises(ConfigError, match="unknown key 'rod.mass'"):
        spec.with_values(**{"rod.mass": 1.0})
    with pytest.raises(ConfigError, match="control.tiv"):
        spec.with_values(**{"control.tiv": 0.0})


def test_check_move_on_the_rotary_delta(tuned_cli):
    """``--check-move`` on the rotary Delta: its own drive limits, the move within them.

    The default point_to_point move from the home pose on the nonlinear model (RK4),
    judged against the rotary robot file's supply voltage, current and motor-speed limits.
    """
    from pinflex.cli.tune import _move_check

    _, result, _ = tuned_cli[0]
    check = _move_check(RotaryDeltaParameters(), result["tuned"]["gains"])
    drive = RotaryDeltaParameters().drive
    assert check["voltage_limit_v"] == drive.supply_voltage
    assert check["current_limit_a"] == drive.max_current
    assert check["motor_speed_limit_rad_s"] == drive.max_motor_speed
    assert 0.0 < check["peak_voltage_v"] <= drive.supply_voltage and check["within_limits"]
    assert 0.0 < check["peak_current_a"] <= drive.max_current
    assert 0.0 < check["peak_motor_speed_rad_s"] <= drive.max_motor_speed


def test_cli_tunes_the_rotary_delta_with_flexible_arms(tmp_path):
    """``[arm] flexible = true``: tuned (k_pp) and written back with the arms still flexible.

    The written robot's coupled closed loop is stable and meets the default min_damping
    (to LIMIT_TOL relative).
    """
    config = tmp_path / "flexible.toml"
    config.write_text('[robot]\nkind = "rotary_delta"\n[arm]\nflexible = true\n')
    out = tmp_path / "tuned.toml"
    status, text, _ = run_cli("tune", "--config", config, "--out", out, "--worst", "0",
                              "--kpv-range", "0.35", "0.35", "--tiv-range", "0.0102", "0.0102",
                              *KPP_RANGE, "--json")
    assert status == 0
    result = json.loads(text)
    assert result["tuned"]["feasible"]
    assert result["active_bounds"] == [] and result["limiting"] == "cascade_ratio"
    written = load_robot_file(out)
    assert written.arm.flexible
    assert written.control.kpp == pytest.approx(result["tuned"]["gains"]["kpp"], rel=1e-12)
    modes = modal_summary(coupled_linear_model(CoupledSystem(written, "position"), HOME))
    assert np.all(modes.real_poles < 0.0)
    assert np.min(modes.damping_ratios) >= TuningLimits().min_damping * (1 - LIMIT_TOL)


def test_extra_starts_follow_the_robots_own_gains(problem):
    """The extra SLSQP starts of the rotary Delta are the paper's spread about its own gains.

    The factors reproduce the paper's absolute starts from its default gains
    (10 000, 2, 0.02) to round-off.
    """
    from pinflex.tuning import optimize

    paper = (10000.0, 2.0, 0.02)
    for absolute, factors in zip(optimize.DEFAULT_STARTS, optimize.START_FACTORS, strict=True):
        assert [g * f for g, f in zip(paper, factors, strict=True)] == pytest.approx(
            absolute, rel=1e-12)
    gains = problem.start_gains
    assert gains == pytest.approx((4000.0, 1.0, 0.01))  # the rotary Delta's spec gains
    starts = optimize.default_starts(problem)
    assert len(starts) == len(optimize.START_FACTORS)
    for start, fac in zip(starts, optimize.START_FACTORS, strict=True):
        assert start == pytest.approx([g * f for g, f in zip(gains, fac, strict=True)])
