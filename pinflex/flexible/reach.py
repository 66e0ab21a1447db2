"""Which end-effector positions a robot reaches, by its own kinematics, in batches.

A robot (the :class:`~pinflex.flexible.robot.Robot` protocol) reaches an
end-effector position when its ``actuator_motion`` maps it to actuator
positions; it refuses one with one of :data:`REACH_ERRORS`. The refusal of a
batch does not say which position failed, so :func:`reachable` splits a refused
batch in halves until each refusal is one position: a set of ``n`` positions of
which ``k`` fail costs ``O(k log n)`` batch calls (closed forms for the Delta
kinds, the general Newton assembly per position otherwise).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from pinflex.exceptions import AssemblyError, SingularConfigurationError, UnreachablePoseError

if TYPE_CHECKING:
    from pinflex.flexible.robot import Robot

REACH_ERRORS = (UnreachablePoseError, SingularConfigurationError, AssemblyError)
"""What a robot raises for an end-effector position it cannot take."""


def reachable(robot: Robot, poses: np.ndarray) -> np.ndarray:
    """Which of the positions ``poses`` (n, 3) [m] the robot takes: a boolean mask (n,).

    Positions go to the robot's ``actuator_motion`` (at rest) in batches; a refused
    batch is split in halves down to the single positions it refuses.
    """
    pts = np.asarray(poses, dtype=float).reshape(-1, 3)
    zero = np.zeros_like(pts)
    mask = np.ones(pts.shape[0], dtype=bool)
    pending = [(0, pts.shape[0])] if pts.shape[0] else []
    while pending:
        lo, hi = pending.pop()
        try:
            robot.actuator_motion(pts[lo:hi], zero[lo:hi], zero[lo:hi])
        except REACH_ERRORS:
            if hi - lo == 1:
                mask[lo] = False
            else:
                mid = (lo + hi) // 2
                pending.extend(((mid, hi), (lo, mid)))
    return mask


__all__ = ["REACH_ERRORS", "reachable"]
