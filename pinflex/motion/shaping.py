r"""Input shaping of end-effector moves: the excited modes, a robust shaper, the shaped move.

**Which modes a move excites.** At a pose ``p`` the coupled linear model
(:func:`~pinflex.coupled.linearization.coupled_linear_model`) maps the chain
commands ``u`` to the end-effector position ``y``. A platform trajectory ``p(t)``
along the unit direction ``e`` commands ``u(s) = (K_0 + s K_1) e p(s)``: ``K_0`` is
the derivative of the commands with respect to the pose (position references),
``K_1`` with respect to the platform velocity (speed references); both are taken
from :func:`~pinflex.coupled.simulate.reference_function` itself, so whatever
the robot's inverse kinematics and servo configuration, the model sees the
commands the simulation sees. With the right and left eigenvectors ``v_k``,
``w_k`` (``w_k^T v_k = 1``) the end-effector response has the residues

.. math::

    R_k = C_y v_k \; w_k^T B_u (K_0 + \lambda_k K_1) e ,

and two integrations by parts of the modal convolution show that a
rest-to-rest move with acceleration ``a(t)`` leaves mode ``k`` ringing with the
amplitude ``2 |R_k / lambda_k^2| |A(lambda_k)|``, ``A`` the Laplace transform
of ``a``. The **participation** ``|R_k| / |lambda_k|^2`` [s] (end-effector metres
of vibration per m/s of acceleration spectrum) is the move-independent part;
a mode is *excited* when its participation is at least :data:`SELECT_FRACTION`
of the largest at that pose. The excited modes of every pose along the move
(and, optionally, of workspace poses) are grouped into frequency bands
(:func:`mode_bands`: sorted frequencies split where neighbours differ by more
than :data:`BAND_GAP`), each band shaped by
:func:`~pinflex.motion.shapers.robust_design` at its lowest damping ratio, and
the band shapers convolved.

**Shaped move.** :class:`ShapedTrajectory` is the exact convolution of a
trajectory with the impulse train, ``sum_i A_i p(t - t_i)`` (and likewise its
velocity and acceleration), so the commands stay analytic; it lasts the
shaper's duration longer (the *added delay*).

**Verification** (:func:`verify_move`): the nonlinear coupled system is
simulated (compiled fixed-step RK4) from rest at the start pose; the residual
vibration is measured after the command has arrived and the servo's real poles
have settled (:func:`settle_delay`), over ``window`` seconds: per axis the
end-effector path is split into its least-squares quadratic in time (the
*creep*: the servo's slow approach, a tracking lag that no shaper changes) and
the rest (the *vibration*), and each is the Euclidean norm of the per-axis half
peak-to-peak excursion. Modes above ~2/window [Hz] are vibration; a constant
offset counts as neither. Peak currents and voltages are the largest absolute
ones over the simulation.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from pinflex._checks import in_range, positive, whole_number
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.simulate import SimulationResult, reference_function, simulate
from pinflex.coupled.system import CoupledSystem, OperatingPoint
from pinflex.exceptions import ConfigError
from pinflex.linear.model import LinearModel
from pinflex.motion.shapers import (
    DEFAULT_VTOL,
    EI_KINDS,
    KIND_NAMES,
    Shaper,
    convolve,
    robust_design,
    worst_case_residual,
)
from pinflex.motion.trajectories import Trajectory, Vectors

log = logging.getLogger(__name__)

SELECT_FRACTION = 0.05
"""A mode is excited when its participation is at least this fraction of the largest [-]."""

BAND_GAP = 0.25
"""Excited frequencies more than this apart (relative) start a new band [-]."""

DEFAULT_TOLERANCE = 0.05
"""Worst residual vibration over every band that ``kind="best"`` asks of a shaper [-]
(5 %: a 20x cut at every frequency of the band, on the linear model)."""

PERIODS = {"zv": 0.5, "mzv": 0.75, "zvd": 1.0, "ei": 1.0, "2hump_ei": 1.5}
"""Duration of each undamped single-mode shaper in periods of its design frequency [-]."""

PRUNE_FACTOR = 0.9
"""``"best"`` skips a kind whose duration bound ``PRUNE_FACTOR sum_b PERIODS / f_max,b``
already exceeds the shortest shaper found within tolerance (a robust design frequency
lies in its band and damping only lengthens a shaper; 0.9 leaves room for the damped
EI solutions, whose durations differ from the undamped by a few per cent)."""

PROBE_STEP_M = 1e-6
"""Central-difference step of the command's pose derivative [m] (the inverse
kinematics is smooth: truncation ~1e-12 relative, rounding ~1e-10)."""

DEFAULT_WINDOW_S = 0.2
"""Time after arrival over which the residual vibration is measured [s]."""

SETTLE_DECAY = 100.0
"""The servo's non-oscillatory settling (its real closed-loop poles: a tracking lag, not
a vibration) is waited out until it has decayed by this factor [-]."""

MIN_FREQUENCY_HZ = 0.5
"""Oscillatory pairs below this are not shaped (drifts and integrators) [Hz]."""


# --------------------------------------------------------------- excited modes
@dataclass(frozen=True)
class ExcitedMode:
    """One oscillatory mode of the coupled model at a pose, and its share in a move direction.

    Attributes:
        pose: platform position [m].
        frequency_hz: undamped natural frequency ``|lambda| / 2 pi`` [Hz].
        damping_ratio: ``-Re(lambda) / |lambda|`` [-].
        participation: ``|R_k| / |lambda_k|^2`` [s] (module docstring).
        relative: participation over the largest one at this pose [-].
    """

    pose: np.ndarray
    frequency_hz: float
    damping_ratio: float
    participation: float
    relative: float


class _Probe:
    """A platform reference with a constant velocity: ``p(t) = p0 + t v``, no acceleration."""

    def __init__(self, pose: np.ndarray, velocity: np.ndarray, moving: bool) -> None:
        self.pose, self.velocity, self.moving = pose, velocity, moving

    def sample(self, t: np.ndarray) -> Vectors:
        t = np.atleast_1d(np.asarray(t, dtype=float))
        pose = self.pose + (t[:, None] * self.velocity if self.moving else 0.0 * t[:, None])
        return pose, np.tile(self.velocity, (t.size, 1)) * (not self.moving), np.zeros((t.size, 3))


def command_derivatives(cs: CoupledSystem, op: OperatingPoint,
                        direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(K_0 e, K_1 e)``: the chain commands' derivatives along a platform direction.

    Args:
        cs: the coupled system.
        op: the operating point at the pose.
        direction: unit platform direction ``e`` (3,) [-].

    Returns:
        The derivative of the commands with respect to the pose along ``e``
        [command units per m] and with respect to the velocity along ``e``
        [command units per m/s], each (n_chains * n_commands,).
    """
    h = PROBE_STEP_M
    moving = reference_function(cs, op, _Probe(op.pose, direction, moving=True))
    k0 = (moving(np.array([h]))[0][0] - moving(np.array([-h]))[0][0]) / (2.0 * h)
    held = reference_function(cs, op, _Probe(op.pose, np.zeros(3), moving=False))
    rate = reference_function(cs, op, _Probe(op.pose, direction, moving=False))
    k1 = rate(np.zeros(1))[0][0] - held(np.zeros(1))[0][0]
    return k0, k1


