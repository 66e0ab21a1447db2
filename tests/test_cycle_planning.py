"""The planned pick-and-place cycle (``pinflex.motion.cycle``, ``pinflex plan --cycle``).

The printer-like Delta (velocity loop) plans a small cycle (30 mm across, 5 mm up,
dwells of 10 ms at place and 5 ms at pick) to a 2 um bound with few jerk
intervals; the concatenated trajectory is checked against the corners and itself,
the measure against the cycle's own simulation, and the plan against the S-curve
cycle of the same bound.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from cli_helpers import PRINTER

from pinflex.cli.main import main
from pinflex.cli.plan import cycle_report
from pinflex.coupled.simulate import reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.fileio import json_text
from pinflex.motion.cycle import (
    CORNERS,
    PLACE_MOVE,
    CycleTrajectory,
    _tightened,
    _Until,
    measure_cycle,
    plan_cycle,
    scurve_cycle,
    shortest_scurve_cycle,
    within_drive,
)
from pinflex.motion.planning import MotionLimits
from pinflex.motion.shaping import grid_duration, settle_delay, verify_move, window_measures
from pinflex.motion.trajectories import PickAndPlace
from pinflex.params import load_parameters

PICK, PLACE, LIFT = (-0.015, 0.0, 0.0), (0.015, 0.0, 0.0), 0.005
DWELL_PLACE, DWELL_PICK = 0.01, 0.005
BOUND_M = 2e-6
INTERVALS = 12
WITHIN = 1.01
"""The cycle's limits must hold on the nonlinear simulation to 1 % (issue 15)."""


@pytest.fixture(scope="module")
def printer():
    """The printer-like Delta's coupled system (velocity loop)."""
    return CoupledSystem(load_parameters(PRINTER), "velocity")


@pytest.fixture(scope="module")
def limits(printer):
    """The printer's drive limits with the 2 um bound."""
    return MotionLimits.from_robot(printer, BOUND_M)


@pytest.fixture(scope="module")
def cycle(printer, limits):
    """The planned small cycle."""
    return plan_cycle(printer, limits, PICK, PLACE, height=LIFT, dwell_place=DWELL_PLACE,
                      dwell_pick=DWELL_PICK, intervals=INTERVALS)


@pytest.fixture(scope="module")
def simulated(printer, cycle):
    """The whole cycle, dwells included, simulated on the nonlinear model, and its settle."""
    traj = cycle.trajectory
    op = printer.operating_point(np.asarray(PICK))
    settle = settle_delay(printer, op)
    span = grid_duration(traj.duration + settle + 0.2, 5000.0)
    res = simulate(printer, span, op, reference_function(printer, op, traj),
                   sample_rate_hz=5000.0, jit=True, method="rk4")
    return res, settle


def test_cycle_visits_the_corners_at_rest_and_is_continuous(printer, cycle):
    """Each move ends at rest on its corner and the next starts there; nothing jumps."""
    traj, corners = cycle.trajectory, cycle.corners
    peak_v = np.max(np.abs(traj.actuators(np.linspace(0.0, traj.duration, 4001),
                                          printer.robot)[1]))
    assert [s.name for s in cycle.segments] == [f"P{a}-P{b}" for a, b in CORNERS]
    for k, (a, b) in enumerate(CORNERS):
        path = cycle.segments[k].move.trajectory.actuator_path
        assert np.array_equal(path.start, corners[a]) and np.array_equal(path.target, corners[b])
        arrival = traj.arrival(k)
        pose = traj.sample(arrival)[0]
        np.testing.assert_allclose(pose, corners[b], rtol=0.0, atol=1e-12)
        # at rest there to the linear program's tolerance (and the times' rounding)
        assert np.max(np.abs(traj.actuators(arrival, printer.robot)[1])) <= 1e-6 * peak_v
    scale = np.max(np.abs(corners))
    for k in range(1, len(CORNERS)):
        joint = traj.begins[k]
        before = traj.actuators(np.array([joint - 1e-12, traj.arrival(k - 1)]), printer.robot)
        after = traj.actuators(np.array([joint, joint + 1e-12]), printer.robot)
        # positions: both sides of the joint at the same actuator positions
        np.testing.assert_allclose(before[0], after[0], rtol=0.0, atol=1e-12 * scale)
        # velocities: the planned moves end at rest to the linear program's tolerance
        assert np.max(np.abs(before[1])) <= 1e-6 * peak_v
        assert np.max(np.abs(after[1])) <= 1e-6 * peak_v
    # the dwells are rests
    place = np.linspace(traj.arrival(PLACE_MOVE), traj.begins[PLACE_MOVE + 1], 7)
    pose, vel, _ = traj.sample(place)
    np.testing.assert_allclose(pose, np.tile(corners[3], (7, 1)), rtol=0.0, atol=1e-12)
    assert np.all(vel == 0.0)


