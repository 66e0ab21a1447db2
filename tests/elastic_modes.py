"""The elastic modes of a robot file's mechanical subsystem at a pose, for sensitivity tests."""

from __future__ import annotations

from functools import cache

import numpy as np
import scipy.linalg

from pinflex.calibration.sensitivity import ExactSensitivity
from pinflex.robots import build_robot


@cache
def elastic_modes(params, pose: tuple[float, ...]):
    """Robot, equilibrium, w^2 [rad^2/s^2] and full-space shapes of the elastic modes."""
    robot = build_robot(params)
    eq = robot.equilibrium(np.asarray(pose))
    mass, stiff, _, jac = robot.mechanical_modes.matrices(eq)
    basis = scipy.linalg.null_space(jac)
    lam, vec = scipy.linalg.eigh(basis.T @ stiff @ basis, basis.T @ mass @ basis)
    elastic = lam > (2.0 * np.pi) ** 2  # above 1 Hz: not the free rotors
    return robot, eq, lam[elastic], (basis @ vec)[:, elastic]


@cache
def exact_sensitivity(params, pose: tuple[float, ...]) -> ExactSensitivity:
    """The exact sensitivities at the equilibrium of :func:`elastic_modes`."""
    robot, eq, _, _ = elastic_modes(params, pose)
    return ExactSensitivity(robot, eq)


def log_sensitivities(params, pose: tuple[float, ...], key: str,
                      step: float) -> tuple[np.ndarray, np.ndarray]:
    """The d ln f / d ln p of every elastic mode: exact, and differences of rebuilt robots.

    Args:
        params: the robot file.
        pose: the end-effector position [m].
        key: the free parameter.
        step: relative step of the differences.
    """
    from pinflex.calibration.fit import parameter_value, with_parameters

    _, _, lam, shapes = elastic_modes(params, pose)
    x = parameter_value(params, key)
    exact = exact_sensitivity(params, pose).eigenvalue_derivatives(shapes, lam, [key])[:, 0]
    lam_p = elastic_modes(with_parameters(params, {key: x * (1.0 + step)}), pose)[2]
    lam_m = elastic_modes(with_parameters(params, {key: x * (1.0 - step)}), pose)[2]
    fd_ln = (np.sqrt(lam_p) - np.sqrt(lam_m)) / (2.0 * step) / np.sqrt(lam)
    return exact * x / (2.0 * lam), fd_ln  # d ln omega / d ln p = d ln f / d ln p


def assert_exact_matches_differences(params, pose: tuple[float, ...], key: str, step: float,
                                     tolerance: float) -> None:
    """Exact and differenced d ln f / d ln p agree within ``tolerance`` x the largest one."""
    exact_ln, fd_ln = log_sensitivities(params, pose, key, step)
    scale = np.max(np.abs(exact_ln))
    assert scale > 1e-5  # the key moves the modes
    assert np.max(np.abs(exact_ln - fd_ln)) < tolerance * scale
