r"""Input shapers: impulse trains that move a lightly damped mode without residual vibration.

An input shaper is a train of impulses of amplitudes ``A_i`` at times ``t_i``
(``t_1 = 0 < t_2 < ... < t_n``, ``sum A_i = 1``). Convolving a reference (for
example an end-effector position trajectory) with it delays the reference by at
most the shaper's duration ``t_n`` and cancels the vibration it would excite in
a second-order mode of natural frequency ``omega`` [rad/s] and damping ratio
``zeta``. The residual vibration of the shaped command, relative to the
vibration of the unshaped one (a single unit impulse), is (Singer & Seering
1990; Singhose, Seering & Singer 1994)

.. math::

    V(\omega, \zeta) = e^{-\zeta \omega t_n} \sqrt{C^2 + S^2},\qquad
    C = \sum_i A_i e^{\zeta \omega t_i} \cos(\omega_d t_i),\qquad
    S = \sum_i A_i e^{\zeta \omega t_i} \sin(\omega_d t_i),

with the damped frequency ``omega_d = omega sqrt(1 - zeta^2)``. ``V = 1`` is
the unshaped vibration, ``V = 0`` none. ``V`` depends on ``omega`` and the
times only through ``omega t_i``: a shaper designed at ``f`` is the one
designed at 1 Hz with its times divided by ``f``.

The shapers (Klipper's ``shaper_type`` names in :data:`KIND_NAMES`); ``T_d =
1 / (f sqrt(1 - zeta^2))`` is the damped period of the design mode and
``K = exp(-zeta pi / sqrt(1 - zeta^2))`` the decay of its half period:

* ``"zv"`` (zero vibration, Smith's posicast): ``A = [1, K] / (1 + K)`` at
  ``[0, T_d/2]``. Exact with damping.
* ``"zvd"`` (zero vibration and derivative): ``A = [1, 2K, K^2] / (1 + K)^2``
  at ``[0, T_d/2, T_d]``; ``V`` and ``dV/domega`` vanish at the design
  frequency. Exact with damping. It is also the ZV shaper convolved with itself.
* ``"mzv"`` (modified ZV, Singhose's three-impulse ZV shaper as used by
  Klipper): three impulses ``3/8 T_d`` apart (phase 135 deg of the damped mode,
  i.e. 3/4 of a damped half period), ``A ~ [1 - 1/sqrt(2), (sqrt(2) - 1) k,
  (1 - 1/sqrt(2)) k^2]`` with ``k = K^{3/4}``; duration ``0.75 T_d``. The
  phasors of the impulses, weighted by their decay, are the symmetric triple
  ``a, sqrt(2) a, a`` at 0, 135 and 270 deg, whose sum is zero: exact with
  damping.
* ``"ei"`` (extra insensitive, Singhose et al. 1996): three impulses with
  ``V = vtol`` and ``dV/domega = 0`` at the design frequency and ``V = 0`` at
  one frequency below and one above it. Undamped it is ``A = [(1 + vtol)/4,
  (1 - vtol)/2, (1 + vtol)/4]`` at ``[0, T/2, T]``.
* ``"2hump_ei"`` (two-hump EI): four impulses with ``V = 0`` at the design
  frequency and at one frequency below and above it, and two humps in between
  where ``V = vtol`` with ``dV/domega = 0``. Undamped it is ``A = [a, 1/2 - a,
  1/2 - a, a]`` at ``[0, T/2, T, 3T/2]``, ``a = (3X^2 + 2X + 3 vtol^2) / (16 X)``,
  ``X = (vtol^2 (sqrt(1 - vtol^2) + 1))^{1/3}``.

The two EI families are not given by the published curve-fitted damped
approximations: with ``zeta > 0`` their defining constraints (above; a square
system of 7 equations for EI, 11 for the two-hump EI, in the amplitudes, the
times and the unknown null and hump frequencies) are solved with
:func:`scipy.optimize.root` (MINPACK hybrd) to a residual of 1e-12, continued in
``zeta`` from the undamped closed form in steps of at most :data:`ZETA_STEP`.
Each step's root must be the intended shaper (positive amplitudes, ascending
times, nulls outside the humps, ``V <= vtol`` between the outer nulls). At
``vtol = 0.05`` this branch exists up to ``zeta`` of about 0.67 for EI and 0.42 for
the two-hump EI (Klipper's own limits are 0.4 and 0.3); beyond it a
:class:`~pinflex.exceptions.ConfigError` is raised. The undamped shapers use the
closed forms. The solutions agree with Singhose's published polynomial fits to
about 1e-3.

Multi-mode shapers are convolutions of single-mode ones (:func:`convolve`,
:func:`design`); :func:`robust_design` chooses the design frequency (and for the
EI families the tolerance) that minimises the worst residual vibration over a
frequency band, for a mode whose frequency varies along a move or over the
workspace.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np
from scipy import optimize

from pinflex.exceptions import ConfigError
from pinflex.motion.shaper_kinds import EI_KINDS, KIND_NAMES

DEFAULT_VTOL = 0.05
"""Vibration tolerance of the EI shapers when none is given (5 %, Klipper's 1/20)."""

SOLVE_TOL = 1e-12
"""Largest residual accepted from the numerical EI solves [-] (V and the times of
a 1 rad/s mode, both of order 1)."""

TIME_ATOL_S = 1e-12
"""Impulse times closer than this are merged by :func:`convolve` [s], relative to
the duration when it exceeds 1 s."""

UNIFORM_RTOL = 1e-6
"""Largest deviation of a sample interval from the mean one accepted by
:meth:`Shaper.apply`, relative to the mean interval."""

ROBUST_GRID = 401
"""Default number of band frequencies at which :func:`robust_design` evaluates V."""

ROBUST_VTOL_BOUNDS = (0.005, 0.5)
"""Range searched for the EI tolerance by :func:`robust_design` [-]."""

SEARCH_GRID = 201
"""Band frequencies of the design searches of :func:`robust_design` (peaks between
them refined by a parabola); the chosen designs are then rated on the full grid."""

FREQ_CANDIDATES = 21
"""Design frequencies tried across the band before the Brent search."""

VTOL_CANDIDATES = 9
"""EI tolerances tried (log-spaced in :data:`ROBUST_VTOL_BOUNDS`) before the Brent search."""


# ------------------------------------------------------------------ validation
def _real(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise ConfigError(f"{name} = {value!r}: must be a real number, not a bool", key=name)
    try:
        number = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {value!r}: must be a real number", key=name) from None
    return number


def _frequency(name: str, value: object) -> float:
    f = _real(name, value)
    if not (math.isfinite(f) and f > 0.0):
        raise ConfigError(f"{name} = {value!r}: a frequency must be finite and > 0 [Hz]", key=name)
    return f


def _damping(name: str, value: object) -> float:
    z = _real(name, value)
    if not (0.0 <= z < 1.0):
        raise ConfigError(f"{name} = {value!r}: a damping ratio must lie in [0, 1)", key=name)
    return z


def _vtol(name: str, value: object) -> float:
    v = _real(name, value)
    if not (0.0 < v < 1.0):
        raise ConfigError(
            f"{name} = {value!r}: a vibration tolerance must lie in (0, 1) (0.05 = 5 %)", key=name
        )
    return v


def _kind(name: str, value: object) -> str:
    if not isinstance(value, str) or value not in KIND_NAMES:
        raise ConfigError(f"{name} = {value!r}: must be one of {', '.join(KIND_NAMES)}", key=name)
    return value


# ---------------------------------------------------------------------- shaper
def _residual(times: np.ndarray, amps: np.ndarray, omega: np.ndarray, zeta: float) -> np.ndarray:
    """V(omega, zeta) for times [s] and angular frequencies omega [rad/s] (any shape)."""
    w = np.asarray(omega, dtype=float)[..., None]
    # e^{zeta w (t_i - t_n)} <= 1 (no overflow) times e^{i w_d t_i}: e^{-zeta w t_n} (C + i S)
    rate = zeta * (times - times[-1]) + 1j * math.sqrt(1.0 - zeta * zeta) * times
    return np.abs(np.exp(w * rate) @ amps)


@dataclass(frozen=True, eq=False, repr=False)
class Shaper:
    """An impulse train that shapes a command.

    Attributes:
        times: impulse times [s], ascending, the first 0.
        amplitudes: impulse amplitudes [-], summing to 1 (positive for the kinds
            of :data:`KIND_NAMES`).
        kind: the shaper's kind: one of :data:`KIND_NAMES`, their convolution
            joined by ``"*"`` (``"zv*zvd"``), or any label.
        frequencies_hz: design frequency of each shaped mode [Hz].
        damping_ratios: design damping ratio of each shaped mode [-].
        vtols: vibration tolerance of each mode's design [-], ``None`` for the
            kinds without one; empty, or as long as ``frequencies_hz``.
    """

    times: np.ndarray
    amplitudes: np.ndarray
    kind: str = "custom"
    frequencies_hz: tuple[float, ...] = ()
    damping_ratios: tuple[float, ...] = ()
    vtols: tuple[float | None, ...] = ()

    def __post_init__(self) -> None:
        times = np.array(self.times, dtype=float).reshape(-1)
        amps = np.array(self.amplitudes, dtype=float).reshape(-1)
        if times.size == 0 or times.shape != amps.shape:
            raise ConfigError(
                f"times ({times.size}) and amplitudes ({amps.size}): need the same number"
                " of impulses, at least one",
                key="times",
            )
        if not (np.all(np.isfinite(times)) and np.all(np.isfinite(amps))):
            raise ConfigError("times and amplitudes must be finite", key="times")
        scale = max(1.0, float(times[-1]))
        if abs(times[0]) > TIME_ATOL_S * scale:
            raise ConfigError(f"times[0] = {times[0]!r}: the first impulse is at 0 s", key="times")
        times[0] = 0.0
        if np.any(np.diff(times) <= 0.0):
            raise ConfigError(f"times = {times.tolist()}: must be strictly ascending", key="times")
        if abs(amps.sum() - 1.0) > 1e-9:
            raise ConfigError(
                f"amplitudes sum to {amps.sum()!r}: must sum to 1 (unit static gain)",
                key="amplitudes",
            )
        if not isinstance(self.kind, str):
            raise ConfigError(f"kind = {self.kind!r}: must be a str", key="kind")
        freqs = tuple(_frequency("frequencies_hz", f) for f in self.frequencies_hz)
        zetas = tuple(_damping("damping_ratios", z) for z in self.damping_ratios)
        if len(zetas) != len(freqs):
            raise ConfigError(
                f"damping_ratios ({len(zetas)}) and frequencies_hz ({len(freqs)}):"
                " need one damping ratio per mode",
                key="damping_ratios",
            )
        vtols = tuple(None if v is None else _vtol("vtols", v) for v in self.vtols)
        if not vtols:
            vtols = (None,) * len(freqs)
        if len(vtols) != len(freqs):
            raise ConfigError(
                f"vtols ({len(vtols)}) and frequencies_hz ({len(freqs)}): need one per mode",
                key="vtols",
            )
        times.flags.writeable = False
        amps.flags.writeable = False
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "amplitudes", amps)
        object.__setattr__(self, "frequencies_hz", freqs)
        object.__setattr__(self, "damping_ratios", zetas)
        object.__setattr__(self, "vtols", vtols)

    @property
    def duration(self) -> float:
        """Delay the shaper adds to a command: the last impulse time [s]."""
        return float(self.times[-1])

    def residual_vibration(self, freq_hz: float | np.ndarray, zeta: float = 0.0) -> np.ndarray:
        """Residual vibration V of a mode excited through the shaper.

        Args:
            freq_hz: natural frequency (or frequencies, any shape) of the mode
                [Hz]; finite and >= 0 (``V(0) = 1``).
            zeta: damping ratio of the mode [-], in [0, 1).

        Returns:
            V(2 pi f, zeta) [-] of the shape of ``freq_hz``: 1.0 is the
            vibration of the unshaped command, 0.0 none.

        Raises:
            ConfigError: a frequency is negative or not finite, or ``zeta`` is
                outside [0, 1).
        """
        z = _damping("zeta", zeta)
        f = np.asarray(freq_hz, dtype=float)
        if not np.all(np.isfinite(f) & (f >= 0.0)):
            raise ConfigError(
                f"freq_hz = {freq_hz!r}: frequencies must be finite and >= 0 [Hz]", key="freq_hz"
            )
        return _residual(self.times, self.amplitudes, 2.0 * math.pi * f, z)

    def apply(self, t: np.ndarray, signal: np.ndarray, *, extend: bool = False) -> np.ndarray:
        """Convolve a uniformly sampled command with the impulse train.

        ``y(t) = sum_i A_i x(t - t_i)``, where ``x`` is the linear interpolant
        of the samples (exact for impulse times on the grid; an impulse between
        two samples is split over them in proportion), held at ``signal[0]``
        before ``t[0]`` and at ``signal[-1]`` after ``t[-1]``.

        Args:
            t: sample times [s], uniform, at least two.
            signal: samples of the command (e.g. a position [m]), time along
                axis 0: shape ``(len(t),)`` or ``(len(t), ...)``.
            extend: if False the shaped command is returned at the times ``t``
                (it reaches ``signal[-1]`` only if the command rests for the
                shaper's duration at the end); if True it is continued past
                ``t[-1]`` on the same grid, ``t[0] + dt * arange(len(result))``,
                up to the first sample at which it rests at ``signal[-1]``.

        Returns:
            The shaped command, of the shape of ``signal`` (longer along axis 0
            when ``extend``).

        Raises:
            ConfigError: ``t`` is not uniform and increasing, or ``signal`` does
                not have ``len(t)`` samples or is not finite.
        """
        tt = np.asarray(t, dtype=float)
        if tt.ndim != 1 or tt.size < 2 or not np.all(np.isfinite(tt)):
            raise ConfigError("t: need a 1-D array of at least two finite sample times", key="t")
        dt = (tt[-1] - tt[0]) / (tt.size - 1)
        if not dt > 0.0 or np.max(np.abs(np.diff(tt) - dt)) > UNIFORM_RTOL * dt:
            raise ConfigError(
                f"t: sample times must be uniform and increasing (mean step {dt!r} s,"
                f" tolerance {UNIFORM_RTOL} relative)",
                key="t",
            )
        x = np.asarray(signal, dtype=float)
        if x.ndim == 0 or x.shape[0] != tt.size:
            raise ConfigError(
                f"signal of shape {x.shape}: need len(t) = {tt.size} samples along axis 0",
                key="signal",
            )
        if not np.all(np.isfinite(x)):
            raise ConfigError("signal must be finite", key="signal")
        taps = self._taps(dt)
        lag = taps.size - 1
        n = tt.size
        n_out = n + lag if extend else n
        head = np.repeat(x[:1], lag, axis=0)
        tail = np.repeat(x[-1:], n_out - n, axis=0)
        xfull = np.concatenate([head, x, tail], axis=0)
        y = np.zeros((n_out,) + x.shape[1:])
        for j in np.flatnonzero(taps):
            y += taps[j] * xfull[lag - j : lag - j + n_out]
        return y

    def _taps(self, dt: float) -> np.ndarray:
        """FIR taps on the grid dt [s]: each impulse split linearly over its two samples."""
        steps = self.times / dt
        k = np.floor(steps + 1e-9).astype(int)
        frac = steps - k
        frac[np.abs(frac) < 1e-9] = 0.0
        taps = np.zeros(int(k[-1]) + 2)
        np.add.at(taps, k, self.amplitudes * (1.0 - frac))
        np.add.at(taps, k + 1, self.amplitudes * frac)
        if taps[-1] == 0.0:
            taps = taps[:-1]
        return taps

    def __repr__(self) -> str:
        freqs = ", ".join(f"{f:.4g}" for f in self.frequencies_hz)
        zetas = ", ".join(f"{z:.3g}" for z in self.damping_ratios)
        return (
            f"Shaper({self.kind}, f=[{freqs}] Hz, zeta=[{zetas}], "
            f"{self.times.size} impulses, duration={1e3 * self.duration:.4g} ms)"
        )


# -------------------------------------------------------------- single modes
def _phasor(amps: np.ndarray, times: np.ndarray, r: float, zeta: float) -> tuple[complex, complex]:
    """Normalised residual phasor Z(r) (|Z| = V) and dZ/dr of a 1 rad/s design.

    ``times`` are in units of 1/omega_m [s rad], ``r = omega / omega_m``.
    """
    sq = math.sqrt(1.0 - zeta * zeta)
    rate = zeta * (times - times[-1]) + 1j * sq * times
    terms = amps * np.exp(r * rate)
    return complex(terms.sum()), complex((terms * rate).sum())


def _ei_undamped(vtol: float) -> np.ndarray:
    """Undamped EI unknowns [A1, A2, A3, t2, t3, r_low, r_high] (times for 1 rad/s)."""
    a1 = (1.0 + vtol) / 4.0
    r_off = math.acos((1.0 - vtol) / (1.0 + vtol)) / math.pi
    return np.array([a1, (1.0 - vtol) / 2.0, a1, math.pi, 2.0 * math.pi, 1 - r_off, 1 + r_off])


def _ei_equations(x: np.ndarray, zeta: float, vtol: float) -> np.ndarray:
    amps, times = x[:3], np.array([0.0, x[3], x[4]])
    z1, dz1 = _phasor(amps, times, 1.0, zeta)
    zl, _ = _phasor(amps, times, x[5], zeta)
    zh, _ = _phasor(amps, times, x[6], zeta)
    return np.array(
        [
            amps.sum() - 1.0,
            abs(z1) - vtol,
            (z1.conjugate() * dz1).real,
            zl.real,
            zl.imag,
            zh.real,
            zh.imag,
        ]
    )


def _ei2_undamped(vtol: float) -> np.ndarray:
    """Undamped two-hump EI unknowns [A1..A4, t2, t3, t4, r_hump1, r_hump2, r_null1, r_null3]."""
    x = (vtol * vtol * (math.sqrt(1.0 - vtol * vtol) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * vtol * vtol) / (16.0 * x)
    a2 = 0.5 - a1
    # V(r) = |8 a1 c^3 - (8 a1 - 1) c| with c = cos(pi r / 2): humps and nulls in c.
    c_hump = math.sqrt((8.0 * a1 - 1.0) / (24.0 * a1))
    c_null = math.sqrt((8.0 * a1 - 1.0) / (8.0 * a1))
    r_hump = 2.0 / math.pi * math.acos(c_hump)
    r_null = 2.0 / math.pi * math.acos(c_null)
    pi = math.pi
    return np.array([a1, a2, a2, a1, pi, 2 * pi, 3 * pi, r_hump, 2 - r_hump, r_null, 2 - r_null])


def _ei2_equations(x: np.ndarray, zeta: float, vtol: float) -> np.ndarray:
    amps, times = x[:4], np.array([0.0, x[4], x[5], x[6]])
    z1, _ = _phasor(amps, times, 1.0, zeta)
    out = [amps.sum() - 1.0, z1.real, z1.imag]
    for r in x[7:9]:
        z, dz = _phasor(amps, times, r, zeta)
        out += [abs(z) - vtol, (z.conjugate() * dz).real]
    for r in x[9:11]:
        z, _ = _phasor(amps, times, r, zeta)
        out += [z.real, z.imag]
    return np.array(out)


ZETA_STEP = 0.05
"""Continuation step in the damping ratio of the numerical EI designs [-]."""


def _valid(x: np.ndarray, n_imp: int, zeta: float, vtol: float, residual: np.ndarray) -> bool:
    """A solution of the EI constraints that is the intended shaper.

    Positive amplitudes, ascending times, null and hump frequencies in their order
    around the design frequency (nulls outside the humps), and V <= vtol between
    the outer nulls (no spurious root with merged or swapped frequencies).
    """
    if not (np.all(np.isfinite(x)) and np.max(np.abs(residual)) <= SOLVE_TOL):
        return False
    amps, times = x[:n_imp], np.concatenate([[0.0], x[n_imp : 2 * n_imp - 1]])
    if not (np.all(amps > 0.0) and np.all(np.diff(times) > 0.0)):
        return False
    freqs = x[2 * n_imp - 1 :]
    if n_imp == 3:  # [r_low_null, r_high_null]
        order = [freqs[0], 1.0, freqs[1]]
    else:  # [r_hump1, r_hump2, r_null1, r_null3]
        order = [freqs[2], freqs[0], 1.0, freqs[1], freqs[3]]
    if not (order[0] > 0.0 and np.all(np.diff(order) > 1e-3)):
        return False
    r = np.linspace(order[0], order[-1], 201)
    v = _residual(times, amps, r, zeta)
    return bool(np.max(v) <= vtol * (1.0 + 1e-9) + 1e-12)


def _solve(equations, x0: np.ndarray, n_imp: int, zeta: float, vtol: float) -> np.ndarray | None:
    """Root of the EI constraints near x0 that passes :func:`_valid`, or None."""
    with np.errstate(over="ignore", invalid="ignore"):
        sol = optimize.root(
            equations, x0, args=(zeta, vtol), method="hybr", options={"xtol": 1e-14}
        )
        res = equations(sol.x, zeta, vtol)
        return sol.x if _valid(sol.x, n_imp, zeta, vtol, res) else None


@lru_cache(maxsize=4096)
def _ei_solution(kind: str, zeta: float, vtol: float) -> np.ndarray | None:
    """Unknowns of the EI or two-hump EI design of a 1 rad/s mode, or None if none found.

    Continued in zeta from the undamped closed form through the cached grid
    ``k * ZETA_STEP`` below zeta (halving the last step if a solve fails), so
    that the designs are one continuous branch.
    """
    if kind == "ei":
        undamped, equations, n_imp = _ei_undamped(vtol), _ei_equations, 3
    else:
        undamped, equations, n_imp = _ei2_undamped(vtol), _ei2_equations, 4
    if zeta == 0.0:
        return undamped
    k_prev = int(math.ceil(zeta / ZETA_STEP - 1e-9)) - 1
    x = _ei_solution(kind, k_prev * ZETA_STEP, vtol)
    if x is None:
        return None
    z_from = k_prev * ZETA_STEP
    for _ in range(6):
        z_to = zeta
        while True:
            x_new = _solve(equations, x, n_imp, z_to, vtol)
            if x_new is not None or z_to - z_from < ZETA_STEP / 16:
                break
            z_to = 0.5 * (z_from + z_to)
        if x_new is None:
            return None
        x, z_from = x_new, z_to
        if z_to == zeta:
            return x
    return None


def _ei_family_unit(kind: str, zeta: float, vtol: float) -> tuple[np.ndarray, np.ndarray]:
    """EI or two-hump EI for a 1 Hz mode: (times [s], amplitudes)."""
    x = _ei_solution(kind, zeta, vtol)
    if x is None:
        raise ConfigError(
            f"zeta = {zeta!r}, vtol = {vtol!r}: no {kind} shaper found (no solution of"
            " its constraints with positive impulses on the branch continued from the"
            " undamped design); use a smaller damping ratio or tolerance",
            key="zeta",
        )
    n_imp = 3 if kind == "ei" else 4
    amps = x[:n_imp] / x[:n_imp].sum()
    times = np.concatenate([[0.0], x[n_imp : 2 * n_imp - 1]]) / (2.0 * math.pi)
    return times, amps


def _unit(kind: str, zeta: float, vtol: float) -> tuple[np.ndarray, np.ndarray]:
    """Single-mode shaper of a kind for a 1 Hz mode: (times [s], amplitudes)."""
    sq = math.sqrt(1.0 - zeta * zeta)
    period = 1.0 / sq  # damped period of a 1 Hz mode [s]
    k = math.exp(-zeta * math.pi / sq)
    if kind == "zv":
        amps, times = np.array([1.0, k]), np.array([0.0, 0.5]) * period
    elif kind == "zvd":
        amps, times = np.array([1.0, 2.0 * k, k * k]), np.array([0.0, 0.5, 1.0]) * period
    elif kind == "mzv":
        k34 = k**0.75
        a = 1.0 - 1.0 / math.sqrt(2.0)
        amps = np.array([a, (math.sqrt(2.0) - 1.0) * k34, a * k34 * k34])
        times = np.array([0.0, 0.375, 0.75]) * period
    else:
        return _ei_family_unit(kind, zeta, vtol)
    return times, amps / amps.sum()


def _single(kind: str, freq_hz: float, zeta: float, vtol: float | None) -> Shaper:
    times, amps = _unit(kind, zeta, DEFAULT_VTOL if vtol is None else vtol)
    return Shaper(
        times / freq_hz,
        amps,
        kind=kind,
        frequencies_hz=(freq_hz,),
        damping_ratios=(zeta,),
        vtols=(vtol if kind in EI_KINDS else None,),
    )


def zv(freq_hz: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration shaper: two impulses half a damped period apart.

    Args:
        freq_hz: natural frequency of the mode [Hz], finite and > 0.
        zeta: damping ratio of the mode [-], in [0, 1).

    Returns:
        ``A = [1, K] / (1 + K)`` at ``[0, T_d / 2]``; duration ``T_d / 2`` [s].

    Raises:
        ConfigError: a bad frequency or damping ratio.
    """
    return _single("zv", _frequency("freq_hz", freq_hz), _damping("zeta", zeta), None)


def zvd(freq_hz: float, zeta: float = 0.0) -> Shaper:
    """Zero-vibration-and-derivative shaper: three impulses over one damped period.

    Arguments and errors as for :func:`zv`.

    Returns:
        ``A = [1, 2K, K^2] / (1 + K)^2`` at ``[0, T_d / 2, T_d]``; duration
        ``T_d`` [s].
    """
    return _single("zvd", _frequency("freq_hz", freq_hz), _damping("zeta", zeta), None)


def mzv(freq_hz: float, zeta: float = 0.0) -> Shaper:
    """Modified zero-vibration shaper (Klipper's ``mzv``): three impulses 3/8 T_d apart.

    Arguments and errors as for :func:`zv`.

    Returns:
        Three impulses at ``[0, 3/8, 3/4] T_d``; duration ``0.75 T_d`` [s]; V = 0
        at the design frequency.
    """
    return _single("mzv", _frequency("freq_hz", freq_hz), _damping("zeta", zeta), None)


def ei(freq_hz: float, zeta: float = 0.0, vtol: float = DEFAULT_VTOL) -> Shaper:
    """Extra-insensitive shaper: V = vtol with a zero slope at the design frequency.

    Undamped: the closed form; damped: a numerical solution of the constraints
    (module docstring).

    Args:
        freq_hz: natural frequency of the mode [Hz], finite and > 0.
        zeta: damping ratio of the mode [-], in [0, 1).
        vtol: residual vibration allowed at the design frequency [-], in (0, 1).

    Returns:
        Three impulses; duration ``T = 1 / freq_hz`` undamped [s].

    Raises:
        ConfigError: a bad argument, or no solution with positive impulses for
            this damping ratio and tolerance.
    """
    f, z, v = _frequency("freq_hz", freq_hz), _damping("zeta", zeta), _vtol("vtol", vtol)
    return _single("ei", f, z, v)


def two_hump_ei(freq_hz: float, zeta: float = 0.0, vtol: float = DEFAULT_VTOL) -> Shaper:
    """Two-hump extra-insensitive shaper: V = 0 at the design frequency, two humps of vtol.

    Undamped: the closed form; damped: a numerical solution of the constraints
    (module docstring).

    Args:
        freq_hz: natural frequency of the mode [Hz], finite and > 0.
        zeta: damping ratio of the mode [-], in [0, 1).
        vtol: height of the two humps of V [-], in (0, 1).

    Returns:
        Four impulses; duration ``1.5 / freq_hz`` undamped [s].

    Raises:
        ConfigError: a bad argument, or no solution with positive impulses for
            this damping ratio and tolerance.
    """
    f, z, v = _frequency("freq_hz", freq_hz), _damping("zeta", zeta), _vtol("vtol", vtol)
    return _single("2hump_ei", f, z, v)


_DESIGNERS: dict[str, Callable[[float, float], Shaper]] = {"zv": zv, "zvd": zvd, "mzv": mzv}
_EI_DESIGNERS: dict[str, Callable[[float, float, float], Shaper]] = {
    "ei": ei,
    "2hump_ei": two_hump_ei,
}


# ----------------------------------------------------------------- multi-mode
def convolve(*shapers: Shaper) -> Shaper:
    """Convolve shapers into one that suppresses all their modes.

    The impulse times are all the sums ``t_i + s_j`` and the amplitudes the
    products; impulses closer than :data:`TIME_ATOL_S` are merged.

    Args:
        *shapers: one or more shapers.

    Returns:
        The convolution, of kind ``"k1*k2*..."``, with the modes of all factors
        (V of the product is the product of the factors' V).

    Raises:
        ConfigError: no shaper, or an argument that is not a :class:`Shaper`.
    """
    if not shapers:
        raise ConfigError("shapers: need at least one shaper to convolve", key="shapers")
    for i, s in enumerate(shapers):
        if not isinstance(s, Shaper):
            raise ConfigError(f"shapers[{i}] = {s!r}: must be a Shaper", key="shapers")
    times, amps = shapers[0].times, shapers[0].amplitudes
    for s in shapers[1:]:
        times = (times[:, None] + s.times[None, :]).ravel()
        amps = (amps[:, None] * s.amplitudes[None, :]).ravel()
    order = np.argsort(times, kind="stable")
    times, amps = times[order], amps[order]
    tol = TIME_ATOL_S * max(1.0, float(times[-1]))
    merged_t, merged_a = [times[0]], [amps[0]]
    for t, a in zip(times[1:], amps[1:], strict=True):
        if t - merged_t[-1] <= tol:
            merged_a[-1] += a
        else:
            merged_t.append(t)
            merged_a.append(a)
    merged = np.array(merged_a)
    return Shaper(
        np.array(merged_t),
        merged / merged.sum(),
        kind="*".join(s.kind for s in shapers),
        frequencies_hz=sum((s.frequencies_hz for s in shapers), ()),
        damping_ratios=sum((s.damping_ratios for s in shapers), ()),
        vtols=sum((s.vtols for s in shapers), ()),
    )


def design(
    kind: str,
    frequencies_hz: float | Sequence[float],
    damping_ratios: float | Sequence[float] = 0.0,
    vtol: float = DEFAULT_VTOL,
) -> Shaper:
    """A multi-mode shaper: the convolution of one single-mode shaper per mode.

    Args:
        kind: one of :data:`KIND_NAMES`, used for every mode.
        frequencies_hz: natural frequency of each mode [Hz] (one number for one
            mode), each finite and > 0.
        damping_ratios: damping ratio of each mode [-], in [0, 1); one number
            applies to all modes.
        vtol: vibration tolerance of the EI kinds [-], in (0, 1); ignored by
            the others.

    Returns:
        The shaper; for one mode, the single-mode shaper itself.

    Raises:
        ConfigError: an unknown kind, no frequency, a bad frequency, damping
            ratio or tolerance, or a damping list of another length.
    """
    k = _kind("kind", kind)
    freqs = np.atleast_1d(np.asarray(frequencies_hz, dtype=object)).ravel().tolist()
    if not freqs:
        raise ConfigError("frequencies_hz: need at least one frequency", key="frequencies_hz")
    freqs = [_frequency(f"frequencies_hz[{i}]", f) for i, f in enumerate(freqs)]
    zetas = np.atleast_1d(np.asarray(damping_ratios, dtype=object)).ravel().tolist()
    if len(zetas) == 1:
        zetas = zetas * len(freqs)
    if len(zetas) != len(freqs):
        raise ConfigError(
            f"damping_ratios ({len(zetas)} values) and frequencies_hz ({len(freqs)}):"
            " need one damping ratio, or one per frequency",
            key="damping_ratios",
        )
    zetas = [_damping(f"damping_ratios[{i}]", z) for i, z in enumerate(zetas)]
    if k in EI_KINDS:
        v = _vtol("vtol", vtol)
        modes = [_EI_DESIGNERS[k](f, z, v) for f, z in zip(freqs, zetas, strict=True)]
    else:
        modes = [_DESIGNERS[k](f, z) for f, z in zip(freqs, zetas, strict=True)]
    return modes[0] if len(modes) == 1 else convolve(*modes)


# ------------------------------------------------------------------ robustness
class RobustDesign(NamedTuple):
    """Result of :func:`robust_design`.

    Attributes:
        shaper: the chosen shaper (its design frequency in ``frequencies_hz``,
            its tolerance in ``vtols``).
        worst_case: the largest residual vibration V over the band [-].
    """

    shaper: Shaper
    worst_case: float


def _band_max(
    times: np.ndarray, amps: np.ndarray, freqs: np.ndarray, zeta: float, refine: bool
) -> float:
    """Largest V over sorted band frequencies [Hz]; interior peaks refined (parabola or Brent)."""
    v = _residual(times, amps, 2.0 * math.pi * freqs, zeta)
    worst = float(max(v[0], v[-1]))
    if v.size < 3 or freqs[-1] == freqs[0]:
        return float(v.max())
    inner = np.flatnonzero((v[1:-1] >= v[:-2]) & (v[1:-1] >= v[2:])) + 1
    for i in inner:
        if refine:
            res = optimize.minimize_scalar(
                lambda f: -float(_residual(times, amps, np.array(2.0 * math.pi * f), zeta)),
                bounds=(freqs[i - 1], freqs[i + 1]),
                method="bounded",
                options={"xatol": 1e-10 * freqs[i]},
            )
            peak = max(-float(res.fun), float(v[i]))
        else:
            den = 2.0 * v[i] - v[i - 1] - v[i + 1]
            peak = float(v[i]) + ((v[i + 1] - v[i - 1]) ** 2 / (8.0 * den) if den > 0 else 0.0)
        worst = max(worst, peak)
    return worst


def worst_case_residual(
    shaper: Shaper, f_min: float, f_max: float, zeta: float = 0.0, n_grid: int = ROBUST_GRID
) -> float:
    """Largest residual vibration of a shaper over a frequency band.

    V is evaluated at ``n_grid`` frequencies spread evenly over the band and
    every interior peak is refined by a bounded scalar search.

    Args:
        shaper: the shaper.
        f_min: lowest natural frequency of the mode [Hz], > 0.
        f_max: highest natural frequency of the mode [Hz], >= ``f_min``.
        zeta: damping ratio of the mode [-], in [0, 1).
        n_grid: number of band frequencies, >= 2.

    Returns:
        max V over [f_min, f_max] [-].

    Raises:
        ConfigError: a bad band, damping ratio or grid size.
    """
    lo, hi, z, n = _band(f_min, f_max, zeta, n_grid)
    return _band_max(shaper.times, shaper.amplitudes, np.linspace(lo, hi, n), z, refine=True)


def _band(f_min: object, f_max: object, zeta: object, n_grid: object) -> tuple:
    lo, hi = _frequency("f_min", f_min), _frequency("f_max", f_max)
    if hi < lo:
        raise ConfigError(f"f_max = {f_max!r} < f_min = {f_min!r}: need f_min <= f_max", "f_max")
    if isinstance(n_grid, bool) or not isinstance(n_grid, int | np.integer) or n_grid < 2:
        raise ConfigError(f"n_grid = {n_grid!r}: must be an integer >= 2", key="n_grid")
    return lo, hi, _damping("zeta", zeta), int(n_grid)


def _best_frequency(
    times: np.ndarray, amps: np.ndarray, freqs: np.ndarray, zeta: float
) -> tuple[float, float]:
    """Design frequency [Hz] in the band minimising the band's worst V, and that V.

    ``times`` are those of the 1 Hz design; designing at ``fd`` divides them by ``fd``.
    """
    lo, hi = float(freqs[0]), float(freqs[-1])
    if hi == lo:
        return lo, _band_max(times / lo, amps, freqs, zeta, refine=False)

    def cost(fd: float) -> float:
        return _band_max(times / fd, amps, freqs, zeta, refine=False)

    cands = np.linspace(lo, hi, FREQ_CANDIDATES)
    costs = np.array([cost(fd) for fd in cands])
    i = int(np.argmin(costs))
    a, b = cands[max(i - 1, 0)], cands[min(i + 1, cands.size - 1)]
    res = optimize.minimize_scalar(
        cost, bounds=(a, b), method="bounded", options={"xatol": 1e-9 * hi}
    )
    if res.fun <= costs[i]:
        return float(res.x), float(res.fun)
    return float(cands[i]), float(costs[i])


def robust_design(
    kind: str,
    f_min: float,
    f_max: float,
    zeta: float = 0.0,
    *,
    vtol: float | None = None,
    n_grid: int = ROBUST_GRID,
) -> RobustDesign:
    """The shaper of a kind with the smallest worst residual vibration over a band.

    The mode's natural frequency is only known to lie in [f_min, f_max] (it
    changes along a move and over the workspace). The design frequency is
    searched in the band (:data:`FREQ_CANDIDATES`, then a bounded Brent search) to
    minimise ``max V`` over the band (``n_grid`` frequencies, peaks refined);
    for the EI kinds with ``vtol=None`` the tolerance is searched too, in
    :data:`ROBUST_VTOL_BOUNDS` (:data:`VTOL_CANDIDATES`, then Brent). The band's
    centre design is always a candidate, so the result is never worse than it.

    Args:
        kind: one of :data:`KIND_NAMES`.
        f_min: lowest natural frequency of the mode [Hz], finite and > 0.
        f_max: highest natural frequency of the mode [Hz], >= ``f_min``.
        zeta: damping ratio of the mode (design and evaluation) [-], in [0, 1).
        vtol: EI tolerance [-] in (0, 1) to keep fixed, or None to optimise it;
            ignored by the non-EI kinds.
        n_grid: number of band frequencies at which V is evaluated, >= 2.

    Returns:
        ``(shaper, worst_case)``: the shaper and its max V over the band [-].

    Raises:
        ConfigError: an unknown kind, a bad band, damping ratio, tolerance or
            grid size, or no EI shaper of the kind at this damping ratio.
    """
    k = _kind("kind", kind)
    lo, hi, z, n = _band(f_min, f_max, zeta, n_grid)
    fixed_vtol = None if vtol is None else _vtol("vtol", vtol)
    freqs = np.linspace(lo, hi, n)
    search = np.linspace(lo, hi, min(n, SEARCH_GRID))

    def best_for(v: float) -> tuple[float, float]:
        try:
            times, amps = _unit(k, z, v)
        except ConfigError:  # no EI shaper with positive impulses at this tolerance
            return math.nan, math.inf
        return _best_frequency(times, amps, search, z)

    candidates: list[tuple[float | None, float]] = []  # (vtol, design frequency)
    if k not in EI_KINDS:
        candidates.append((None, best_for(DEFAULT_VTOL)[0]))
    elif fixed_vtol is not None:
        candidates.append((fixed_vtol, best_for(fixed_vtol)[0]))
    else:
        grid = np.geomspace(*ROBUST_VTOL_BOUNDS, VTOL_CANDIDATES)
        costs = np.array([best_for(float(v))[1] for v in grid])
        i = int(np.argmin(costs))
        candidates.append((float(grid[i]), best_for(float(grid[i]))[0]))
        if np.isfinite(costs[i]):  # refine about the best; none at any: too damped a mode
            la, lb = np.log(grid[max(i - 1, 0)]), np.log(grid[min(i + 1, grid.size - 1)])
            res = optimize.minimize_scalar(
                lambda lv: best_for(float(np.exp(lv)))[1],
                bounds=(la, lb),
                method="bounded",
                options={"xatol": 1e-3},
            )
            v_opt = float(np.exp(res.x))
            candidates.append((v_opt, best_for(v_opt)[0]))
    centre_vtol = fixed_vtol if fixed_vtol is not None else DEFAULT_VTOL
    candidates.append((centre_vtol if k in EI_KINDS else None, 0.5 * (lo + hi)))
    best: RobustDesign | None = None
    for v, fd in candidates:
        if not math.isfinite(fd):
            continue
        try:
            shaper = _single(k, fd, z, v)
        except ConfigError:  # no EI shaper at this damping ratio and tolerance
            continue
        worst = _band_max(shaper.times, shaper.amplitudes, freqs, z, refine=True)
        if best is None or worst < best.worst_case:
            best = RobustDesign(shaper, worst)
    if best is None:
        raise ConfigError(
            f"zeta = {zeta!r}: no {k} shaper exists at this damping ratio for any"
            f" tolerance tried in {ROBUST_VTOL_BOUNDS}",
            key="zeta",
        )
    return best


def sensitivity_curve(
    shaper: Shaper, freqs_hz: float | np.ndarray, zeta: float = 0.0
) -> np.ndarray:
    """Residual vibration against the mode's frequency, for a sensitivity plot.

    Args:
        shaper: the shaper.
        freqs_hz: natural frequencies of the mode [Hz], finite and >= 0.
        zeta: damping ratio of the mode [-], in [0, 1).

    Returns:
        V at each frequency [-] (1 = unshaped), of the shape of ``freqs_hz``.

    Raises:
        ConfigError: ``shaper`` is not a :class:`Shaper`, or a bad frequency or
            damping ratio.
    """
    if not isinstance(shaper, Shaper):
        raise ConfigError(f"shaper = {shaper!r}: must be a Shaper", key="shaper")
    return shaper.residual_vibration(freqs_hz, zeta)


# --------------------------------------------------------------------- Klipper
def klipper_section(shaper_kind: str, freq_x: float, freq_y: float) -> str:
    """A Klipper ``[input_shaper]`` config section with one shaper type on both axes.

    Args:
        shaper_kind: one of :data:`KIND_NAMES` (Klipper's ``shaper_type``).
        freq_x: shaper frequency of the X axis [Hz], finite and > 0 (written
            with one decimal, which must not round to 0).
        freq_y: shaper frequency of the Y axis [Hz], likewise.

    Returns:
        The section, ``[input_shaper]`` then ``shaper_type_x``, ``shaper_freq_x``,
        ``shaper_type_y``, ``shaper_freq_y`` lines (``key: value``), ending in a
        newline.

    Raises:
        ConfigError: an unknown kind or a bad frequency.
    """
    k = _kind("shaper_kind", shaper_kind)
    lines = ["[input_shaper]"]
    for axis, value in (("x", freq_x), ("y", freq_y)):
        name = f"freq_{axis}"
        f = _frequency(name, value)
        if round(f, 1) <= 0.0:
            raise ConfigError(
                f"{name} = {value!r}: rounds to 0.0 Hz, which Klipper reads as no shaping",
                key=name,
            )
        lines += [f"shaper_type_{axis}: {k}", f"shaper_freq_{axis}: {f:.1f}"]
    return "\n".join(lines) + "\n"


__all__ = [
    "DEFAULT_VTOL",
    "EI_KINDS",
    "KIND_NAMES",
    "RobustDesign",
    "Shaper",
    "convolve",
    "design",
    "ei",
    "klipper_section",
    "mzv",
    "robust_design",
    "sensitivity_curve",
    "two_hump_ei",
    "worst_case_residual",
    "zv",
    "zvd",
]
