r"""End-effector motion laws: reference trajectories for simulations of any robot.

A :class:`Trajectory` has a ``duration`` [s] and ``sample(t)``, which gives the
end effector's position, velocity and acceleration [m, m/s, m/s^2] in the
world frame (the linear Delta's platform centre); before ``t = 0`` and after the
end it rests at its first and last pose. ``actuators(t, robot)`` maps it through
the robot's inverse kinematics to actuator positions, rates and accelerations
(``sliders(t, kinematics)``: the linear Delta's closed forms).

A straight move from ``p0`` by ``D`` in the time ``T`` is
``p(t) = p0 + D sigma(tau)``, ``tau = t / T``, with one of two laws
(both rest-to-rest, acceleration continuous):

* ``"quintic"`` (minimum jerk): ``sigma = 10 tau^3 - 15 tau^4 + 6 tau^5``;
  peaks ``|v| = 15/8 |D|/T``, ``|a| = 10/sqrt(3) |D|/T^2``, ``|j| = 60 |D|/T^3``.
* ``"scurve"``: the 7-segment double-S of constant jerk pieces (Biagiotti &
  Melchiorri, *Trajectory Planning for Automatic Machines and Robots*, 2008,
  sec. 3.4) with its bounds chosen from the duration: acceleration phase
  ``Ta = alpha T``, jerk phases ``Tj = beta Ta`` (:data:`SCURVE_ACCEL_FRACTION`,
  :data:`SCURVE_JERK_FRACTION`), hence ``v_max = |D| / ((1 - alpha) T)``,
  ``a_max = v_max / (Ta - Tj)``, ``j_max = a_max / Tj``.

Trajectories given a robot are checked against its workspace at construction
(:func:`check_workspace`), densely in time: the linear Delta (its robot file or
the robot) by its rod-height rule, any other robot by its own reach (its
``actuator_motion`` refusing a position, :mod:`pinflex.motion.reach`).
"""

from __future__ import annotations

import inspect
import logging
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np

from pinflex._checks import finite, non_negative, positive, whole_number
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.motion.reach import check_reach, largest_scale
from pinflex.params import SINGULAR_HEIGHT, DeltaParameters

if TYPE_CHECKING:
    from pinflex.flexible.robot import Robot

logger = logging.getLogger(__name__)

SCURVE_ACCEL_FRACTION = 0.4
"""alpha = Ta / T of the S-curve: 40 % accelerating, 20 % cruising, 40 % braking."""

SCURVE_JERK_FRACTION = 0.25
"""beta = Tj / Ta of the S-curve. With alpha = 0.4 the peaks are 1.667 |D|/T,
5.556 |D|/T^2 and 55.56 |D|/T^3: acceleration and jerk just below the quintic's."""

CHECK_SAMPLES = 2001
"""Samples per trajectory (per cycle) of the construction-time workspace check."""

MARGIN_SLACK_M = 1e-12
"""Rounding allowed below a required rod height [m]: a path scaled to touch the
margin exactly must pass its own check."""

PICK_AND_PLACE_HEIGHT = 0.025
"""Lift of the standard pick-and-place cycle [m] (25/305/25 mm)."""

PICK_AND_PLACE_WIDTH = 0.305
"""Horizontal travel of the standard pick-and-place cycle [m]."""

PERIMETER_SAMPLES = 16
"""Samples per side of the pick-and-place rectangle when a robot's reach scales it."""

Vectors = tuple[np.ndarray, np.ndarray, np.ndarray]

class _InverseRates(Protocol):
    """Closed-form inverse kinematics with rates (the linear Delta's ``DeltaKinematics``)."""

    def inverse_rates(self, pose: np.ndarray, vel: np.ndarray, acc: np.ndarray) -> Vectors:
        """Actuator positions, rates and accelerations at one pose."""


# --------------------------------------------------------------------- laws
@dataclass(frozen=True)
class _Law:
    """A rest-to-rest shape sigma(tau) on [0, 1] and its peak derivatives."""

    shape: Callable[[np.ndarray], Vectors]
    peak_velocity: float
    peak_acceleration: float
    peak_jerk: float


