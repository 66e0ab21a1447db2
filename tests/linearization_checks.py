"""The coupled linearization against central differences of the nonlinear equations."""

from __future__ import annotations

import numpy as np

from pinflex.coupled.linearization import coupled_linear_model, manifold_basis


def manifold_difference_error(cs, op, h: float = 1e-7) -> float:
    """Largest difference between ``T A`` and central differences of the state derivative.

    The differences are taken along the unit manifold directions ``T`` at the operating
    point ``op`` (truncation ~h^2), relative to the largest entry of ``T A``.
    """
    lm = coupled_linear_model(cs, op=op)
    tr = manifold_basis(cs, op).transform
    fd = np.zeros((cs.n_states, tr.shape[1]))
    for k in range(tr.shape[1]):
        step = h * tr[:, k]
        fd[:, k] = (cs.state_derivative(op.x + step, op.u)
                    - cs.state_derivative(op.x - step, op.u)) / (2 * h)
    exact = tr @ lm.A
    return float(np.max(np.abs(fd - exact)) / np.max(np.abs(exact)))
