"""``pinflex shape`` on any robot: the reachable workspace grid, the rotary Delta's shaper.

The workspace grid (:func:`pinflex.sweep.workspace_map.reachable_grid`) is checked
against the linear Delta's rule written out pose by pose (the grid ``pinflex shape``
used before it became robot-generic) and against the rotary Delta's closed-form
inverse kinematics; the rotary Delta's shaper against the nonlinear simulation of
its standard move (30 mm along x in 0.12 s, S-curve) at the centre and at two corners
of its 5 x 5 x 3 grid (the low one the grid's least cut at equal move time).
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from cli_helpers import PRINTER, rotary_and_urdf, run_cli

from pinflex.coupled.system import CoupledSystem
from pinflex.delta.kinematics import DeltaKinematics
from pinflex.exceptions import ConfigError, SingularConfigurationError, UnreachablePoseError
from pinflex.flexible.reach import reachable
from pinflex.motion.shaping import ShapedTrajectory, shape_move, verify_move
from pinflex.motion.trajectories import PointToPoint
from pinflex.params import load_parameters
from pinflex.robot_file import load_robot_file
from pinflex.rotary.kinematics import RotaryDeltaKinematics
from pinflex.sweep.defaults import VOLUME_FRACTION
from pinflex.sweep.workspace_map import make_grid, reachable_grid, workspace_box

HALF_MOVE = np.array([0.015, 0.0, 0.0])
"""Half the standard move [m]: 30 mm along x, centred on the pose."""

MOVE_TIME_S = 0.12
"""Duration of the standard move [s]."""

REQUIRED_CUT = 10.0
"""The shaping claim: nonlinear residual vibration unshaped / shaped."""

EQUAL_TIME_CUT = 4.0
"""The same at equal move time (the shaped move's S-curve shortened by the added delay):
the rotary's excited mode is heavily damped (zeta ~0.86), so much of the plain cut is the
later start of the window; 4.22x was the least measured over the 5 x 5 x 3 grid (at
its low +x +y corner, tested here; median 41x)."""

WIDE = np.array([[-0.5, 0.5], [-0.5, 0.5], [-0.95, -0.15]])
"""A box [m] well beyond the rotary Delta's reach (its grid has rejected points)."""


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    """The rotary Delta's robot file and its URDF through ``[robot] urdf``."""
    return rotary_and_urdf(tmp_path_factory.mktemp("robots"))


@pytest.fixture(scope="module")
def rotary(files):
    """The rotary Delta's robot file and coupled system (position loop)."""
    params = load_robot_file(files[0])
    return params, CoupledSystem(params, "position")


def _todays_linear_grid(params, shape, bounds, margin) -> np.ndarray:
    """The linear Delta's grid as ``pinflex shape`` built it, one pose at a time."""
    if bounds is None:
        box = workspace_box(params, margin)
        mid, half = box.mean(axis=1), 0.5 * (box[:, 1] - box[:, 0])
        half[:2] *= VOLUME_FRACTION
        bounds = np.stack([mid - half, mid + half], axis=1)
    kin = DeltaKinematics(params)
    kept = []
    for pose in make_grid(params, shape, bounds, margin=margin).points()[1]:
        try:
            s = kin.inverse(pose)
        except UnreachablePoseError:
            continue
        if np.min(np.asarray(s) - pose[2]) >= margin:
            kept.append(pose)
    return np.array(kept)


@pytest.mark.parametrize(("robot", "shape", "bounds", "margin"), [
    ("reference", (5, 5, 3), None, 0.05),
    ("reference", (7, 7, 3), [[-0.3, 0.3], [-0.3, 0.3], [-0.1, 0.0]], 0.05),
    ("printer", (5, 5, 3), None, 0.05),
    ("printer", (7, 7, 3), [[-0.3, 0.3], [-0.3, 0.3], [-0.1, 0.0]], 0.1),
], ids=["reference", "reference-wide", "printer", "printer-wide"])
def test_linear_delta_grid_is_the_rod_height_rule(reference_params, robot, shape, bounds,
                                                  margin):
    """Bit for bit the grid of the rod-height rule, default and explicit bounds."""
    params = reference_params if robot == "reference" else load_parameters(PRINTER)
    box = None if bounds is None else np.array(bounds)
    got = reachable_grid(params, shape, box, margin)
    expected = _todays_linear_grid(params, shape, box, margin)
    np.testing.assert_array_equal(got, expected)
    if bounds is not None:  # the wide box rejects some points, the rule is exercised
        assert 0 < len(got) < np.prod(shape)


def _rotary_reaches(kin: RotaryDeltaKinematics, pose: np.ndarray) -> bool:
    try:
        kin.jacobian(pose)  # the closed-form inverse, then the singularity test
    except (UnreachablePoseError, SingularConfigurationError):
        return False
    return True


@pytest.mark.parametrize("margin", [0.0, 0.05])
def test_rotary_grid_is_what_the_closed_form_reaches(rotary, margin):
    """Kept: the pose and its six neighbours at +-margin pass the closed-form IK; else not."""
    params, cs = rotary
    kin = RotaryDeltaKinematics(params)
    shape = (9, 9, 5)
    got = reachable_grid(params, shape, WIDE, margin, robot=cs.robot)
    steps = np.concatenate([np.zeros((1, 3)), margin * np.eye(3), -margin * np.eye(3)])
    expected = [p for p in make_grid(params, shape, WIDE).points()[1]
                if all(_rotary_reaches(kin, p + s) for s in steps)]
    np.testing.assert_array_equal(got, np.array(expected))
    assert 0 < len(got) < np.prod(shape)


def test_rotary_default_grid_is_the_home_box(rotary):
    """The default box: home +- L_a / 2, all of it reachable with the default clearance."""
    params, cs = rotary
    got = reachable_grid(params, (3, 3, 3), margin=0.05, robot=cs.robot)
    half = 0.5 * params.geometry.arm_length
    home = params.home_pose
    assert len(got) == 27
    np.testing.assert_allclose(got.min(axis=0), home - half, rtol=0, atol=1e-15)
    np.testing.assert_allclose(got.max(axis=0), home + half, rtol=0, atol=1e-15)


def test_reachable_splits_a_refused_batch(rotary):
    """The batch mask equals the pose-by-pose answer, with refusals anywhere in the batch."""
    params, cs = rotary
    kin = RotaryDeltaKinematics(params)
    rng = np.random.default_rng(15)
    poses = params.home_pose + rng.uniform(-0.6, 0.6, (200, 3))
    mask = reachable(cs.robot, poses)
    np.testing.assert_array_equal(mask, [_rotary_reaches(kin, p) for p in poses])
    assert 0 < mask.sum() < len(poses)


def test_no_reachable_point_and_bad_margin_are_refused(rotary):
    """A grid with no reachable point, a negative or NaN margin: ConfigError naming it."""
    params, cs = rotary
    far = np.array([[2.0, 2.1], [2.0, 2.1], [0.0, 0.1]])
    with pytest.raises(ConfigError, match="no point is reachable"):
        reachable_grid(params, (2, 2, 2), far, robot=cs.robot)
    for bad in (-0.01, float("nan")):
        with pytest.raises(ConfigError, match="margin"):
            reachable_grid(params, (2, 2, 2), margin=bad, robot=cs.robot)


# ----------------------------------------------------------------- the shaper
@pytest.fixture(scope="module")
def rotary_shaper(rotary):
    """The rotary Delta's shaper for its standard move over a 2 x 2 x 2 reachable grid."""
    params, cs = rotary
    home = params.home_pose
    move = PointToPoint(home - HALF_MOVE, home + HALF_MOVE, MOVE_TIME_S, "scurve",
                        params=params)
    grid = reachable_grid(params, (2, 2, 2), robot=cs.robot)
    return shape_move(cs, move, workspace_poses=grid).design


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (0.125, 0.125, -0.125),
                                    (0.125, -0.125, 0.125)],
                         ids=["home", "low-corner", "high-corner"])
