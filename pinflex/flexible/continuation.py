"""Configurations along sampled end-effector positions by continuation, on the cold start's branch.

A robot without closed forms assembles a configuration by the general Newton
assembly from its reference configuration (the *cold start*), several iterations
per position. A path is sampled densely (the workspace check of a move takes
thousands of samples), so :func:`along` starts each sample's Newton from the
previous sample's configuration instead (the *warm start*; extrapolated from
the two before it along the position step): one or two iterations.

A parallel robot takes one end-effector position in several assembly modes; the
robot's own is the one its cold start finds. A warm start follows the branch it
starts on continuously, so it must start on the cold start's branch and never
leave it. The samples are therefore taken in segments of :data:`ANCHOR_SPACING`:
the first sample is assembled cold, and so is the last one of each segment, which
must agree with the warm result there to :data:`BRANCH_TOLERANCE` in the tangent
space (another branch differs by a finite angle). A segment whose warm steps fail,
need more than :data:`WARM_ITERATIONS` iterations or end on another branch is
assembled cold, sample by sample: its configurations and refusals are then
exactly the cold start's, in the same order. Inside an agreeing segment a sample
is taken from the warm start alone: the cold start's configuration to Newton's
tolerance wherever the cold start converges (as it did at every sample of the
tests' paths, up to the workspace's edge); a sample between two agreeing ends
that the cold start alone would fail to converge to is the one case where the two
differ (the path reaches it continuously: the continuation takes it).
"""

from __future__ import annotations

from collections.abc import Callable, Iterator

import numpy as np
import pinocchio as pin

from pinflex.exceptions import AssemblyError, UnreachablePoseError

ANCHOR_SPACING = 64
"""Samples per segment of :func:`along`: each segment's last one is also assembled cold."""

WARM_ITERATIONS = 8
"""Newton iterations a warm start may take (a small step needs one or two)."""

BRANCH_TOLERANCE = 1e-8
"""Largest tangent-space distance [m or rad] between the warm and the cold
configuration at a segment's end for both to be on one branch (Newton's
tolerance is 1e-13; the other assembly modes lie a finite angle away)."""

Cold = Callable[[np.ndarray], np.ndarray]
"""The cold start: the configuration q at a position [m] (raises when unreachable)."""

Warm = Callable[[np.ndarray, np.ndarray, int], np.ndarray]
"""The warm start: ``warm(position, q_guess, max_iterations)`` -> q (raises AssemblyError)."""


def along(
    poses: np.ndarray, cold: Cold, warm: Warm, model: pin.Model
) -> Iterator[tuple[int, np.ndarray]]:
    """Yield ``(k, q_k)`` for the positions ``poses`` (n, 3) [m] in order, by continuation.

    Args:
        poses: end-effector positions along a path [m].
        cold: the cold start (its refusal is passed on, at the first refused sample).
        warm: the warm start from a guess, with an iteration limit.
        model: the Pinocchio model of the configurations (for their distance).

    Each ``q_k`` is the cold start's configuration to Newton's tolerance (exactly
    it at the first sample and at each segment's end).
    """
    n = poses.shape[0]
    if n == 0:
        return
    q = cold(poses[0])
    yield 0, q
    start = 0
    while start < n - 1:
        end = min(start + ANCHOR_SPACING, n - 1)
        segment = _warm_segment(poses[start + 1 : end + 1], q, cold, warm, model)
        if segment is None:  # the cold start, sample by sample (its refusals in order)
            for k in range(start + 1, end + 1):
                q = cold(poses[k])
                yield k, q
        else:
            yield from zip(range(start + 1, end + 1), segment, strict=True)
            q = segment[-1]
        start = end


def _warm_segment(
    poses: np.ndarray, q: np.ndarray, cold: Cold, warm: Warm, model: pin.Model
) -> list[np.ndarray] | None:
    """The warm configurations at ``poses`` from ``q``, its last one cold; None off the branch."""
    out = [q]
    try:
        for k in range(poses.shape[0]):
            out.append(warm(poses[k], _predicted(out, poses, k, model), WARM_ITERATIONS))
        last_warm = out.pop()
        last = cold(poses[-1])
    except (AssemblyError, UnreachablePoseError):
        return None
    if float(np.max(np.abs(pin.difference(model, last_warm, last)))) > BRANCH_TOLERANCE:
        return None
    out.append(last)
    return out[1:]


def _predicted(qs: list[np.ndarray], poses: np.ndarray, k: int, model: pin.Model) -> np.ndarray:
    """The start of the warm Newton at ``poses[k]``: the last two configurations extrapolated.

    ``qs`` ends with the configurations at ``poses[k - 1]`` and ``poses[k - 2]``
    (``qs[0]`` is the segment's start, before ``poses[0]``); the step is the last
    one scaled by the projection of the position step on the previous position step.
    """
    if k < 2:  # the previous position before the segment is not at hand
        return qs[-1]
    dp = poses[k - 1] - poses[k - 2]
    norm = float(dp @ dp)
    if norm == 0.0:
        return qs[-1]
    ratio = float((poses[k] - poses[k - 1]) @ dp) / norm
    return pin.integrate(model, qs[-1], ratio * pin.difference(model, qs[-2], qs[-1]))


__all__ = ["ANCHOR_SPACING", "BRANCH_TOLERANCE", "WARM_ITERATIONS", "along"]