def _quintic(tau: np.ndarray) -> Vectors:
    sigma = tau**3 * (10.0 - 15.0 * tau + 6.0 * tau**2)
    dsigma = 30.0 * tau**2 * (1.0 - tau) ** 2
    ddsigma = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
    return sigma, dsigma, ddsigma


def _scurve_bounds() -> tuple[float, float, float, float, float]:
    """Ta, Tj, v_max, a_max, j_max of the unit S-curve (D = 1, T = 1)."""
    ta = SCURVE_ACCEL_FRACTION
    tj = SCURVE_JERK_FRACTION * ta
    vmax = 1.0 / (1.0 - ta)
    amax = vmax / (ta - tj)
    return ta, tj, vmax, amax, amax / tj


def _scurve_accelerating(u: np.ndarray) -> Vectors:
    """Position, velocity and acceleration of the unit S-curve for u in [0, Ta]."""
    ta, tj, vmax, amax, jmax = _scurve_bounds()
    w = ta - u
    rising, falling = u < tj, u > ta - tj
    q = np.where(
        rising,
        jmax * u**3 / 6.0,
        np.where(
            falling,
            vmax * ta / 2.0 - vmax * w + jmax * w**3 / 6.0,
            amax * (3.0 * u**2 - 3.0 * tj * u + tj**2) / 6.0,
        ),
    )
    v = np.where(
        rising, jmax * u**2 / 2.0, np.where(falling, vmax - jmax * w**2 / 2.0, amax * (u - tj / 2))
    )
    a = np.where(rising, jmax * u, np.where(falling, jmax * w, amax))
    return q, v, a


def _scurve(tau: np.ndarray) -> Vectors:
    ta, _, vmax, _, _ = _scurve_bounds()
    q1, v1, a1 = _scurve_accelerating(np.clip(tau, 0.0, ta))
    q3, v3, a3 = _scurve_accelerating(np.clip(1.0 - tau, 0.0, ta))
    accel, brake = tau <= ta, tau >= 1.0 - ta
    q = np.where(accel, q1, np.where(brake, 1.0 - q3, vmax * (tau - ta / 2.0)))
    v = np.where(accel, v1, np.where(brake, v3, vmax))
    a = np.where(accel, a1, np.where(brake, -a3, 0.0))
    return q, v, a


_LAWS: dict[str, _Law] = {
    "quintic": _Law(_quintic, 15.0 / 8.0, 10.0 / math.sqrt(3.0), 60.0),
    "scurve": _Law(_scurve, *_scurve_bounds()[2:]),
}


def _law(name: str) -> _Law:
    if name not in _LAWS:
        raise ConfigError(f"law = {name!r}: must be one of {', '.join(map(repr, _LAWS))}")
    return _LAWS[name]


