r"""Cascade gain tuning: the widest position bandwidth that meets stated limits.

Any robot (:class:`~pinflex.flexible.robot.Robot`: the linear Delta, the rotary
Delta, a ``[robot] urdf`` robot): its coupled model, one cascade per actuator.
Positions are in the actuators' unit: metres for prismatic actuators, radians for
revolute ones (all actuators of one robot alike: the same gains go on every chain).

Decision variables ``g = (log k_pp, log k_pv, log T_iv)`` within :class:`GainBounds`
(k_pp [(motor rad/s)/m or /rad], k_pv [V/(rad/s)], T_iv [s]); the same gains on every
chain.

Objective: the -3 dB bandwidth [Hz] of the end effector's vertical motion ``platform_z``
for the position references that move it along z (``s_ref,i = w_i delta`` with ``w_i``
the actuator rates per unit z rate at the pose, :func:`z_reference_weights`: equal
references on the linear Delta's vertical rails), relative to its DC gain, with the
mechanism, at the design pose (the first pose). Maximised as ``-log f_b``.

Limits (:class:`TuningLimits`), each at every pose (the design pose and the worst
poses of a workspace map, :func:`worst_poses`), on the coupled linear model:

- ``min_damping``: ``zeta = -Re lambda / |lambda|`` of every closed-loop eigenvalue
  (real poles count as 1, unstable ones as -1) at least this;
- ``max_peak_ratio``: ``max |platform_z / platform_force_z|`` over frequency at most
  this times the static compliance of the mechanism with the rotors clamped (the
  gearbox springs and rods: what an ideally stiff servo leaves);
- ``min_gain_margin_db`` and ``min_{velocity,position}_phase_margin_deg``: the margins
  of the velocity and position loops of every chain, broken at the chain's controller
  output with the mechanism (:mod:`pinflex.tuning.loops`).

Default limits. ``min_damping = 1e-4`` and ``max_peak_ratio = 3000`` are set from the
paper's default (and widest-bandwidth) set (k_pp, k_pv, T_iv) = (10000, 2, 0.02): its
least damped modes, the sliders on the gearbox springs (565-617 Hz), have zeta =
2.4e-4 and its compliance peak (595 Hz) is 1930 times the clamped static compliance, so
both defaults hold for it with a factor ~1.5-2.4 to spare; they keep the structural
modes no less damped than that class of design. The margins are the usual 6 dB, 30 deg
(velocity) and 45 deg (position). The paper's sets give 26-33 dB and 88-89 deg on the
position loops but only 5.7-8.9 deg on the velocity loops (the velocity PI crosses over
near 200 Hz, above the 77 Hz electromechanical resonance of L, R, J_m, K_t), so none of
them meets the velocity phase-margin default; :attr:`TuningResult.paper` says which
limits each set misses.

Constraints handed to SLSQP are normalised slacks (>= 0 when met): damping
``(zeta - zeta_min) / max(zeta_min, 1e-4)`` for the :data:`DAMPING_MODES` smallest
zeta per pose, peak ``log(limit) - log(ratio)``, margins ``(value - limit) / 6 dB`` or
``/ 30 deg``, flat at :data:`MARGIN_CAP`.

A practitioner's limits on top (:class:`TuningLimits`, each liftable):

- ``cascade_ratio`` (default 2): the velocity loop's lowest gain crossover at least
  twice the position loop's, every chain and pose: the usual cascade order (the
  inner loop faster than the outer). Without it (and the three below) the widest
  bandwidth on the reference robot is k_pv 0.042, T_iv 0.92 ms, 41 Hz: an inverted
  cascade, the velocity loop the slower one.
- ``max_sensitivity`` (default 2, i.e. 6 dB): ``max 1/|1 + L|`` of every loop, the
  classical robustness bound (a modulus margin of 0.5).
- ``max_noise_gain``: ``k_pv k_pp`` [V/m or V/rad], the gain from position-measurement
  noise to the armature voltage above the loops' crossovers; default 1 % of the supply
  voltage per micrometre or microradian (:data:`~pinflex.tuning.limits.NOISE_QUANTUM_M`,
  :data:`~pinflex.tuning.limits.NOISE_VOLTAGE_FRACTION`).
- ``step_m`` (default 1 mm, or 1 mrad on revolute actuators): a position step of this
  size must not saturate the
  voltage at its first instant, ``k_pv k_pp step <= U_max`` (the drives' smallest
  ``supply_voltage``): that is where the cascade's voltage peaks, the proportional
  kick before any motion; currents and speeds are checked afterwards on the
  nonlinear simulation of a move (``pinflex tune --check-move``) against the
  ``[drive]`` keys ``max_current`` and ``max_motor_speed``.

Slacks: ``log(value / limit)`` for the ratio, ``log(limit / value)`` for the three
upper limits; their gradients are exact (crossover and sensitivity peak by the
implicit-function and envelope theorems, the monomial in closed form).

The optimiser is SLSQP with exact gradients (:mod:`pinflex.tuning.response`).
"""

