r"""Vibration-bounded minimum-time point-to-point moves (CasADi), checked on the robot.

**The move** (:class:`PlannedTrajectory`) is a synchronous point-to-point move in
actuator space: every actuator travels ``s(t) = s_0 + (s_1 - s_0) sigma(t)``
with one path parameter whose jerk is piecewise constant on ``N`` equal
intervals of ``h = T / N`` (``sigma(0) = 0``, ``sigma(T) = 1``, ``sigma' =
sigma'' = 0`` at both ends), the end effector following by the forward
kinematics (Newton on the robot's own inverse kinematics, to 1e-12 m). The end
effector leaves the chord between the two poses by a little (reported as
``path_deviation_m``); in exchange the chain commands that the servo receives
(:func:`~pinflex.coupled.simulate.reference_function` of this trajectory, what
:func:`~pinflex.motion.shaping.verify_move` feeds the nonlinear model) are
*exactly* ``u_held + K_0 sigma + K_1 sigma'``, constant ``K_0``, ``K_1``: the
command map that a straight Cartesian move would bend is linear here, with no
approximation (tested to rounding).

**The model the optimiser uses, and why.** The coupled linear model
(:func:`~pinflex.coupled.linearization.coupled_linear_model`) at
:data:`PATH_POSES` poses along the path (start, middle, end), each in its own
modal coordinates, each driven by the same exact commands; for the residual
vibration every one of them also with its oscillatory eigenvalues scaled by
``1 - spread``, ``1`` and ``1 + spread`` (:data:`DEFAULT_SPREAD`). The plan must
leave every one of these models below the residual bound, as a robust input
shaper must hold over a frequency band: it cannot rely on the exact
cancellation of one model's modes, which the pose-dependence of the modes and
the model's error break (a prototype planned on the start pose's model alone,
with the commands of a straight move linearized there, left 59 um against a 2 um
bound on the nonlinear robot). Why not the nonlinear model in the optimiser:
each of the ~10 fixed-time solves would become a nonconvex NLP over the
~70-state trajectory, with thousands of variables instead of ``N``, well over
the 30 s budget; with linear models and exact linear commands every fixed-time
problem is a linear program in the ``N`` jerks (below), which CasADi's conic
interface solves with HiGHS in a fraction of a second (IPOPT through the same
interface, :data:`~pinflex.motion.plan_defaults.SOLVERS`, finds the same optimum,
about 15x slower on the printer's problems). What the linear models still miss
(the inertia and Coriolis forces of the real motion, the modes between the
sampled poses) is measured, not assumed: every plan is simulated on the
nonlinear coupled model (compiled RK4, :func:`~pinflex.motion.shaping.verify_move`),
and while a measured peak or the measured residual exceeds its limit, the
planner tightens that limit in the optimiser (:data:`TIGHTEN_MARGIN`,
:data:`RESIDUAL_CUT`) and plans again, at most :data:`MAX_ROUNDS` rounds. The
first round plans to :data:`PLAN_MARGIN` of the actuator limits. The figures a
:class:`PlannedMove` reports are the measured ones.

**The fixed-time problem.** In each model's modal coordinates, with the
integrator chain of ``sigma``, the motion is discretized exactly (the jerk held
on each interval; closed forms in ``phi_k`` functions), so every output of every
path model at every knot and interval midpoint -- armature voltages, currents,
motor speeds, rod midspan bending, and ``sigma`` itself, kept in ``[0, 1]`` -- is
affine in the jerks; each mode's amplitude at ``T`` about the final
equilibrium, ``a_k = xi_k(T) + f0_k / lambda_k``, is linear in them once the move
ends at rest: ``a_k = -alpha_k int_0^T e^{lambda_k (T - t)} j(t) dt`` with
``alpha_k = -(f0_k / lambda_k + f1_k) / lambda_k^2`` (:func:`_final_amplitudes`;
the jerks are corrected onto the end at rest exactly). This form is the
well-conditioned one: in ``xi_k(T) + f0_k / lambda_k`` every jerk's coefficient
and the offset are of the size of the whole move (on the rotary Delta's 305 mm
move 1e5 times the 2 um bound) and cancel to the bound, where here an early
jerk's coefficient is what of its effect has not decayed by ``T``. The residual vibration that
:func:`~pinflex.motion.shaping.verify_move` measures (after the servo's
settling ``t_s``) is bounded by ``sum_k c_k e^{Re(lambda_k) t_s} |a_k|``
(triangle inequality): ``c_k = 2 |C_y v_k|`` for an oscillatory pair, and for a
real servo pole ``|C_y v_k|`` times what of its decay the measure's quadratic
detrending leaves. ``|a_k|`` is bounded by ``t_k / cos(pi/8)`` when the
projections of ``a_k`` on four directions 45 degrees apart lie in ``[-t_k,
t_k]``: linear constraints. A move time is feasible when some jerks keep every
model's bound at most the residual bound within the limits (of those, the
problem takes the least mean bound over the models); a solver's optimum is
accepted only if its point meets the output rows (:data:`FEASIBILITY_TOL`) and
the residual bound recomputed from its jerks with the whole amplitudes
(:data:`DROP_TOL`) is within the bound. The least
feasible ``T`` is found by bisection to :data:`TIME_RTOL`.

Limits (:class:`MotionLimits`): ``|armature voltage| <= U_max`` (the drive's
``supply_voltage``), ``|current| <= max_current``, ``|motor speed| <=
max_motor_speed`` (robot file ``[drive]``), the residual vibration bound [m] and
the rod bending bound [m].
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TypeVar

import casadi as ca
import numpy as np
import scipy.sparse

from pinflex._checks import finite_vector, in_range, one_of, positive, whole_number
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.simulate import reference_function
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.motion.plan_defaults import DEFAULT_INTERVALS, DEFAULT_SPREAD, SOLVERS
from pinflex.motion.shaping import (
    DEFAULT_WINDOW_S,
    MIN_FREQUENCY_HZ,
    MoveCheck,
    _settle,
    end_effector_rows,
    verify_move,
)
from pinflex.motion.trajectories import Trajectory, Vectors

log = logging.getLogger(__name__)

M = TypeVar("M")

PATH_POSES = (0.0, 0.5, 1.0)
"""Path parameters of the poses whose linear models the optimiser uses."""

TIME_RTOL = 0.01
"""Relative width of the final bisection bracket of the move time [-]."""

MAX_ROUNDS = 8
"""Plan-and-measure rounds (each tightens the limits the nonlinear simulation exceeded)."""

TIGHTEN_MARGIN = 0.97
"""A limit exceeded on the simulation by the factor ``m`` is planned again at
``TIGHTEN_MARGIN / m`` of its last planned value (the residual: see
:data:`RESIDUAL_CUT`)."""

RESIDUAL_CUT = 0.5
"""A residual the simulation finds above its bound halves the optimiser's bound at least:
near the bound the measured residual is the models' error, which a small cut does not
reach (it barely lengthens the move)."""

PLAN_MARGIN = 0.9
"""The first round plans to this fraction of the actuator limits: the drive's voltage
clips at U_max on the simulation, and a clipped drive rings far beyond the model."""

FEASIBILITY_TOL = 1e-6
"""Largest violation of an output row (each scaled to a largest coefficient of 1) that a
solver's solution may have to be accepted [-] (the residual is recomputed instead).
(HiGHS's simplex optimum of the reference robot's 115.7 mm move across its
pick-and-place cycle in 0.8 s missed 1e-7 by 5.6e-7, which
left the bisection a 1.03 s move where 0.6 s is feasible; 1e-6 of a limit is far below
what the nonlinear check measures.)"""

DROP_TOL = 1e-6
"""Coefficients of a residual row below this fraction of its largest (or of its ``t_k``'s)
are left out of the linear program [-]: the decayed effect of early jerks on a mode's
amplitude at ``T``. The accepted residual is recomputed from the whole amplitudes
(:meth:`MovePlanner._residual_share`), so a point the pruned rows admit but the whole
ones do not is refused, never accepted. (HiGHS ignores coefficients below 1e-9 itself;
at 1e-9 the printer's 30 mm move took HiGHS twice the simplex time of 1e-6, its dual
simplex ending "Unknown" where 1e-6 proves the time infeasible.)"""

MIN_DURATION_S = 1e-3
"""Shortest move time the bisection tries [s] (below it the jerk intervals are shorter
than the drive's electrical time constants that the linear models resolve)."""

SCURVE_SCAN = 10
"""S-curve times scanned by :func:`shortest_scurve` before its bisection."""

LATER_GROWTH = 1.15
"""A later round, whose last time its tightened limits made infeasible, first tries this
factor longer (then growing steps up to doubling), not twice the time."""

MAX_BRACKET_STEPS = 12
"""Doublings allowed to find a feasible move time."""

IPOPT_MAX_ITER = 3000
"""Iterations allowed to IPOPT in one fixed-time solve."""

SOLVER_OPTIONS: dict[str, tuple[dict, ...]] = {
    "highs": tuple({"highs": {"output_flag": False, "presolve": "off", "time_limit": 10.0,
                              **strategy}, "error_on_fail": False}
                   for strategy in ({}, {"solver": "ipm", "run_crossover": "off"},
                                    {"simplex_strategy": 4})),
    "ipopt": ({"error_on_fail": False, "nlpsol": "ipopt", "nlpsol_options": {
        "ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
        "ipopt.max_iter": IPOPT_MAX_ITER, "ipopt.tol": 1e-9, "ipopt.constr_viol_tol": 1e-9,
        "ipopt.bound_relax_factor": 0.0}},),
}
"""Options of each solver (quiet), tried in turn while a solve neither succeeds nor
proves the problem infeasible (HiGHS: dual simplex, interior point, primal simplex).

The interior point runs without crossover: the crossover of the HiGHS that CasADi 3.8
bundles corrupts the heap on some of these LPs (a short move on the reference robot,
``tests/test_planning.py``), killing the process; the planner checks every point it
accepts against the rows and the exact residual, so it needs no basic solution."""

_PLUGIN = {"highs": "highs", "ipopt": "nlpsol"}

PATH_CHECKS = 101
"""Path parameters at which the actuator-space path is checked to stay assembled."""

NEWTON_TOL_M = 1e-12
"""Forward-kinematics Newton tolerance on the actuator positions [m or rad]."""

WEIGHT_FLOOR = 1e-6
"""Modes whose end-effector weight is below this fraction of the largest are left out [-]."""

_OCTAGON = 1.0 / math.cos(math.pi / 8.0)
_DIRECTIONS = np.exp(-1j * np.pi / 4.0 * np.arange(4))


@dataclass(frozen=True)
class MotionLimits:
    """The limits of a planned move.

    Attributes:
        voltage_v: armature voltage bound U_max [V].
        current_a: motor current bound [A].
        motor_speed_rad_s: motor speed bound [rad/s].
        residual_m: end-effector residual vibration bound after arrival [m].
        rod_bending_m: rod midspan bending bound [m] (inf: none).
    """

    voltage_v: float
    current_a: float
    motor_speed_rad_s: float
    residual_m: float
    rod_bending_m: float = math.inf

    def __post_init__(self) -> None:
        for name in ("voltage_v", "current_a", "motor_speed_rad_s", "residual_m"):
            value = getattr(self, name)
            if not (isinstance(value, int | float) and math.isfinite(value) and value > 0.0):
                raise ConfigError(f"{name} = {value!r}: must be finite and > 0 (a bound of zero "
                                  "leaves no move)", key=name)
        rod = self.rod_bending_m
        if not (isinstance(rod, int | float) and not math.isnan(rod) and rod > 0.0):
            raise ConfigError(f"rod_bending_m = {rod!r}: must be > 0 (inf: no bound)",
                              key="rod_bending_m")

    @classmethod
    def from_robot(cls, cs: CoupledSystem, residual_m: float,
                   rod_bending_m: float = math.inf) -> MotionLimits:
        """The actuator limits of the robot file's ``[drive]``, with the two bounds [m].

        Raises:
            ConfigError: the robot has no ``[drive]`` section with the limits.
        """
        values = [drive_limit(cs, key) for key in DRIVE_LIMIT_KEYS]
        if any(v is None for v in values):
            missing = [k for k, v in zip(DRIVE_LIMIT_KEYS, values, strict=True) if v is None]
            raise ConfigError(f"the robot file has no [drive] {', '.join(missing)}: a planned "
                              "move needs supply_voltage, max_current and max_motor_speed",
                              key="drive")
        voltage, current, speed = (float(v) for v in values)  # type: ignore[arg-type]
        return cls(voltage, current, speed, residual_m, rod_bending_m)

    def value(self, key: str) -> float:
        """The limit of one key of :data:`LIMIT_KEYS`."""
        return float(getattr(self, key))


DRIVE_LIMIT_KEYS = ("supply_voltage", "max_current", "max_motor_speed")
"""The drive keys of the actuator limits (robot file ``[drive]``, or a URDF actuator's)."""


def drive_limit(cs: CoupledSystem, key: str) -> float | None:
    """The smallest ``key`` of the actuators' drives, else the robot file's ``[drive]`` one.

    A URDF robot's actuators carry their extension's drive (with the robot file's
    overrides); a key none states is None.
    """
    robot = getattr(cs.robot, "robot", None)
    values = [a.drive.get(key) for a in getattr(robot, "actuated", ())]
    if values and all(v is not None for v in values):
        return float(min(values))
    table = getattr(cs.params, "drive", None)
    value = table.get(key) if isinstance(table, dict) else getattr(table, key, None)
    return None if value is None else float(value)


LIMIT_KEYS = ("voltage_v", "current_a", "motor_speed_rad_s", "rod_bending_m")
"""The limits checked at every knot, by their :class:`MotionLimits` field."""

_OUTPUT_PREFIX = {"voltage_v": "armature_voltage_", "current_a": "motor_current_",
                  "motor_speed_rad_s": "motor_speed_"}


# ------------------------------------------------------------ actuator path
class ActuatorPath:
    """The synchronous actuator-space line between two poses, and its forward kinematics.

    Args:
        cs: the coupled system (its robot's inverse kinematics).
        start, target: end-effector poses [m], distinct and reachable.

    Raises:
        ConfigError: the poses are equal, non-finite, or the robot does not have
            three actuators for three end-effector coordinates.
        UnreachablePoseError: a pose, or a pose on the path between them, is outside
            the workspace.
    """

    def __init__(self, cs: CoupledSystem, start: Sequence[float], target: Sequence[float]) -> None:
        self.robot = cs.robot
        self.start = finite_vector("start", start, 3, "m")
        self.target = finite_vector("target", target, 3, "m")
        if not np.linalg.norm(self.target - self.start) > 0.0:
            raise ConfigError(f"target = start = {self.start.tolist()} m: a move needs two "
                              "distinct poses", key="target")
        self.s0 = self._inverse(self.start, "start")
        self.s1 = self._inverse(self.target, "target")
        if self.s0.size != 3:
            raise ConfigError(f"the robot has {self.s0.size} actuators: a planned move needs "
                              "three, one per end-effector coordinate", key="robot")
        self.delta = self.s1 - self.s0
        sigma = np.linspace(0.0, 1.0, PATH_CHECKS)
        chord = self.start + sigma[:, None] * (self.target - self.start)
        poses = self.poses(sigma)
        self.deviation = float(np.max(np.linalg.norm(poses - chord, axis=1)))

    def _inverse(self, pose: np.ndarray, name: str) -> np.ndarray:
        try:
            return np.asarray(self.robot.actuator_motion(pose[None], np.zeros((1, 3)),
                                                         np.zeros((1, 3)))[0][0], dtype=float)
        except UnreachablePoseError as exc:
            raise UnreachablePoseError(f"{name} pose {pose.tolist()} m is outside the "
                                       f"workspace: {exc}") from exc

    def _jacobians(self, pose: np.ndarray) -> np.ndarray:
        """D actuators / d pose at the poses (n, 3) -> (n, 3, 3)."""
        n = pose.shape[0]
        rep = np.repeat(pose, 3, axis=0)
        unit = np.tile(np.eye(3), (n, 1))
        rates = self.robot.actuator_motion(rep, unit, np.zeros_like(unit))[1]
        return rates.reshape(n, 3, 3).transpose(0, 2, 1)

    def poses(self, sigma: np.ndarray) -> np.ndarray:
        """End-effector poses (n, 3) [m] where the actuators are at ``s0 + delta sigma``."""
        sigma = np.asarray(sigma, dtype=float).reshape(-1)
        goal = self.s0 + sigma[:, None] * self.delta
        pose = self.start + sigma[:, None] * (self.target - self.start)
        zero = np.zeros_like(pose)
        for _ in range(30):
            try:
                err = self.robot.actuator_motion(pose, zero, zero)[0] - goal
            except UnreachablePoseError as exc:
                raise UnreachablePoseError(
                    f"the actuator-space move from {self.start.tolist()} to "
                    f"{self.target.tolist()} m leaves the workspace: {exc}") from exc
            if np.max(np.abs(err)) <= NEWTON_TOL_M:
                return pose
            pose = pose - np.linalg.solve(self._jacobians(pose), err[..., None])[..., 0]
        raise UnreachablePoseError(
            f"the actuator-space move from {self.start.tolist()} to {self.target.tolist()} m "
            "passes a singular configuration (its forward kinematics does not converge)")

    def motion(self, sigma: np.ndarray, rate: np.ndarray, accel: np.ndarray) -> Vectors:
        """End-effector pose, velocity, acceleration (n, 3) for the path parameter's motion."""
        pose = self.poses(sigma)
        jac = self._jacobians(pose)
        sd = rate[:, None] * self.delta
        vel = np.linalg.solve(jac, sd[..., None])[..., 0]
        bias = self.robot.actuator_motion(pose, vel, np.zeros_like(vel))[2]
        acc = np.linalg.solve(jac, (accel[:, None] * self.delta - bias)[..., None])[..., 0]
        return pose, vel, acc


def _knots(jerks: np.ndarray, h: float) -> np.ndarray:
    """sigma, sigma', sigma'' at the knots (n + 1, 3) of a piecewise-constant jerk."""
    knots = np.zeros((jerks.size + 1, 3))
    for k, j in enumerate(jerks):
        s, v, a = knots[k]
        knots[k + 1] = (s + v * h + a * h * h / 2 + j * h**3 / 6, v + a * h + j * h * h / 2,
                        a + j * h)
    return knots


class PlannedTrajectory(Trajectory):
    """The actuator-space move of :class:`ActuatorPath` with a piecewise-constant jerk.

    Args:
        path: the actuator-space line.
        duration: move time T [s].
        jerks: sigma''' on each of the equal intervals [1/s^3].
    """

    def __init__(self, path: ActuatorPath, duration: float,
                 jerks: Sequence[float] | np.ndarray) -> None:
        self.actuator_path = path
        self._duration = positive("duration", duration)
        self.jerks = np.asarray(jerks, dtype=float).reshape(-1)
        self._h = self._duration / self.jerks.size
        self._knots = _knots(self.jerks, self._h)

    @property
    def duration(self) -> float:
        """The move time [s]."""
        return self._duration

    @property
    def breakpoints(self) -> np.ndarray:
        """The knots of the jerk intervals [s]."""
        return self._h * np.arange(self.jerks.size + 1)

    def path(self, t: np.ndarray) -> Vectors:
        """sigma, sigma', sigma'' at the times t [s] (held at the ends)."""
        t = np.atleast_1d(np.asarray(t, dtype=float))
        tc = np.clip(t, 0.0, self._duration)
        k = np.minimum((tc / self._h).astype(int), self.jerks.size - 1)
        u = tc - k * self._h
        s0, v0, a0 = self._knots[k].T
        j = self.jerks[k]
        s = s0 + v0 * u + a0 * u * u / 2 + j * u**3 / 6
        v = v0 + a0 * u + j * u * u / 2
        a = a0 + j * u
        end, before = t >= self._duration, t <= 0.0
        s = np.where(end, 1.0, np.where(before, 0.0, s))
        rest = end | before
        return s, np.where(rest, 0.0, v), np.where(rest, 0.0, a)

    def _evaluate(self, t: np.ndarray) -> Vectors:
        return self.actuator_path.motion(*self.path(t))


class _Held(Trajectory):
    """A probe of the command map: at one path parameter and rate for t > 0.

    It rests at the start for t <= 0, where the simulation's commands take their offset.
    """

    def __init__(self, path: ActuatorPath, sigma: float, rate: float) -> None:
        self.actuator_path, self.sigma, self.rate = path, sigma, rate

    @property
    def duration(self) -> float:
        return 1.0

    def _evaluate(self, t: np.ndarray) -> Vectors:
        moved = t > 0.0
        return self.actuator_path.motion(np.where(moved, self.sigma, 0.0),
                                         np.where(moved, self.rate, 0.0), np.zeros(t.size))


def command_map(cs: CoupledSystem, path: ActuatorPath) -> tuple[np.ndarray, np.ndarray]:
    """``(K_0, K_1)``: the commands of a planned move are ``u_held + K_0 sigma + K_1 sigma'``.

    Read from :func:`~pinflex.coupled.simulate.reference_function` itself (the
    commands the simulation receives) at ``(sigma, sigma') = (0, 0), (1, 0), (0, 1)``.
    """
    op = cs.operating_point(path.start)
    t = np.array([0.5])

    def probe(sigma: float, rate: float) -> np.ndarray:
        return reference_function(cs, op, _Held(path, sigma, rate))(t)[0][0]

    base = probe(0.0, 0.0)
    k0, k1 = probe(1.0, 0.0) - base, probe(0.0, 1.0) - base
    if not (np.any(k0) or np.any(k1)):
        raise ConfigError(f"loop = {cs.loop!r}: the servo's commands do not follow the move, "
                          "so there is nothing to plan", key="loop")
    return k0, k1


# ------------------------------------------------------------------ models
@dataclass
class _PathModel:
    """One linear model along the path in modal form, driven by the move's exact commands.

    ``x = V xi``, ``xi_k' = lambda_k xi_k + f0_k sigma + f1_k sigma'`` with
    ``(f0, f1) = W B (K_0, K_1)``; outputs ``y = Re(C V xi) + D K_0 sigma + D K_1 sigma'``.
    """

    lam: np.ndarray  # every eigenvalue (m,)
    forcing: np.ndarray  # (m, 2)
    outputs: dict[str, tuple[np.ndarray, np.ndarray]]  # key -> (C V (rows, m), D K (rows, 2))
    residual: np.ndarray  # indices of the modes the residual counts
    weight: np.ndarray  # their end-effector metres of measured residual per unit amplitude
    settle: float  # [s]


def _tail_factor(rate: np.ndarray, window: float) -> np.ndarray:
    """Half range of ``e^{rate tau}`` less its least-squares quadratic over ``[0, window]``.

    What :func:`~pinflex.motion.shaping.window_measures` counts as vibration of a real
    pole's decay that starts in the window at 1 (the quadratic takes the rest) [-].
    """
    tau = np.linspace(0.0, window, 401)
    basis = np.stack([np.ones_like(tau), tau, tau * tau], axis=1)
    out = np.empty(rate.size)
    for i, r in enumerate(np.asarray(rate, dtype=float)):
        curve = np.exp(r * tau)
        rest = curve - basis @ np.linalg.lstsq(basis, curve, rcond=None)[0]
        out[i] = 0.5 * (rest.max() - rest.min())
    return out


def _output_rows(names: Sequence[str], key: str) -> list[int]:
    """Rows of the outputs a limit key bounds."""
    if key in _OUTPUT_PREFIX:
        return [i for i, name in enumerate(names) if name.startswith(_OUTPUT_PREFIX[key])]
    return [i for i, name in enumerate(names) if ".midspan_" in name]


def _path_model(cs: CoupledSystem, pose: np.ndarray, k0: np.ndarray, k1: np.ndarray,
                window: float) -> _PathModel:
    op = cs.operating_point(pose)
    model = coupled_linear_model(cs, op=op)
    n_cmd = k0.size
    a, b, c, d = model.A, model.B[:, :n_cmd], model.C, model.D[:, :n_cmd]
    lam, right = np.linalg.eig(a)
    left = np.linalg.inv(right)
    forcing = np.stack([left @ b @ k0, left @ b @ k1], axis=1)
    names = list(model.output_names)
    outputs = {}
    for key in LIMIT_KEYS:
        rows = _output_rows(names, key)
        if rows:
            outputs[key] = (c[rows] @ right, np.stack([d[rows] @ k0, d[rows] @ k1], axis=1))
    settle = _settle(model)
    # oscillatory pairs (one of each) and the servo's real poles; integrators and drifts
    # below MIN_FREQUENCY_HZ only shift the end pose, which the measure ignores
    fast = np.abs(lam) > 2.0 * math.pi * MIN_FREQUENCY_HZ
    real = np.abs(lam.imag) <= 1e-9 * np.abs(lam)
    modes = np.flatnonzero(fast & ((lam.imag > 0.0) | real))
    shape = np.linalg.norm(c[end_effector_rows(model)] @ right[:, modes], axis=0)
    weight = np.where(real[modes], shape * _tail_factor(lam[modes].real, window), 2.0 * shape)
    # a mode's share of the residual: its weight times how hard the commands drive it
    share = weight * np.exp(lam[modes].real * settle) * np.abs(forcing[modes]).sum(axis=1)
    keep = share >= WEIGHT_FLOOR * share.max()
    return _PathModel(lam, forcing, outputs, modes[keep], weight[keep], settle)


def _phi(z: np.ndarray) -> np.ndarray:
    """``phi_1..phi_4(z)`` (4, m), ``phi_k(z) = sum_i z^i / (i + k)!``, stable for every z."""
    z = np.asarray(z, dtype=complex)
    out = np.empty((4, z.size), dtype=complex)
    small = np.abs(z) < 0.5
    zs = z[small]
    for k in range(1, 5):
        term = np.full(zs.shape, 1.0 / math.factorial(k), dtype=complex)
        total = term.copy()
        for i in range(1, 18):
            term = term * zs / (i + k)
            total += term
        out[k - 1, small] = total
    zl = z[~small]
    prev = np.exp(zl)
    for k in range(1, 5):
        prev = (prev - 1.0 / math.factorial(k - 1)) / zl
        out[k - 1, ~small] = prev
    return out


def _mode_step(lam: np.ndarray, forcing: np.ndarray, h: float) -> tuple[np.ndarray, np.ndarray]:
    """Exact transition (m, 4, 4) and jerk input (m, 4) over h of ``[xi, s, s', s'']``."""
    m = lam.size
    p1, p2, p3, p4 = _phi(lam * h)
    f0, f1 = forcing[:, 0], forcing[:, 1]
    phi = np.zeros((m, 4, 4), dtype=complex)
    phi[:, 0, 0] = np.exp(lam * h)
    phi[:, 0, 1] = f0 * h * p1
    phi[:, 0, 2] = f0 * h**2 * p2 + f1 * h * p1
    phi[:, 0, 3] = f0 * h**3 * p3 + f1 * h**2 * p2
    phi[:, 1, 1] = phi[:, 2, 2] = phi[:, 3, 3] = 1.0
    phi[:, 1, 2] = phi[:, 2, 3] = h
    phi[:, 1, 3] = h * h / 2.0
    gam = np.empty((m, 4), dtype=complex)
    gam[:, 0] = f0 * h**4 * p4 + f1 * h**3 * p3
    gam[:, 1], gam[:, 2], gam[:, 3] = h**3 / 6.0, h * h / 2.0, h
    return phi, gam


def _mode_maps(lam: np.ndarray, forcing: np.ndarray, h: float, n: int,
               midpoints: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
    """Maps from the n jerks to the modal states at the knots and the interval midpoints.

    Shapes (n + 1, m, 4, n) and (n, m, 4, n): ``z_k = sum_{j<k} Phi^(k-1-j) Gamma u_j``.
    """
    phi, gam = _mode_step(lam, forcing, h)
    m = lam.size
    powers = np.empty((n, m, 4), dtype=complex)
    powers[0] = gam
    for k in range(1, n):
        powers[k] = np.einsum("mij,mj->mi", phi, powers[k - 1])
    knots = np.zeros((n + 1, m, 4, n), dtype=complex)
    for k in range(1, n + 1):
        knots[k, :, :, :k] = np.moveaxis(powers[k - 1::-1], 0, -1)
    if not midpoints:
        return knots, None
    ph, gh = _mode_step(lam, forcing, 0.5 * h)
    mids = np.einsum("mij,kmjn->kmin", ph, knots[:-1])
    mids[np.arange(n), :, :, np.arange(n)] += gh
    return knots, mids


def _final_amplitudes(lam: np.ndarray, forcing: np.ndarray, h: float,
                      n: int) -> np.ndarray:
    """The modal amplitudes about the final rest at T per unit jerk (m, n), offset-free.

    With ``e = xi - alpha_0 sigma - alpha_1 sigma' - alpha_2 sigma''``, ``alpha_0 =
    -f0/lam``, ``alpha_1 = (alpha_0 - f1)/lam``, ``alpha_2 = alpha_1/lam``, the mode
    obeys ``e' = lam e - alpha_2 j``, ``e(0) = 0``; at an end at rest (``sigma = 1``,
    ``sigma' = sigma'' = 0``, which the planner's rows impose and
    :meth:`MovePlanner._solve` makes exact) ``e(T) = xi(T) + f0/lam``, the amplitude
    ``a``. So ``a = -alpha_2 int_0^T e^{lam (T - t)} j(t) dt``: no offset, and no
    coefficient of an early jerk that only the end rows cancel (in ``xi(T) + f0/lam``
    a slow servo mode's coefficients and offset are 1e5 of the residual bound on a
    305 mm move, and they cancel to the bound: the linear programs HiGHS failed).
    """
    f0, f1 = forcing[:, 0], forcing[:, 1]
    alpha2 = -(f0 / lam + f1) / lam**2
    held = h * _phi(lam * h)[0]  # int over one interval of e^{lam (h - t)}
    decay = np.exp(np.outer(lam * h, np.arange(n - 1, -1, -1)))  # interval k: n - 1 - k steps
    return (-alpha2 * held)[:, None] * decay


# ------------------------------------------------------------------ results
@dataclass(frozen=True)
class PlannedMove:
    """A planned move, measured on the nonlinear model.

    Attributes:
        trajectory: the move.
        duration: its time [s].
        check: the nonlinear simulation's figures (:class:`~pinflex.motion.shaping.MoveCheck`).
        met: whether every measured figure is within its limit.
        predicted: the optimiser's peaks over its models at the knots of the last
            round [same units as the limits], and ``residual_m`` (its bound) [m].
        planned_limits: the limits the last round planned to (tightened from the
            robot's where the simulation exceeded them).
        rounds: plan-and-measure rounds.
        solves: IPOPT solves in all.
        seconds: wall time [s].
        path_deviation_m: largest distance of the end effector from the chord [m].
    """

    trajectory: PlannedTrajectory
    duration: float
    check: MoveCheck
    met: bool
    predicted: dict[str, float]
    planned_limits: dict[str, float]
    rounds: int
    solves: int
    seconds: float
    path_deviation_m: float
    history: list[dict[str, float]] = field(default_factory=list)

    def measured(self) -> dict[str, float]:
        """The simulation's figures by limit key [V, A, rad/s, m, m]."""
        c = self.check
        return {"voltage_v": c.peak_voltage, "current_a": c.peak_current,
                "motor_speed_rad_s": c.peak_motor_speed, "rod_bending_m": c.peak_rod_deflection,
                "residual_m": c.residual_vibration}


# ------------------------------------------------------------------ planner
class MovePlanner:
    """The minimum-time move problem between two poses on one robot.

    Args:
        cs: the coupled system (its servo's commands are what the move drives).
        start, target: end poses [m] (distinct, reachable).
        limits: the motion limits.
        intervals: jerk intervals N, 4..400.
        spread: relative eigenvalue spread of the residual's robustness, in [0, 0.5).
        window: residual measuring window of the verification [s].
        solver: one of :data:`SOLVERS`.

    Raises:
        ConfigError, UnreachablePoseError: bad poses or arguments (one sentence each).
    """

    def __init__(self, cs: CoupledSystem, start: Sequence[float], target: Sequence[float],
                 limits: MotionLimits, intervals: int = DEFAULT_INTERVALS,
                 spread: float = DEFAULT_SPREAD, window: float = DEFAULT_WINDOW_S,
                 solver: str = "highs") -> None:
        if not isinstance(limits, MotionLimits):
            raise ConfigError(f"limits = {limits!r}: must be MotionLimits", key="limits")
        self.cs, self.limits = cs, limits
        self.intervals = whole_number("intervals", intervals, minimum=4, maximum=400)
        self.spread = in_range("spread", spread, 0.0, 0.5, open_high=True)
        self.window = positive("window", window)
        self.solver = one_of("solver", solver, SOLVERS)
        if cs.loop == "open":
            raise ConfigError("loop = 'open': a planned move drives the servo's references; "
                              "use the position or velocity loop", key="loop")
        self.path = ActuatorPath(cs, start, target)
        self.k0, self.k1 = command_map(cs, self.path)
        poses = self.path.poses(np.asarray(PATH_POSES))
        self.models = [_path_model(cs, p, self.k0, self.k1, self.window) for p in poses]
        self.held = {}
        names = list(cs.output_names)
        op = cs.operating_point(self.path.start)
        y0 = np.asarray(cs.outputs(op.x, op.u), dtype=float).ravel()
        for key in LIMIT_KEYS:
            self.held[key] = y0[_output_rows(names, key)]
        self._check_holding()
        self.settle = max(m.settle for m in self.models)
        self.solves = 0

    def _check_holding(self) -> None:
        """Refuse limits that the robot at rest at the start pose already exceeds."""
        for key in LIMIT_KEYS:
            held = self.held[key]
            limit = self.limits.value(key)
            if held.size and float(np.max(np.abs(held))) >= limit:
                raise ConfigError(
                    f"{key} = {limit:g}: the robot at rest at the start pose "
                    f"{self.path.start.tolist()} m already needs {np.max(np.abs(held)):.4g} "
                    "(the holding value), so no move fits within it", key=key)

    # --------------------------------------------------------------- one T
    def _output_maps(self, model: _PathModel, duration: float
                     ) -> tuple[dict[str, np.ndarray], np.ndarray]:
        """The output maps of one model for a move time.

        Per limit key the outputs' deviation at the knots 1..N and the midpoints, per
        unit of the scaled jerk ``q = j T^3`` (2N, rows, N), and under ``"sigma"`` the
        path parameter there (2N, 1, N); and sigma, sigma', sigma'' at T per unit q (3, N).
        """
        n = self.intervals
        unit = duration**-3
        knots, mids = _mode_maps(model.lam, model.forcing, duration / n, n)
        assert mids is not None
        states = np.concatenate([knots[1:], mids]) * unit  # (2n, m, 4, n)
        sigma, rate = states[:, 0, 1, :].real, states[:, 0, 2, :].real
        out = {}
        for key, (cv, dk) in model.outputs.items():
            out[key] = (np.einsum("rm,kmn->krn", cv, states[:, :, 0, :]).real
                        + dk[None, :, 0:1] * sigma[:, None, :]
                        + dk[None, :, 1:2] * rate[:, None, :])
        out["sigma"] = sigma[:, None, :]
        return out, knots[n, 0, 1:, :].real * unit

    def _constraints(self, duration: float, planned: dict[str, float]
                     ) -> tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray]]:
        """Output rows at knots and midpoints (dense in the N scaled jerks), their bounds."""
        n = self.intervals
        rows: list[np.ndarray] = []
        lo: list[np.ndarray] = []
        hi: list[np.ndarray] = []
        end = np.zeros((3, n))
        for model in self.models:
            maps, end = self._output_maps(model, duration)
            path = maps.pop("sigma")
            if not rows:  # the path parameter stays on the checked segment [0, 1]
                rows.append(path.reshape(-1, n))
                lo.append(np.zeros(2 * n))
                hi.append(np.ones(2 * n))
            for key, m in maps.items():
                lim = planned.get(key, math.inf)
                if not math.isfinite(lim):
                    continue
                base = np.tile(self.held[key], 2 * n) / lim
                rows.append(m.reshape(-1, n) / lim)
                lo.append(-1.0 - base)
                hi.append(1.0 - base)
        rows.append(end)  # sigma, sigma', sigma'' at T
        lo.append(np.array([1.0, 0.0, 0.0]))
        hi.append(np.array([1.0, 0.0, 0.0]))
        return rows, lo, hi

    def _residual_terms(self, duration: float, bound: float
                        ) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per model variant: mode amplitudes per scaled jerk (m, N) and weights (m,).

        A weight is the end-effector residual per unit amplitude, over the bound. The
        amplitudes are in the offset-free form of :func:`_final_amplitudes`, exact at
        an end at rest, so a mode's amplitude is ``amp @ q``.
        """
        n, h = self.intervals, duration / self.intervals
        unit = duration**-3
        scales = (1.0,) if self.spread == 0.0 else (1.0 - self.spread, 1.0, 1.0 + self.spread)
        out = []
        for model in self.models:
            idx = model.residual
            for c in scales:
                lam = model.lam[idx] * c
                amp = _final_amplitudes(lam, model.forcing[idx], h, n) * unit
                weight = model.weight * np.exp(lam.real * self.settle) * _OCTAGON / bound
                out.append((amp, weight))
        return out

    def _solve(self, duration: float, planned: dict[str, float],
               bound: float) -> tuple[bool, np.ndarray, float]:
        """A move of this time within the planned limits and the residual bound.

        Every model must leave a residual within ``bound``; of those moves the one with
        the least mean residual over the models.

        Returns whether one exists, its jerks [1/s^3] and its largest model residual
        relative to ``bound``.
        """
        n = self.intervals
        rows, lo, hi = self._constraints(duration, planned)
        terms = self._residual_terms(duration, bound)
        n_t = sum(t[0].shape[0] for t in terms)
        n_x = n + n_t  # scaled jerks, mode bounds t_k
        n_out = sum(r.shape[0] for r in rows)
        blocks = [scipy.sparse.hstack([scipy.sparse.csr_matrix(np.vstack(rows)),
                                       scipy.sparse.csr_matrix((n_out, n_t))])]
        cost = np.zeros(n_x)
        lbg, ubg = [np.concatenate(lo)], [np.concatenate(hi)]
        col = n
        for amp, weight in terms:
            # t_k: mode k's share of the residual relative to the bound (well scaled,
            # unlike the modal amplitudes, whose scale is the eigenvectors')
            m = amp.shape[0]
            eye = scipy.sparse.identity(m, format="csr")
            for d in _DIRECTIONS:
                proj = weight[:, None] * (d * amp).real
                # the decayed effect of early jerks: below what the solver resolves, and
                # the residual is recomputed from the whole amplitudes below
                scale = np.maximum(np.max(np.abs(proj), axis=1, keepdims=True), 1.0)
                proj = np.where(np.abs(proj) < DROP_TOL * scale, 0.0, proj)
                for sign in (-1.0, 1.0):
                    # proj q + sign t in [0, inf) (sign +1) or (-inf, 0] (sign -1)
                    blocks.append(scipy.sparse.hstack([
                        scipy.sparse.csr_matrix(proj), scipy.sparse.csr_matrix((m, col - n)),
                        sign * eye, scipy.sparse.csr_matrix((m, n_x - col - m))]))
                    lbg.append(np.zeros(m) if sign > 0 else np.full(m, -np.inf))
                    ubg.append(np.full(m, np.inf) if sign > 0 else np.zeros(m))
            # sum_k t_k <= 1: this model's residual within the bound
            row = np.zeros(n_x)
            row[col:col + m] = 1.0
            cost += row / len(terms)
            blocks.append(scipy.sparse.csr_matrix(row))
            lbg.append(np.array([-np.inf]))
            ubg.append(np.array([1.0]))
            col += m
        g_mat = scipy.sparse.vstack(blocks).tocsr()
        # each row scaled to a largest coefficient of 1 (the modal rows span decades)
        scale = 1.0 / np.maximum(abs(g_mat).max(axis=1).toarray().ravel(), 1e-300)
        g_mat = (scipy.sparse.diags(scale) @ g_mat).tocsr()
        lba, uba = np.concatenate(lbg) * scale, np.concatenate(ubg) * scale
        lbx, ubx = np.full(n_x, -np.inf), np.full(n_x, np.inf)
        lbx[n:] = 0.0
        # a row of one coefficient is a bound of its variable (an early knot's output, a
        # bound of 1e7 on the first jerk: HiGHS's dual simplex failed on such rows, and
        # its interior point after it crashed)
        single = np.diff(g_mat.indptr) == 1
        for i in np.flatnonzero(single):
            j, a = g_mat.indices[g_mat.indptr[i]], g_mat.data[g_mat.indptr[i]]
            low, high = sorted((lba[i] / a, uba[i] / a))
            lbx[j], ubx[j] = max(lbx[j], low), min(ubx[j], high)
        lp = g_mat[~single].tocsc()
        a_sp = ca.Sparsity(lp.shape[0], lp.shape[1], lp.indptr.tolist(), lp.indices.tolist())
        end = rows[-1]
        near = False
        for options in SOLVER_OPTIONS[self.solver]:
            solver = ca.conic("plan", _PLUGIN[self.solver],
                              {"a": a_sp, "h": ca.Sparsity(n_x, n_x)}, options)
            res = solver(g=cost, a=ca.DM(a_sp, lp.data), lbx=lbx, ubx=ubx,
                         lba=lba[~single], uba=uba[~single])
            self.solves += 1
            stats = solver.stats()
            sol = np.array(res["x"]).ravel()
            # the residual rows' amplitudes assume the end at rest exactly: the least-norm
            # correction of the jerks onto sigma(T) = 1, sigma'(T) = sigma''(T) = 0
            q = sol[:n] - end.T @ np.linalg.solve(end @ end.T, end @ sol[:n] - lo[-1])
            worst = self._residual_share(terms, q)
            # a solver's "optimal" is taken only if its point meets the (scaled) output
            # rows, and the residual its jerks leave is within the bound
            g = g_mat[:n_out] @ sol
            ok = bool(stats["success"]) and bool(
                np.all(g >= lba[:n_out] - FEASIBILITY_TOL)
                and np.all(g <= uba[:n_out] + FEASIBILITY_TOL)) and worst <= 1.0 + 1e-6
            if ok or ("nfeasible" in str(stats.get("return_status")) and not near):
                break  # solved, or proven infeasible; otherwise the next strategy
            # an optimum just outside the rows makes a later "infeasible" a numerical verdict
            # (HiGHS's interior point refuted IPOPT-feasible moves so), not a proof
            near = near or bool(stats["success"])
        log.debug("T %.4g s: %s, residual %.3g of the bound", duration,
                  stats.get("return_status"), worst)
        return ok, q * duration**-3, worst

    @staticmethod
    def _residual_share(terms: list[tuple[np.ndarray, np.ndarray]],
                        q: np.ndarray) -> float:
        """The largest model residual bound of the scaled jerks q, relative to the bound.

        Each mode's share is the least ``t_k`` its rows allow: its largest projection
        on the four directions (the full amplitudes, no coefficient dropped).
        """
        worst = 0.0
        for amp, weight in terms:
            a = amp @ q
            share = np.max(np.abs((a[:, None] * _DIRECTIONS[None, :]).real), axis=1)
            worst = max(worst, float(weight @ share))
        return worst

    def predicted_peaks(self, duration: float, jerks: np.ndarray) -> dict[str, float]:
        """The largest absolute output over the models at the knots and midpoints, per key."""
        q = np.asarray(jerks, dtype=float) * duration**3
        out: dict[str, float] = {}
        for model in self.models:
            maps = self._output_maps(model, duration)[0]
            maps.pop("sigma")
            for key, m in maps.items():
                peak = float(np.max(np.abs(m @ q + self.held[key])))
                out[key] = max(out.get(key, 0.0), peak)
        return out

    def _least_time(self, planned: dict[str, float], bound: float, guess: float,
                    infeasible: float = 0.0) -> tuple[float, np.ndarray, float]:
        """Bisection for the least feasible move time [s].

        Args:
            planned: the actuator limits of the optimiser, by :data:`LIMIT_KEYS`.
            bound: the residual bound of the optimiser [m].
            guess: the first time to try [s].
            infeasible: a time known to be infeasible [s] (0: none); the limits of a
                later round are only ever tighter, so a round's bracket carries over.

        Returns:
            The time, its jerks and the largest time found infeasible.
        """
        lo, hi, best = infeasible, max(guess, infeasible), None
        grow = 2.0 if infeasible == 0.0 else LATER_GROWTH
        for _ in range(MAX_BRACKET_STEPS):
            ok, jerks, _ = self._solve(hi, planned, bound)
            if ok:
                best = (hi, jerks)
                break
            lo, hi = hi, grow * hi
            grow = min(2.0 * grow - 1.0, 2.0)
        if best is None:
            raise ConfigError(
                f"no move from {self.path.start.tolist()} to {self.path.target.tolist()} m "
                f"within {lo:.3g} s meets the limits: the residual bound "
                f"{self.limits.residual_m:g} m, U_max {self.limits.voltage_v:g} V, current "
                f"{self.limits.current_a:g} A or motor speed "
                f"{self.limits.motor_speed_rad_s:g} rad/s is too tight for it", key="limits")
        if lo == 0.0:
            lo = 0.5 * hi
            while lo >= MIN_DURATION_S:
                ok, jerks, _ = self._solve(lo, planned, bound)
                if not ok:
                    break
                best, hi, lo = (lo, jerks), lo, 0.5 * lo
        while hi - lo > TIME_RTOL * hi:
            mid = 0.5 * (lo + hi)
            ok, jerks, _ = self._solve(mid, planned, bound)
            if ok:
                best, hi = (mid, jerks), mid
            else:
                lo = mid
        return best[0], best[1], lo

    def plan(self, guess: float | None = None) -> PlannedMove:
        """Plan, measure on the nonlinear model, tighten what it exceeded, and plan again.

        Args:
            guess: a first move time to try [s] (default 0.1 s).

        Raises:
            ConfigError: no feasible time within :data:`MAX_BRACKET_STEPS` doublings
                (the limits make the move impossible).
        """
        start = time.perf_counter()
        planned = {key: self.limits.value(key) * (PLAN_MARGIN if key in _OUTPUT_PREFIX else 1.0)
                   for key in LIMIT_KEYS}
        bound = self.limits.residual_m
        duration = positive("guess", guess) if guess is not None else 0.1
        history: list[dict[str, float]] = []
        infeasible = 0.0
        for rounds in range(1, MAX_ROUNDS + 1):
            duration, jerks, infeasible = self._least_time(planned, bound, duration, infeasible)
            traj = PlannedTrajectory(self.path, duration, jerks)
            check = verify_move(self.cs, traj, window=self.window)[0]
            move = PlannedMove(traj, duration, check, False,
                               {**self.predicted_peaks(duration, jerks), "residual_m": bound},
                               {**planned, "residual_m": bound}, rounds, self.solves,
                               time.perf_counter() - start, self.path.deviation, history)
            measured = move.measured()
            history.append({"duration_s": duration, **measured})
            excess = {key: measured[key] / self.limits.value(key)
                      for key in (*LIMIT_KEYS, "residual_m") if math.isfinite(measured[key])}
            log.info("round %d: %.4g s, measured/limit %s", rounds, duration,
                     {k: round(v, 3) for k, v in excess.items()})
            if max(excess.values()) <= 1.0:
                return _with(move, met=True)
            for key, ratio in excess.items():
                if ratio > 1.0:
                    if key == "residual_m":
                        bound *= min(TIGHTEN_MARGIN / ratio, RESIDUAL_CUT)
                    else:
                        planned[key] *= TIGHTEN_MARGIN / ratio
        return move


def _with(move: PlannedMove, met: bool) -> PlannedMove:
    return PlannedMove(move.trajectory, move.duration, move.check, met, move.predicted,
                       move.planned_limits, move.rounds, move.solves, move.seconds,
                       move.path_deviation_m, move.history)


def plan_move(cs: CoupledSystem, start: Sequence[float], target: Sequence[float],
              limits: MotionLimits, intervals: int = DEFAULT_INTERVALS,
              spread: float = DEFAULT_SPREAD, guess: float | None = None) -> PlannedMove:
    """The minimum-time move within the limits, measured on the nonlinear model."""
    return MovePlanner(cs, start, target, limits, intervals, spread).plan(guess)


def least_passing_time(measure: Callable[[float], M], passes: Callable[[M], bool],
                       t_min: float, t_max: float, scan: int = SCURVE_SCAN,
                       rtol: float = TIME_RTOL) -> tuple[float, M] | None:
    """The least time whose measure passes, for a measure not monotone in the time.

    ``scan`` times spaced geometrically over ``[t_min, t_max]`` are measured; the
    first that passes and the one before it bracket the answer, which is bisected to
    ``rtol`` (keeping a passing upper end). The S-curve searches of
    :func:`shortest_scurve` and :func:`pinflex.motion.cycle.shortest_scurve_cycle`.

    Args:
        measure: the figures of a time [s].
        passes: whether figures are within the bound.
        t_min: the shortest time scanned [s], ``0 < t_min < t_max``.
        t_max: the longest time scanned [s].
        scan: scanned times (at least 2).
        rtol: relative width of the final bracket.

    Returns:
        The least passing time found [s] and its figures, or None when no scanned
        time passes.
    """
    whole_number("scan", scan, minimum=2)
    if not 0.0 < t_min < t_max:
        raise ConfigError(f"t_min = {t_min!r}, t_max = {t_max!r}: need 0 < t_min < t_max [s]",
                          key="t_min")
    found, lo = None, 0.0
    for duration in np.geomspace(t_min, t_max, scan):
        figures = measure(float(duration))
        if passes(figures):
            found = (float(duration), figures)
            break
        lo = float(duration)
    if found is None:
        return None
    hi, best = found
    while lo > 0.0 and hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        figures = measure(mid)
        if passes(figures):
            hi, best = mid, figures
        else:
            lo = mid
    return hi, best


def shortest_scurve(cs: CoupledSystem, start: Sequence[float] | np.ndarray,
                    target: Sequence[float] | np.ndarray,
                    residual_m: float, t_min: float = 0.02, t_max: float = 1.0,
                    window: float = DEFAULT_WINDOW_S, scan: int = SCURVE_SCAN,
                    rtol: float = TIME_RTOL) -> dict[str, float]:
    """The shortest straight S-curve whose measured residual is at most ``residual_m`` [m].

    The residual of an S-curve is not monotone in its time (its spectrum has nulls),
    so ``scan`` times spaced geometrically over ``[t_min, t_max]`` are simulated on the
    nonlinear model (:func:`~pinflex.motion.shaping.verify_move`) and the first
    bracket is bisected to ``rtol`` (:func:`least_passing_time`).

    Returns:
        ``duration_s`` (NaN when none up to ``t_max``), ``residual_m``,
        ``peak_current_a``, ``peak_voltage_v``, ``peak_motor_speed_rad_s`` of it, and
        ``searched_up_to_s``.
    """
    from pinflex.motion.trajectories import PointToPoint

    positive("residual_m", residual_m)

    def measure(duration: float) -> MoveCheck:
        return verify_move(cs, PointToPoint(start, target, duration, "scurve"), window)[0]

    found = least_passing_time(measure, lambda c: c.residual_vibration <= residual_m,
                               t_min, t_max, scan, rtol)
    if found is None:
        return {"duration_s": math.nan, "residual_m": math.nan, "peak_current_a": math.nan,
                "peak_voltage_v": math.nan, "peak_motor_speed_rad_s": math.nan,
                "searched_up_to_s": t_max}
    hi, best = found
    return {"duration_s": hi, "residual_m": best.residual_vibration,
            "peak_current_a": best.peak_current, "peak_voltage_v": best.peak_voltage,
            "peak_motor_speed_rad_s": best.peak_motor_speed, "searched_up_to_s": t_max}


__all__ = ["DEFAULT_INTERVALS", "DEFAULT_SPREAD", "DRIVE_LIMIT_KEYS", "LIMIT_KEYS", "PATH_POSES",
           "ActuatorPath", "MotionLimits", "MovePlanner", "PlannedMove", "PlannedTrajectory",
           "command_map", "drive_limit", "least_passing_time", "plan_move", "shortest_scurve"]