# ------------------------------------------------------------------- base
class Trajectory(ABC):
    """A platform reference: pose, velocity and acceleration as functions of time.

    Subclasses define :attr:`duration` and :meth:`_evaluate`; the trajectory
    rests at its first pose for ``t < 0`` and at its last for ``t > duration``.
    """

    @property
    @abstractmethod
    def duration(self) -> float:
        """Time from the start to the end of the motion [s]."""

    @property
    def breakpoints(self) -> np.ndarray:
        """Times where one piece of the motion joins the next [s] (may be empty)."""
        return np.array([0.0, self.duration])

    @abstractmethod
    def _evaluate(self, t: np.ndarray) -> Vectors:
        """Pose, velocity, acceleration, each (n, 3), at the finite times ``t`` (n,) [s]."""

    def sample(self, t: float | Sequence[float] | np.ndarray) -> Vectors:
        """Platform position, velocity and acceleration [m, m/s, m/s^2] at ``t`` [s].

        Each is shape (3,) for a scalar ``t`` and (n, 3) for n times.

        Raises:
            ConfigError: ``t`` is not finite or has more than one dimension.
        """
        times = np.asarray(t, dtype=float)
        if times.ndim > 1 or not np.all(np.isfinite(times)):
            raise ConfigError(f"t must be a finite time or a 1-D array of them [s], got {t!r}")
        flat = np.atleast_1d(times)
        pose, vel, acc = self._evaluate(flat)
        resting = (flat < 0.0) | (flat > self.duration)
        vel[resting] = 0.0
        acc[resting] = 0.0
        if times.ndim == 0:
            return pose[0], vel[0], acc[0]
        return pose, vel, acc

    def sliders(
        self, t: float | Sequence[float] | np.ndarray, kinematics: _InverseRates
    ) -> Vectors:
        """Slider positions, velocities, accelerations [m, m/s, m/s^2] at ``t`` [s].

        Computed with :meth:`DeltaKinematics.inverse_rates`; shapes as :meth:`sample`.

        Raises:
            UnreachablePoseError: a sampled pose is outside ``kinematics``' workspace.
        """
        pose, vel, acc = self.sample(t)
        if pose.ndim == 1:
            return kinematics.inverse_rates(pose, vel, acc)
        if len(pose) == 0:
            return pose, vel, acc
        rates = [kinematics.inverse_rates(p, v, a) for p, v, a in zip(pose, vel, acc, strict=True)]
        s, sd, sdd = (np.array(x).reshape(-1, 3) for x in zip(*rates, strict=True))
        return s, sd, sdd

    def actuators(self, t: float | Sequence[float] | np.ndarray, robot: Robot) -> Vectors:
        """Actuator positions, rates, accelerations [m or rad, per s, per s^2] at ``t`` [s].

        Computed with the robot's ``actuator_motion``; each (n_actuators,) for a
        scalar ``t`` and (n, n_actuators) for n times.

        Raises:
            UnreachablePoseError: a sampled pose is outside the robot's workspace.
        """
        pose, vel, acc = self.sample(t)
        out = robot.actuator_motion(*(np.reshape(a, (-1, 3)) for a in (pose, vel, acc)))
        if np.ndim(pose) == 1:
            return out[0][0], out[1][0], out[2][0]
        return out


# ------------------------------------------------------------ workspace check
def as_workspace(workspace: Any) -> DeltaParameters | Robot:
    """What a trajectory is checked against: a linear Delta's robot file, or a robot.

    A robot (anything with ``actuator_motion``) and a linear Delta's robot file are
    taken as they are; the robot-file object of another kind becomes its robot
    (:func:`pinflex.flexible.robot.robot_of`).
    """
    if isinstance(workspace, DeltaParameters) or hasattr(workspace, "actuator_motion"):
        return workspace
    from pinflex.flexible.robot import robot_of

    return robot_of(workspace)


def rod_rule(workspace: Any) -> DeltaParameters | None:
    """The linear Delta's robot file behind ``workspace`` (itself, or a robot's), else None."""
    if isinstance(workspace, DeltaParameters):
        return workspace
    params = getattr(workspace, "params", None)
    return params if isinstance(params, DeltaParameters) else None


def check_workspace(
    trajectory: Trajectory,
    params: DeltaParameters | Robot,
    *,
    min_rod_height: float = 0.0,
    samples: int = CHECK_SAMPLES,
) -> float | None:
    """Check a trajectory against the workspace, densely; the smallest rod height [m].

    The pose is sampled at ``samples`` equally spaced times over the duration,
    at every breakpoint and at rest before the start. On a linear Delta (its
    robot file or the robot) a chain fails when its rods cannot reach (the rule
    of :class:`~pinflex.delta.kinematics.DeltaKinematics`) or their vertical
    extent ``s_i - p_z`` drops below ``min_rod_height`` [m]. Any other robot
    fails where its own kinematics refuses a sample
    (:func:`pinflex.motion.reach.check_reach`).

    Returns:
        The smallest vertical rod extent over all samples and chains [m] (a
        linear Delta), else None.

    Raises:
        ConfigError: ``samples < 2``, or ``min_rod_height`` for a robot without rods' rule.
        UnreachablePoseError: at the first failing time, naming the time, the
            pose and the chain (``chain`` attribute).
    """
    if samples < 2:
        raise ConfigError(f"samples = {samples!r}: must be at least 2")
    times = np.unique(
        np.concatenate(
            ([-1.0], np.linspace(0.0, trajectory.duration, samples), trajectory.breakpoints)
        )
    )
    poses = trajectory.sample(times)[0]
    params = as_workspace(params)
    rule = rod_rule(params)
    if rule is None:
        if min_rod_height != 0.0:
            raise ConfigError(
                f"min_rod_height = {min_rod_height!r}: only a linear Delta has the rod-height "
                "rule; other robots are checked by their own reach", key="min_rod_height",
            )  # fmt: skip
        check_reach(params, times, poses, type(trajectory).__name__)  # type: ignore[arg-type]
        return None
    return _check_rods(trajectory, rule, times, poses, min_rod_height)


