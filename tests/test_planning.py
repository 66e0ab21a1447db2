"""Vibration-bounded minimum-time moves (``pinflex.motion.planning``, ``pinflex plan``).

The printer-like Delta (velocity loop) plans the 30 mm move about the centre that the
shaping tests use, to a 2 um residual bound; every figure is checked independently:
the commands against the robot's inverse kinematics, the optimiser's modal maps
against an ODE integration of the linear model, and the plan against a BDF
simulation of the nonlinear model (the planner's own check is fixed-step RK4).
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import PRINTER
from scipy.integrate import solve_ivp

from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.simulate import reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.motion import planning
from pinflex.motion.planning import (
    ActuatorPath,
    MotionLimits,
    MovePlanner,
    PlannedTrajectory,
    command_map,
)
from pinflex.motion.shaping import grid_duration, verify_move, window_measures
from pinflex.motion.trajectories import PointToPoint
from pinflex.params import load_parameters

START, TARGET = np.array([-0.015, 0.0, 0.0]), np.array([0.015, 0.0, 0.0])
BOUND_M = 2e-6
"""Residual vibration bound of the planned move [m]."""

WITHIN = 1.01
"""The plan's limits must hold on an independent nonlinear simulation to 1 % (issue 15)."""


@pytest.fixture(scope="module")
def printer():
    """The printer-like Delta's coupled system (velocity loop: a stepper-like drive)."""
    return CoupledSystem(load_parameters(PRINTER), "velocity")


@pytest.fixture(scope="module")
def planner(printer):
    """The planner of the 30 mm move to a 2 um bound."""
    return MovePlanner(printer, START, TARGET, MotionLimits.from_robot(printer, BOUND_M))


@pytest.fixture(scope="module")
def planned(planner):
    """The planned move (plan, measure, tighten)."""
    return planner.plan()


@pytest.mark.parametrize("robot", ["printer", "reference"])
def test_commands_are_exactly_linear_in_the_path(robot, printer, reference_params):
    """The servo's commands of a planned move are u_held + K0 sigma + K1 sigma' to rounding.

    Velocity loop (printer: speed references) and position loop (reference robot:
    position references). K0 and K1 are checked against the actuator travel from the
    robot's inverse kinematics (independent of the probes command_map reads them from).
    """
    cs = printer if robot == "printer" else CoupledSystem(reference_params, "position")
    path = ActuatorPath(cs, START, TARGET)
    rng = np.random.default_rng(3)
    jerks = rng.normal(size=12) * 1e3
    jerks -= jerks.mean()
    traj = PlannedTrajectory(path, 0.08, jerks)
    t = np.sort(rng.uniform(0.0, 0.08, 40))
    op = cs.operating_point(START)
    commands = reference_function(cs, op, traj)(t)[0]
    sigma, rate, _ = traj.path(t)
    k0, k1 = command_map(cs, path)
    expected = op.u[:k0.size] + sigma[:, None] * k0 + rate[:, None] * k1
    assert np.max(np.abs(commands - expected)) <= 1e-9 * np.max(np.abs(commands - op.u[:k0.size]))
    zero = np.zeros((1, 3))
    travel = (cs.robot.actuator_motion(TARGET[None], zero, zero)[0]
              - cs.robot.actuator_motion(START[None], zero, zero)[0])[0]
    to_motor = np.array([1.0 / d.speed_to_slider for d in cs.drives])
    names = cs.commands
    expect = {"speed_ref": (np.zeros(3), travel * to_motor), "position_ref": (travel, np.zeros(3))}
    for name, (want0, want1) in expect.items():
        if name in names:
            k = names.index(name)
            scale = 1e-12 * np.max(np.abs(travel * to_motor))
            np.testing.assert_allclose(k0[k::len(names)], want0, rtol=1e-9, atol=scale)
            np.testing.assert_allclose(k1[k::len(names)], want1, rtol=1e-9, atol=scale)