def test_rotary_shaper_cuts_the_nonlinear_residual(rotary, rotary_shaper, offset):
    """>= 10x on the nonlinear simulation, >= 4x at equal move time, within the supply."""
    params, cs = rotary
    centre = params.home_pose + np.array(offset)
    move = PointToPoint(centre - HALF_MOVE, centre + HALF_MOVE, MOVE_TIME_S, "scurve",
                        params=params)
    delay = rotary_shaper.added_delay
    equal_time = ShapedTrajectory(PointToPoint(centre - HALF_MOVE, centre + HALF_MOVE,
                                               MOVE_TIME_S - delay, "scurve", params=params),
                                  rotary_shaper.shaper)
    plain = verify_move(cs, move)[0]
    shaped = verify_move(cs, ShapedTrajectory(move, rotary_shaper.shaper))[0]
    equal = verify_move(cs, equal_time)[0]
    assert plain.residual_vibration / shaped.residual_vibration >= REQUIRED_CUT
    assert plain.residual_vibration / equal.residual_vibration >= EQUAL_TIME_CUT
    assert shaped.arrival == pytest.approx(MOVE_TIME_S + delay, rel=1e-12)
    assert 0.0 < delay < MOVE_TIME_S
    assert 0.0 < max(shaped.peak_voltage, equal.peak_voltage) < cs.drives[0].voltage_limit