def _check_rods(
    trajectory: Trajectory,
    params: DeltaParameters,
    times: np.ndarray,
    poses: np.ndarray,
    min_rod_height: float,
) -> float:
    """The linear Delta's rule of :func:`check_workspace`: the smallest rod height [m]."""
    g = params.geometry
    offsets = (g.platform_radius - g.base_radius) * params.radial_units[:, :2]
    horiz = poses[:, None, :2] + offsets[None, :, :]
    rad = g.rod_length**2 - np.sum(horiz**2, axis=2)
    unreachable = rad <= SINGULAR_HEIGHT**2
    heights = np.sqrt(np.maximum(rad, 0.0))
    failing = unreachable | (heights < min_rod_height - MARGIN_SLACK_M)
    if not failing.any():
        return float(heights.min())
    k, i = np.argwhere(failing)[0]
    when = "before the start (t < 0)" if times[k] < 0.0 else f"at t = {times[k]:.6g} s"
    pose = "(" + ", ".join(f"{x:.6g}" for x in poses[k]) + ")"
    if unreachable[k, i]:
        why = (
            f"the rods of chain {i + 1} cannot reach (horizontal distance "
            f"{math.hypot(*horiz[k, i]):.6g} m, rod length {g.rod_length:.6g} m)"
        )
    else:
        why = (
            f"the rods of chain {i + 1} stand only {heights[k, i]:.6g} m high, "
            f"below the required {min_rod_height:.6g} m"
        )
    raise UnreachablePoseError(
        f"{type(trajectory).__name__} leaves the workspace {when}: pose {pose} m, {why}",
        chain=int(i) + 1,
    )


# ------------------------------------------------------------------- step
class Step(Trajectory):
    """A position step from ``start`` to ``target`` [m] at the time ``at`` [s].

    The reference step of servo-loop tests: the pose is ``start`` for ``t < at``
    and ``target`` from ``at`` on; velocity and acceleration are zero (the
    jump is not differentiated). Its duration is ``at``. With ``params`` (a
    linear Delta's robot file or any robot) both poses are checked against the
    workspace.
    """

    def __init__(
        self,
        start: Sequence[float] | np.ndarray,
        target: Sequence[float] | np.ndarray,
        at: float = 0.0,
        *,
        params: DeltaParameters | Robot | None = None,
    ) -> None:
        self.start = _point(start, "start")
        self.target = _point(target, "target")
        self.at = non_negative("at", at)
        if params is not None:
            check_workspace(self, params)

    @property
    def duration(self) -> float:
        """The step time ``at`` [s]."""
        return self.at

    def _evaluate(self, t: np.ndarray) -> Vectors:
        pose = np.where((t >= self.at)[:, None], self.target, self.start)
        return pose, np.zeros_like(pose), np.zeros_like(pose)


# ------------------------------------------------------------ move sequences
class _Moves(Trajectory):
    """A superposition of straight rest-to-rest moves in ``cycle_time``, repeated ``cycles`` times.

    ``p(t) = origin + sum_k D_k sigma((t - t_k) / T_k)`` with ``sigma`` held at 0
    before and 1 after each move; every term has zero velocity and acceleration
    at its ends, so the sum has continuous acceleration wherever moves join or
    overlap.
    """

    def __init__(
        self,
        origin: np.ndarray,
        deltas: np.ndarray,
        starts: np.ndarray,
        durations: np.ndarray,
        law: _Law,
        cycle_time: float,
        cycles: int = 1,
    ) -> None:
        self._origin = origin
        self._deltas = deltas
        self._starts = starts
        self._durations = durations
        self._law = law
        self._cycle_time = cycle_time
        self._cycles = cycles

    @property
    def duration(self) -> float:
        """Total time of all cycles [s]."""
        return self._cycles * self._cycle_time

    @property
    def breakpoints(self) -> np.ndarray:
        """Start and end times of every move of every cycle [s]."""
        one = np.unique(np.concatenate((self._starts, self._starts + self._durations)))
        return np.unique((np.arange(self._cycles)[:, None] * self._cycle_time + one).ravel())

    def _evaluate(self, t: np.ndarray) -> Vectors:
        tc = np.clip(t, 0.0, self.duration)
        local = np.where(tc >= self.duration, self._cycle_time, np.mod(tc, self._cycle_time))
        tau = np.clip((local[:, None] - self._starts) / self._durations, 0.0, 1.0)
        sigma, dsigma, ddsigma = self._law.shape(tau)
        pose = self._origin + sigma @ self._deltas
        vel = (dsigma / self._durations) @ self._deltas
        acc = (ddsigma / self._durations**2) @ self._deltas
        return pose, vel, acc


