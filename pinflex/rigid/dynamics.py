r"""Constrained rigid dynamics of a closed-loop robot (Pinocchio).

Equations of motion with the loop closures ``phi(q) = 0``::

    M(q) a + b(q, v) = S f + J(q)^T lambda,      J a + gamma(q, v) = 0,

with ``S`` the actuation matrix (:meth:`RobotModel.selection`), ``f`` the
actuator forces [N or N m] and ``lambda`` the closure forces [N] (the force on
the first link of each closure, world axes). Forward dynamics is Pinocchio's
``constraintDynamics``; inverse dynamics solves the same balance for ``f`` and
``lambda``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinflex._rk4 import rk4_step as _rk4
from pinflex.exceptions import SimulationError, SingularConfigurationError
from pinflex.rigid.closures import closure_drift, closure_jacobian
from pinflex.rigid.model import RobotModel

RANK_TOLERANCE = 1e-9
"""Relative singular-value threshold below which a constraint system is singular."""


@dataclass(frozen=True)
class InverseDynamicsResult:
    """Actuator forces and closure forces that produce a motion."""

    actuator_forces: np.ndarray  # [N] or [N m], actuator order
    constraint_forces: np.ndarray  # [N], 3 per closure, world axes
    residual: float  # |M a + b - S f - J^T lambda|_inf


def solve_balance(
    robot: RobotModel,
    data: pin.Data,
    q: np.ndarray,
    generalized_force: np.ndarray,
    constraint_datas=None,
) -> InverseDynamicsResult:
    """Actuator forces f and closure forces lambda with ``S f + J^T lambda = generalized_force``.

    Raises:
        SingularConfigurationError: the actuators and closures cannot balance
            every direction (a singular configuration).
    """
    jac = closure_jacobian(robot, data, q, constraint_datas)
    selection = robot.selection()
    system = np.hstack([selection, jac.T])
    sol, _, rank, sv = np.linalg.lstsq(system, generalized_force, rcond=None)
    if rank < system.shape[1] or sv[-1] < RANK_TOLERANCE * sv[0]:
        raise SingularConfigurationError(
            "the actuators and loop closures cannot hold every direction of motion at this "
            f"configuration (condition {sv[0] / max(sv[-1], 1e-300):.3g}): it is singular"
        )
    n_act = selection.shape[1]
    residual = float(np.max(np.abs(system @ sol - generalized_force)))
    return InverseDynamicsResult(sol[:n_act], sol[n_act:], residual)


class ConstrainedDynamics:
    """Forward and inverse dynamics, velocity and acceleration maps of a closed-loop robot."""

    def __init__(self, robot: RobotModel) -> None:
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.cdatas = robot.new_constraint_datas()
        pin.initConstraintDynamics(self.model, self.data, robot.constraint_models, self.cdatas)
        self._selection = robot.selection()

    # -------------------------------------------------------------- forward
    def forward(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Accelerations ``a`` (nv,) and closure forces ``lambda`` for joint torques ``tau``."""
        a = pin.constraintDynamics(
            self.model, self.data, q, v, tau, self.robot.constraint_models, self.cdatas,
            self.robot.prox,
        )
        lam = np.array(self.data.lambda_c)
        if not np.all(np.isfinite(a)):
            raise SimulationError(
                "constrained forward dynamics returned NaN: the configuration is singular "
                "or the state has diverged"
            )
        return np.array(a), lam

    def forward_actuated(
        self, q: np.ndarray, v: np.ndarray, forces: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Forward dynamics with actuator forces (actuator order)."""
        return self.forward(q, v, self._selection @ np.asarray(forces, float))

    # --------------------------------------------------------------- inverse
    def inverse(self, q: np.ndarray, v: np.ndarray, a: np.ndarray) -> InverseDynamicsResult:
        """Actuator and closure forces that produce the (consistent) motion ``q, v, a``.

        Raises:
            SingularConfigurationError: the actuators and closures cannot balance
                every direction (a singular configuration).
        """
        rhs = pin.rnea(self.model, self.data, q, v, a)
        return solve_balance(self.robot, self.data, q, rhs, self.cdatas)

    # ---------------------------------------------------- velocity mappings
    def complete_velocity(
        self, q: np.ndarray, independent: np.ndarray, values: np.ndarray
    ) -> np.ndarray:
        """The velocity v with ``v[independent] = values`` and ``J v = 0``."""
        jac = closure_jacobian(self.robot, self.data, q, self.cdatas)
        return self._complete(jac, independent, values, np.zeros(jac.shape[0]))

    def complete_acceleration(
        self, q: np.ndarray, v: np.ndarray, independent: np.ndarray, values: np.ndarray
    ) -> np.ndarray:
        """The acceleration a with ``a[independent] = values`` and ``J a + gamma = 0``."""
        jac = closure_jacobian(self.robot, self.data, q, self.cdatas)
        gamma = closure_drift(self.robot, self.data, q, v)
        return self._complete(jac, independent, values, -gamma)

    def _complete(
        self, jac: np.ndarray, independent: np.ndarray, values: np.ndarray, rhs: np.ndarray
    ) -> np.ndarray:
        independent = np.asarray(independent, dtype=int)
        free = np.ones(self.robot.nv, dtype=bool)
        free[independent] = False
        dependent = np.flatnonzero(free)  # setdiff1d's sorting costs ~10x
        out = np.zeros(self.robot.nv)
        out[independent] = values
        jd = jac[:, dependent]
        target = rhs - jac[:, independent] @ out[independent]
        sol, _, rank, sv = np.linalg.lstsq(jd, target, rcond=None)
        if rank < len(dependent) or sv[-1] < RANK_TOLERANCE * sv[0]:
            raise SingularConfigurationError(
                "the chosen independent coordinates do not determine the motion at this "
                "configuration (singular configuration, or too few independent coordinates)"
            )
        mismatch = float(np.max(np.abs(jd @ sol - target), initial=0.0))
        if mismatch > 1e-9 * max(1.0, float(np.max(np.abs(target), initial=0.0))):
            raise SingularConfigurationError(
                "the given independent rates are inconsistent with the loop closures "
                f"(mismatch {mismatch:.3g}): too many independent coordinates were fixed"
            )
        out[dependent] = sol
        return out

    # ---------------------------------------------------------------- energy
    def energy(self, q: np.ndarray, v: np.ndarray) -> tuple[float, float]:
        """Kinetic and gravitational potential energy [J]."""
        kinetic = pin.computeKineticEnergy(self.model, self.data, q, v)
        potential = pin.computePotentialEnergy(self.model, self.data, q)
        return float(kinetic), float(potential)


def rk4_step(
    model: pin.Model,
    dynamics: Callable[[np.ndarray, np.ndarray], np.ndarray],
    q: np.ndarray,
    v: np.ndarray,
    dt: float,
) -> tuple[np.ndarray, np.ndarray]:
    """One classical Runge-Kutta step of ``qdot = v, vdot = dynamics(q, v)`` on the manifold."""
    nv = model.nv

    def slope(_tau: float, state: tuple[np.ndarray, np.ndarray]) -> np.ndarray:
        return np.concatenate([state[1], dynamics(*state)])

    def add(state: tuple[np.ndarray, np.ndarray], dx: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return pin.integrate(model, state[0], dx[:nv]), state[1] + dx[nv:]

    return _rk4(slope, (q, v), dt, add)
