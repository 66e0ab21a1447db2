"""The tuning problems' exact gradients against central differences (shared by the tests)."""

from __future__ import annotations

import numpy as np


def gradients_checked(problem, gains: np.ndarray, step: float, rel: float,
                      abs_tol: float) -> set[str]:
    """Check a tuning problem's exact objective gradient and limit Jacobian at log ``gains``.

    Central differences of step ``step`` in log gain; the objective to ``rel`` of its
    largest entry, each limit row to ``rel`` of its largest entry plus ``abs_tol`` (a row
    that is exactly zero, a margin without a crossover, must difference to zero).

    Returns:
        The names of the limits whose rows were checked (non-zero rows).
    """
    jac = problem.constraints_jacobian(gains)
    grad = problem.objective_gradient(gains)
    names = [e.name for e in problem.figures(gains)[1]]
    fd_jac, fd_grad = np.zeros_like(jac), np.zeros(3)
    for k in range(3):
        e = np.zeros(3)
        e[k] = step
        fd_jac[:, k] = (problem.constraints(gains + e) - problem.constraints(gains - e)) / (
            2 * step)
        fd_grad[k] = (problem.objective(gains + e) - problem.objective(gains - e)) / (2 * step)
    assert np.max(np.abs(grad - fd_grad)) <= rel * np.max(np.abs(grad))
    checked = set()
    for row in range(jac.shape[0]):
        scale = np.max(np.abs(jac[row]))
        if scale == 0.0:  # a margin without a crossover: flat by definition
            assert np.all(fd_jac[row] == 0.0)
            continue
        assert np.max(np.abs(jac[row] - fd_jac[row])) <= rel * scale + abs_tol, names[row]
        checked.add(names[row])
    return checked