def _unit(direction: Sequence[float] | np.ndarray) -> np.ndarray:
    e = np.asarray(direction, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(e)) if e.shape == (3,) and np.all(np.isfinite(e)) else 0.0
    if norm == 0.0:
        raise ConfigError(f"direction = {np.asarray(direction).tolist()!r}: need three finite "
                          "numbers, not all zero", key="direction")
    return e / norm


def end_effector_rows(model: LinearModel) -> np.ndarray:
    """Rows of the outputs ``platform_x|y|z`` of a coupled linear model (3,)."""
    return np.array([model.output_index(f"platform_{a}") for a in "xyz"])


def excited_modes(cs: CoupledSystem, pose: Sequence[float] | np.ndarray,
                  direction: Sequence[float] | np.ndarray,
                  op: OperatingPoint | None = None) -> list[ExcitedMode]:
    """Every oscillatory mode at a pose with its participation in a move along ``direction``.

    Args:
        cs: the coupled system.
        pose: platform position [m].
        direction: the move's direction (3,), any length but zero.
        op: the operating point at ``pose`` when already computed.

    Returns:
        The modes above :data:`MIN_FREQUENCY_HZ`, ascending by frequency.

    Raises:
        ConfigError: a zero direction, or the closed loop is unstable at this pose.
        UnreachablePoseError: the pose is outside the workspace.
    """
    e = _unit(direction)
    op = cs.operating_point(np.asarray(pose, dtype=float)) if op is None else op
    model = coupled_linear_model(cs, op=op)
    k0, k1 = command_derivatives(cs, op, e)
    n_cmd = k0.size
    lam, right = np.linalg.eig(model.A)
    unstable = lam.real > 1e-9 * np.maximum(np.abs(lam), 1.0)
    if np.any(unstable):
        worst = lam[np.argmax(lam.real)]
        raise ConfigError(
            f"the closed loop is unstable at pose {np.round(op.pose, 6).tolist()} m (eigenvalue "
            f"{worst.real:.4g} {worst.imag:+.4g}j 1/s): check the [control] gains and the loop",
            key="control")
    left = np.linalg.inv(right)  # rows: left eigenvectors with w_k^T v_k = 1
    c_y = model.C[end_effector_rows(model)]
    b_u = model.B[:, :n_cmd]
    modes = []
    for k in np.flatnonzero(lam.imag > 0.0):
        f = abs(lam[k]) / (2.0 * math.pi)
        if f < MIN_FREQUENCY_HZ:
            continue
        drive = left[k] @ b_u @ (k0 + lam[k] * k1)
        residue = c_y @ right[:, k] * drive
        participation = float(np.linalg.norm(residue)) / abs(lam[k]) ** 2
        modes.append((f, -lam[k].real / abs(lam[k]), participation))
    if not modes:
        return []
    top = max(m[2] for m in modes)
    return [ExcitedMode(np.asarray(op.pose, dtype=float), f, z, p, p / top if top > 0 else 0.0)
            for f, z, p in sorted(modes)]


