r"""The analyses of the paper's section 4 as functions: parameters in, data out.

Each function computes one kind of result for a list of gain sets on linear
models (exact and fast); the examples and :mod:`pinflex.report.runner` call
them, and :mod:`pinflex.report.figures` draws what they return.

- :func:`servo_frequency_responses`: closed-loop FRFs of the velocity or the
  position loop *without* the mechanism (the lumped load of
  :mod:`pinflex.servo.loops`), with bandwidth and margins (Figures 14, 17).
- :func:`coupled_step_responses`: step responses of the loop *with* the coupled
  mechanism (:func:`pinflex.coupled.linearization.frf_linear_model`): the references of all
  chains step together, in the proportions that move the end effector along z (equal
  on the linear Delta, :func:`step_weights`), one unit on the reference chain;
  that chain's motor speed (velocity loop) or actuator position (position loop) is
  shown as a fraction of the step (Figures 15, 18).
- :func:`step_spectrum`: Welch PSD of a step response (Figures 16, 19).
- :func:`swept_sine` and :func:`platform_frf`: the platform driven in z by a
  swept sine of 1 N amplitude, and its exact z FRF (or x, y) with the resonances
  read off it (Figures 20, 21).

Every function takes a robot-file object of any kind (its gain sets change its
``[control]`` table) and the pose [m] to analyse at.
- :func:`platform_spectra`: the PSD of the platform's z displacement under a
  unit white-noise force on the platform in z, ``S_zz = |H_zz|^2 x 1 N^2/Hz``,
  for gain sets of the full cascade (Figures 23, 24).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
import scipy.optimize
import scipy.signal
from numpy.typing import ArrayLike

from pinflex._checks import one_of
from pinflex.coupled.linearization import frf_linear_model
from pinflex.exceptions import ConfigError
from pinflex.flexible.robot import robot_of
from pinflex.linear.analysis import Margins, bandwidth_hz, margins, psd, step_response
from pinflex.linear.model import LinearModel
from pinflex.report.paper import POSITION_GAINS, VELOCITY_SETS
from pinflex.robot_file import RobotFile
from pinflex.servo.drives import ServoDrive
from pinflex.servo.loops import loop_transfer_model, lumped_linear_model
from pinflex.tuning.optimize import z_reference_weights

LOOP_SIGNALS = {"velocity": ("speed_ref", "motor_speed"), "position": ("position_ref", "slider")}
"""Command and measured output of each loop (suffixed with the chain number); the position
loop's output is the robot's actuator signal (``slider`` on the linear Delta, ``arm`` on
the rotary one)."""

AXES = ("x", "y", "z")
"""The end-effector axes of the platform FRFs."""

WEIGHT_TIE = 1e-9
"""Relative tolerance within which step weights count as the largest (the first such chain
is the reference chain)."""

FIT_HALF_WIDTH = 0.008
"""Half-width of the window of the local resonance fit, relative to the peak frequency."""

PROMINENCE_DB = 1.0
"""Smallest prominence [dB] of a peak of |H| that counts as a resonance."""

STEP_PSD_BAND_HZ = (20.0, math.inf)
"""Band [Hz] in which the resonance peak of a step response's PSD is read."""


@dataclass(frozen=True)
class GainSet:
    """Controller gains by robot-file key, with the label the paper uses."""

    label: str
    values: dict[str, float]

    def apply(self, params: RobotFile) -> RobotFile:
        """``params`` with these gains."""
        return params.with_values(**self.values)


def velocity_gain_sets(sets: Sequence[tuple[float, float]] = VELOCITY_SETS) -> list[GainSet]:
    """The velocity-loop sets (k_pv, T_iv) as gain sets."""
    return [GainSet(f"(k_pv, T_iv) = ({kpv:g}, {tiv:g})",
                    {"control.kpv": float(kpv), "control.tiv": float(tiv)}) for kpv, tiv in sets]