def test_cycle_time_is_the_sum_of_its_moves_and_dwells(cycle):
    """Six move times and two dwells, nothing else."""
    moves = [s.duration for s in cycle.segments]
    assert cycle.cycle_time == pytest.approx(sum(moves) + DWELL_PLACE + DWELL_PICK, rel=1e-12)
    starts = np.cumsum([0.0, *moves[:-1]]) + np.array([0, 0, 0, 1, 1, 1]) * DWELL_PLACE
    np.testing.assert_allclose([s.begins_s for s in cycle.segments], starts, rtol=1e-12)
    assert cycle.dwell_place_s == DWELL_PLACE and cycle.dwell_pick_s == DWELL_PICK


def test_cycle_is_within_every_limit_on_the_nonlinear_simulation(printer, cycle, limits,
                                                                 simulated):
    """Residuals at pick and place within the bound; peaks within the limits to 1 %."""
    assert cycle.met
    measured = cycle.measured()
    assert measured["residual_place_m"] <= BOUND_M
    assert measured["residual_pick_m"] <= BOUND_M
    for key in ("voltage_v", "current_a", "motor_speed_rad_s"):
        assert measured[key] <= WITHIN * limits.value(key), key
    # the whole cycle's own simulation (dwells included) gives the same pick residual
    # and peaks: the final dwell is a rest, and the measure's simulation is that cycle
    res, settle = simulated
    after = window_measures(res.t, res.y[:, :3], cycle.trajectory.arrival(5) + settle, 0.2)[0]
    assert after == pytest.approx(measured["residual_pick_m"], rel=1e-6)
    names = list(printer.output_names)
    volts = [names.index(f"armature_voltage_{i}") for i in (1, 2, 3)]
    assert np.max(np.abs(res.y[:, volts])) == pytest.approx(measured["voltage_v"], rel=1e-9)


def test_place_residual_is_the_cycle_held_at_place(printer, cycle, simulated):
    """The place measure's simulation is the cycle's own up to the arrival at place."""
    arrival = cycle.trajectory.arrival(PLACE_MOVE)
    check, held = verify_move(printer, _Until(cycle.trajectory, arrival))
    res, _ = simulated
    upto = res.t <= arrival
    n = int(np.count_nonzero(upto))
    scale = np.max(np.abs(res.y), axis=0)
    assert np.all(np.abs(held.y[:n] - res.y[:n]) <= 1e-9 * scale)
    assert check.residual_vibration == pytest.approx(cycle.measured()["residual_place_m"],
                                                     rel=1e-12)


def test_an_exceeded_stop_cuts_the_moves_into_it(printer, cycle, limits, simulated):
    """A residual over the bound at place cuts the three moves into place, not the others."""
    res, _ = simulated
    excess = {"residual_place_m": 2.0, "residual_pick_m": 0.5}
    out = _tightened(printer, limits, [limits] * 6, excess, cycle.trajectory, res)
    assert [o.residual_m < limits.residual_m for o in out] == [True] * 3 + [False] * 3
    assert out[0].residual_m == pytest.approx(0.97 / 2.0 * limits.residual_m)
    assert all(o.voltage_v == limits.voltage_v for o in out)  # no peak above its limit
    low = MotionLimits(0.5 * cycle.measured()["voltage_v"], limits.current_a,
                       limits.motor_speed_rad_s, limits.residual_m)
    out = _tightened(printer, low, [low] * 6, {"residual_place_m": 0.5, "residual_pick_m": 0.5},
                     cycle.trajectory, res)
    assert any(o.voltage_v < low.voltage_v for o in out)


def test_planned_cycle_beats_the_scurve_cycle_of_the_same_bound(printer, cycle):
    """At least 25 % less time than the shortest S-curve cycle within 2 um at pick and place."""
    dwells = DWELL_PLACE + DWELL_PICK
    # the S-curve's motion time at which the plan would be just 25 % shorter
    even = cycle.cycle_time / 0.75 - dwells
    # (scanned from just below it: an S-curve passing there fails the claim)
    scurve = shortest_scurve_cycle(printer, cycle.corners, BOUND_M, 0.95 * even, 3.0 * even,
                                   dwell_place=DWELL_PLACE, dwell_pick=DWELL_PICK, scan=4,
                                   rtol=0.1)
    assert scurve["residual_place_m"] <= BOUND_M and scurve["residual_pick_m"] <= BOUND_M
    assert sum(scurve["segments_s"]) + dwells == pytest.approx(
        scurve["cycle_time_s"], rel=1e-12)
    assert cycle.cycle_time <= 0.75 * scurve["cycle_time_s"]
    result, text = cycle_report(cycle, (scurve, scurve))
    data = json.loads(json_text(result))
    assert data["cycle_time_s"] == pytest.approx(cycle.cycle_time)
    assert {"segments", "measured", "scurve", "corners", "history"} <= set(data)
    assert len(data["segments"]) == 6 and "less time" in text


