r"""Frequency-domain figures of a gain-parametrised loop, with exact gain sensitivities.

Every function takes a :class:`~pinflex.linear.model.ParametricLinearModel` (matrices and their
derivatives by ``g = log(k_pp, k_pv, T_iv)``) and returns a value and its gradient
``d value / d g`` (3,):

- :func:`damping_ratios`: ``zeta = -Re lambda / |lambda|`` of every eigenvalue, by
  ``d lambda = w^H dA v / (w^H v)`` (``w^H`` the rows of ``V^-1``);
- :func:`bandwidth`: the -3 dB frequency, by implicit differentiation of
  ``|H(j omega_b)|^2 = |H(0)|^2 / 2``;
- :func:`peak`: ``max_omega |H(j omega)|``, by the envelope theorem at the peak;
- :func:`loop_margins`: gain and phase margins of a loop transfer function, by
  implicit differentiation at the phase and gain crossovers.

Crossings are those of :mod:`pinflex.linear.crossings`, bracketed on a log grid
refined around every lightly damped pole (its width ``|Re lambda|``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike

from pinflex.linear.crossings import (
    bandwidth_crossing,
    gain_crossovers,
    phase_crossovers,
    phase_margin_deg,
)
from pinflex.linear.model import ParametricLinearModel

POINTS_PER_DECADE = 60
"""Density of the base bracketing grid."""

POLE_OFFSETS = (-30.0, -10.0, -5.0, -3.0, -2.0, -1.5, -1.0, -0.6, -0.3, 0.0,
                0.3, 0.6, 1.0, 1.5, 2.0, 3.0, 5.0, 10.0, 30.0)
"""Extra grid points at ``Im lambda + t |Re lambda|`` around every pole [rad/s]."""

F_MIN_HZ = 1e-3
"""Lower end of every search [Hz]."""

REAL_TOLERANCE = 1e-9
"""An eigenvalue is real when |Im| <= this times |lambda|."""


Eigen = tuple[np.ndarray, np.ndarray, np.ndarray]
"""Eigenvalues, right eigenvectors V and V^-1 of a state matrix."""


@dataclass(frozen=True)
class Value:
    """A figure and its gradient by the log gains; ``at_hz`` where it is attained (or NaN)."""

    value: float
    grad: np.ndarray
    at_hz: float = math.nan


class Siso:
    """One input/output pair of a state space: exact response and its derivatives.

    Args:
        ss: the state space.
        input_weights: (m,) combination of the inputs (e.g. ones for equal references).
        output_weights: (p,) combination of the outputs.
    """

    def __init__(self, ss: ParametricLinearModel, input_weights: ArrayLike,
                 output_weights: ArrayLike, eig: Eigen | None = None) -> None:
        wi, wo = np.asarray(input_weights, float), np.asarray(output_weights, float)
        self.a, self.da = ss.A, ss.dA
        self.b, self.db = ss.B @ wi, ss.dB @ wi
        self.c, self.dc = wo @ ss.C, np.einsum("p,lpn->ln", wo, ss.dC)
        self.d, self.dd = float(wo @ ss.D @ wi), np.einsum("p,lpm,m->l", wo, ss.dD, wi)
        self.lam, v, vinv = eig if eig is not None else eigen(ss)
        # residues (C v_k)(w_k^H B); einsum, not BLAS: small threaded BLAS calls are slow
        # on a loaded machine
        self._residues = np.einsum("n,nk->k", self.c, v) * np.einsum("kn,n->k", vinv, self.b)
        self.n = self.a.shape[0]
        # the figures of one loop share its grid, the response on it, its gain crossovers
        # and the exact solves at a crossing: each is computed once (the same numbers)
        self._grids: dict[float, np.ndarray] = {}
        self._scanned: tuple[np.ndarray, np.ndarray] | None = None
        self._crossovers: list[float] | None = None
        self._solved: dict[float, tuple[np.ndarray, np.ndarray, complex]] = {}

    def scan(self, f_hz: np.ndarray) -> np.ndarray:
        """H(j 2 pi f) on a grid (modal formula, for bracketing; read-only on :meth:`grid`)."""
        if self._scanned is not None and f_hz is self._scanned[0]:
            return self._scanned[1]
        s = 2j * np.pi * np.asarray(f_hz, float)
        h = (self._residues[None, :] / (s[:, None] - self.lam[None, :])).sum(axis=1) + self.d
        if any(f_hz is g for g in self._grids.values()):
            h.flags.writeable = False
            self._scanned = (f_hz, h)
        return h

    def at(self, f_hz: float) -> complex:
        """H(j 2 pi f) by the modal formula (for root finding; :meth:`derivatives` solves)."""
        s = 2j * np.pi * f_hz
        return complex((self._residues / (s - self.lam)).sum() + self.d)

    def exact(self, f_hz: float) -> complex:
        """H(j 2 pi f) by a linear solve: the value :meth:`derivatives` returns, to the bit."""
        return self._solve(f_hz)[2]

    def _solve(self, f_hz: float) -> tuple[np.ndarray, np.ndarray, complex]:
        """``(sI - A, (sI - A)^-1 b, H)`` at f [Hz], kept for the loop's later figures."""
        found = self._solved.get(f_hz)
        if found is None:
            s = 2j * np.pi * f_hz
            m = s * np.eye(self.n) - self.a
            x = np.linalg.solve(m, self.b)
            found = (m, x, complex(self.c @ x + self.d))
            self._solved[f_hz] = found
        return found

    def derivatives(self, f_hz: float) -> tuple[complex, complex, np.ndarray]:
        """H, dH/d omega [1/(rad/s)] and dH/dg (3,) at f [Hz]."""
        m, x, h = self._solve(f_hz)
        y = np.linalg.solve(m.T, self.c)  # y^T = c (sI - A)^-1
        dh_dw = complex(-1j * (y @ x))
        dh_dg = self.dc @ x + np.einsum("n,lnk,k->l", y, self.da, x) + self.db @ y + self.dd
        return h, dh_dw, dh_dg

    def static(self) -> tuple[float, np.ndarray]:
        """H(0) and dH(0)/dg (A must be nonsingular)."""
        x = np.linalg.solve(-self.a, self.b)
        y = np.linalg.solve(-self.a.T, self.c)
        h = float(self.c @ x + self.d)
        return h, self.dc @ x + np.einsum("n,lnk,k->l", y, self.da, x) + self.db @ y + self.dd

    def grid(self, f_min_hz: float = F_MIN_HZ) -> np.ndarray:
        """Log grid up to 10x the fastest pole, refined around each oscillatory pole [Hz].

        Computed once per ``f_min_hz`` (the same array each call: do not modify it).
        """
        known = self._grids.get(f_min_hz)
        if known is not None:
            return known
        top = max(float(np.max(np.abs(self.lam))) / (2 * np.pi) * 10.0, 10.0 * f_min_hz)
        n = int(math.ceil(math.log10(top / f_min_hz) * POINTS_PER_DECADE)) + 1
        pts = [np.geomspace(f_min_hz, top, n)]
        osc = self.lam[self.lam.imag > REAL_TOLERANCE * np.abs(self.lam)]
        if osc.size:
            w = osc.imag[:, None] + np.abs(osc.real)[:, None] * np.array(POLE_OFFSETS)[None, :]
            pts.append(w.ravel() / (2 * np.pi))
        f = np.concatenate(pts)
        grid = np.unique(f[(f >= f_min_hz) & (f <= top)])
        grid.flags.writeable = False
        self._grids[f_min_hz] = grid
        return grid

    def gain_crossovers(self) -> list[float]:
        """Frequencies [Hz] where ``|H| = 1`` on :meth:`grid` (computed once)."""
        if self._crossovers is None:
            self._crossovers = gain_crossovers(self, self.grid())
        return list(self._crossovers)