# ---------------------------------------------------------------------- bands
@dataclass(frozen=True)
class ModeBand:
    """Excited modes grouped by frequency: what one factor of the shaper must cover.

    Attributes:
        f_min, f_max: lowest and highest natural frequency in the band [Hz].
        damping_ratio: lowest damping ratio in the band [-] (the design's).
        participation: largest participation of a mode in the band [s].
        count: number of (pose, mode) samples in the band.
    """

    f_min: float
    f_max: float
    damping_ratio: float
    participation: float
    count: int


def mode_bands(modes: Sequence[ExcitedMode], fraction: float = SELECT_FRACTION,
               gap: float = BAND_GAP) -> list[ModeBand]:
    """The frequency bands of the excited modes (relative participation >= ``fraction``).

    Args:
        modes: modes of one or more poses (:func:`excited_modes`).
        fraction: selection threshold on the relative participation, in (0, 1].
        gap: neighbouring excited frequencies more than ``gap`` apart (relative to
            the lower) start a new band, > 0.

    Returns:
        The bands, ascending by frequency (empty when nothing is excited).
    """
    in_range("fraction", fraction, 0.0, 1.0, open_low=True)
    positive("gap", gap)
    chosen = sorted((m for m in modes if m.relative >= fraction), key=lambda m: m.frequency_hz)
    groups: list[list[ExcitedMode]] = []
    for m in chosen:
        if groups and m.frequency_hz <= groups[-1][-1].frequency_hz * (1.0 + gap):
            groups[-1].append(m)
        else:
            groups.append([m])
    return [ModeBand(g[0].frequency_hz, g[-1].frequency_hz, min(m.damping_ratio for m in g),
                     max(m.participation for m in g), len(g)) for g in groups]


# --------------------------------------------------------------------- design
@dataclass(frozen=True)
class BandDesign:
    """The shaper factor of one band, and its worst residual vibration over the band [-]."""

    band: ModeBand
    shaper: Shaper
    worst_case: float


@dataclass(frozen=True)
class ShaperDesign:
    """A multi-band shaper and how it was chosen.

    Attributes:
        shaper: the convolution of the band factors.
        kind: the single-mode kind used for every band.
        bands: per band, the factor and its worst V over the band.
        worst_case: the largest V of the whole shaper over every band [-].
        candidates: per kind, ``(duration [s], worst_case [-])``; NaN when no
            shaper of the kind exists at the bands' damping, or when ``"best"``
            skipped it because it cannot be shorter than one within tolerance.
    """

    shaper: Shaper
    kind: str
    bands: tuple[BandDesign, ...]
    worst_case: float
    candidates: dict[str, tuple[float, float]]

    @property
    def added_delay(self) -> float:
        """The delay the shaper adds to a move [s]."""
        return self.shaper.duration