def position_gain_sets(gains: Sequence[float] = POSITION_GAINS) -> list[GainSet]:
    """The position-loop gains k_pp as gain sets."""
    return [GainSet(f"k_pp = {kpp:g}", {"control.kpp": float(kpp)}) for kpp in gains]


def robot_gains(params: RobotFile) -> tuple[float, float, float]:
    """The first actuator's (k_pp, k_pv, T_iv) of a robot file of any kind."""
    act = robot_of(params).robot.actuated[0]
    kpp, kpv, tiv = (float(act.parameter(k)) for k in ("kpp", "kpv", "tiv"))
    return kpp, kpv, tiv


def scaled_gain_sets(params: RobotFile) -> tuple[list[GainSet], list[GainSet]]:
    """The paper's pattern of gain sets around a robot's own gains (velocity, position).

    The paper's velocity sets scale (k_pv, T_iv) by 1, 2, 3 and its position gains are
    0.6, 0.8 and 1 times the largest: the same ratios applied to the robot's own gains
    (:func:`robot_gains`), for a robot whose gains are not the paper's units.
    """
    kpp, kpv, tiv = robot_gains(params)
    kpv0, tiv0 = VELOCITY_SETS[0]
    top = max(POSITION_GAINS)
    return (velocity_gain_sets([(kpv * a / kpv0, tiv * b / tiv0) for a, b in VELOCITY_SETS]),
            position_gain_sets([kpp * k / top for k in POSITION_GAINS]))


def step_weights(params: RobotFile, loop: str, pose: ArrayLike) -> tuple[np.ndarray, int]:
    """The references' proportions of a step along z, and the reference chain (1-based).

    The actuator rates per unit end-effector z rate
    (:func:`~pinflex.tuning.optimize.z_reference_weights`), as motor speeds for the
    velocity loop (divided by each drive's ``n l``), scaled to 1 on the reference chain:
    the first chain of the largest weight. ``(1, 1, 1)`` and chain 1 on the linear Delta.
    """
    _check_loop(loop)
    robot = robot_of(params)
    w = z_reference_weights(robot, np.asarray(pose, float))
    if loop == "velocity":
        w = w / np.array([ServoDrive.from_actuator(a.drive).speed_to_slider
                          for a in robot.robot.actuated])
    big = np.abs(w) >= (1.0 - WEIGHT_TIE) * np.max(np.abs(w))
    k = int(np.argmax(big))
    return w / w[k], k + 1


def _check_loop(loop: str) -> None:
    one_of("loop", loop, tuple(LOOP_SIGNALS))


# ------------------------------------------------------------ Figures 14, 17
@dataclass(frozen=True)
class LoopResponse:
    """Closed-loop FRF of one loop of chain 1 without the mechanism, with its figures of merit.

    Attributes:
        gains: the gain set.
        loop: ``"velocity"`` or ``"position"``.
        freqs_hz: frequencies [Hz].
        response: complex closed-loop response (rad/s per rad/s, or m per m).
        bandwidth_hz: -3 dB frequency of the closed loop [Hz].
        peak_db: largest |response| [dB].
        margins: margins of the loop broken at its feedback.
    """

    gains: GainSet
    loop: str
    freqs_hz: np.ndarray
    response: np.ndarray
    bandwidth_hz: float
    peak_db: float
    margins: Margins


