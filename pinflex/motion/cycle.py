r"""The least-time pick-and-place cycle within the drive limits, checked on the robot.

**The cycle** is that of :class:`~pinflex.motion.trajectories.PickAndPlace`: pick
``P0``, up to ``P1``, across to ``P2``, down to place ``P3``, and back
(``P3-P2-P1-P0``): six moves, the robot's standard cycle scaled into its workspace
or the cycle through explicit ``pick`` and ``place`` points. ``dwell_place`` [s]
holds the end effector at ``P3`` before the way back and ``dwell_pick`` at ``P0``
after it (the gripper's time; both 0 by default). The cycle time is the sum of the
six move times and the two dwells.

**The formulation** (:func:`plan_cycle`): every move is planned rest-to-rest by
:class:`~pinflex.motion.planning.MovePlanner` (its own limits, its own residual
bound at its own stop, checked on its own nonlinear simulation), and the moves are
played back to back (:class:`CycleTrajectory`), each corner reached at rest as by
``PickAndPlace(blend=0)``. The lift corners ``P1`` and ``P2`` get the same residual
bound as pick and place: a move is planned from rest, so the vibration a move
leaves at a corner is what the next move's plan does not know of; bounding it there
keeps what each move carries over as small as what it is asked to leave. The sum of
least move times is then the least cycle of this formulation. The cycle is judged on
its own measured figures (below); a move whose planner could not bring its own
rest-to-rest residual within the bound in its rounds is reported
(``segments[k].move.met``), not hidden. Nothing is assumed about mirror images
(``P0-P1`` and ``P3-P2`` or ``P1-P2`` and ``P2-P1`` differ in the pose-dependent,
non-reversible dynamics): each move is planned; a plan is reused only for exactly
the same move (start, target and limits), which happens between rounds.

**The check.** The whole cycle is simulated on the nonlinear coupled robot
(compiled RK4, :func:`~pinflex.motion.shaping.verify_move`): the residual
vibration at a stop is measured as ``verify_move`` measures a move's, over its
window after the servo's settling from the arrival, on the cycle held at that stop
from its arrival (:class:`_Until`; the simulation is causal, so up to the arrival
it is the cycle's own): at place the vibration the cycle carries into ``P3``
(whatever it then does), at pick the vibration after the whole cycle. The peak
voltage, current, motor speed and rod bending are those of the whole cycle's
simulation. The corners' carried-over vibration adds up at a stop; when a measured
stop residual exceeds the bound, the bound of the three moves into that stop is
cut (:data:`~pinflex.motion.planning.RESIDUAL_CUT` at least), and when a measured
peak exceeds its limit, that limit of the move where it occurs is tightened
(:data:`~pinflex.motion.planning.TIGHTEN_MARGIN`), and the changed moves are
planned again, at most :data:`CYCLE_ROUNDS` rounds.

**The comparison** (:func:`shortest_scurve_cycle`): the ``PickAndPlace`` S-curve
cycle (``law="scurve"``, ``blend=0``: each move's time proportional to the square
root of its length), with the same dwells, of the least cycle time whose residuals
at pick and place, measured the same way, are within a bound: scanned and bisected
as :func:`~pinflex.motion.planning.shortest_scurve` (their shared
:func:`~pinflex.motion.planning.least_passing_time`); optionally also within the
drive's limits (:func:`within_drive`), which the S-curve, unlike the plan, knows
nothing of.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from pinflex._checks import in_range, non_negative, whole_number
from pinflex.coupled.simulate import SimulationResult
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.motion.plan_defaults import DEFAULT_INTERVALS, DEFAULT_SPREAD
from pinflex.motion.planning import (
    LIMIT_KEYS,
    RESIDUAL_CUT,
    SCURVE_SCAN,
    TIGHTEN_MARGIN,
    TIME_RTOL,
    MotionLimits,
    MovePlanner,
    PlannedMove,
    least_passing_time,
)
from pinflex.motion.shaping import DEFAULT_WINDOW_S, MoveCheck, drive_peaks, verify_move
from pinflex.motion.trajectories import (
    PICK_AND_PLACE_HEIGHT,
    PickAndPlace,
    PointToPoint,
    Trajectory,
    Vectors,
)

log = logging.getLogger(__name__)

CYCLE_ROUNDS = 4
"""Plan-and-measure rounds of the whole cycle (each re-plans the moves whose limits the
cycle's simulation found exceeded)."""

CORNERS = ((0, 1), (1, 2), (2, 3), (3, 2), (2, 1), (1, 0))
"""The six moves of the cycle by their corners: P0 pick, P1, P2, P3 place."""

PLACE_MOVE = 2
"""Index of the move that arrives at place (P2-P3); the pick is the last move's stop."""

STOP_KEYS = ("residual_place_m", "residual_pick_m")
"""The measured residuals at the stops, by their key in :meth:`PlannedCycle.measured`."""

MAX_DWELL_S = 10.0
"""Longest dwell [s]: the rest at place is simulated with the cycle."""

CLIP_RTOL = 1e-9
"""A peak voltage this close to U_max (relative) is the model's drive clipped at U_max."""

SCURVE_SPAN = (0.5, 10.0)
"""The S-curve cycle's motion times scanned by default, relative to the planned cycle's."""


# ---------------------------------------------------------------- trajectories
class CycleTrajectory(Trajectory):
    """Moves played back to back, each followed by a rest of its dwell.

    Move ``k`` starts at ``sum_{j<k} (T_j + d_j)``; the trajectory lasts
    ``sum_k (T_k + d_k)`` (the last dwell included). Each move must end where the
    next starts.

    Args:
        moves: the rest-to-rest moves.
        dwells: the rest after each move [s] (>= 0), one per move.

    Raises:
        ConfigError: no moves, a count of dwells that is not the moves', a negative
            dwell, or a move that does not start where the previous one ends (1e-9 m).
    """

    def __init__(self, moves: Sequence[Trajectory], dwells: Sequence[float]) -> None:
        self.moves = tuple(moves)
        if not self.moves or len(dwells) != len(self.moves):
            raise ConfigError(f"dwells = {list(dwells)!r}: need one dwell [s] per move "
                              f"({len(self.moves)} moves, at least one)", key="dwells")
        self.dwells = np.array([non_negative("dwell", d) for d in dwells])
        self.move_times = np.array([m.duration for m in self.moves])
        self.begins = np.concatenate(([0.0], np.cumsum(self.move_times + self.dwells)[:-1]))
        for k in range(1, len(self.moves)):
            end = self.moves[k - 1].sample(self.moves[k - 1].duration)[0]
            start = self.moves[k].sample(0.0)[0]
            if not np.linalg.norm(end - start) <= 1e-9:
                raise ConfigError(f"moves: move {k + 1} starts at {start.tolist()} m, not where "
                                  f"move {k} ends ({end.tolist()} m)", key="moves")

    @property
    def duration(self) -> float:
        """The moves' times and the dwells [s]."""
        return float(self.begins[-1] + self.move_times[-1] + self.dwells[-1])

    @property
    def breakpoints(self) -> np.ndarray:
        """Every move's breakpoints, the dwells' ends [s]."""
        parts = [b + m.breakpoints for b, m in zip(self.begins, self.moves, strict=True)]
        return np.unique(np.concatenate([*parts, [self.duration]]))

    def arrival(self, k: int) -> float:
        """The time move ``k`` arrives at its stop [s]."""
        return float(self.begins[k] + self.move_times[k])

    def _evaluate(self, t: np.ndarray) -> Vectors:
        k = np.clip(np.searchsorted(self.begins, t, side="right") - 1, 0, len(self.moves) - 1)
        pose, vel, acc = (np.empty((t.size, 3)) for _ in range(3))
        for i, move in enumerate(self.moves):
            mask = k == i
            if np.any(mask):
                pose[mask], vel[mask], acc[mask] = move.sample(t[mask] - self.begins[i])
        return pose, vel, acc


class _Until(Trajectory):
    """A trajectory held at rest from ``end`` [s] on (where it must be at rest)."""

    def __init__(self, base: Trajectory, end: float) -> None:
        self.base, self.end = base, end

    @property
    def duration(self) -> float:
        return self.end

    @property
    def breakpoints(self) -> np.ndarray:
        b = self.base.breakpoints
        return np.unique(np.concatenate([b[b < self.end], [self.end]]))

    def _evaluate(self, t: np.ndarray) -> Vectors:
        return self.base.sample(np.minimum(t, self.end))


# ------------------------------------------------------------------ measuring
@dataclass(frozen=True)
class CycleCheck:
    """A cycle measured on the nonlinear model at its stops.

    Attributes:
        place: the simulation of the cycle held at place from its arrival (its
            residual vibration is the one at place).
        pick: the simulation of the whole cycle, held at pick after it (its residual
            is the one at pick, its peaks the cycle's).
    """

    place: MoveCheck
    pick: MoveCheck

    def measured(self) -> dict[str, float]:
        """Residuals at place and pick, the cycle's peaks by limit key [m, V, A, rad/s, m]."""
        c = self.pick
        return {"residual_place_m": self.place.residual_vibration,
                "residual_pick_m": c.residual_vibration, "voltage_v": c.peak_voltage,
                "current_a": c.peak_current, "motor_speed_rad_s": c.peak_motor_speed,
                "rod_bending_m": c.peak_rod_deflection}


def measure_cycle(cs: CoupledSystem, trajectory: CycleTrajectory,
                  window: float = DEFAULT_WINDOW_S, place_bound: float = math.inf
                  ) -> tuple[CycleCheck | None, SimulationResult | None]:
    """Simulate a cycle on the nonlinear model (RK4) and measure it at place and pick.

    Args:
        cs: the coupled system.
        trajectory: the six moves P0-P1-P2-P3-P2-P1-P0 with their dwells.
        window: the residual's measuring window after the servo's settling [s].
        place_bound: the whole cycle is simulated only when the residual at place is
            within this [m] (a search that needs both stops skips the rest).

    Returns:
        The figures and the whole cycle's simulation, or ``(None, None)`` when the
        residual at place exceeds ``place_bound``.
    """
    if len(trajectory.moves) != len(CORNERS):
        raise ConfigError(f"trajectory: a cycle has {len(CORNERS)} moves, not "
                          f"{len(trajectory.moves)}", key="trajectory")
    place = verify_move(cs, _Until(trajectory, trajectory.arrival(PLACE_MOVE)), window)[0]
    if not place.residual_vibration <= place_bound:
        return None, None
    pick, res = verify_move(cs, _Until(trajectory, trajectory.arrival(len(CORNERS) - 1)),
                            window)
    return CycleCheck(place, pick), res


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class CycleSegment:
    """One planned move of the cycle.

    Attributes:
        name: its corners, e.g. ``"P0-P1"``.
        begins_s: its start within the cycle [s].
        move: the planned move (its own rest-to-rest check and figures).
    """

    name: str
    begins_s: float
    move: PlannedMove

    @property
    def duration(self) -> float:
        """The move time [s]."""
        return self.move.duration


@dataclass(frozen=True)
class PlannedCycle:
    """A planned pick-and-place cycle, measured on the nonlinear model.

    Attributes:
        corners: P0 (pick), P1, P2, P3 (place), (4, 3) [m].
        segments: the six planned moves in order.
        dwell_place_s, dwell_pick_s: the rests at place and at pick [s].
        trajectory: the whole cycle.
        check: its measured figures.
        met: whether every measured figure of the cycle is within its limit (a move's
            own rest-to-rest check, its corner's, is ``segments[k].move.met``).
        limits: the cycle's limits (its residual bound holds at pick and place).
        rounds: plan-and-measure rounds of the whole cycle.
        seconds: wall time [s].
        history: the cycle time and measured figures of every round.
    """

    corners: np.ndarray
    segments: tuple[CycleSegment, ...]
    dwell_place_s: float
    dwell_pick_s: float
    trajectory: CycleTrajectory
    check: CycleCheck
    met: bool
    limits: MotionLimits
    rounds: int
    seconds: float
    history: list[dict[str, float]] = field(default_factory=list)

    @property
    def cycle_time(self) -> float:
        """The six move times and the two dwells [s]."""
        return self.trajectory.duration

    def measured(self) -> dict[str, float]:
        """The simulation's figures (:meth:`CycleCheck.measured`)."""
        return self.check.measured()

    def excess(self) -> dict[str, float]:
        """Each measured figure over its limit [-] (<= 1: within)."""
        measured = self.measured()
        out = {key: measured[key] / self.limits.residual_m for key in STOP_KEYS}
        out.update({key: measured[key] / self.limits.value(key) for key in LIMIT_KEYS
                    if math.isfinite(measured[key])})
        return out


# ------------------------------------------------------------------ planning
def check_dwell(name: str, value: Any) -> float:
    """A dwell [s] in ``[0, MAX_DWELL_S]``.

    Raises:
        ConfigError: naming the key, the value and the rule.
    """
    return in_range(name, value, 0.0, MAX_DWELL_S, unit="s")


def cycle_corners(cs: CoupledSystem, pick: Sequence[float] | None = None,
                  place: Sequence[float] | None = None, height: float = PICK_AND_PLACE_HEIGHT,
                  **kwargs: Any) -> np.ndarray:
    """P0..P3 (4, 3) [m] of the robot's standard cycle or of explicit pick and place.

    Those of :class:`~pinflex.motion.trajectories.PickAndPlace` (its scaling and
    refusals; ``kwargs`` are its ``width``, ``z0``, ``direction_deg``, ``margin``,
    ``scale``).
    """
    return PickAndPlace(cs.robot, height, pick=pick, place=place, **kwargs).corners.copy()


def plan_cycle(cs: CoupledSystem, limits: MotionLimits, pick: Sequence[float] | None = None,
               place: Sequence[float] | None = None, *, height: float = PICK_AND_PLACE_HEIGHT,
               dwell_place: float = 0.0, dwell_pick: float = 0.0,
               intervals: int = DEFAULT_INTERVALS, spread: float = DEFAULT_SPREAD,
               window: float = DEFAULT_WINDOW_S, solver: str = "highs",
               rounds: int = CYCLE_ROUNDS, **cycle: Any) -> PlannedCycle:
    """The least-time pick-and-place cycle within the limits, measured on the nonlinear model.

    Args:
        cs: the coupled system.
        limits: the drive limits and the residual bound [m] at pick and place (and at
            the corners of the rest-to-rest moves; module docstring).
        pick: P0 [m] (pick and place both or neither: neither is the robot's
            standard cycle, :class:`~pinflex.motion.trajectories.PickAndPlace`).
        place: P3 [m].
        height: the lift [m] (the standard cycle's is scaled with it).
        dwell_place: rest at place before the way back [s].
        dwell_pick: rest at pick after the cycle [s].
        intervals: jerk intervals of every move
            (:class:`~pinflex.motion.planning.MovePlanner`).
        spread: eigenvalue spread of every move's residual bound [-].
        window: the residual's measuring window [s].
        solver: the moves' linear-program solver.
        rounds: plan-and-measure rounds of the whole cycle (>= 1).
        **cycle: ``width``, ``z0``, ``direction_deg``, ``margin``, ``scale`` of the
            standard cycle.

    Raises:
        ConfigError, UnreachablePoseError: bad points, limits or arguments, or limits
            that leave a move impossible (one sentence each).
    """
    started = time.perf_counter()
    if not isinstance(limits, MotionLimits):
        raise ConfigError(f"limits = {limits!r}: must be MotionLimits", key="limits")
    whole_number("rounds", rounds, minimum=1)
    dwells = [0.0, 0.0, check_dwell("dwell_place", dwell_place), 0.0, 0.0,
              check_dwell("dwell_pick", dwell_pick)]
    corners = cycle_corners(cs, pick, place, height, **cycle)
    segment_limits = [limits] * len(CORNERS)
    plans: dict[tuple, PlannedMove] = {}
    history: list[dict[str, float]] = []
    result: PlannedCycle | None = None
    for round_ in range(1, rounds + 1):
        moves = []
        for k, (a, b) in enumerate(CORNERS):
            key = (tuple(corners[a]), tuple(corners[b]), segment_limits[k])
            if key not in plans:
                log.info("cycle round %d: planning P%d-P%d", round_, a, b)
                planner = MovePlanner(cs, corners[a], corners[b], segment_limits[k],
                                      intervals, spread, window, solver)
                plans[key] = planner.plan()
            moves.append(plans[key])
        trajectory = CycleTrajectory([m.trajectory for m in moves], dwells)
        check, res = measure_cycle(cs, trajectory, window)
        assert check is not None and res is not None
        segments = tuple(CycleSegment(f"P{a}-P{b}", float(trajectory.begins[k]), moves[k])
                         for k, (a, b) in enumerate(CORNERS))
        history.append({"cycle_time_s": trajectory.duration, **check.measured()})
        result = PlannedCycle(corners, segments, dwells[PLACE_MOVE], dwells[-1], trajectory,
                              check, False, limits, round_, time.perf_counter() - started,
                              history)
        excess = result.excess()
        log.info("cycle round %d: %.4g s, measured/limit %s", round_, result.cycle_time,
                 {k: round(v, 3) for k, v in excess.items()})
        if max(excess.values()) <= 1.0:
            return dataclasses.replace(result, met=True)
        tightened = _tightened(cs, limits, segment_limits, excess, trajectory, res)
        if tightened == segment_limits:
            break  # nothing to tighten: the moves are what their planners could do
        segment_limits = tightened
    assert result is not None
    return result


def _tightened(cs: CoupledSystem, limits: MotionLimits, segment_limits: list[MotionLimits],
               excess: dict[str, float], trajectory: CycleTrajectory,
               res: SimulationResult) -> list[MotionLimits]:
    """The moves' limits for the next round: cut where the cycle's simulation exceeded them.

    A stop's residual above the bound cuts the bound of the three moves into that
    stop; a peak above the cycle's limit tightens that limit of each move in whose
    span (the move and its dwell) it occurs.
    """
    out = list(segment_limits)
    for stop, moves in ((STOP_KEYS[0], range(PLACE_MOVE + 1)),
                        (STOP_KEYS[1], range(PLACE_MOVE + 1, len(CORNERS)))):
        ratio = excess[stop]
        if ratio > 1.0:
            for k in moves:
                cut = min(TIGHTEN_MARGIN / ratio, RESIDUAL_CUT)
                out[k] = dataclasses.replace(out[k], residual_m=out[k].residual_m * cut)
    ends = np.append(trajectory.begins[1:], np.inf)
    for k in range(len(CORNERS)):
        inside = (res.t >= trajectory.begins[k]) & (res.t < ends[k])
        current, voltage, speed, rod = drive_peaks(cs, res.y[inside])
        peaks = {"voltage_v": voltage, "current_a": current, "motor_speed_rad_s": speed,
                 "rod_bending_m": rod}
        for key, peak in peaks.items():
            ratio = peak / limits.value(key)
            if math.isfinite(ratio) and ratio > 1.0:
                value = out[k].value(key) * TIGHTEN_MARGIN / ratio
                out[k] = dataclasses.replace(out[k], **{key: value})
    return out


# ------------------------------------------------------------------ S-curve
def within_drive(measured: dict[str, float], limits: MotionLimits) -> bool:
    """Whether measured peaks keep the drive limits, the voltage below U_max (unclipped).

    A peak voltage within :data:`CLIP_RTOL` of U_max is the drive clipped there.
    """
    return (measured["voltage_v"] < (1.0 - CLIP_RTOL) * limits.voltage_v
            and all(not measured[key] > limits.value(key)
                    for key in ("current_a", "motor_speed_rad_s", "rod_bending_m")))


def scurve_cycle(corners: np.ndarray, motion_time: float, dwell_place: float = 0.0,
                 dwell_pick: float = 0.0) -> CycleTrajectory:
    """The S-curve cycle through the corners: ``PickAndPlace(law="scurve", blend=0)``'s moves.

    Each move's time is proportional to the square root of its length (the six
    moves then share one peak acceleration), the six summing to ``motion_time`` [s];
    the dwells as :func:`plan_cycle`'s.
    """
    corners = np.asarray(corners, dtype=float)
    root = np.array([math.sqrt(float(np.linalg.norm(corners[b] - corners[a])))
                     for a, b in CORNERS])
    times = motion_time * root / root.sum()
    moves = [PointToPoint(corners[a], corners[b], float(t), "scurve")
             for (a, b), t in zip(CORNERS, times, strict=True)]
    return CycleTrajectory(moves, [0.0, 0.0, dwell_place, 0.0, 0.0, dwell_pick])


def shortest_scurve_cycle(cs: CoupledSystem, corners: np.ndarray, residual_m: float,
                          t_min: float, t_max: float, *, dwell_place: float = 0.0,
                          dwell_pick: float = 0.0, window: float = DEFAULT_WINDOW_S,
                          scan: int = SCURVE_SCAN, rtol: float = TIME_RTOL,
                          limits: MotionLimits | None = None) -> dict[str, Any]:
    """The shortest S-curve cycle (:func:`scurve_cycle`) within ``residual_m`` at pick and place.

    Its six moves' time is searched over ``[t_min, t_max]`` [s] as
    :func:`~pinflex.motion.planning.shortest_scurve` searches a move's
    (:func:`~pinflex.motion.planning.least_passing_time`); the residuals are those
    of :func:`measure_cycle`. With ``limits`` the S-curve must also keep the drive's:
    current, motor speed and rod bending within theirs, and the voltage below U_max
    (the model's drive clips at U_max, so a peak there is a saturated drive).

    Returns:
        ``cycle_time_s`` (the moves and the dwells; NaN when no motion time up to
        ``t_max`` passes), ``segments_s`` (the six move times), the measured figures
        of :meth:`CycleCheck.measured`, and ``searched_up_to_s`` (motion time).
    """
    bound = float(residual_m)
    if not (math.isfinite(bound) and bound > 0.0):
        raise ConfigError(f"residual_m = {residual_m!r}: must be finite and > 0",
                          key="residual_m")

    def measure(motion_time: float) -> CycleCheck | None:
        traj = scurve_cycle(corners, motion_time, dwell_place, dwell_pick)
        return measure_cycle(cs, traj, window, place_bound=bound)[0]

    def passes(check: CycleCheck | None) -> bool:
        return (check is not None and check.pick.residual_vibration <= bound
                and (limits is None or within_drive(check.measured(), limits)))

    found = least_passing_time(measure, passes, t_min, t_max, scan, rtol)
    if found is None:
        nan = math.nan
        return {"cycle_time_s": nan, "segments_s": [nan] * len(CORNERS), "motion_time_s": nan,
                **dict.fromkeys((*STOP_KEYS, *LIMIT_KEYS), nan), "searched_up_to_s": t_max}
    motion_time, check = found
    assert check is not None
    traj = scurve_cycle(corners, motion_time, dwell_place, dwell_pick)
    return {"cycle_time_s": traj.duration, "segments_s": traj.move_times.tolist(),
            "motion_time_s": motion_time,
            **check.measured(), "searched_up_to_s": t_max}


__all__ = ["CLIP_RTOL", "CORNERS", "CYCLE_ROUNDS", "MAX_DWELL_S", "SCURVE_SPAN", "CycleCheck",
           "CycleSegment", "CycleTrajectory", "PlannedCycle", "check_dwell", "cycle_corners",
           "measure_cycle", "plan_cycle", "scurve_cycle", "shortest_scurve_cycle",
           "within_drive"]
