r"""Calibration: identify robot-file parameters from measured platform-z natural frequencies.

**Targets.** The paper measured its frequencies on the platform-z frequency
response (20-sim, Figure 21) and by modal analysis (ADAMS). The model
frequencies matched here are therefore the *platform-z resonances*: the
mechanical modes (:meth:`pinflex.flexible.robot.ParallelRobot.modes`, servo loops open, rotors
free, undamped) whose residue in the driving-point FRF from a platform force
in z to the platform's z displacement,
``H_zz(w) = sum_k phi_zk^2 / (w_k^2 - w^2)`` with mass-normalised shapes
``phi``, carries at least :data:`RESIDUE_SHARE` of the sum of all residues.
Target ``j`` (ascending) is matched to the ``j``-th lowest such mode. For the
reference robot at the home pose these are the symmetric rod-bending mode of
the first cluster (214.79 Hz) and the symmetric drive mode, the three sliders
moving together on their gearbox springs (595.03 Hz); by the robot's
three-fold symmetry every other mode has a zero residue there.

**Any robot.** The robot file may be of any kind (:mod:`pinflex.robot_file`);
its robot is built through the kind registry (:func:`pinflex.flexible.robot.robot_of`),
the platform is its end effector (``z``: the end effector's world z, from the
position Jacobian of the equilibrium) and the pose defaults to its home pose.

**Free parameters** are dotted robot-file keys with float values
(``drive.transmission``, ``geometry.rod_spacing``, ``drive.gear_stiffness``,
...; a ``[robot] urdf`` file's are its ``[drive]``/``[control]`` overrides,
:mod:`pinflex.calibration.keys`), each with bounds, and, for a kind with a
``[rod]`` table, the derived :data:`TUBE_AT_FIXED_MASS`
(``rod.outer_diameter``): the rod becomes a tube of the same mass, its inner
diameter following from ``A = m / (rho L)``, so that only the bending
stiffness EI (and the rods' small section inertia) changes. There is no
joint-compliance key in the robot file.

**Sensitivities** ``d f / d p`` [Hz per unit of p] come from
``d f = d(w^2) / (8 pi^2 f)`` and, per key (:attr:`CalibrationResult.sensitivity_methods`):

- ``"exact"`` for the keys whose effect on the robot model has an exact partial
  (:func:`pinflex.calibration.keys.key_effect`: found by comparing the model rebuilt
  with the key changed, on any robot kind; e.g. the gearbox/rotor keys
  ``drive.gear_stiffness``, ``drive.gear_ratio``, ``drive.transmission``,
  ``drive.rotor_inertia`` of every actuator; flexible links' Young's modulus
  ``rod.youngs_modulus``; :data:`TUBE_AT_FIXED_MASS`; rigid masses and inertias such
  as ``platform.mass``, ``slider.mass``, ``hub.inertia``, ``elbow.mass``): the total
  derivative of the constrained eigenvalue at the moving equilibrium,
  ``d w^2/dp = phi^T (K' - w^2 M') phi - 2 mu^T J' phi``, with analytic partials,
  the equilibrium shift by the implicit function theorem and CasADi directional
  derivatives (:class:`pinflex.calibration.sensitivity.ExactSensitivity`). Nothing is
  differenced.
- ``"central differences"`` for every other key (a logged fallback): the
  eigenvalue formula ``d w^2/dp = psi^T (dK_r/dp - w^2 dM_r/dp) psi`` of the
  reduced pencil ``(N^T K N, N^T M N)`` with ``M_r``-normalised ``psi``, the
  matrix derivatives being central differences of the *matrices* of models
  rebuilt at ``p +- h``, ``h`` = :data:`RELATIVE_STEP` of the value, in the
  smoothly varying basis ``N(p) = (I - J^+ J)(p) N_0`` (one-sided second order
  near a bound); truncation ``O(h^2)``, ~1e-8 relative. Each such key costs two
  model builds per Jacobian.

The solution does not depend on the Jacobian's accuracy (the residual is
driven to round-off); exact sensitivities make it cheaper and the reported
identifiability exact.

**Solver.** ``scipy.optimize.least_squares`` (trust-region reflective, bounds)
on the relative residuals ``(f_model - f_target) / f_target`` in variables
scaled by their initial values. The result reports the residual, and the
identifiability: the normalised sensitivity matrix ``S_ij = d ln f_i / d ln p_j``,
its rank and condition number.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, Generic, TypeVar

import numpy as np
import scipy.linalg
import scipy.optimize

from pinflex._display import vector
from pinflex.calibration import sensitivity as _exact
from pinflex.calibration.keys import (
    TUBE_AT_FIXED_MASS,
    KeyEffect,
    check_key,
    key_effect,
    parameter_value,
    with_parameters,
)
from pinflex.exceptions import ConfigError
from pinflex.flexible.modal import Equilibrium
from pinflex.flexible.robot import Robot, robot_of
from pinflex.robot_file import RobotFile, plausible_range

log = logging.getLogger(__name__)

RESIDUE_SHARE = 1e-4
"""Share of the platform-z residues a mode must carry to count as a platform-z resonance."""

RIGID_BODY_HZ = 1.0
"""Modes below this frequency [Hz] are rigid-body modes (the free rotors)."""

RELATIVE_STEP = 1e-4
"""Step of the central differences of the matrices (fallback keys), relative to the value."""

EXACT = "exact"
"""Sensitivity method: analytic partials, implicit equilibrium shift, CasADi derivatives."""

CENTRAL_DIFFERENCES = "central differences"
"""Sensitivity method (fallback): differences of the matrices of rebuilt models."""

RANK_TOLERANCE = 1e-8
"""Singular values of S below this times the largest count as zero (rank)."""

BOUND_TOLERANCE = 1e-6
"""A value within this relative distance of a bound is on the bound."""

SENSITIVITY_FLOOR = 1e-6
"""Singular values of S (d ln f / d ln p) below this count as zero however large the others:
a parameter that moves no frequency by a millionth of its own relative change is not seen."""

DEFAULT_BOUND_FACTOR = 2.0
"""Default bounds of a free parameter: [x0 / factor, x0 * factor]."""

SOLVER_TOLERANCE = 1e-14
"""ftol, xtol and gtol of least_squares."""


@dataclass(frozen=True)
class FreeParameter:
    """A parameter to identify: dotted robot-file key and bounds (None: the default)."""

    key: str
    lower: float | None = None
    upper: float | None = None


@dataclass(frozen=True)
class PlatformModes:
    """The platform-z resonances of the mechanical subsystem at one pose.

    Attributes:
        frequencies_hz: the selected modes, ascending [Hz].
        residues: their platform-z residues phi_z^2 [1/kg].
        shares: their shares of the sum of residues.
        mode_indices: their indices among the elastic modes.
    """

    frequencies_hz: np.ndarray
    residues: np.ndarray
    shares: np.ndarray
    mode_indices: np.ndarray


P = TypeVar("P", bound=RobotFile)
"""The robot-file object a calibration starts from and returns (any kind)."""


@dataclass(frozen=True)
class CalibrationResult(Generic[P]):
    """Identified parameters with the fit's residual and identifiability.

    Attributes:
        keys: the free parameters' keys.
        initial: their initial values.
        values: their identified values.
        lower, upper: their bounds.
        target_hz: the measured frequencies [Hz].
        model_hz: the calibrated model's platform-z resonances [Hz].
        initial_hz: the initial model's platform-z resonances [Hz].
        relative_residuals: (model - target) / target per frequency.
        sensitivity: S_ij = d ln f_i / d ln p_j at the solution.
        singular_values: of S.
        rank: numerical rank of S (RANK_TOLERANCE relative, SENSITIVITY_FLOOR absolute).
        condition: sigma_max / sigma_min of S (inf when rank-deficient).
        identifiable: rank equals the number of free parameters.
        params: the calibrated robot file (of the kind of the initial one).
        evaluations: model builds (1 per residual, plus 2 per central-difference key
            with the Jacobian).
        message: the solver's message.
        derived: derived values of the calibrated robot (the tube's inner diameter, EI).
        sensitivity_methods: per key, ``"exact"`` or ``"central differences"``.
    """

    keys: tuple[str, ...]
    initial: np.ndarray
    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    target_hz: np.ndarray
    model_hz: np.ndarray
    initial_hz: np.ndarray
    relative_residuals: np.ndarray
    sensitivity: np.ndarray
    singular_values: np.ndarray
    rank: int
    condition: float
    identifiable: bool
    params: P
    evaluations: int
    message: str
    derived: dict[str, float] = field(default_factory=dict)
    sensitivity_methods: dict[str, str] = field(default_factory=dict)

    @property
    def max_relative_residual(self) -> float:
        """Largest |relative residual|."""
        return float(np.max(np.abs(self.relative_residuals)))

    @property
    def at_bounds(self) -> dict[str, float]:
        """The free parameters that ended on a bound (key to that bound's value)."""
        out = {}
        for k, v, lo, hi in zip(self.keys, self.values, self.lower, self.upper, strict=True):
            for bound in (lo, hi):
                if abs(v - bound) <= BOUND_TOLERANCE * max(abs(bound), 1e-300):
                    out[k] = float(bound)
        return out

    def unmet_targets(self, max_relative_residual: float) -> list[str]:
        """One clause per target frequency whose residual exceeds ``max_relative_residual``."""
        return [f"target {t:.6g} Hz: the model gives {m:.6g} Hz (relative residual {r:+.3g})"
                for t, m, r in zip(self.target_hz, self.model_hz, self.relative_residuals,
                                   strict=True) if abs(r) > max_relative_residual]

    def to_dict(self) -> dict:
        """Plain values for JSON."""
        return {
            "parameters": {k: float(v) for k, v in zip(self.keys, self.values, strict=True)},
            "initial": {k: float(v) for k, v in zip(self.keys, self.initial, strict=True)},
            "bounds": {k: [float(lo), float(hi)]
                       for k, lo, hi in zip(self.keys, self.lower, self.upper, strict=True)},
            "derived": dict(self.derived),
            "target_hz": self.target_hz.tolist(),
            "model_hz": self.model_hz.tolist(),
            "initial_hz": self.initial_hz.tolist(),
            "relative_residuals": self.relative_residuals.tolist(),
            "max_relative_residual": self.max_relative_residual,
            "sensitivity": self.sensitivity.tolist(),
            "singular_values": self.singular_values.tolist(),
            "rank": self.rank,
            "condition": self.condition if math.isfinite(self.condition) else None,
            "identifiable": self.identifiable,
            "evaluations": self.evaluations,
            "message": self.message,
            "sensitivity_methods": dict(self.sensitivity_methods),
        }


# ------------------------------------------------------------ parameters
def _bounds(params: RobotFile, free: FreeParameter, robot: Robot) -> tuple[float, float]:
    x0 = parameter_value(params, free.key, robot)
    if free.key == TUBE_AT_FIXED_MASS:  # a Delta kind's (check_key)
        delta: Any = params
        solid = math.sqrt(4.0 * delta.rod.mass / (delta.rod.density * delta.geometry.rod_length)
                          / math.pi)
        lo_default, hi_default = solid, DEFAULT_BOUND_FACTOR * x0
    else:
        lo_default, hi_default = sorted((x0 / DEFAULT_BOUND_FACTOR, x0 * DEFAULT_BOUND_FACTOR))
    lo = lo_default if free.lower is None else float(free.lower)
    hi = hi_default if free.upper is None else float(free.upper)
    if free.key == TUBE_AT_FIXED_MASS and lo < solid * (1.0 - 1e-12):
        raise ConfigError(f"bounds of {free.key}: lower = {lo!r} is below the solid rod's "
                          f"diameter {solid:.6g} m", key=free.key)
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ConfigError(f"bounds of {free.key}: [{lo!r}, {hi!r}] must be finite with "
                          "lower < upper", key=free.key)
    if not lo <= x0 <= hi:
        raise ConfigError(f"{free.key} = {x0!r}: the initial value must lie within its bounds "
                          f"[{lo!r}, {hi!r}]", key=free.key)
    plausible = plausible_range(params, free.key)
    if plausible is not None and not (plausible[0] <= lo and hi <= plausible[1]
                                      and (lo > 0.0 or plausible[0] == 0.0)):
        raise ConfigError(f"bounds of {free.key}: [{lo!r}, {hi!r}] leave its plausible range "
                          f"[{plausible[0]:g}, {plausible[1]:g}] {plausible[2]}", key=free.key)
    return lo, hi


# ----------------------------------------------------------------- modes
@dataclass(frozen=True)
class _Pencil:
    """Mass, stiffness and constraint Jacobian of one model at the equilibrium at a pose."""

    mass: np.ndarray
    stiffness: np.ndarray
    jacobian: np.ndarray
    platform_z: np.ndarray
    robot: Robot
    equilibrium: Equilibrium


def _pencil(params: RobotFile, pose: np.ndarray | None) -> _Pencil:
    robot = robot_of(params)
    eq = robot.equilibrium(robot.home_pose if pose is None else pose)
    modes = robot.mechanical_modes
    mass, stiff, _, jac = modes.matrices(eq)
    terms = modes.terms_at(eq)
    z_row = np.zeros(mass.shape[0])  # the end effector's z displacement per coordinate
    z_row[: modes.mech.nx] = terms.position_jacobian[2]
    return _Pencil(mass, stiff, jac, z_row, robot, eq)


def _reduced(p: _Pencil, basis0: np.ndarray | None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    if basis0 is None:
        basis = scipy.linalg.null_space(p.jacobian)
    else:
        proj = np.eye(p.jacobian.shape[1]) - np.linalg.pinv(p.jacobian, rcond=1e-12) @ p.jacobian
        basis = proj @ basis0
    m_r = basis.T @ p.mass @ basis
    k_r = basis.T @ p.stiffness @ basis
    return 0.5 * (m_r + m_r.T), 0.5 * (k_r + k_r.T), basis


def _select(freq: np.ndarray, phi_z: np.ndarray, count: int) -> PlatformModes:
    elastic = np.flatnonzero(freq >= RIGID_BODY_HZ)
    res = phi_z[elastic] ** 2
    share = res / max(float(res.sum()), 1e-300)
    keep = np.flatnonzero(share >= RESIDUE_SHARE)[:count]
    if keep.size < count:
        raise ConfigError(
            f"the model has {keep.size} platform-z resonances (residue share >= {RESIDUE_SHARE}),"
            f" fewer than the {count} targets", key="target_hz")
    idx = elastic[keep]
    return PlatformModes(freq[idx], res[keep], share[keep], idx)


def platform_z_modes(params: RobotFile, pose: Sequence[float] | None = None,
                     count: int = 2) -> PlatformModes:
    """The ``count`` lowest platform-z resonances of the mechanical subsystem (module docstring).

    Args:
        params: the robot file (any kind).
        pose: end-effector position [m] (default: the robot's home pose).
        count: how many.
    """
    pencil = _pencil(params, _pose(pose))
    m_r, k_r, basis = _reduced(pencil, None)
    lam, vec = scipy.linalg.eigh(k_r, m_r)
    freq = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
    return _select(freq, pencil.platform_z @ (basis @ vec), count)


# ------------------------------------------------------------ evaluation
def key_effects(params: RobotFile, keys: Sequence[str],
                robot: Robot | None = None) -> dict[str, KeyEffect]:
    """What each key moves in the robot of ``params`` (see :func:`.keys.key_effect`)."""
    robot = robot_of(params) if robot is None else robot
    return {k: key_effect(params, k, robot) for k in keys}


def sensitivity_methods(params: RobotFile, keys: Sequence[str], exact: bool = True,
                        robot: Robot | None = None) -> dict[str, str]:
    """How the sensitivity of each key is computed: :data:`EXACT` or :data:`CENTRAL_DIFFERENCES`.

    Args:
        params: the robot file (any kind).
        keys: free-parameter keys.
        exact: use the exact sensitivities where available (``False``: differences for all).
        robot: the robot of ``params``, when built.
    """
    effects = key_effects(params, keys, robot) if exact else {}
    return {k: EXACT if exact and effects[k].exact else CENTRAL_DIFFERENCES for k in keys}


class _Evaluator:
    """Frequencies and their sensitivities (module docstring), cached per parameter vector."""

    def __init__(self, params: RobotFile, keys: Sequence[str], lower: np.ndarray,
                 upper: np.ndarray, pose: np.ndarray | None, count: int, exact: bool = True,
                 robot: Robot | None = None) -> None:
        self.params, self.keys, self.pose, self.count = params, list(keys), pose, count
        self.lower, self.upper = lower, upper
        self.evaluations = 0
        self._cache: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}
        self.effects = key_effects(params, self.keys, robot) if exact else {}
        self.methods = {k: EXACT if exact and self.effects[k].exact else CENTRAL_DIFFERENCES
                        for k in self.keys}
        self._exact = [j for j, k in enumerate(self.keys) if self.methods[k] == EXACT]
        for key, method in self.methods.items():
            if method != EXACT:
                reason = self.effects[key].reason if key in self.effects else "asked for"
                log.info("sensitivity of %s: central differences of the matrices of rebuilt "
                         "models (relative step %g): no exact one (%s)", key, RELATIVE_STEP,
                         reason)

    def _model(self, values: np.ndarray) -> _Pencil:
        self.evaluations += 1
        values_by_key = dict(zip(self.keys, values, strict=True))
        return _pencil(with_parameters(self.params, values_by_key), self.pose)

    def __call__(self, values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(frequencies [Hz], d f / d p [Hz per unit]) at ``values``."""
        key = np.asarray(values, float).tobytes()
        if key in self._cache:
            return self._cache[key]
        values = np.asarray(values, float)
        p0 = self._model(values)
        m0, k0, basis0 = _reduced(p0, None)
        lam, vec = scipy.linalg.eigh(k0, m0)
        freq = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
        sel = _select(freq, p0.platform_z @ (basis0 @ vec), self.count)
        self._check_simple(lam, sel.mode_indices)
        psi = vec[:, sel.mode_indices]
        lam_sel = lam[sel.mode_indices]
        dfdp = np.zeros((self.count, len(self.keys)))
        if self._exact:
            exact = _exact.ExactSensitivity(p0.robot, p0.equilibrium, self.effects)
            dlam = exact.eigenvalue_derivatives(
                basis0 @ psi, lam_sel, [self.keys[j] for j in self._exact])
            dfdp[:, self._exact] = dlam / (8.0 * np.pi**2 * sel.frequencies_hz[:, None])
        for j in range(len(self.keys)):
            if j in self._exact:
                continue
            dm, dk = self._matrix_derivatives(values, j, basis0, m0, k0)
            dlam = np.einsum("ik,ij,jk->k", psi, dk, psi) - lam_sel * np.einsum(
                "ik,ij,jk->k", psi, dm, psi)
            dfdp[:, j] = dlam / (8.0 * np.pi**2 * sel.frequencies_hz)
        out = (sel.frequencies_hz, dfdp)
        self._cache[key] = out
        return out

    def frequencies(self, values: np.ndarray) -> np.ndarray:
        """The platform-z resonances [Hz] at ``values`` (no sensitivities)."""
        pencil = self._model(np.asarray(values, float))
        m_r, k_r, basis = _reduced(pencil, None)
        lam, vec = scipy.linalg.eigh(k_r, m_r)
        freq = np.sqrt(np.clip(lam, 0.0, None)) / (2.0 * np.pi)
        return _select(freq, pencil.platform_z @ (basis @ vec), self.count).frequencies_hz

    def _matrix_derivatives(self, values, j, basis0, m0, k0):
        h = RELATIVE_STEP * max(abs(values[j]), 1e-12)
        def at(step: float):
            v = values.copy()
            v[j] += step
            m, k, _ = _reduced(self._model(v), basis0)
            return m, k
        if values[j] - h >= self.lower[j] and values[j] + h <= self.upper[j]:
            (mp, kp), (mm, km) = at(h), at(-h)
            return (mp - mm) / (2 * h), (kp - km) / (2 * h)
        sign = 1.0 if values[j] - h < self.lower[j] else -1.0
        (m1, k1), (m2, k2) = at(sign * h), at(2 * sign * h)
        return (sign * (-3 * m0 + 4 * m1 - m2) / (2 * h),
                sign * (-3 * k0 + 4 * k1 - k2) / (2 * h))

    @staticmethod
    def _check_simple(lam: np.ndarray, idx: np.ndarray) -> None:
        for k in idx:
            gaps = np.abs(np.delete(lam, k) - lam[k]) / max(abs(lam[k]), 1e-300)
            if gaps.size and gaps.min() < 1e-9:
                log.warning("target mode %d is (nearly) repeated: its sensitivity is not unique",
                            int(k))


# --------------------------------------------------------------- solving
def _pose(pose: Sequence[float] | None) -> np.ndarray | None:
    if pose is None:
        return None
    point = np.asarray(pose, float).ravel()
    if point.shape != (3,) or not np.all(np.isfinite(point)):
        raise ConfigError(f"pose = {vector(pose)}: need 3 finite coordinates [m]",
                          key="pose")
    return point


def sensitivities(params: RobotFile, keys: Sequence[str],
                  pose: Sequence[float] | None = None, count: int = 2,
                  exact: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Platform-z resonances [Hz] and their derivatives d f_i / d p_j [Hz per unit] at ``params``.

    ``exact=False`` uses the central differences of the matrices for every key
    (:func:`sensitivity_methods` tells which method each key gets). ``pose``: the
    end-effector position [m] (default: the robot's home pose).
    """
    for key in keys:
        check_key(params, key)
    robot = robot_of(params)
    x0 = np.array([parameter_value(params, k, robot) for k in keys])
    ev = _Evaluator(params, keys, np.full(len(keys), -np.inf), np.full(len(keys), np.inf),
                    _pose(pose), count, exact, robot)
    return ev(x0)


def calibrate(
    params: P,
    target_hz: Sequence[float],
    free: Sequence[FreeParameter | str],
    pose: Sequence[float] | None = None,
    progress: Callable[[int, float], None] | None = None,
    max_evaluations: int = 40,
) -> CalibrationResult[P]:
    """Identify ``free`` so that the platform-z resonances equal ``target_hz`` (ascending).

    Args:
        params: the initial robot file, of any kind (its values are the starting point).
        target_hz: measured frequencies [Hz], matched in ascending order to the lowest
            platform-z resonances (module docstring).
        free: the free parameters (keys or :class:`FreeParameter` with bounds).
        pose: end-effector position of the measurement [m] (default: the home pose).
        progress: called as ``progress(evaluation, max |relative residual|)``.
        max_evaluations: most residual evaluations of the solver.

    The Jacobian is exact for the keys with an exact partial on the robot
    (:func:`~pinflex.calibration.keys.key_effect`) and central differences of the matrices
    otherwise (``result.sensitivity_methods``).
    """
    targets = np.sort(np.asarray(target_hz, dtype=float).ravel())
    if targets.size == 0 or not np.all(np.isfinite(targets)) or np.any(targets <= 0):
        raise ConfigError(f"target_hz = {vector(target_hz)}: need positive frequencies [Hz]",
                          key="target_hz")
    frees = [FreeParameter(f) if isinstance(f, str) else f for f in free]
    if not frees:
        raise ConfigError("calibrate: name at least one free parameter", key="free")
    keys = tuple(f.key for f in frees)
    if len(set(keys)) != len(keys):
        raise ConfigError(f"free parameters {list(keys)}: each may be named once", key="free")
    for key in keys:
        check_key(params, key)
    robot = robot_of(params)
    bounds = np.array([_bounds(params, f, robot) for f in frees])
    x0 = np.array([parameter_value(params, k, robot) for k in keys])
    ev = _Evaluator(params, keys, bounds[:, 0], bounds[:, 1], _pose(pose), targets.size,
                    robot=robot)
    scale = np.where(np.abs(x0) > 0, np.abs(x0), 1.0)
    f_init = ev(x0)[0]

    def fun(u: np.ndarray) -> np.ndarray:
        f, _ = ev(u * scale)
        r = (f - targets) / targets
        if progress is not None:
            progress(ev.evaluations, float(np.max(np.abs(r))))
        return r

    def jac(u: np.ndarray) -> np.ndarray:
        _, dfdp = ev(u * scale)
        return dfdp * scale[None, :] / targets[:, None]

    sol = scipy.optimize.least_squares(
        fun, x0 / scale, jac=jac, bounds=(bounds[:, 0] / scale, bounds[:, 1] / scale),
        method="trf", ftol=SOLVER_TOLERANCE, xtol=SOLVER_TOLERANCE, gtol=SOLVER_TOLERANCE,
        max_nfev=max_evaluations, x_scale=1.0)
    values = np.clip(sol.x * scale, bounds[:, 0], bounds[:, 1])
    f_model, dfdp = ev(values)
    sens = dfdp * values[None, :] / f_model[:, None]
    sv = np.linalg.svd(sens, compute_uv=False)
    tol = max(RANK_TOLERANCE * sv.max(initial=0.0), SENSITIVITY_FLOOR)
    rank = int(np.count_nonzero(sv > tol))
    condition = float(sv[0] / sv[-1]) if rank == len(keys) and sv[-1] > 0 else math.inf
    calibrated = with_parameters(params, dict(zip(keys, values, strict=True)))
    derived = {}
    if TUBE_AT_FIXED_MASS in keys:
        derived = {"rod.inner_diameter": calibrated.rod.inner_diameter,
                   "rod.bending_stiffness": calibrated.rod_bending_stiffness}
    return CalibrationResult(
        keys, x0, values, bounds[:, 0], bounds[:, 1], targets, f_model, f_init,
        (f_model - targets) / targets, sens, sv, rank, condition, rank == len(keys),
        calibrated, ev.evaluations, str(sol.message), derived, dict(ev.methods))


__all__ = [
    "CENTRAL_DIFFERENCES",
    "EXACT",
    "RESIDUE_SHARE",
    "TUBE_AT_FIXED_MASS",
    "CalibrationResult",
    "FreeParameter",
    "PlatformModes",
    "calibrate",
    "parameter_value",
    "platform_z_modes",
    "key_effects",
    "sensitivities",
    "sensitivity_methods",
    "with_parameters",
]