class PointToPoint(_Moves):
    """A straight rest-to-rest move from ``start`` to ``target`` [m] in ``duration`` [s].

    ``law`` is ``"quintic"`` (minimum jerk) or ``"scurve"`` (7-segment double S);
    see the module docstring for the formulas. Velocity and acceleration are
    zero at both ends. With ``params`` (a linear Delta's robot file or any robot)
    the path is checked against the workspace.

    Raises:
        ConfigError: bad poses, duration or law.
        UnreachablePoseError: with ``params``, the move leaves the workspace.
    """

    def __init__(
        self,
        start: Sequence[float] | np.ndarray,
        target: Sequence[float] | np.ndarray,
        duration: float,
        law: str = "quintic",
        *,
        params: DeltaParameters | Robot | None = None,
    ) -> None:
        self.start = _point(start, "start")
        self.target = _point(target, "target")
        self.law = law
        super().__init__(
            self.start,
            (self.target - self.start)[None, :],
            np.zeros(1),
            np.array([positive("duration", duration)]),
            _law(law),
            float(duration),
        )
        if params is not None:
            check_workspace(self, params)

    @property
    def peak_velocity(self) -> float:
        """Largest speed along the move [m/s]."""
        return self._law.peak_velocity * self._distance / self._cycle_time

    @property
    def peak_acceleration(self) -> float:
        """Largest acceleration magnitude along the move [m/s^2]."""
        return self._law.peak_acceleration * self._distance / self._cycle_time**2

    @property
    def peak_jerk(self) -> float:
        """Largest jerk magnitude along the move [m/s^3]."""
        return self._law.peak_jerk * self._distance / self._cycle_time**3

    @property
    def _distance(self) -> float:
        return float(np.linalg.norm(self.target - self.start))