def _design_kind(kind: str, bands: Sequence[ModeBand], vtol: float | None) -> ShaperDesign:
    parts = []
    for band in bands:
        res = robust_design(kind, band.f_min, band.f_max, band.damping_ratio,
                            vtol=vtol if kind in EI_KINDS else None)
        parts.append(BandDesign(band, res.shaper, res.worst_case))
    shaper = convolve(*(p.shaper for p in parts))
    worst = max(worst_case_residual(shaper, b.f_min, b.f_max, b.damping_ratio) for b in bands)
    return ShaperDesign(shaper, kind, tuple(parts), worst, {})


def design_for_bands(bands: Sequence[ModeBand], kind: str = "best",
                     tolerance: float = DEFAULT_TOLERANCE,
                     vtol: float | None = None) -> ShaperDesign:
    """The shaper for a set of bands: one kind, or the shortest that meets ``tolerance``.

    Args:
        bands: the bands to cover (:func:`mode_bands`), at least one.
        kind: one of :data:`~pinflex.motion.shapers.KIND_NAMES`, or ``"best"``: of
            all kinds the one with the least added delay whose worst V over every
            band is at most ``tolerance`` (kinds tried shortest first, those that
            cannot be shorter skipped: :data:`PRUNE_FACTOR`); if none meets it, the
            one with the least worst V.
        tolerance: the worst V ``"best"`` asks for [-], in (0, 1).
        vtol: EI tolerance to hold fixed, or None to optimise it per band.

    Raises:
        ConfigError: no band, an unknown kind, a bad tolerance, or no shaper of
            the kind at the bands' damping ratios.
    """
    if not bands:
        raise ConfigError("bands: the move excites no oscillatory mode; nothing to shape",
                          key="bands")
    in_range("tolerance", tolerance, 0.0, 1.0, open_low=True, open_high=True)
    if kind != "best":
        if kind not in KIND_NAMES:
            raise ConfigError(f"kind = {kind!r}: must be 'best' or one of {', '.join(KIND_NAMES)}",
                              key="kind")
        return _design_kind(kind, bands, vtol)
    designs: dict[str, ShaperDesign] = {}
    candidates: dict[str, tuple[float, float]] = {}
    for k in sorted(KIND_NAMES, key=lambda k: PERIODS[k]):
        bound = PRUNE_FACTOR * sum(PERIODS[k] / b.f_max for b in bands)
        delays = [d.added_delay for d in designs.values() if d.worst_case <= tolerance]
        if delays and bound >= min(delays):  # cannot be shorter than one already found
            candidates[k] = (math.nan, math.nan)
            continue
        try:
            designs[k] = _design_kind(k, bands, vtol)
            candidates[k] = (designs[k].added_delay, designs[k].worst_case)
        except ConfigError:  # no EI shaper at this damping ratio
            candidates[k] = (math.nan, math.nan)
    if not designs:
        raise ConfigError("no shaper kind exists at the bands' damping ratios "
                          f"{[round(b.damping_ratio, 4) for b in bands]}", key="kind")
    meeting = [d for d in designs.values() if d.worst_case <= tolerance]
    best = (min(meeting, key=lambda d: d.added_delay) if meeting
            else min(designs.values(), key=lambda d: d.worst_case))
    return ShaperDesign(best.shaper, best.kind, best.bands, best.worst_case, candidates)


# ------------------------------------------------------------- whole design
@dataclass(frozen=True)
class MoveShaping:
    """The shaper designed for a move, and what it was designed from.

    Attributes:
        design: the shaper and the choice of kind.
        direction: the move's main direction (unit, at its peak speed) [-].
        move_poses: poses along the move where the modes were computed [m].
        workspace_poses: the further poses whose modes widened the bands [m].
        modes: every pose's modes (:func:`excited_modes`), move poses first.
        trajectory: the shaped move.
    """

    design: ShaperDesign
    direction: np.ndarray
    move_poses: np.ndarray
    workspace_poses: np.ndarray
    modes: tuple[tuple[ExcitedMode, ...], ...]
    trajectory: ShapedTrajectory