def test_forward_kinematics_of_the_path_is_consistent(planner):
    """Poses invert to the actuator line (1e-11 m), with their time derivatives.

    Velocity and acceleration are the pose's time derivatives (central differences,
    truncation ~ h^2 |p'''| ~ 1e-7).
    """
    path = planner.path
    sigma = np.linspace(0.0, 1.0, 11)
    back = path.robot.actuator_motion(path.poses(sigma), np.zeros((11, 3)), np.zeros((11, 3)))[0]
    assert np.max(np.abs(back - (path.s0 + sigma[:, None] * path.delta))) <= 1e-11
    traj = PlannedTrajectory(path, 0.1, np.array([1, 1, -1, -1, -1, -1, 1, 1]) * 3.2e3)
    h = 1e-5
    t = np.array([0.02, 0.045, 0.07])
    p, v, a = traj.sample(t)
    pp, vp, _ = traj.sample(t + h)
    pm, vm, _ = traj.sample(t - h)
    np.testing.assert_allclose((pp - pm) / (2 * h), v, atol=1e-6 * np.max(np.abs(v)))
    np.testing.assert_allclose((vp - vm) / (2 * h), a, atol=1e-5 * np.max(np.abs(a)))


def test_modal_output_maps_match_the_linear_ode(printer, planner):
    """The optimiser's knot currents (start model) equal an ODE of the linear model.

    The linear model is driven by the simulation's own commands (rtol 1e-9 ODE); the
    currents agree to 1e-5 of the peak.
    """
    duration, n = 0.06, planner.intervals
    rng = np.random.default_rng(5)
    q = rng.normal(size=n)
    traj = PlannedTrajectory(planner.path, duration, q * duration**-3)
    maps, _ = planner._output_maps(planner.models[0], duration)
    predicted = maps["current_a"][:n] @ q  # knots 1..N, deviation from the held current
    op = printer.operating_point(START)
    model = coupled_linear_model(printer, op=op)
    command = reference_function(printer, op, traj)
    n_cmd = len(printer.commands) * printer.n_chains
    row = [model.output_index(f"motor_current_{i}") for i in (1, 2, 3)]

    k0, k1 = command_map(printer, planner.path)  # exact: see the first test
    bk0, bk1 = model.B[:, :n_cmd] @ k0, model.B[:, :n_cmd] @ k1

    def rhs(t, x):
        sigma, rate, _ = traj.path(np.array([t]))
        return model.A @ x + bk0 * sigma[0] + bk1 * rate[0]

    knots = duration / n * np.arange(1, n + 1)
    sol = solve_ivp(rhs, (0.0, duration), np.zeros(model.A.shape[0]), t_eval=knots,
                    rtol=1e-9, atol=1e-14, method="LSODA")
    du = command(knots)[0] - op.u[:n_cmd]
    ode = sol.y.T @ model.C[row].T + du @ model.D[row, :n_cmd].T
    assert np.max(np.abs(ode - predicted)) <= 1e-5 * np.max(np.abs(ode))


def test_planned_move_meets_every_limit_on_an_independent_nonlinear_simulation(printer,
                                                                             planned):
    """Voltage, current, speed and residual within 1 % of their limits on a BDF simulation."""
    assert planned.met
    limits = MotionLimits.from_robot(printer, BOUND_M)
    check = planned.check
    for key, value in planned.measured().items():
        if math.isfinite(limits.value(key)):
            assert value <= limits.value(key), key
    traj = planned.trajectory
    op = printer.operating_point(START)
    span = grid_duration(traj.duration + check.settle + 0.2, 5000.0)
    res = simulate(printer, span, op, reference_function(printer, op, traj),
                   sample_rate_hz=5000.0, method="bdf", rtol=1e-8, atol=1e-12)
    vibration, _ = window_measures(res.t, res.y[:, :3], traj.duration + check.settle, 0.2)
    assert vibration <= WITHIN * BOUND_M
    # it does arrive: the path parameter ends at 1 with the knots, and so does the robot
    np.testing.assert_allclose(traj._knots[-1], [1.0, 0.0, 0.0], atol=1e-6)
    assert np.linalg.norm(res.y[-1, :3] - TARGET) <= 1e-4
    assert np.linalg.norm(res.y[0, :3] - START) <= 1e-9
    names = list(printer.output_names)
    for prefix, limit in (("armature_voltage", limits.voltage_v),
                          ("motor_current", limits.current_a),
                          ("motor_speed", limits.motor_speed_rad_s)):
        first = names.index(f"{prefix}_1")
        assert np.max(np.abs(res.y[:, first:first + 3])) <= WITHIN * limit, prefix