class PickAndPlace(_Moves):
    r"""The standard 25/305/25 mm pick-and-place cycle, scaled into the workspace, on any robot.

    Path, in the vertical plane through the cycle's centre ``c`` along the
    horizontal unit vector ``e = (cos direction, sin direction, 0)``, at scale
    ``k``, with ``W = k width`` and ``H = k height``: pick point
    ``P0 = c - (W/2) e``, ``P1 = P0 + H e_z``, ``P2 = P1 + W e``,
    place point ``P3 = P2 - H e_z``. One cycle is the six moves
    P0-P1-P2-P3-P2-P1-P0 (up, across, down, and back), each a rest-to-rest
    ``law`` move whose duration is proportional to the square root of its length,
    so that all six have the same peak acceleration; ``cycle_time`` [s] is one
    round trip, repeated ``cycles`` times.

    With ``blend = 0`` the end effector stops at each corner and follows the
    polyline exactly. ``0 < blend < 1`` starts each move at a corner (P1, P2)
    ``blend`` times the shorter move's duration before the previous one ends,
    rounding the corner inside the rectangle P0-P2 (pick and place are still
    reached at rest); the acceleration stays continuous either way.

    ``pick`` and ``place`` [m] give P0 and P3 explicitly (then ``P1 = P0 + H e_z``,
    ``P2 = P3 + H e_z``, ``k = 1``, and ``width``, ``direction_deg`` and ``z0`` are
    not used): the cycle of any robot. Without them the cycle is a robot's
    standard one:

    * **Linear Delta** (its robot file or the robot): ``c = (0, 0, z0)`` with
      ``z0 = 0`` by default. ``scale = None`` takes the largest ``k <= 1`` for which
      both ends of the line keep every chain's rods at least ``margin`` [m] high:
      the rails have no length limit, so the workspace does not depend on ``z``,
      and its horizontal section (an intersection of discs) is convex, so the
      rectangle fits when the ends of its line do. For rails at 90/210/330 deg
      the default direction (along x) is the best centred line; the reference
      robot gets ``k = 0.379186`` (115.7 mm across, 9.48 mm up; 0.341 along y),
      with peaks 1.36 m/s and 26.4 m/s^2 at the default 0.5 s cycle.
    * **A robot whose robot file gives a cycle centre** (``pick_and_place_centre``:
      the rotary Delta's home pose, ``z0`` replacing its height): ``scale = None``
      takes the largest ``k <= 1`` for which the robot's own kinematics reaches
      the cycle's rectangle grown by the clearance ``margin`` [m] on every side;
      the rotary Delta of the spec takes the full cycle, ``k = 1``.
    * **Any other robot** (a ``[robot] urdf`` one) has no standard cycle: give
      ``pick`` and ``place``.

    Attributes:
        scale: the scale factor k [-].
        height: scaled lift H [m].
        width: horizontal travel W [m] (explicit points: ``|P3 - P0|``).
        corners: P0 (pick), P1, P2, P3 (place), shape (4, 3) [m].
        min_rod_height: smallest vertical rod extent along the path [m] (a
            linear Delta; None for other robots).

    Raises:
        ConfigError: bad sizes, times, law, blend or points, only one of pick and
            place, no cycle points for a robot without a standard cycle, or an
            unreachable ``margin``.
        UnreachablePoseError: an explicit ``scale`` or explicit points leave the
            workspace.
    """

    def __init__(
        self,
        params: DeltaParameters | Robot,
        height: float = PICK_AND_PLACE_HEIGHT,
        width: float = PICK_AND_PLACE_WIDTH,
        z0: float | None = None,
        cycle_time: float = 0.5,
        *,
        cycles: int = 1,
        law: str = "quintic",
        blend: float = 0.0,
        direction_deg: float = 0.0,
        margin: float = 0.02,
        scale: float | None = None,
        pick: Sequence[float] | np.ndarray | None = None,
        place: Sequence[float] | np.ndarray | None = None,
    ) -> None:
        height, width = positive("height", height), positive("width", width)
        cycle_time = positive("cycle_time", cycle_time)
        direction_deg = finite("direction_deg", direction_deg)
        if z0 is not None:
            z0 = finite("z0", z0)
        margin = positive("margin", margin)
        whole_number("cycles", cycles, minimum=1)
        if not 0.0 <= blend < 1.0:
            raise ConfigError(f"blend = {blend!r}: must lie in [0, 1)")
        params = as_workspace(params)
        rule = rod_rule(params)
        up_unit = np.array([0.0, 0.0, 1.0])
        if pick is not None or place is not None:
            p0, across, e = self._explicit(pick, place, scale)
            scale, z = 1.0, float(p0[2])
            self.width = float(np.linalg.norm(across))
        else:
            phi = math.radians(direction_deg)
            e = np.array([math.cos(phi), math.sin(phi), 0.0])
            centre = self._centre(params, rule, z0)
            if scale is None and rule is not None:
                scale = min(1.0, 2.0 * _line_half_reach(rule, e, margin) / width)
            elif scale is None:
                scale = _robot_scale(params, centre, e, width, height, margin)  # type: ignore[arg-type]
            else:
                scale = positive("scale", scale)
            self.width = scale * width
            across = self.width * e
            p0 = centre - across / 2.0
            z = float(centre[2])
        self.scale = scale
        self.height = scale * height
        self.z0, self.direction, self.law, self.blend = z, e, law, blend
        up = self.height * up_unit
        self.corners = np.array([p0, p0 + up, p0 + up + across, p0 + across])
        deltas = np.array([up, across, -up, up, -across, -up])
        corner = np.array([True, True, False, True, True])  # joint k -> k+1 turns a corner
        root = np.sqrt(np.linalg.norm(deltas, axis=1))
        overlap = blend * np.minimum(root[:-1], root[1:]) * corner
        unit = cycle_time / (root.sum() - overlap.sum())
        durations = unit * root
        starts = np.concatenate(([0.0], np.cumsum(durations[:-1] - unit * overlap)))
        durations[-1] = cycle_time - starts[-1]  # end exactly at the cycle time
        super().__init__(p0, deltas, starts, durations, _law(law), cycle_time, cycles)
        self.min_rod_height = check_workspace(
            self, params, min_rod_height=margin if rule is not None else 0.0
        )
        logger.info(
            "pick-and-place scaled by %.6g: %.6g m across, %.6g m up",
            scale,
            self.width,
            self.height,
        )

    @staticmethod
    def _explicit(pick: Any, place: Any, scale: float | None) -> tuple[np.ndarray, np.ndarray,
                                                                      np.ndarray]:
        """P0, the move P0 -> P3 and its horizontal direction, from explicit points."""
        for name, value in (("pick", pick), ("place", place)):
            if value is None:
                raise ConfigError(
                    f"{name} is missing: explicit cycle points need both pick and place [m]",
                    key=name,
                )
        if scale is not None:
            raise ConfigError(
                f"scale = {scale!r}: explicit pick and place points are not scaled", key="scale"
            )
        p0, p3 = _point(pick, "pick"), _point(place, "place")
        across = p3 - p0
        horizontal = math.hypot(across[0], across[1])
        if horizontal == 0.0:
            raise ConfigError(
                f"place = {p3.tolist()!r}: must lie horizontally apart from pick = "
                f"{p0.tolist()!r}", key="place",
            )  # fmt: skip
        return p0, across, np.array([across[0], across[1], 0.0]) / horizontal

    @staticmethod
    def _centre(params: Any, rule: DeltaParameters | None, z0: float | None) -> np.ndarray:
        """The centre of a robot's standard cycle [m] (``z0`` replacing its height)."""
        if rule is not None:
            return np.array([0.0, 0.0, 0.0 if z0 is None else z0])
        given = getattr(getattr(params, "params", None), "pick_and_place_centre", None)
        if given is None:
            raise ConfigError(
                "pick_and_place: this robot has no standard cycle of its own (a [robot] urdf "
                "robot): give its cycle points pick and place [m]", key="pick",
            )  # fmt: skip
        centre = np.array(given, dtype=float)
        if z0 is not None:
            centre[2] = z0
        return centre

    @property
    def cycle_time(self) -> float:
        """Duration of one round trip [s]."""
        return self._cycle_time

    @property
    def cycles(self) -> int:
        """Number of round trips."""
        return self._cycles