def servo_frequency_responses(params: RobotFile, loop: str, gain_sets: Sequence[GainSet],
                              freqs_hz: np.ndarray) -> list[LoopResponse]:
    """Closed-loop FRFs of ``loop`` without the mechanism for each gain set (Figures 14, 17)."""
    _check_loop(loop)
    if robot_of(params).lumped_load_inertia is None:
        raise ConfigError(
            f"the servo loops without the mechanism need a lumped load at the motor; a "
            f"{params.kind} robot has none", key="robot",
        )  # fmt: skip
    cmd, out = (f"{s}_1" for s in LOOP_SIGNALS[loop])
    result = []
    for gs in gain_sets:
        p = cast(Any, gs.apply(params))  # a Delta kind: it has a lumped load
        model = lumped_linear_model(p, loop)
        h = model.frequency_response(freqs_hz, cmd, out)
        result.append(LoopResponse(
            gs, loop, np.asarray(freqs_hz, float), h, bandwidth_hz(model, cmd, out),
            float(20 * np.log10(np.max(np.abs(h)))), margins(loop_transfer_model(p, loop))))
    return result


# ------------------------------------------------------------ Figures 15, 18
@dataclass(frozen=True)
class StepResult:
    """A unit step response of one loop with the coupled mechanism.

    Attributes:
        gains: the gain set.
        loop: ``"velocity"`` or ``"position"``.
        output: the output shown (``motor_speed_1`` or ``slider_1``).
        t: time [s].
        response: output per unit step (dimensionless).
        final_value: the steady state, the command itself (1): the velocity loop's PI
            and the position loop's plant integrator leave no steady-state error.
        rise_time_s: 10 % to 90 % of the final value [s].
        settling_time_s: last time outside +-2 % of the final value [s].
        overshoot_pct: (max - final) / final [%], 0 when the response stays below.
    """

    gains: GainSet
    loop: str
    output: str
    t: np.ndarray
    response: np.ndarray
    final_value: float
    rise_time_s: float
    settling_time_s: float
    overshoot_pct: float

    @property
    def sample_rate_hz(self) -> float:
        """Samples per second [Hz]."""
        return 1.0 / float(self.t[1] - self.t[0])


def _crossing(t: np.ndarray, y: np.ndarray, level: float) -> float:
    k = int(np.argmax(y >= level))
    if y[k] < level:
        return math.nan
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (level - y[k - 1]) * (t[k] - t[k - 1]) / (y[k] - y[k - 1]))


def step_metrics(t: np.ndarray, y: np.ndarray, final: float) -> tuple[float, float, float]:
    """(rise time 10-90 % [s], 2 % settling time [s], overshoot [%]) of a step response."""
    rise = _crossing(t, y / final, 0.9) - _crossing(t, y / final, 0.1)
    outside = np.flatnonzero(np.abs(y - final) > 0.02 * abs(final))
    settle = float(t[min(outside[-1] + 1, t.size - 1)]) if outside.size else float(t[0])
    if outside.size and outside[-1] == t.size - 1:
        settle = math.nan
    return float(rise), settle, max(0.0, float(100.0 * (np.max(y) - final) / final))


def coupled_step_responses(
    params: RobotFile, loop: str, gain_sets: Sequence[GainSet], duration_s: float,
    sample_rate_hz: float, pose: ArrayLike = (0.0, 0.0, 0.0),
) -> list[StepResult]:
    """Unit step responses with the coupled mechanism for each gain set (Figures 15, 18).

    Every chain's reference steps by its :func:`step_weights` share (one unit on the
    reference chain ``c``); the output is chain ``c``'s motor speed or actuator position.
    """
    _check_loop(loop)
    cmd, out = LOOP_SIGNALS[loop]
    if loop == "position":
        out = robot_of(params).actuator_signal
    weights, chain = step_weights(params, loop, pose)
    output = f"{out}_{chain}"
    t = np.arange(int(round(duration_s * sample_rate_hz)) + 1) / sample_rate_hz
    result = []
    for gs in gain_sets:
        model = frf_linear_model(gs.apply(params), np.asarray(pose, float), loop)
        ys = [w * step_response(model, t, f"{cmd}_{i}", output)
              for i, w in enumerate(weights, start=1)]
        y = ys[0]
        for yi in ys[1:]:
            y = y + yi
        final = 1.0  # zero steady-state error: the PI integrator, the position integrator
        rise, settle, over = step_metrics(t, y, final)
        result.append(StepResult(gs, loop, output, t, y, final, rise, settle, over))
    return result