def test_planned_move_is_25_percent_faster_than_any_equal_residual_scurve(printer, planned):
    """No S-curve of up to T / 0.75 reaches the planned move's bound (RK4, six durations)."""
    for duration in np.linspace(planned.duration, planned.duration / 0.75, 6):
        check, _ = verify_move(printer, PointToPoint(START, TARGET, float(duration), "scurve"))
        assert check.residual_vibration > BOUND_M, duration


def test_the_model_set_is_robust_not_one_exact_cancellation(planner, planned):
    """The plan holds the bound on every path model and spread.

    Its measured residual is within the bound although the start model alone is not
    the robot.
    """
    terms = planner._residual_terms(planned.duration, planned.planned_limits["residual_m"])
    assert len(terms) == len(planning.PATH_POSES) * 3
    q = planned.trajectory.jerks * planned.duration**3
    for amp, weight in terms:  # weight carries the octagon's factor 1/cos(pi/8)
        assert float(weight @ np.abs(amp @ q)) / planning._OCTAGON <= 1.0 + 1e-6


def test_ipopt_and_highs_find_the_same_optimum(printer):
    """The fixed-time linear program through IPOPT equals the HiGHS optimum (1e-5)."""
    limits = MotionLimits.from_robot(printer, BOUND_M)
    planned = {"voltage_v": 21.6, "current_a": 1.8, "motor_speed_rad_s": 135.0,
               "rod_bending_m": math.inf}
    worst = []
    for solver in ("highs", "ipopt"):
        p = MovePlanner(printer, START, TARGET, limits, intervals=20, solver=solver)
        ok, _, value = p._solve(0.08, planned, BOUND_M)
        assert ok
        worst.append(value)
    assert worst[1] == pytest.approx(worst[0], rel=1e-5, abs=1e-9)


@pytest.mark.parametrize(("args", "message"), [
    (("--target", "0.5", "0", "0"), "outside the workspace"),
    (("--residual", "0"), "residual_m = 0.0"),
    (("--residual", "-1e-6"), "residual_m = -1e-06"),
    (("--target", "0", "0", "0"), "two distinct poses"),
    (("--rod-bending", "0"), "rod_bending_m = 0.0"),
    (("--spread", "0.7"), "spread"),
])
def test_cli_plan_bad_input(cli, args, message):
    """Unreachable or equal poses, bounds <= 0 and a bad spread exit 2 in one sentence."""
    status, _, err = cli("plan", *args)
    assert status == 2
    assert message in err
    assert err.count("\n") == 1


def test_cli_plan_refuses_a_limit_the_held_robot_exceeds(cli, tmp_path):
    """A current limit below the reference robot's holding current exits 2 naming it."""
    robot = tmp_path / "weak.toml"
    robot.write_text("[drive]\nmax_current = 0.005\n")
    status, _, err = cli("plan", "--config", robot)
    assert status == 2
    assert "current_a = 0.005" in err and "holding" in err
    assert err.count("\n") == 1


def test_limits_that_leave_no_move_are_refused(printer):
    """A motor-speed limit that the move cannot meet in any time tried is one ConfigError."""
    d = printer.params.drive
    limits = MotionLimits(d.supply_voltage, d.max_current, 1e-3, BOUND_M)
    with pytest.raises(ConfigError, match="too tight"):
        MovePlanner(printer, START, TARGET, limits, intervals=8).plan()