def _robot_scale(robot: Robot, centre: np.ndarray, e: np.ndarray, width: float,
                 height: float, margin: float) -> float:
    """The largest scale <= 1 whose cycle rectangle, grown by ``margin`` [m], the robot reaches.

    The rectangle spans ``+-(k width / 2 + margin)`` along ``e`` and
    ``[-margin, k height + margin]`` in z about ``centre``; its sides are sampled
    :data:`PERIMETER_SAMPLES` times each.
    """
    s = np.linspace(0.0, 1.0, PERIMETER_SAMPLES, endpoint=False)[:, None]
    ez = np.array([0.0, 0.0, 1.0])

    def perimeter(k: float) -> np.ndarray:
        half = 0.5 * k * width + margin
        low, high = centre - margin * ez, centre + (k * height + margin) * ez
        a, b, c, d = low - half * e, low + half * e, high + half * e, high - half * e
        return np.concatenate([p + s * (q - p) for p, q in ((a, b), (b, c), (c, d), (d, a))])

    return largest_scale(robot, perimeter, "margin", margin)


def _line_half_reach(params: DeltaParameters, e: np.ndarray, margin: float) -> float:
    r"""Largest ``c`` such that ``+-c e`` keeps every chain's rods ``margin`` [m] high.

    Chain ``i`` keeps them when ``|c e + (r - R) u_i|^2 <= L^2 - margin^2``; with
    ``q = R - r`` and ``a_i = e.u_i`` the bound is
    ``c <= q a_i + sqrt(L^2 - margin^2 - q^2 (1 - a_i^2))`` for ``+e`` and the same
    with ``-a_i`` for ``-e``.
    """
    g = params.geometry
    q = g.base_radius - g.platform_radius
    reach2 = g.rod_length**2 - margin**2
    if not q**2 < reach2:
        raise ConfigError(
            f"margin = {margin!r}: even at the workspace centre the rods stand only "
            f"{params.home_slider_height:.6g} m high",
            key="margin",
        )
    a = params.radial_units[:, :2] @ e[:2]
    root = np.sqrt(reach2 - q**2 * (1.0 - a**2))
    return float(min(np.min(q * a + root), np.min(-q * a + root)))