def eigen(ss: ParametricLinearModel) -> Eigen:
    """Eigenvalues, right eigenvectors V and V^-1 (rows: left eigenvectors) of ss.A."""
    lam, v = np.linalg.eig(ss.A)
    return lam, v, np.linalg.inv(v)


def damping_ratios(ss: ParametricLinearModel, eig: Eigen | None = None
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Damping ratio of each eigenvalue (one per conjugate pair; real poles give +-1).

    Returns ``(zeta, dzeta/dg (k, 3), eigenvalues)``, ascending by zeta.
    """
    lam, v, vinv = eig if eig is not None else eigen(ss)  # vinv rows: w^H with w^H v = 1
    keep = lam.imag >= -REAL_TOLERANCE * np.abs(lam)
    dlam = np.einsum("kn,lnm,mk->kl", vinv[keep], ss.dA, v[:, keep])  # (k, 3)
    lam = lam[keep]
    sigma, omega, r = lam.real, lam.imag, np.abs(lam)
    real = np.abs(omega) <= REAL_TOLERANCE * r
    zeta = np.where(real, -np.sign(sigma), -sigma / r)
    dzeta = (omega * (sigma * dlam.imag.T - omega * dlam.real.T) / r**3).T
    dzeta[real] = 0.0
    order = np.argsort(zeta, kind="stable")
    return zeta[order], dzeta[order], lam[order]


def bandwidth(h: Siso) -> Value:
    """Lowest frequency where |H| falls to |H(0)|/sqrt(2) [Hz], with its gradient."""
    h0, dh0 = h.static()
    fb = bandwidth_crossing(h, h.grid(), abs(h0) / math.sqrt(2.0))
    if fb is None:
        return Value(math.nan, np.zeros(3))
    hv, dw, dg = h.derivatives(fb)
    f_w = 2.0 * (np.conj(hv) * dw).real
    f_g = 2.0 * (np.conj(hv) * dg).real - h0 * dh0.real
    dwb = -f_g / f_w  # d omega_b / dg [rad/s]
    return Value(fb, dwb / (2 * np.pi), fb)


def peak(h: Siso) -> Value:
    """The peak max_f |H(j 2 pi f)|, with its gradient (envelope theorem) and where [Hz]."""
    grid = h.grid()
    mag = np.abs(h.scan(grid))
    k = int(np.argmax(mag))
    fk = float(grid[k])
    lo, hi = grid[max(k - 1, 0)] - fk, grid[min(k + 1, grid.size - 1)] - fk
    # offsets from the grid point, so the tolerance resolves even a very sharp peak
    res = scipy.optimize.minimize_scalar(lambda u: -abs(h.at(fk + u)), bounds=(lo, hi),
                                         method="bounded", options={"xatol": 1e-13 * fk})
    f = fk + float(res.x) if -res.fun >= mag[k] else fk
    hv, _, dg = h.derivatives(f)
    return Value(abs(hv), (np.conj(hv) * dg).real / abs(hv), f)


def loop_margins(loop: Siso) -> tuple[Value, Value]:
    """Worst phase margin [deg] and gain margin [dB] of a loop L (closed loop 1 + L).

    The phase margin is the angular distance [0, 180] deg of L from -1 at each gain
    crossover (|L| = 1), ``|180 + angle L|`` wrapped; the gain margin is
    ``-20 log10 |L|`` at each phase crossover (Im L = 0, Re L < 0). The smallest of
    each is returned (``inf`` with a zero gradient if there is no crossover).
    Closed-loop stability is not implied by these numbers (a crossover at a resonance
    may be phase-stabilised); check it on the eigenvalues (:func:`damping_ratios`).
    """
    pm = Value(math.inf, np.zeros(3))
    # the worst crossing is chosen on the exact value; its gradient alone is needed
    worst = _smallest(loop.gain_crossovers(), lambda f: abs(phase_margin_deg(loop.exact(f))))
    if worst is not None:
        hv, dw, dg = loop.derivatives(worst)
        wrapped = phase_margin_deg(hv)
        dwc = -(np.conj(hv) * dg).real / (np.conj(hv) * dw).real
        dphi = (dg / hv).imag + (dw / hv).imag * dwc
        pm = Value(abs(wrapped), math.copysign(1.0, wrapped) * np.degrees(dphi), worst)
    gm = Value(math.inf, np.zeros(3))
    worst = _smallest(phase_crossovers(loop, loop.grid()),
                      lambda f: -20.0 * math.log10(abs(loop.exact(f))))
    if worst is not None:
        hv, dw, dg = loop.derivatives(worst)
        dwp = -dg.imag / dw.imag
        dlog = (dg / hv).real + (dw / hv).real * dwp
        gm = Value(-20.0 * math.log10(abs(hv)), -20.0 / math.log(10.0) * dlog, worst)
    return pm, gm


def _smallest(candidates: list[float], value: Callable[[float], float]) -> float | None:
    """The first candidate of the smallest ``value`` (None when none is below inf)."""
    best, least = None, math.inf
    for f in candidates:
        v = value(f)
        if v < least:
            best, least = f, v
    return best


def crossover(loop: Siso) -> Value:
    """The lowest gain crossover (|L| = 1) [Hz] of a loop, with its gradient [Hz].

    ``inf`` with a zero gradient if |L| never crosses 1.
    """
    found = loop.gain_crossovers()
    if not found:
        return Value(math.inf, np.zeros(3))
    f = min(found)
    hv, dw, dg = loop.derivatives(f)
    dwc = -(np.conj(hv) * dg).real / (np.conj(hv) * dw).real  # d omega_c / dg [rad/s]
    return Value(f, dwc / (2.0 * math.pi), f)


def sensitivity_peak(loop: Siso) -> Value:
    """``M_s = max_f 1 / |1 + L|`` of a loop, with its gradient (envelope theorem) and where."""
    grid = loop.grid()
    dist = np.abs(1.0 + loop.scan(grid))
    k = int(np.argmin(dist))
    fk = float(grid[k])
    lo, hi = grid[max(k - 1, 0)] - fk, grid[min(k + 1, grid.size - 1)] - fk
    res = scipy.optimize.minimize_scalar(lambda u: abs(1.0 + loop.at(fk + u)), bounds=(lo, hi),
                                         method="bounded", options={"xatol": 1e-13 * fk})
    f = fk + float(res.x) if res.fun <= dist[k] else fk
    hv, _, dg = loop.derivatives(f)
    r = abs(1.0 + hv)
    return Value(1.0 / r, -(np.conj(1.0 + hv) * dg).real / r**3, f)


__all__ = ["Siso", "Value", "bandwidth", "crossover", "damping_ratios", "eigen", "loop_margins",
           "peak", "sensitivity_peak"]