# ------------------------------------------------------------ Figures 16, 19
@dataclass(frozen=True)
class Spectrum:
    """A power spectral density with its resonance peak.

    Attributes:
        label: what it is the spectrum of.
        freqs_hz: frequencies [Hz].
        density: PSD [(unit)^2/Hz].
        peak_hz: frequency of the resonance peak [Hz].
        peak_density: the PSD there [(unit)^2/Hz].
    """

    label: str
    freqs_hz: np.ndarray
    density: np.ndarray
    peak_hz: float
    peak_density: float


def _band_peak(f: np.ndarray, s: np.ndarray, band: tuple[float, float]) -> tuple[float, float]:
    inside = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    if inside.size < 3:
        raise ConfigError(f"PSD band {band} Hz holds fewer than 3 frequencies", key="band")
    sub = s[inside]
    peaks, _ = scipy.signal.find_peaks(sub)
    k = inside[peaks[np.argmax(sub[peaks])]] if peaks.size else inside[np.argmax(sub)]
    return float(f[k]), float(s[k])


def step_spectrum(step: StepResult, band_hz: tuple[float, float] = STEP_PSD_BAND_HZ,
                  segments: int = 2) -> Spectrum:
    """Welch PSD of a step response (per unit step squared per Hz) and its peak in ``band_hz``.

    Hann windows of ``len / segments`` samples with half overlap, the mean removed per
    segment (scipy's default); the peak is the highest local maximum in the band.
    """
    n = step.response.size
    f, s = psd(step.response, step.sample_rate_hz, nperseg=max(16, n // segments))
    peak_hz, peak = _band_peak(f, s, band_hz)
    return Spectrum(step.gains.label, f, s, peak_hz, peak)


# ------------------------------------------------------------ Figures 20, 21
@dataclass(frozen=True)
class Sweep:
    """A linear swept sine on the platform in z and the platform's z response.

    Attributes:
        t: time [s]; force: excitation [N]; response: platform z displacement [m];
        f0_hz, f1_hz: start and end frequency [Hz]; amplitude: [N].
    """

    t: np.ndarray
    force: np.ndarray
    response: np.ndarray
    f0_hz: float
    f1_hz: float
    amplitude: float


def swept_sine(params: RobotFile, f0_hz: float, f1_hz: float, duration_s: float,
               sample_rate_hz: float, amplitude: float = 1.0, loop: str = "position",
               pose: ArrayLike = (0.0, 0.0, 0.0)) -> Sweep:
    """Drive the linear coupled model with a linear chirp force on the platform in z.

    The response is exact for the force held over each sample (zero-order hold).
    """
    if not (0.0 < f0_hz < f1_hz < 0.5 * sample_rate_hz):
        raise ConfigError(f"sweep {f0_hz!r}..{f1_hz!r} Hz at {sample_rate_hz!r} Hz: need "
                          "0 < f0 < f1 < sample_rate / 2", key="sweep")
    t = np.arange(int(round(duration_s * sample_rate_hz)) + 1) / sample_rate_hz
    force = amplitude * scipy.signal.chirp(t, f0_hz, t[-1], f1_hz, method="linear", phi=-90.0)
    model = frf_linear_model(params, np.asarray(pose, float), loop).select(
        "platform_force_z", "platform_z")
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((model.A, model.B, model.C, model.D),
                                                   1.0 / sample_rate_hz, method="zoh")
    _, y, _ = scipy.signal.dlsim((ad, bd, cd, dd, 1.0 / sample_rate_hz), force[:, None])
    return Sweep(t, force, np.asarray(y)[:, 0], f0_hz, f1_hz, amplitude)


@dataclass(frozen=True)
class Resonance:
    """A resonance read off an FRF.

    Attributes:
        frequency_hz: natural frequency of the local two-pole fit [Hz].
        damping_ratio: damping ratio of that fit.
        peak_hz: the grid frequency of the peak of |H| [Hz].
        peak_magnitude: max |H| near the peak, refined on the exact response where given.
        prominence_db: height of the peak over its surroundings [dB].
    """

    frequency_hz: float
    damping_ratio: float
    peak_hz: float
    peak_magnitude: float
    prominence_db: float


EIG_CHECK_TOLERANCE = 1e-6
"""Largest relative difference between the modal and the solved FRF for the modal one to be used."""


def _two_pole_fit(f: np.ndarray, h: np.ndarray, f_peak: float) -> tuple[float, float]:
    """Natural frequency [Hz] and damping of (b0 + .. + b3 s^3) / (a0 + a1 s + s^2) fitted to h.

    Levy's linear least squares in s normalised by 2 pi f_peak, weighted by 1/|h|;
    the cubic numerator absorbs the other modes' contribution (a background and its
    slope over the window).
    """
    s = 1j * f / f_peak
    rows = np.column_stack([np.ones_like(s), s, s**2, s**3, -h, -h * s])
    a = np.vstack([rows.real, rows.imag])
    b = np.concatenate([(h * s**2).real, (h * s**2).imag])
    w = 1.0 / np.maximum(np.abs(np.concatenate([h, h])), 1e-300)
    coef = np.linalg.lstsq(a * w[:, None], b * w, rcond=None)[0]
    a0, a1 = coef[4], coef[5]
    if not a0 > 0:
        return math.nan, math.nan
    wn = math.sqrt(a0)
    return float(wn * f_peak), float(a1 / (2.0 * wn))


def read_resonances(freqs_hz: np.ndarray, response: np.ndarray, count: int = 2,
                    exact: Callable[[np.ndarray], np.ndarray] | None = None,
                    minimum: int | None = None) -> tuple[Resonance, ...]:
    """The ``count`` most prominent peaks of |H| (in dB), ascending in frequency.

    With ``minimum``, fewer peaks (at least ``minimum``) are accepted and all are read.

    Each peak's natural frequency and damping come from a two-pole fit over
    +- FIT_HALF_WIDTH of its frequency (see :func:`_two_pole_fit`); with ``exact``
    (H as a function of frequency [Hz]) the peak magnitude is refined by a bounded
    scalar search between the neighbouring grid points.
    """
    f = np.asarray(freqs_hz, float)
    h = np.asarray(response, complex)
    db = 20.0 * np.log10(np.maximum(np.abs(h), 1e-300))
    peaks, props = scipy.signal.find_peaks(db, prominence=PROMINENCE_DB)
    needed = count if minimum is None else minimum
    if peaks.size < needed:
        raise ConfigError(f"the FRF shows {peaks.size} resonances (prominence >= "
                          f"{PROMINENCE_DB} dB), fewer than {needed}", key="count")
    order = np.argsort(-props["prominences"])[:count]
    out = []
    for k, prom in sorted(zip(peaks[order], props["prominences"][order], strict=True)):
        win = np.flatnonzero(np.abs(f - f[k]) <= FIT_HALF_WIDTH * f[k])
        fn, zeta = _two_pole_fit(f[win], h[win], f[k])
        mag = float(abs(h[k]))
        if exact is not None:
            lo, hi = f[max(k - 1, 0)], f[min(k + 1, f.size - 1)]
            opt = scipy.optimize.minimize_scalar(
                lambda x: -abs(exact(np.array([x]))[0]), bounds=(lo, hi), method="bounded",
                options={"xatol": 1e-9 * f[k]})
            mag = max(mag, float(-opt.fun))
        out.append(Resonance(fn, zeta, float(f[k]), mag, float(prom)))
    return tuple(out)


def frequency_response(model: LinearModel, freqs_hz: np.ndarray) -> np.ndarray:
    """H(f) of a one-input one-output model on a dense grid, by the modal formula when exact.

    The modal formula (one eigendecomposition) is checked against linear solves at
    a few frequencies and used when they agree to EIG_CHECK_TOLERANCE; else every
    frequency is solved.
    """
    f = np.asarray(freqs_hz, float)
    fast = model.frequency_response(f, method="eig")[:, 0, 0]
    probe = np.unique(np.linspace(0, f.size - 1, min(f.size, 25)).astype(int))
    ref = model.frequency_response(f[probe], method="solve")[:, 0, 0]
    if np.max(np.abs(fast[probe] - ref) / np.maximum(np.abs(ref), 1e-300)) <= EIG_CHECK_TOLERANCE:
        return fast
    return model.frequency_response(f, method="solve")[:, 0, 0]


@dataclass(frozen=True)
class PlatformFRF:
    """The platform's z FRF (platform force z -> platform z) of the coupled model (or x, y).

    Attributes:
        gains: the gain set (None: the robot's own gains).
        loop: servo configuration.
        freqs_hz: frequencies [Hz].
        response: complex compliance [m/N].
        resonances: the first and second resonance read off it.
    """

    gains: GainSet | None
    loop: str
    freqs_hz: np.ndarray
    response: np.ndarray
    resonances: tuple[Resonance, ...]
    axis: str = "z"

    @property
    def density(self) -> np.ndarray:
        """PSD of z under a unit white-noise force in z, |H|^2 x 1 N^2/Hz [m^2/Hz]."""
        return np.abs(self.response) ** 2


def platform_model(params: RobotFile, loop: str = "position",
                   pose: ArrayLike = (0.0, 0.0, 0.0), axis: str = "z") -> LinearModel:
    """The coupled linear model from the platform force along ``axis`` to its motion [m/N]."""
    one_of("axis", axis, AXES)
    return frf_linear_model(params, np.asarray(pose, float), loop).select(
        f"platform_force_{axis}", f"platform_{axis}")


def platform_frf(params: RobotFile, freqs_hz: np.ndarray, loop: str = "position",
                 pose: ArrayLike = (0.0, 0.0, 0.0), gains: GainSet | None = None,
                 count: int = 2, axis: str = "z", minimum: int | None = None) -> PlatformFRF:
    """The platform FRF along ``axis`` with its ``count`` resonances (Figure 21: z).

    ``minimum``: accept fewer resonances, at least this many (see :func:`read_resonances`).
    """
    p = gains.apply(params) if gains is not None else params
    model = platform_model(p, loop, pose, axis)
    f = np.asarray(freqs_hz, float)
    h = frequency_response(model, f)
    res = read_resonances(f, h, count, lambda x: model.frequency_response(x)[:, 0, 0], minimum)
    return PlatformFRF(gains, loop, f, h, res, axis)


def platform_spectra(params: RobotFile, gain_sets: Sequence[GainSet],
                     freqs_hz: np.ndarray, pose: ArrayLike = (0.0, 0.0, 0.0)
                     ) -> list[PlatformFRF]:
    """The platform z FRF (and so its PSD) of the full cascade for each gain set (Figs. 23, 24)."""
    return [platform_frf(params, freqs_hz, "position", pose, gs) for gs in gain_sets]


__all__ = [
    "AXES",
    "LOOP_SIGNALS",
    "GainSet",
    "LoopResponse",
    "PlatformFRF",
    "Resonance",
    "Spectrum",
    "StepResult",
    "Sweep",
    "coupled_step_responses",
    "frequency_response",
    "platform_frf",
    "platform_model",
    "platform_spectra",
    "position_gain_sets",
    "read_resonances",
    "robot_gains",
    "scaled_gain_sets",
    "servo_frequency_responses",
    "step_metrics",
    "step_spectrum",
    "step_weights",
    "swept_sine",
    "velocity_gain_sets",
]