# ------------------------------------------------------------------ factory
_FACTORIES: dict[str, Callable[..., Trajectory]] = {
    "pick_and_place": PickAndPlace,
    "point_to_point": PointToPoint,
    "step": Step,
}


def by_name(
    name: str, params: DeltaParameters | Robot | None, **kwargs: Any
) -> Trajectory:
    """Build the trajectory called ``name``, checked against ``params``' workspace.

    ``name`` is ``"step"``, ``"point_to_point"`` or ``"pick_and_place"`` (``-``
    may stand for ``_``); ``kwargs`` are the class's arguments.

    Raises:
        ConfigError: unknown name (the message lists the valid ones) or arguments.
        UnreachablePoseError: the trajectory leaves the workspace.
    """
    key = name.replace("-", "_") if isinstance(name, str) else name
    if key not in _FACTORIES:
        raise ConfigError(
            f"unknown trajectory {name!r}; valid: {', '.join(sorted(_FACTORIES))}", key=name
        )
    cls = _FACTORIES[key]
    signature = inspect.signature(cls)
    try:
        if key == "pick_and_place":
            signature.bind(params, **kwargs)
        else:
            signature.bind(**kwargs, params=params)
    except TypeError as exc:
        accepted = [p for p in signature.parameters if p != "params"]
        raise ConfigError(
            f"trajectory {key!r}: {exc}; it takes {', '.join(accepted)}", key=key
        ) from None
    if key == "pick_and_place":
        return cls(params, **kwargs)
    return cls(**kwargs, params=params)


DEFAULT_TRAJECTORY_ARGUMENTS = {
    "step": {"start": (0.0, 0.0, 0.0), "target": (0.0, 0.0, 0.001), "at": 0.001},
    "point_to_point": {"start": (0.0, 0.0, 0.0), "target": (0.02, 0.0, 0.02), "duration": 0.2},
}
"""Arguments of the named trajectories, for those not given; poses relative to the robot's
home pose (the linear Delta's is the origin). The step comes 1 ms after the start, so that
a simulation starts at rest at ``start`` and then moves."""


def trajectory_by_name(
    name: str, params: DeltaParameters | Robot, **kwargs: Any
) -> Trajectory:
    """A named trajectory (``step``, ``point_to_point``, ``pick_and_place``), with defaults.

    By default ``step`` is a 1 mm rise of z at 1 ms and ``point_to_point`` a 0.2 s quintic
    move by (20, 0, 20) mm, both from the home pose (a linear Delta: the origin; another
    robot: its ``home_pose``); ``pick_and_place`` has its own defaults. Arguments given
    replace only those defaults (a file with ``target`` alone keeps the default ``start``).
    """
    key = name.replace("-", "_") if isinstance(name, str) else name
    defaults = DEFAULT_TRAJECTORY_ARGUMENTS.get(key, {})
    if defaults and rod_rule(params) is None:
        params = as_workspace(params)
        home = np.asarray(params.home_pose, dtype=float)  # type: ignore[union-attr]
        defaults = {k: tuple(home + v) if k in ("start", "target") else v
                    for k, v in defaults.items()}
    return by_name(name, params, **{**defaults, **kwargs})


# --------------------------------------------------------------- validation
def _point(value: Any, name: str) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        arr = np.empty(0)
    if arr.shape != (3,) or not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} = {value!r}: expected three finite numbers [m]", key=name)
    return arr


__all__ = [
    "CHECK_SAMPLES",
    "DEFAULT_TRAJECTORY_ARGUMENTS",
    "PICK_AND_PLACE_HEIGHT",
    "PICK_AND_PLACE_WIDTH",
    "SCURVE_ACCEL_FRACTION",
    "SCURVE_JERK_FRACTION",
    "PickAndPlace",
    "PointToPoint",
    "Step",
    "Trajectory",
    "as_workspace",
    "by_name",
    "check_workspace",
    "rod_rule",
    "trajectory_by_name",
]
