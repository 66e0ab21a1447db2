"""Configurations along a path by continuation (``pinflex.flexible.continuation``).

A robot without closed forms (a ``[robot] urdf`` robot) maps a sampled path to
actuator positions by warm-started Newton assemblies. Independent checks:

- the rotary Delta's URDF against the rotary kind's closed forms
  (``pinflex.rotary``), along the paths the workspace check samples (a move from
  home and the standard pick-and-place cycle): positions, rates and
  accelerations;
- against the cold start sample by sample (the robot's branch kept), also up to the
  workspace's edge;
- a segment whose warm end is on another branch than the cold start, or whose
  warm step fails, is taken from the cold start exactly;
- the cost: one cold start per segment, not one per sample.
"""

from __future__ import annotations

import numpy as np
import pytest

from pinflex.exceptions import AssemblyError, UnreachablePoseError
from pinflex.flexible import continuation
from pinflex.flexible.continuation import ANCHOR_SPACING, along
from pinflex.motion.trajectories import CHECK_SAMPLES, PickAndPlace, PointToPoint
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import UrdfRobotFile
from pinflex.robots import UrdfRobot, build_robot
from pinflex.rotary.urdf import write_urdf

ANGLE_TOLERANCE = 1e-10
"""Actuator angles [rad]: the assembly's residual is 1e-13 m on ~0.3 m arms."""


@pytest.fixture(scope="module")
def robots(tmp_path_factory):
    """The rotary Delta (closed forms) and its URDF robot (Newton assembly)."""
    params = RotaryDeltaParameters()
    path = write_urdf(params, tmp_path_factory.mktemp("urdf") / "rotary.urdf")
    generic = build_robot(UrdfRobotFile(path))
    assert isinstance(generic, UrdfRobot)
    return build_robot(params), generic


@pytest.fixture(scope="module")
def paths(robots):
    """Positions, velocities, accelerations [m, m/s, m/s^2] sampled as the check samples."""
    rotary, _ = robots
    home = np.asarray(rotary.home_pose)
    move = PointToPoint(home, home + [0.1, 0.05, -0.05], 0.3, "scurve")
    cycle = PickAndPlace(rotary)
    return {name: traj.sample(np.linspace(0.0, traj.duration, CHECK_SAMPLES))
            for name, traj in (("move", move), ("pick_and_place", cycle))}


@pytest.fixture(scope="module")
def warm(robots, paths):
    """Each path's configurations by continuation, and how many cold starts they took."""
    _, generic = robots
    out = {}
    for name, (poses, _, _) in paths.items():
        calls = []

        def cold(p, calls=calls):
            calls.append(1)
            return generic.configuration(p)

        qs = dict(along(poses, cold, generic._warm_configuration, generic.robot.model))
        assert sorted(qs) == list(range(len(poses)))
        out[name] = np.array([qs[k] for k in range(len(poses))]), len(calls)
    return out


@pytest.mark.parametrize("name", ["move", "pick_and_place"])
def test_urdf_path_matches_the_closed_forms(robots, paths, warm, name):
    """The URDF robot's actuator angles along the checked path = the rotary kind's."""
    rotary, generic = robots
    poses = paths[name][0]
    want = rotary.actuator_motion(poses, 0 * poses, 0 * poses)[0]
    got = warm[name][0][:, generic.robot.actuated_q]
    assert np.max(np.abs(got - want)) <= ANGLE_TOLERANCE


def test_urdf_rates_match_the_closed_forms(robots, paths):
    """Rates and accelerations too, through ``actuator_motion`` (every 40th sample)."""
    rotary, generic = robots
    p, v, a = (x[::40] for x in paths["pick_and_place"])
    got, want = generic.actuator_motion(p, v, a), rotary.actuator_motion(p, v, a)
    scale = [1.0, float(np.max(np.abs(want[1]))), float(np.max(np.abs(want[2])))]
    for g, w, s in zip(got, want, scale, strict=True):
        assert np.max(np.abs(g - w)) <= ANGLE_TOLERANCE * s


def test_continuation_is_the_cold_start(robots, paths, warm):
    """Every sample's configuration is the cold start's (its branch), to Newton's tolerance."""
    _, generic = robots
    poses = paths["pick_and_place"][0]
    for k in range(0, len(poses), 25):
        assert np.max(np.abs(warm["pick_and_place"][0][k] - generic.configuration(poses[k]))) \
            <= ANGLE_TOLERANCE


def test_continuation_to_the_edge_of_the_workspace_is_the_cold_start(robots):
    """Along x from home up to 5 mm from the reach limit (0.455 m), where the arms turn fastest."""
    _, generic = robots
    poses = np.asarray(generic.home_pose) + np.linspace(0.0, 0.45, 451)[:, None] * [1, 0, 0]
    qs = dict(along(poses, generic.configuration, generic._warm_configuration,
                    generic.robot.model))
    for k in range(0, len(poses), 15):
        assert np.max(np.abs(qs[k] - generic.configuration(poses[k]))) <= ANGLE_TOLERANCE
    with pytest.raises(UnreachablePoseError):  # the limit: the cold start refuses 0.455 m
        generic.configuration(poses[0] + [0.455, 0.0, 0.0])


@pytest.mark.parametrize("name", ["move", "pick_and_place"])
def test_one_cold_start_per_segment(paths, warm, name):
    """The cold starts along a checked path: the first sample and each segment's end."""
    n = len(paths[name][0])
    assert warm[name][1] == 1 + -(-(n - 1) // ANCHOR_SPACING)


def test_another_branch_or_a_failed_step_falls_back_to_the_cold_start(robots, paths):
    """A segment ending on another branch, or with a failing warm step, is all cold."""
    _, generic = robots
    poses = paths["move"][0][: 2 * ANCHOR_SPACING + 1]
    model = generic.robot.model
    other = np.zeros(model.nq)
    other[generic.robot.actuated_q] = 0.5  # "another branch" [rad]: a finite angle away

    def cold(p):  # the second segment's cold start on "another branch"
        k = int(np.flatnonzero((poses == p).all(axis=1))[0])
        q = generic.configuration(p)
        return q + other if k > ANCHOR_SPACING else q

    out = dict(along(poses, cold, generic._warm_configuration, model))
    for k in (ANCHOR_SPACING + 1, 2 * ANCHOR_SPACING):  # the cold values, exactly
        assert np.array_equal(out[k], cold(poses[k]))
    assert np.max(np.abs(out[ANCHOR_SPACING // 2] - cold(poses[ANCHOR_SPACING // 2]))) <= 1e-10

    def failing(p, guess, iterations):
        raise AssemblyError("warm step refused")

    out = dict(along(poses, generic.configuration, failing, model))
    assert all(np.array_equal(out[k], generic.configuration(poses[k])) for k in (1, 7, 128))


def test_refusal_is_the_cold_starts_first(robots):
    """A path leaving the workspace is refused at its first unreachable sample, as cold."""
    _, generic = robots
    home = np.asarray(generic.home_pose)
    poses = home + np.linspace(0.0, 0.4, 200)[:, None] * np.array([0.0, 0.0, -1.0])
    first = next(k for k, p in enumerate(poses) if not _reaches(generic, p))
    seen = []
    with pytest.raises(UnreachablePoseError):
        for k, _ in along(poses, generic.configuration, generic._warm_configuration,
                          generic.robot.model):
            seen.append(k)
    assert seen == list(range(first))
    assert continuation.ANCHOR_SPACING < first < len(poses)  # a warm segment before it


def _reaches(robot, pose) -> bool:
    try:
        robot.configuration(pose)
    except UnreachablePoseError:
        return False
    return True