def test_scurve_cycle_is_the_pick_and_place_scurve(printer):
    """Without dwells the S-curve cycle is PickAndPlace(law="scurve", blend=0)."""
    pp = PickAndPlace(printer.robot, LIFT, pick=PICK, place=PLACE, cycle_time=0.4,
                      law="scurve")
    mine = scurve_cycle(pp.corners, 0.4)
    t = np.linspace(-0.01, 0.41, 2001)
    for a, b in zip(mine.sample(t), pp.sample(t), strict=True):
        np.testing.assert_allclose(a, b, rtol=0.0, atol=1e-12 * max(1.0, np.max(np.abs(b))))


def test_cycle_trajectory_and_measure_refusals(cycle):
    """A gap between moves, a dwell count that does not fit, a cycle of other than 6 moves."""
    moves = [s.move.trajectory for s in cycle.segments]
    with pytest.raises(ConfigError, match="starts at"):
        CycleTrajectory([moves[0], moves[2]], [0.0, 0.0])
    with pytest.raises(ConfigError, match="one dwell"):
        CycleTrajectory(moves, [0.0])
    with pytest.raises(ConfigError, match="dwell"):
        CycleTrajectory(moves[:1], [-1.0])
    with pytest.raises(ConfigError, match="6 moves"):
        measure_cycle(None, CycleTrajectory(moves[:1], [0.0]))  # type: ignore[arg-type]


CYCLE = ["plan", "--config", str(PRINTER), "--loop", "velocity", "--cycle"]


@pytest.mark.parametrize(("argv", "message"), [
    (CYCLE + ["--start", "0", "0", "0"], "--start"),
    (["plan", "--pick", "0", "0", "0"], "--pick"),
    (CYCLE + ["--dwell-place", "-0.1"], "--dwell-place"),
    (CYCLE + ["--dwell-pick", "11"], "--dwell-pick"),
    (CYCLE + ["--lift", "0"], "--lift"),
    (CYCLE + ["--pick", "0", "0", "0"], "place is missing"),
    (CYCLE + ["--pick", "0", "0", "0", "--place", "0", "0", "0.01"], "horizontally"),
    (CYCLE + ["--pick", "0", "0", "0", "--place", "1", "0", "0"], "workspace"),
    (CYCLE + ["--residual", "0"], "residual_m"),
    (CYCLE + ["--intervals", "2"], "intervals"),
])
def test_cli_plan_cycle_bad_input_exits_2(argv, message, capsys):
    """Bad cycle input exits 2 with one sentence naming what is wrong."""
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert err.startswith("pinflex plan") and message in err, err


def test_cli_urdf_robot_needs_pick_and_place(capsys, tmp_path):
    """A URDF robot has no standard cycle: exit 2 naming pick (the PickAndPlace refusal)."""
    urdf = Path(__file__).resolve().parents[1] / "urdf" / "linear_delta.urdf"
    robot = tmp_path / "robot.toml"
    robot.write_text(f'[robot]\nurdf = "{urdf}"\n')
    status = main(["plan", "--config", str(robot), "--cycle"])
    err = capsys.readouterr().err.strip().splitlines()[-1]
    assert status == 2 and "pick" in err, err


def test_within_drive_refuses_a_clipped_voltage_and_an_exceeded_limit(limits):
    """The S-curve's drive rule: below U_max (the model clips there), within the others."""
    ok = {"voltage_v": 0.9 * limits.voltage_v, "current_a": 0.5 * limits.current_a,
          "motor_speed_rad_s": 0.5 * limits.motor_speed_rad_s, "rod_bending_m": float("nan")}
    assert within_drive(ok, limits)
    assert not within_drive({**ok, "voltage_v": limits.voltage_v}, limits)
    # the clip's rounding: 24 V as the simulation reports a clipped drive
    assert not within_drive({**ok, "voltage_v": limits.voltage_v * (1.0 - 1e-15)}, limits)
    assert not within_drive({**ok, "current_a": 1.001 * limits.current_a}, limits)
    assert not within_drive({**ok, "motor_speed_rad_s": 1.001 * limits.motor_speed_rad_s},
                            limits)
