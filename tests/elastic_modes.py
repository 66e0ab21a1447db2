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