from __future__ import annotations

import copy
import logging
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.optimize

from pinflex._checks import whole_number
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.fileio import atomic_write_text
from pinflex.flexible.robot import Robot
from pinflex.linear.model import LinearModel
from pinflex.robot_file import RobotFile
from pinflex.sweep.engine import RunOptions
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.workspace_map import make_grid, workspace_map
from pinflex.tuning.limits import GainBounds, TuningLimits
from pinflex.tuning.loops import GAIN_NAMES, GainLoop, measured_rows
from pinflex.tuning.response import (
    Siso,
    Value,
    bandwidth,
    crossover,
    damping_ratios,
    eigen,
    loop_margins,
    peak,
    sensitivity_peak,
)

_LOG = logging.getLogger(__name__)

PAPER_GAIN_SETS = tuple((kpp, kpv, tiv) for kpv, tiv in ((2.0, 0.02), (4.0, 0.04), (6.0, 0.06))
                        for kpp in (6000.0, 8000.0, 10000.0))
"""The paper's nine sets (k_pp, k_pv, T_iv), of its linear Delta (see :func:`paper_gain_sets`)."""

PAPER_KIND = "linear_delta"
"""The robot kind of the paper (Wang et al., Appl. Sci. 2025): its gain sets apply to it."""

POSITION_UNITS = {"prismatic": "m", "revolute": "rad"}
"""The unit of an actuator's positions (and of ``step_m``, and the noise gain's per-unit)."""

DEFAULT_STARTS = ((1e5, 0.05, 1e-3), (3e4, 0.1, 3e-3))
"""Extra SLSQP starts (k_pp, k_pv, T_iv) spread over the default box (the problem has
several local optima: from the paper's gains alone SLSQP stops at a narrower one)."""

START_FACTORS = ((10.0, 0.025, 0.05), (3.0, 0.05, 0.15))
"""The extra starts of a robot other than the paper's, as factors on its own gains: the
same spread as :data:`DEFAULT_STARTS` about the paper's default gains (10 000, 2, 0.02)
(absolute starts in the linear Delta's units land far off another robot's gains: on the
rotary Delta they end infeasible, and cost half of a tuning run)."""

DAMPING_MODES = 6
"""Smallest damping ratios per pose handed to the optimiser as constraints."""

MARGIN_CAP = 10.0
"""Normalised margin slack beyond which a margin constraint is flat (no crossover: inf)."""

FEASIBILITY_TOLERANCE = 1e-6
"""Largest normalised violation accepted at the optimum."""

ACTIVE_TOLERANCE = 1e-3
"""A constraint with a normalised slack below this is active."""

UPPER_LOG_LIMITS = ("max_peak_ratio", "velocity_sensitivity_peak", "position_sensitivity_peak",
                    "noise_gain", "step_voltage")
"""Upper limits whose slack is ``log(limit) - log(value)``."""

