"""Reach of any robot along an end-effector path, through the robot's own kinematics.

A robot (the :class:`~pinflex.flexible.robot.Robot` protocol) reaches an
end-effector position when its :meth:`actuator_motion` maps it to actuator
positions: closed forms for a kind that has them (the rotary Delta), the general
Newton assembly otherwise. Refusals are the robot's own
(:data:`pinflex.flexible.reach.REACH_ERRORS`: an
:class:`~pinflex.exceptions.UnreachablePoseError`, a
:class:`~pinflex.exceptions.SingularConfigurationError` or an
:class:`~pinflex.exceptions.AssemblyError`). This module checks sampled paths
against that rule and finds the largest scale of a path that stays reachable.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np

from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.flexible.reach import REACH_ERRORS

if TYPE_CHECKING:
    from pinflex.flexible.robot import Robot

SCALE_BISECTIONS = 40
"""Bisection steps of :func:`largest_scale` (the scale to 1e-12 of its bracket)."""


def first_unreachable(robot: Robot, poses: np.ndarray) -> tuple[int, Exception] | None:
    """The first of the positions ``poses`` (n, 3) [m] the robot cannot take, and why.

    All positions go to the robot's ``actuator_motion`` at once; only when that
    refuses are they taken one by one to find the first culprit.

    Returns:
        ``(index, error)``, or ``None`` when every position is reachable.
    """
    pts = np.asarray(poses, dtype=float).reshape(-1, 3)
    zero = np.zeros_like(pts)
    try:
        robot.actuator_motion(pts, zero, zero)
        return None
    except REACH_ERRORS:
        pass
    for k in range(pts.shape[0]):
        try:
            robot.actuator_motion(pts[k : k + 1], zero[:1], zero[:1])
        except REACH_ERRORS as exc:
            return k, exc
    return None  # each alone is reachable (a batch-only refusal cannot happen twice)


def check_reach(robot: Robot, times: np.ndarray, poses: np.ndarray, what: str) -> None:
    """Refuse a path whose sampled positions the robot cannot take.

    Args:
        robot: the robot.
        times: sample times [s], (n,) (negative: at rest before the start).
        poses: end-effector positions at ``times`` [m], (n, 3).
        what: the path's name, for the message.

    A position held over several samples (a rest) is checked once, at its first time.

    Raises:
        UnreachablePoseError: at the first failing sample, naming the time, the
            position and the robot's own reason (its ``chain`` passed on).
    """
    first = np.sort(np.unique(poses, axis=0, return_index=True)[1])  # each pose once
    found = first_unreachable(robot, poses[first])
    if found is None:
        return
    k, exc = int(first[found[0]]), found[1]
    when = "before the start (t < 0)" if times[k] < 0.0 else f"at t = {times[k]:.6g} s"
    pose = "(" + ", ".join(f"{x:.6g}" for x in poses[k]) + ")"
    raise UnreachablePoseError(
        f"{what} leaves the workspace {when}: pose {pose} m, {exc}",
        chain=getattr(exc, "chain", None),
    )


def largest_scale(
    robot: Robot, points: Callable[[float], np.ndarray], name: str, value: float
) -> float:
    """The largest ``k`` in (0, 1] for which the robot reaches every position ``points(k)``.

    ``points(k)`` gives (n, 3) positions [m] that shrink towards a reachable
    centre as ``k`` goes to 0; the reachable scales are taken to be an interval
    from 0 (the path's final check refuses any that is not).

    Raises:
        ConfigError: not even the smallest scale is reachable (``name`` and ``value``:
            the setting to blame, e.g. the clearance [m]).
    """
    if first_unreachable(robot, points(1.0)) is None:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(SCALE_BISECTIONS):
        mid = 0.5 * (lo + hi)
        if first_unreachable(robot, points(mid)) is None:
            lo = mid
        else:
            hi = mid
    if lo <= 0.0:
        raise ConfigError(
            f"{name} = {value!r}: no scale of the path is reachable, not even its centre "
            "with that clearance", key=name,
        )  # fmt: skip
    return lo


__all__ = ["REACH_ERRORS", "SCALE_BISECTIONS", "check_reach", "first_unreachable", "largest_scale"]