# --------------------------------------------------------------------- CLI
def test_cli_rotary_json_figure_and_klipper(files, tmp_path):
    """Rotary: grid used, cuts measured (also at equal time), Klipper refused, figure written."""
    figure = tmp_path / "shaper.png"
    status, out, err = run_cli("shape", "--config", files[0], "--workspace-grid", "2", "2", "1",
                            "--figure", figure, "--json")
    assert status == 0, err
    res = json.loads(out)
    assert res["workspace_poses"] == 4
    v = res["verification"]
    assert v["reduction"] >= REQUIRED_CUT and v["equal_time"]["reduction"] >= EQUAL_TIME_CUT
    assert v["equal_time"]["arrival_s"] == pytest.approx(v["unshaped"]["arrival_s"], rel=1e-12)
    assert v["equal_time"]["reduction"] == pytest.approx(
        v["unshaped"]["residual_vibration_m"] / v["equal_time"]["residual_vibration_m"])
    assert "not applicable to a rotary_delta robot" in res["klipper"]["not_applicable"]
    assert set(res["klipper"]) == {"not_applicable"}
    assert figure.read_bytes().startswith(b"\x89PNG")
    status, out, _ = run_cli("shape", "--config", files[0], "--move-only", "--no-verify")
    assert status == 0 and "Klipper: not applicable" in out


def test_urdf_robot_grid_needs_bounds_and_matches_its_kind(files, rotary):
    """A [robot] urdf robot needs --bounds; with them its grid is its kind's.

    Without --bounds the command exits 2 naming them (before any model is built); with
    bounds the grid (general Newton assembly) is the rotary kind's (closed forms),
    rejected points included.
    """
    status, _, err = run_cli("shape", "--config", files[1], "--no-verify")
    assert status == 2 and "--bounds" in err and err.count("\n") == 1
    line = np.array([[-0.6, 0.6], [0.0, 0.0], [-0.55, -0.55]])
    urdf = reachable_grid(load_robot_file(files[1]), (13, 1, 1), line, 0.05)
    kind = reachable_grid(rotary[0], (13, 1, 1), line, 0.05, robot=rotary[1].robot)
    np.testing.assert_array_equal(urdf, kind)
    assert 0 < len(urdf) < 13


@pytest.mark.parametrize("bounds", [("0.1", "-0.1", "-0.1", "0.1", "-0.6", "-0.5"),
                                    ("-0.1", "0.1", "0.1", "0.1", "-0.6", "-0.5"),
                                    ("nan", "0.1", "-0.1", "0.1", "-0.6", "-0.5")],
                         ids=["min-above-max", "min-equal-max", "nan"])
def test_cli_bad_bounds_exit_2(files, bounds):
    """Bounds out of order or not finite exit 2 naming the bounds."""
    status, _, err = run_cli("shape", "--config", files[0], "--no-verify", "--bounds", *bounds)
    assert status == 2 and "bounds" in err and err.count("\n") == 1


def test_equal_time_says_when_it_does_not_apply():
    """A named trajectory, or a delay as long as the move: no equal-time move, and why."""
    from types import SimpleNamespace

    from pinflex.cli.shape import _equal_time

    design = SimpleNamespace(added_delay=0.2)
    named = SimpleNamespace(trajectory="pick_and_place", duration=0.12)
    assert "--trajectory" in _equal_time(None, None, named, design, None)["not_applicable"]
    short = SimpleNamespace(trajectory=None, duration=0.12)
    assert "not shorter than --duration 0.12 s" in _equal_time(None, None, short, design,
                                                              None)["not_applicable"]