LIMIT_OPTIONS = {
    "min_damping": "--min-damping",
    "max_peak_ratio": "--max-peak-ratio",
    "velocity_gain_margin_db": "--min-gain-margin",
    "position_gain_margin_db": "--min-gain-margin",
    "velocity_phase_margin_deg": "--min-velocity-phase-margin",
    "position_phase_margin_deg": "--min-position-phase-margin",
    "cascade_ratio": "--cascade-ratio",
    "velocity_sensitivity_peak": "--max-sensitivity",
    "position_sensitivity_peak": "--max-sensitivity",
    "noise_gain": "--max-noise-gain",
    "step_voltage": "--step",
}
"""The command-line option that sets each limit."""


@dataclass(frozen=True)
class LimitCheck:
    """The worst value of one limit over the poses and chains.

    Attributes:
        name: constraint name (a key of :data:`LIMIT_OPTIONS`).
        value: worst value (damping [-], peak ratio [-], margin [dB] or [deg]).
        limit: the stated limit.
        satisfied: the value meets the limit.
        slack: normalised slack (>= 0 when met; 0 when active).
        pose: where the worst value occurs [m].
        chain: the broken chain for margins (1-based), else 0.
        at_hz: frequency of the worst value (crossover, peak, mode) [Hz].
    """

    name: str
    value: float
    limit: float
    satisfied: bool
    slack: float
    pose: np.ndarray
    chain: int
    at_hz: float


@dataclass(frozen=True)
class Assessment:
    """A gain set judged at the limits.

    Attributes:
        gains: ``{"kpp", "kpv", "tiv"}``.
        bandwidth_hz: -3 dB bandwidth of platform_z for equal references at the design pose.
        slider_bandwidth_hz: -3 dB bandwidth of the first actuator's position
            (``slider_1``, ``arm_1``, ...) over position_ref_1 there.
        checks: the worst value of each limit.
    """

    gains: dict[str, float]
    bandwidth_hz: float
    slider_bandwidth_hz: float
    checks: tuple[LimitCheck, ...]

    @property
    def feasible(self) -> bool:
        """Every limit met."""
        return all(c.satisfied for c in self.checks)

    @property
    def limiting(self) -> LimitCheck:
        """The check with the smallest normalised slack."""
        return min(self.checks, key=lambda c: c.slack)


@dataclass(frozen=True)
class _Entry:
    name: str
    pose: int
    chain: int
    value: float
    grad: np.ndarray
    at_hz: float


def clamped_compliance(plant: LinearModel) -> float:
    """Static compliance platform_z / platform_force_z [m/N] with the rotors clamped.

    The open-loop coupled model's mass matrix does not couple the rotors to the
    mechanism (they meet through the gearbox springs), so clamping the rotors keeps
    the ``manifold_*`` states alone; their static response is the compliance of the
    rods and gearbox springs.
    """
    idx = [k for k, n in enumerate(plant.state_names) if n.startswith("manifold_")]
    a = plant.A[np.ix_(idx, idx)]
    b = plant.B[idx, plant.input_index("platform_force_z")]
    c = plant.C[plant.output_index("platform_z"), idx]
    return float(-c @ np.linalg.solve(a, b))


