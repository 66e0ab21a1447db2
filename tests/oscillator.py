"""RK4 on an undamped oscillator against RK4's amplification factor (shared by the tests)."""

from __future__ import annotations

import numpy as np

from pinflex._rk4 import rk4_step
from pinflex.coupled import fixed_step


def rk4_oscillator(omega: float, h: float, steps: int) -> tuple[np.ndarray, complex]:
    """``steps`` RK4 steps of ``x'' = -omega^2 x`` from (1, 0), and the closed form's phasor.

    Returns ``(x, v / omega)`` after the steps, and ``conj R(i omega h)^steps``: the phasor
    ``z = x + i v / omega`` obeys ``z' = -i omega z``, so each step multiplies it by
    ``conj R(i omega h)``.
    """

    def slope(_tau, x):
        return np.array([x[1], -omega**2 * x[0]])

    x = np.array([1.0, 0.0])
    for _ in range(steps):
        x = rk4_step(slope, x, h)
    phasor = np.conj(fixed_step.rk4_amplification(1j * omega * h)) ** steps
    return np.array([x[0], x[1] / omega]), complex(phasor)