def move_samples(trajectory: Trajectory, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Poses (count, 3) [m] and unit directions of motion (count, 3) along a trajectory.

    The poses are taken at ``count`` evenly spaced times of the move (ends
    included); the direction at each is that of the velocity, or, at rest, of
    the move's velocity at its peak speed.
    """
    whole_number("samples", count, minimum=2)
    dense = np.linspace(0.0, trajectory.duration, 201)
    _, vel, _ = trajectory.sample(dense)
    speed = np.linalg.norm(vel, axis=1)
    if not speed.max() > 0.0:
        raise ConfigError("the trajectory does not move; nothing to shape", key="trajectory")
    main = vel[int(np.argmax(speed))] / speed.max()
    t = np.linspace(0.0, trajectory.duration, count)
    pose, v, _ = trajectory.sample(t)
    norm = np.linalg.norm(v, axis=1)
    dirs = np.where((norm > 1e-9 * speed.max())[:, None], v / np.maximum(norm, 1e-300)[:, None],
                    main)
    return pose, dirs


def shape_move(cs: CoupledSystem, trajectory: Trajectory, kind: str = "best", *,
               samples: int = 5, workspace_poses: Sequence[Sequence[float]] | np.ndarray = (),
               tolerance: float = DEFAULT_TOLERANCE, vtol: float | None = None,
               fraction: float = SELECT_FRACTION) -> MoveShaping:
    """Design the shaper for a move from the modes it excites, and shape it.

    The coupled modes are computed at ``samples`` poses along the move (each
    with the local direction of motion) and at every workspace pose (with the
    move's main direction); the excited ones are grouped into bands
    (:func:`mode_bands`) and shaped by :func:`design_for_bands`.

    Args:
        cs: the coupled system.
        trajectory: the unshaped end-effector move.
        kind: a shaper kind or ``"best"`` (:func:`design_for_bands`).
        samples: poses along the move, >= 2.
        workspace_poses: further poses (m, 3) [m] the shaper must also cover.
        tolerance: worst band V asked by ``"best"`` [-].
        vtol: EI tolerance to hold fixed (None: optimised).
        fraction: participation threshold of :func:`mode_bands`.

    Raises:
        ConfigError: bad arguments, an unstable loop, or nothing to shape.
        UnreachablePoseError: a pose outside the workspace.
    """
    poses, dirs = move_samples(trajectory, samples)
    main = dirs[int(np.argmax(np.linalg.norm(trajectory.sample(
        np.linspace(0.0, trajectory.duration, samples))[1], axis=1)))]
    extra = np.asarray(workspace_poses, dtype=float).reshape(-1, 3)
    found: list[tuple[ExcitedMode, ...]] = []
    for pose, e in zip(np.vstack([poses, extra]), [*dirs, *([main] * len(extra))], strict=True):
        found.append(tuple(excited_modes(cs, pose, e)))
    bands = mode_bands([m for ms in found for m in ms], fraction)
    design = design_for_bands(bands, kind, tolerance, vtol)
    log.info("shaper %s over %d band(s): delay %.4g s, worst V %.3g", design.kind, len(bands),
             design.added_delay, design.worst_case)
    return MoveShaping(design, main, poses, extra, tuple(found),
                       ShapedTrajectory(trajectory, design.shaper))


@dataclass(frozen=True)
class SensitivityCurve:
    """Residual vibration of a shaper against the frequency error of one band's mode.

    Attributes:
        label: what the curve is (the band and the kind).
        design_hz: the band factor's design frequency [Hz].
        error: relative frequency error of the mode, ``f / design_hz - 1`` [-].
        residual: V of the whole shaper at that frequency, at the band's damping [-].
        band: the band's span as relative errors ``(f_min, f_max) / design_hz - 1`` [-].
    """

    label: str
    design_hz: float
    error: np.ndarray
    residual: np.ndarray
    band: tuple[float, float]


def sensitivity_curves(design: ShaperDesign, span: float = 0.5,
                       points: int = 201) -> list[SensitivityCurve]:
    """V of the shaper against the frequency error of each band's mode, over ``+-span``."""
    in_range("span", span, 0.0, 1.0, open_low=True, open_high=True)
    whole_number("points", points, minimum=3)
    err = np.linspace(-span, span, points)
    out = []
    for part in design.bands:
        fd = part.shaper.frequencies_hz[0]
        b = part.band
        out.append(SensitivityCurve(
            f"{design.kind} at {fd:.4g} Hz (band {b.f_min:.4g}-{b.f_max:.4g} Hz)", fd, err,
            design.shaper.residual_vibration(fd * (1.0 + err), b.damping_ratio),
            (b.f_min / fd - 1.0, b.f_max / fd - 1.0)))
    return out


# ---------------------------------------------------------------- shaped move
class ShapedTrajectory(Trajectory):
    """A trajectory convolved with an impulse train: ``sum_i A_i p(t - t_i)``, exactly.

    Args:
        base: the unshaped trajectory (resting before 0 and after its duration).
        shaper: the impulse train.
    """

    def __init__(self, base: Trajectory, shaper: Shaper) -> None:
        if not isinstance(base, Trajectory):
            raise ConfigError(f"base = {base!r}: must be a Trajectory", key="base")
        if not isinstance(shaper, Shaper):
            raise ConfigError(f"shaper = {shaper!r}: must be a Shaper", key="shaper")
        self.base, self.shaper = base, shaper

    @property
    def duration(self) -> float:
        """The base duration plus the shaper's [s]."""
        return self.base.duration + self.shaper.duration

    @property
    def breakpoints(self) -> np.ndarray:
        """Every breakpoint of the base, shifted by every impulse time [s]."""
        return np.unique((self.base.breakpoints[:, None] + self.shaper.times[None, :]).ravel())

    def _evaluate(self, t: np.ndarray) -> Vectors:
        out = [np.zeros((t.size, 3)) for _ in range(3)]
        for ti, ai in zip(self.shaper.times, self.shaper.amplitudes, strict=True):
            for acc, part in zip(out, self.base.sample(t - ti), strict=True):
                acc += ai * part
        return out[0], out[1], out[2]


# --------------------------------------------------------------- verification
@dataclass(frozen=True)
class MoveCheck:
    """A move measured on a simulation.

    Attributes:
        arrival: time the command comes to rest [s].
        settle: the servo settling waited out after arrival (:func:`settle_delay`) [s].
        residual_vibration: norm of the per-axis half peak-to-peak end-effector
            vibration (the path less its quadratic trend) over the window that
            starts ``settle`` after arrival [m].
        creep: the same of the quadratic trend: the servo's slow approach [m].
        peak_current: largest absolute motor current [A].
        peak_voltage: largest absolute armature voltage [V].
        peak_motor_speed: largest absolute motor speed [rad/s].
        peak_rod_deflection: largest midspan rod deflection from the chord [m]
            (NaN without flexible links).
        method: ``"rk4"`` (nonlinear) or ``"linear"``.
    """

    arrival: float
    settle: float
    residual_vibration: float
    creep: float
    peak_current: float
    peak_voltage: float
    peak_motor_speed: float
    peak_rod_deflection: float
    method: str


def settle_delay(cs: CoupledSystem, op: OperatingPoint) -> float:
    """The servo's settling time at ``op`` [s]: its slowest real pole decayed by SETTLE_DECAY.

    ``ln(SETTLE_DECAY) / |sigma_min|`` over the real poles of the coupled model (0 without one).
    Real poles slower than ``2 pi MIN_FREQUENCY_HZ`` (integrators, drifts) are not waited for.
    """
    return _settle(coupled_linear_model(cs, op=op))


def _settle(model: LinearModel) -> float:
    lam = np.linalg.eigvals(model.A)
    real = -lam.real[(np.abs(lam.imag) <= 1e-9 * np.maximum(np.abs(lam), 1.0))
                     & (-lam.real > 2.0 * math.pi * MIN_FREQUENCY_HZ)]
    return float(math.log(SETTLE_DECAY) / real.min()) if real.size else 0.0


def window_measures(t: np.ndarray, platform: np.ndarray, start: float,
                    window: float) -> tuple[float, float]:
    """``(vibration, creep)`` [m] of ``platform`` (n, 3) [m] over ``[start, start + window]``.

    Per axis the samples in the window are fitted by a quadratic in time (least
    squares); the creep is the norm of the per-axis half peak-to-peak of the fit, the
    vibration that of what the fit leaves.
    """
    inside = (t >= start - 1e-12) & (t <= start + window + 1e-12)
    if np.count_nonzero(inside) < 4:
        raise ConfigError(f"window = {window!r} s from {start:.6g} s holds fewer than "
                          "four samples", key="window")
    tau = (t[inside] - start) / window
    seg = platform[inside]
    basis = np.stack([np.ones_like(tau), tau, tau * tau], axis=1)
    coef = np.linalg.lstsq(basis, seg - seg.mean(axis=0), rcond=None)[0]
    trend = basis @ coef
    rest = seg - trend

    def half_range(x: np.ndarray) -> float:
        return float(np.linalg.norm(0.5 * (x.max(axis=0) - x.min(axis=0))))

    return half_range(rest), half_range(trend)


def residual_after(t: np.ndarray, platform: np.ndarray, start: float,
                   window: float) -> float:
    """The vibration of :func:`window_measures` [m]."""
    return window_measures(t, platform, start, window)[0]


def drive_peaks(cs: CoupledSystem, y: np.ndarray) -> tuple[float, float, float, float]:
    """The drive's and the rods' peaks of a simulation's outputs ``y``.

    Returns:
        The largest absolute motor current [A], armature voltage [V], motor speed
        [rad/s] and rod midspan deflection [m] (NaN without flexible links).
    """
    names = list(cs.output_names)
    n = cs.n_chains

    def block(prefix: str) -> np.ndarray:
        start = names.index(f"{prefix}_1")
        return y[:, start:start + n]

    defl = [names.index(f"{link}.midspan_{a}") for link, _ in cs.midspan for a in "yz"]
    rod = float(np.max(np.abs(y[:, defl]))) if defl else math.nan
    return (float(np.max(np.abs(block("motor_current")))),
            float(np.max(np.abs(block("armature_voltage")))),
            float(np.max(np.abs(block("motor_speed")))), rod)


def grid_duration(span: float, sample_rate_hz: float) -> float:
    """A duration >= ``span`` [s] split by :func:`simulate` into steps of exactly 1/rate.

    The same double step lets every move reuse one compiled integrator; not every
    count of intervals has one, so the next counts are tried.
    """
    step = 1.0 / positive("sample_rate_hz", sample_rate_hz)
    first = int(math.ceil(positive("span", span) * sample_rate_hz - 1e-9))
    for n in range(max(first, 1), max(first, 1) + 1000):
        d = n * step
        for k in range(-4, 5):
            cand = d + k * math.ulp(d)
            if cand / n == step and round(cand * sample_rate_hz) == n:
                return cand
    return first * step


def verify_move(cs: CoupledSystem, trajectory: Trajectory, window: float = DEFAULT_WINDOW_S,
                sample_rate_hz: float = 5000.0, jit: bool = True) -> tuple[MoveCheck,
                                                                             SimulationResult]:
    """Simulate a move on the nonlinear coupled system (RK4) and measure it.

    Args:
        cs: the coupled system.
        trajectory: the platform trajectory (from rest to rest).
        window: time over which the residual vibration is measured, from ``settle``
            (:func:`settle_delay`) after arrival [s].
        sample_rate_hz: output samples per second [Hz].
        jit: compile the RK4 step to C (cached on disk).

    Returns:
        The measured figures and the simulation.
    """
    positive("window", window)
    op = cs.operating_point(np.asarray(trajectory.sample(0.0)[0], dtype=float))
    arrival = trajectory.duration
    settle = settle_delay(cs, op)
    span = grid_duration(arrival + settle + window, sample_rate_hz)
    res = simulate(cs, span, op, reference_function(cs, op, trajectory),
                   sample_rate_hz=sample_rate_hz, jit=jit, method="rk4")
    vibration, creep = window_measures(res.t, res.y[:, :3], arrival + settle, window)
    return MoveCheck(arrival, settle, vibration, creep, *drive_peaks(cs, res.y), "rk4"), res


def linear_response(cs: CoupledSystem, trajectory: Trajectory, duration: float,
                    sample_rate_hz: float = 5000.0, op: OperatingPoint | None = None,
                    model: LinearModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The end-effector path of the coupled model linearized at the move's start.

    The commands of :func:`~pinflex.coupled.simulate.reference_function` (their
    deviation from the held ones) drive the linear model, discretized exactly
    with the commands linear between samples (first-order hold), for
    ``duration`` [s] from the start.

    Args:
        cs: the coupled system.
        trajectory: the move.
        duration: simulated time [s].
        sample_rate_hz: samples per second [Hz].
        op: the operating point at the move's start (computed when None).
        model: the coupled linear model at ``op`` (computed when None).

    Returns:
        Times (n,) [s] and end-effector positions (n, 3) [m] (the start pose
        plus the linear deviation).
    """
    if op is None:
        op = cs.operating_point(np.asarray(trajectory.sample(0.0)[0], dtype=float))
    model = coupled_linear_model(cs, op=op) if model is None else model
    command = reference_function(cs, op, trajectory)
    n = int(math.ceil(positive("duration", duration) * positive("sample_rate_hz",
                                                                 sample_rate_hz)))
    dt = duration / n
    t = dt * np.arange(n + 1)
    values = command(t)[0]
    n_cmd = values.shape[1]
    du = values - op.u[:n_cmd]
    ns = model.A.shape[0]
    # exact first-order hold: expm of [[A, B, 0], [0, 0, I], [0, 0, 0]] dt
    big = np.zeros((ns + 2 * n_cmd, ns + 2 * n_cmd))
    big[:ns, :ns] = model.A * dt
    big[:ns, ns:ns + n_cmd] = model.B[:, :n_cmd] * dt
    big[ns:ns + n_cmd, ns + n_cmd:] = np.eye(n_cmd)
    phi = scipy.linalg.expm(big)
    ad, g1, g2 = phi[:ns, :ns], phi[:ns, ns:ns + n_cmd], phi[:ns, ns + n_cmd:]
    # x_{k+1} = Ad x_k + G1 u_k + G2 (u_{k+1} - u_k)
    forcing = du[:-1] @ (g1 - g2).T + du[1:] @ g2.T
    x = np.zeros((n + 1, ns))
    for k in range(n):
        x[k + 1] = ad @ x[k] + forcing[k]
    rows = end_effector_rows(model)
    y = x @ model.C[rows].T + du @ model.D[rows, :n_cmd].T
    return t, op.pose + y


def linear_residuals(cs: CoupledSystem, trajectories: Sequence[Trajectory],
                     window: float = DEFAULT_WINDOW_S, sample_rate_hz: float = 5000.0,
                     op: OperatingPoint | None = None) -> list[float]:
    """Residual vibrations [m] of moves from one start pose on the linear model.

    Measured as :func:`verify_move` measures the nonlinear simulation (the same
    settling delay and window); the model is linearized once at the first
    move's start, which every move must share.
    """
    if not trajectories:
        return []
    start = np.asarray(trajectories[0].sample(0.0)[0], dtype=float)
    for tr in trajectories[1:]:
        if not np.allclose(tr.sample(0.0)[0], start, rtol=0.0, atol=1e-12):
            raise ConfigError("trajectories: every move must start at the same pose",
                              key="trajectories")
    op = cs.operating_point(start) if op is None else op
    model = coupled_linear_model(cs, op=op)
    settle = _settle(model)
    out = []
    for tr in trajectories:
        t, y = linear_response(cs, tr, tr.duration + settle + window, sample_rate_hz, op, model)
        out.append(residual_after(t, y, tr.duration + settle, window))
    return out


__all__ = [
    "BAND_GAP",
    "DEFAULT_TOLERANCE",
    "DEFAULT_VTOL",
    "SELECT_FRACTION",
    "BandDesign",
    "ExcitedMode",
    "ModeBand",
    "MoveShaping",
    "MoveCheck",
    "SensitivityCurve",
    "ShapedTrajectory",
    "ShaperDesign",
    "command_derivatives",
    "design_for_bands",
    "drive_peaks",
    "excited_modes",
    "grid_duration",
    "linear_residuals",
    "linear_response",
    "mode_bands",
    "move_samples",
    "residual_after",
    "window_measures",
    "sensitivity_curves",
    "settle_delay",
    "shape_move",
    "verify_move",
]