def test_cli_plan_non_finite_bound(cli):
    """A NaN bound is refused as an option value (exit 2)."""
    status, _, err = cli("plan", "--residual", "nan")
    assert status == 2
    assert "--residual" in err


def test_cli_plan_json(cli):
    """A coarse plan on the printer: strict JSON with the measured figures within limits."""
    status, out, _ = cli("plan", "--config", PRINTER, "--loop", "velocity", "--start",
                         *START, "--target", *TARGET, "--intervals", "16", "--json")
    result = json.loads(out)
    assert status == 0 and result["met"]
    for key in ("voltage_v", "current_a", "motor_speed_rad_s", "residual_m"):
        assert result["measured"][key] <= result["limits"][key]
    assert len(result["jerks"]) == 16
    assert result["path_deviation_m"] < 1e-3


def test_rotary_delta_plan_runs_to_a_met_move_in_a_fresh_interpreter(tmp_path):
    """Issue 15: the rotary Delta's 100 mm move at z = -0.55 m plans to a met move.

    Its HiGHS solves were reported to crash natively in round 2. In a child interpreter,
    so a native crash (a negative return code: the signal) fails this test instead of
    killing the test run.
    """
    robot = tmp_path / "rotary.toml"
    robot.write_text('[robot]\nkind = "rotary_delta"\n')
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run(
        [sys.executable, "-X", "faulthandler", "-m", "pinflex.cli.main", "plan", "--config",
         str(robot), "--start", "0", "0", "-0.55", "--target", "0.1", "0", "-0.55",
         "--intervals", "20", "--json"],
        capture_output=True, text=True, env=env, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    result = json.loads(proc.stdout)
    assert result["met"]
    for key in ("voltage_v", "current_a", "motor_speed_rad_s", "residual_m"):
        assert 0.0 < result["measured"][key] <= result["limits"][key], key


def test_interior_point_fallback_does_not_crash_the_process():
    """Issue 15: a 0.67 ms try of a 5.2 mm move on the reference robot ends in a result.

    Its LP fails dual simplex and went to HiGHS's interior point, whose crossover (the
    HiGHS CasADi 3.8 bundles) corrupted the heap: "double free or corruption", the
    process aborted. Without crossover the fallback returns; the move time is far too
    short, so the answer must be "no move". In a child interpreter: a crash is a
    negative return code here, not a dead test run.
    """
    script = (
        "import pinflex.motion.planning as P\n"
        "from pinflex.coupled.system import CoupledSystem\n"
        "from pinflex.robot_file import load_robot_file\n"
        "cs = CoupledSystem(load_robot_file(None), 'position')\n"
        "x = 0.002602947703351176\n"
        "limits = P.MotionLimits.from_robot(cs, 2e-6)\n"
        "p = P.MovePlanner(cs, [-x, 0.0, 0.0], [x, 0.0, 0.0], limits)\n"
        "planned = {'voltage_v': 180.0, 'current_a': 12.053665607028803,\n"
        "           'motor_speed_rad_s': 565.47, 'rod_bending_m': float('inf')}\n"
        "ok, _, worst = p._solve(0.0006653900204571586, planned, 2e-6)\n"
        "print(ok, worst > 1.0, p.solves)\n"
    )
    root = Path(__file__).resolve().parents[1]
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(root), os.environ.get("PYTHONPATH", "")])}
    proc = subprocess.run([sys.executable, "-X", "faulthandler", "-c", script],
                          capture_output=True, text=True, env=env, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-2000:]
    ok, over, solves = proc.stdout.split()
    assert (ok, over) == ("False", "True")
    assert int(solves) == 3  # dual simplex, interior point, primal simplex: all tried


def test_module_exports():
    """Everything in __all__ exists."""
    assert set(planning.__all__) <= set(dir(planning))