def z_reference_weights(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Actuator rates per unit end-effector z rate at ``pose`` [m/m or rad/m], chain order.

    The position references ``w delta`` move the end effector by ``delta`` along z (at
    DC, to first order): ``(1, 1, 1)`` on the linear Delta's vertical rails.
    """
    zero = np.zeros(3)
    return np.asarray(robot.actuator_motion(pose, np.array([0.0, 0.0, 1.0]), zero)[1],
                      dtype=float).ravel()


def position_unit(robot: Robot) -> str:
    """``"m"`` or ``"rad"``: the unit of the robot's actuator positions (all alike).

    Raises:
        ConfigError: prismatic and revolute actuators mixed (one gain set cannot serve both).
    """
    kinds = sorted({a.kind for a in robot.robot.actuated})
    if len(kinds) != 1:
        raise ConfigError(
            f"the robot mixes {' and '.join(kinds)} actuators: the tuning puts the same gains "
            "on every chain, which needs actuators of one kind (positions in m or in rad)",
            key="actuator",
        )  # fmt: skip
    return POSITION_UNITS[kinds[0]]


class _Pose:
    """The loop models of one pose."""

    def __init__(self, system: CoupledSystem, pose: np.ndarray) -> None:
        self.pose = np.asarray(pose, dtype=float)
        plant = coupled_linear_model(system, self.pose)
        self.compliance = clamped_compliance(plant)
        robot, stem = system.robot, system.robot.actuator_signal
        measured = measured_rows(plant, [a.measure for a in robot.robot.actuated], stem,
                                 [d.speed_to_slider for d in system.drives])
        self.closed = GainLoop(plant, stem=stem, measured=measured)
        na = self.closed.n_chains
        self.velocity = [GainLoop(plant, "velocity_cut", i, stem, measured)
                         for i in range(1, na + 1)]
        self.position = [GainLoop(plant, "position_cut", i, stem, measured)
                         for i in range(1, na + 1)]
        names = self.closed.input_names
        weights = z_reference_weights(robot, self.pose)
        self.refs = np.array([weights[int(n.rsplit("_", 1)[1]) - 1]
                              if n.startswith("position_ref_") else 0.0 for n in names])
        self.ref1 = np.array([n == "position_ref_1" for n in names], dtype=float)
        self.force = np.array([n == "platform_force_z" for n in names], dtype=float)
        out = self.closed.output_names
        self.z = np.array([n == "platform_z" for n in out], dtype=float)
        self.slider1 = np.array([n == f"{stem}_1" for n in out], dtype=float)


class TuningProblem:
    """The tuning problem over a set of poses.

    Args:
        params: the robot: a robot-file object of any kind or a
            :class:`~pinflex.flexible.robot.Robot` (its first actuator's gains are the
            default start).
        poses: (k, 3) end-effector positions [m]; the first is the design pose (objective).
        limits: the stated limits (positions in the actuators' unit, :attr:`unit`).
        bounds: the gain search box.

    Raises:
        ConfigError: bad poses, or prismatic and revolute actuators mixed.
    """

    def __init__(self, params: RobotFile | Robot | None,
                 poses: Sequence[Sequence[float]] | np.ndarray,
                 limits: TuningLimits | None = None, bounds: GainBounds | None = None) -> None:
        pts = np.atleast_2d(np.asarray(poses, dtype=float))
        if pts.ndim != 2 or pts.shape[1] != 3 or pts.shape[0] < 1 or not np.all(np.isfinite(pts)):
            raise ConfigError(f"poses: expected (k, 3) finite positions [m], got shape "
                              f"{pts.shape}", key="pose")
        self.system = CoupledSystem(params, "open")
        self.params = self.system.params
        self.unit = position_unit(self.system.robot)
        self.supply_voltage = min(d.voltage_limit for d in self.system.drives)
        self.limits = limits or TuningLimits()
        self.bounds = bounds or GainBounds()
        self.poses = [_Pose(self.system, p) for p in pts]
        self._cache: tuple[bytes, tuple] | None = None

    @property
    def start_gains(self) -> tuple[float, float, float]:
        """The first actuator's (k_pp, k_pv, T_iv): the default start."""
        act = self.system.robot.robot.actuated[0]
        kpp, kpv, tiv = (float(act.parameter(n)) for n in GAIN_NAMES)
        return kpp, kpv, tiv

    def design_only(self) -> TuningProblem:
        """The same problem at the design pose alone (sharing its models)."""
        sub = copy.copy(self)
        sub.poses, sub._cache = self.poses[:1], None
        return sub

    # ------------------------------------------------------------ figures
    def figures(self, log_gains: np.ndarray) -> tuple[Value, list[_Entry]]:
        """Bandwidth (value, grad) at the design pose and every constraint entry."""
        g = np.asarray(log_gains, dtype=float)
        key = g.tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        entries: list[_Entry] = []
        bw: Value | None = None
        for k, pm in enumerate(self.poses):
            ss = pm.closed.state_space(g)
            eig = eigen(ss)
            if k == 0:
                bw = bandwidth(Siso(ss, pm.refs, pm.z, eig))
            zeta, dzeta, lam = damping_ratios(ss, eig)
            for j in range(min(DAMPING_MODES, zeta.size)):
                entries.append(_Entry("min_damping", k, 0, float(zeta[j]), dzeta[j],
                                      float(abs(lam[j]) / (2 * math.pi))))
            pk = peak(Siso(ss, pm.force, pm.z, eig))
            entries.append(_Entry("max_peak_ratio", k, 0, pk.value / pm.compliance,
                                  pk.grad / pm.compliance, pk.at_hz))
            crossings: dict[str, list[Value]] = {}
            for loop, cuts in (("velocity", pm.velocity), ("position", pm.position)):
                for i, cut in enumerate(cuts, start=1):
                    siso = Siso(cut.state_space(g), [1.0], [1.0])
                    phase, gain = loop_margins(siso)
                    entries.append(_Entry(f"{loop}_phase_margin_deg", k, i, phase.value,
                                          phase.grad, phase.at_hz))
                    entries.append(_Entry(f"{loop}_gain_margin_db", k, i, gain.value, gain.grad,
                                          gain.at_hz))
                    ms = sensitivity_peak(siso)
                    entries.append(_Entry(f"{loop}_sensitivity_peak", k, i, ms.value, ms.grad,
                                          ms.at_hz))
                    crossings.setdefault(loop, []).append(crossover(siso))
            if self.limits.cascade_ratio > 0.0:
                for i, (fv, fp) in enumerate(zip(crossings["velocity"], crossings["position"],
                                                 strict=True), start=1):
                    ratio = fv.value / fp.value
                    grad = ratio * (fv.grad / fv.value - fp.grad / fp.value)
                    if not math.isfinite(ratio):
                        ratio, grad = (math.inf if math.isinf(fv.value) else 0.0), np.zeros(3)
                    entries.append(_Entry("cascade_ratio", k, i, ratio, grad, fp.value))
        # k_pv k_pp: the high-frequency gain from slider noise, and the step's voltage kick
        noise = math.exp(g[0] + g[1])
        entries.append(_Entry("noise_gain", 0, 0, noise, noise * np.array([1.0, 1.0, 0.0]),
                              math.inf))
        kick = noise * self.limits.step_m
        entries.append(_Entry("step_voltage", 0, 0, kick, kick * np.array([1.0, 1.0, 0.0]),
                              0.0))
        if bw is None:
            raise ConfigError("TuningProblem: no pose to evaluate, need at least one", key="pose")
        out = (bw, entries)
        self._cache = (key, out)
        return out

    def slack(self, entry: _Entry) -> tuple[float, np.ndarray]:
        """Normalised slack (>= 0 when met) of one entry and its gradient."""
        lim = self._limit(entry.name)
        if entry.name == "min_damping":
            scale = max(lim, 1e-4)
            return (entry.value - lim) / scale, entry.grad / scale
        if entry.name in UPPER_LOG_LIMITS:
            return math.log(lim) - math.log(entry.value), -entry.grad / entry.value
        if entry.name == "cascade_ratio":
            if entry.value <= 0.0 or not math.isfinite(entry.value):
                return (MARGIN_CAP if entry.value > 0.0 else -MARGIN_CAP), np.zeros(3)
            return math.log(entry.value) - math.log(lim), entry.grad / entry.value
        scale = 6.0 if entry.name.endswith("_db") else 30.0
        s = (entry.value - lim) / scale
        if not math.isfinite(s) or s > MARGIN_CAP:
            return MARGIN_CAP, np.zeros(3)
        return s, entry.grad / scale

    def _limit(self, name: str) -> float:
        return self.limits.limit(name, self.supply_voltage)

    # ------------------------------------------------------------ scipy
    def objective(self, log_gains: np.ndarray) -> float:
        """``-log f_b`` of the design pose."""
        bw = self.figures(log_gains)[0]
        return -math.log(bw.value) if math.isfinite(bw.value) else 50.0

    def objective_gradient(self, log_gains: np.ndarray) -> np.ndarray:
        """Exact gradient of :meth:`objective`."""
        bw = self.figures(log_gains)[0]
        return -bw.grad / bw.value if math.isfinite(bw.value) else np.zeros(3)

    def constraints(self, log_gains: np.ndarray) -> np.ndarray:
        """Every normalised slack (SLSQP inequality ``c >= 0``)."""
        return np.array([self.slack(e)[0] for e in self.figures(log_gains)[1]])

    def constraints_jacobian(self, log_gains: np.ndarray) -> np.ndarray:
        """Exact Jacobian of :meth:`constraints`."""
        return np.array([self.slack(e)[1] for e in self.figures(log_gains)[1]])

    # ------------------------------------------------------------ reports
    def assess(self, gains: Sequence[float] | dict[str, float]) -> Assessment:
        """Bandwidths and the worst value of every limit for (k_pp, k_pv, T_iv)."""
        vals = [gains[n] for n in GAIN_NAMES] if isinstance(gains, dict) else list(gains)
        g = np.log(np.asarray(vals, dtype=float))
        bw, entries = self.figures(g)
        pm = self.poses[0]
        slider = bandwidth(Siso(pm.closed.state_space(g), pm.ref1, pm.slider1)).value
        checks = []
        for name in LIMIT_OPTIONS:
            mine = [e for e in entries if e.name == name]
            if not mine:  # a lifted limit (cascade_ratio = 0)
                continue
            worst = min(mine, key=lambda e: self.slack(e)[0])
            s = self.slack(worst)[0]
            checks.append(LimitCheck(name, worst.value, self._limit(name),
                                     s >= -FEASIBILITY_TOLERANCE, s,
                                     self.poses[worst.pose].pose, worst.chain, worst.at_hz))
        return Assessment(dict(zip(GAIN_NAMES, (float(v) for v in vals), strict=True)),
                          bw.value, slider, tuple(checks))


@dataclass(frozen=True)
class TuningResult:
    """The tuned gains and how they compare with the paper's sets.

    Attributes:
        tuned: the optimum, assessed at the limits.
        start: the start gains, assessed.
        paper: the paper's nine sets, assessed at the same limits (empty on a robot that
            is not the paper's kind: :func:`paper_gain_sets`).
        limiting: the active limits and gain bounds at the optimum, most active first
            (e.g. ``"position_gain_margin_db, velocity_gain_margin_db"``).
        active_bounds: gain bounds active at the optimum, e.g. ``["kpp upper"]``.
        poses: the poses checked [m] (the first is the design pose).
        iterations: SLSQP iterations over every run.
        seconds: wall time of the optimisation [s].
        message: the optimiser's message.
    """

    tuned: Assessment
    start: Assessment
    paper: tuple[Assessment, ...]
    limiting: str
    active_bounds: list[str]
    poses: np.ndarray
    iterations: int
    seconds: float
    message: str = field(default="")

    @property
    def paper_best(self) -> Assessment | None:
        """The paper's set of widest bandwidth that meets every limit (else of all sets).

        None when no paper set was assessed (a robot that is not the paper's kind).
        """
        if not self.paper:
            return None
        ok = [a for a in self.paper if a.feasible]
        return max(ok or list(self.paper), key=lambda a: a.bandwidth_hz)


def _slsqp(problem: TuningProblem, x0: np.ndarray, maxiter: int) -> scipy.optimize.OptimizeResult:
    lb = problem.bounds.log_bounds()
    res = scipy.optimize.minimize(
        problem.objective, x0, jac=problem.objective_gradient, method="SLSQP", bounds=lb,
        constraints=[{"type": "ineq", "fun": problem.constraints,
                      "jac": problem.constraints_jacobian}],
        options={"maxiter": maxiter, "ftol": 1e-10})
    # every gain pinned by its bounds: scipy evaluates the point and reports no iterations
    res.setdefault("nit", 0)
    res.worst = float(np.min(problem.constraints(res.x)))
    return res


def _rank(res: scipy.optimize.OptimizeResult) -> tuple[int, float]:
    """Feasible first, then the wider bandwidth (infeasible: the smaller violation)."""
    feasible = res.worst >= -FEASIBILITY_TOLERANCE
    return (0, float(res.fun)) if feasible else (1, -res.worst)


def default_starts(problem: TuningProblem) -> tuple[tuple[float, ...], ...]:
    """The extra SLSQP starts of a tuning problem.

    :data:`DEFAULT_STARTS` on the paper's kind, else :data:`START_FACTORS` on the
    robot's own gains.
    """
    if is_paper_robot(problem.params):
        return DEFAULT_STARTS
    gains = problem.start_gains
    return tuple(tuple(g * f for g, f in zip(gains, factors, strict=True))
                 for factors in START_FACTORS)


def is_paper_robot(params: object) -> bool:
    """Whether a robot file is of the paper's kind (:data:`PAPER_KIND`).

    The paper's gain sets (in the linear Delta's units, (rad/s)/m), frequency pairs,
    calibration targets and trends are those of its linear Delta: the tuning and the
    report compare with them on that kind only.
    """
    return getattr(params, "kind", None) == PAPER_KIND


def paper_gain_sets(params: object) -> tuple[tuple[float, float, float], ...]:
    """The paper's gain sets to compare with: :data:`PAPER_GAIN_SETS` on its kind, else none."""
    return PAPER_GAIN_SETS if is_paper_robot(params) else ()


def tune(problem: TuningProblem, starts: Sequence[Sequence[float]] | None = None,
         maxiter: int = 200, progress: Callable[[str], None] | None = None,
         compare: Sequence[Sequence[float]] | None = None) -> TuningResult:
    """Maximise the bandwidth subject to the limits (SLSQP, exact gradients, log gains).

    The problem is not convex (several local optima), so SLSQP runs from every start at
    the design pose alone; the best of those runs is then polished with every pose's
    limits (falling back to the next best if the polish ends infeasible).

    Args:
        problem: the tuning problem.
        starts: (k_pp, k_pv, T_iv) sets to start from (default: the robot's gains and
            :func:`default_starts`), clipped into the bounds.
        maxiter: SLSQP iteration limit per run.
        progress: called with one line after every SLSQP run (a long tuning shows
            where it is).
        compare: (k_pp, k_pv, T_iv) sets assessed for comparison (default: the paper's
            on its kind, :func:`paper_gain_sets`).

    Raises:
        ConfigError: the limits cannot all be met within the bounds (key: the option of
            the most violated limit).
    """
    t0 = time.perf_counter()
    if starts is None:
        starts = (problem.start_gains, *default_starts(problem))
    lb = problem.bounds.log_bounds()
    lower, upper = [b[0] for b in lb], [b[1] for b in lb]
    x_starts: list[np.ndarray] = []
    for st in starts:  # clipped into the box, duplicates dropped
        x = np.clip(np.log(np.asarray(st, dtype=float)), lower, upper)
        if not any(np.allclose(x, y, rtol=0.0, atol=1e-9) for y in x_starts):
            x_starts.append(x)
    design = problem.design_only()

    def run(prob: TuningProblem, x: np.ndarray, what: str) -> scipy.optimize.OptimizeResult:
        res = _slsqp(prob, x, maxiter)
        if progress is not None:
            progress(f"{what}: {int(res.nit)} iterations, "
                     f"{'feasible' if res.worst >= -FEASIBILITY_TOLERANCE else 'infeasible'}, "
                     f"at {time.perf_counter() - t0:.1f} s")
        return res

    runs = sorted((run(design, x, f"start {k} of {len(x_starts)} (design pose)")
                   for k, x in enumerate(x_starts, start=1)), key=_rank)
    nit = sum(int(r.nit) for r in runs)
    best = runs[0]
    if len(problem.poses) > 1:
        for cand in runs:
            best = run(problem, cand.x, f"polish at all {len(problem.poses)} poses")
            nit += int(best.nit)
            if best.worst >= -FEASIBILITY_TOLERANCE:
                break
    seconds = time.perf_counter() - t0
    gains = np.exp(best.x)
    tuned = problem.assess(gains)
    _LOG.info("SLSQP: %s, %d iterations in all, %.2f s", best.message, nit, seconds)
    if not tuned.feasible:
        bad = min(tuned.checks, key=lambda ch: ch.slack)
        raise ConfigError(
            f"the limits cannot all be met within the gain bounds: at the closest gains found "
            f"(kpp {gains[0]:.6g}, kpv {gains[1]:.6g}, tiv {gains[2]:.6g}) {bad.name} = "
            f"{bad.value:.6g} against the limit {bad.limit:.6g} at pose {bad.pose.tolist()}; "
            f"relax {LIMIT_OPTIONS[bad.name]} or widen the gain ranges",
            key=LIMIT_OPTIONS[bad.name])
    active_bounds = [f"{n} {side}" for n, x, (lo, hi) in zip(GAIN_NAMES, best.x, lb, strict=True)
                     for side, edge in (("lower", lo), ("upper", hi))
                     if abs(x - edge) <= 1e-6 and lo < hi]
    active = [ch.name for ch in sorted(tuned.checks, key=lambda ch: ch.slack)
              if ch.slack <= ACTIVE_TOLERANCE]
    limiting = ", ".join(active + [f"bound {b}" for b in active_bounds]) or "none"
    start_a = problem.assess(np.exp(x_starts[0]))
    sets = paper_gain_sets(problem.params) if compare is None else compare
    paper = tuple(problem.assess(st) for st in sets)
    return TuningResult(tuned, start_a, paper, limiting, active_bounds,
                        np.array([p.pose for p in problem.poses]), nit, seconds,
                        str(best.message))


def worst_poses(params: RobotFile, count: int, grid_shape: tuple[int, int, int] = (5, 5, 1),
                options: RunOptions | None = None,
                bounds: np.ndarray | Sequence[Sequence[float]] | None = None) -> np.ndarray:
    """The ``count`` poses [m] of a coupled workspace map with the lowest first frequency.

    The map (:func:`pinflex.sweep.workspace_map.workspace_map`, ``coupled=True``, position
    loop, the robot's own gains) covers ``bounds`` ((3, 2) [m]; default the kind's
    workspace box, which a ``[robot] urdf`` robot lacks) with ``grid_shape`` points, run
    with ``options`` (executor, workers, progress).
    """
    whole_number("worst", count, minimum=0)
    if count == 0:
        return np.zeros((0, 3))
    box = None if bounds is None else np.asarray(bounds, dtype=float)
    result = workspace_map(params, make_grid(params, grid_shape, box),
                           ModesEvaluator(1, coupled=True), options)
    table = result.result.table
    f1 = table["f1"].to_numpy(zero_copy_only=False)
    pos = np.column_stack([table[a].to_numpy(zero_copy_only=False) for a in "xyz"])
    ok = np.flatnonzero(np.isfinite(f1))
    order = ok[np.argsort(f1[ok], kind="stable")]
    return pos[order[:count]]


def tuned_parameters(params: RobotFile, gains: dict[str, float]) -> RobotFile:
    """The robot file with the tuned gains in its own ``[control]`` table.

    (A ``[robot] urdf`` file's ``[control]`` overrides every actuator's gains.)
    """
    return params.with_values(**{f"control.{n}": float(gains[n]) for n in GAIN_NAMES})


def write_tuned_robot(params: RobotFile, gains: dict[str, float], path: str | Path) -> Path:
    """Write the robot file with the tuned gains (atomic)."""
    path = Path(path)
    if not path.parent.is_dir():
        raise ConfigError(f"cannot write '{path}': directory '{path.parent}' does not exist",
                          key="--out")
    return atomic_write_text(path, tuned_parameters(params, gains).to_toml())


__all__ = [
    "PAPER_GAIN_SETS",
    "Assessment",
    "GainBounds",
    "LimitCheck",
    "TuningLimits",
    "TuningProblem",
    "TuningResult",
    "clamped_compliance",
    "is_paper_robot",
    "paper_gain_sets",
    "position_unit",
    "tune",
    "tuned_parameters",
    "worst_poses",
    "write_tuned_robot",
    "z_reference_weights",
]
