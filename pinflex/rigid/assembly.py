"""Assembly of closed loops: a consistent configuration by Newton's method.

Given targets for some coordinates (the position of a 1-dof joint, or the world
position of a link's origin), :func:`assemble` solves the loop closures and the
targets together, ``[phi(q); c(q) - c*] = 0``, by damped Gauss-Newton steps in
the tangent space (``pin.integrate``). It works for any :class:`RobotModel`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from pinflex.exceptions import AssemblyError, ConfigError
from pinflex.rigid.closures import closure_jacobian, closure_residual
from pinflex.rigid.model import RobotModel

ASSEMBLY_TOLERANCE = 1e-13
"""Largest residual [m or rad] accepted as assembled."""


@dataclass(frozen=True)
class JointTarget:
    """Hold a 1-dof joint at ``value`` [m or rad]."""

    joint: str
    value: float


@dataclass(frozen=True)
class LinkPositionTarget:
    """Put the origin of ``link`` at the world position ``xyz`` [m]."""

    link: str
    xyz: tuple[float, float, float]


Target = JointTarget | LinkPositionTarget


@dataclass(frozen=True)
class AssemblyResult:
    """An assembled configuration and how it was reached."""

    q: np.ndarray
    residual: float
    iterations: int


def _target_residuals(
    robot: RobotModel, data: pin.Data, q: np.ndarray, targets: Sequence[Target]
) -> np.ndarray:
    """Residuals of the targets; needs the joint placements of ``q`` computed."""
    model = robot.model
    res = []
    for t in targets:
        if isinstance(t, JointTarget):
            res.append([q[model.joints[model.getJointId(t.joint)].idx_q] - t.value])
        else:
            fid = model.getFrameId(t.link, pin.FrameType.BODY)
            pin.updateFramePlacement(model, data, fid)
            res.append(data.oMf[fid].translation - np.asarray(t.xyz, dtype=float))
    return np.concatenate(res) if res else np.zeros(0)


def _target_jacobian(robot: RobotModel, data: pin.Data, targets: Sequence[Target]) -> np.ndarray:
    """Jacobians (tangent space) of the targets; needs joint Jacobians and frames computed."""
    model = robot.model
    rows = []
    for t in targets:
        if isinstance(t, JointTarget):
            row = np.zeros((1, robot.nv))
            row[0, model.joints[model.getJointId(t.joint)].idx_v] = 1.0
            rows.append(row)
        else:
            fid = model.getFrameId(t.link, pin.FrameType.BODY)
            jac = pin.getFrameJacobian(model, data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
            rows.append(jac[:3])
    return np.vstack(rows) if rows else np.zeros((0, robot.nv))


def _check_targets(robot: RobotModel, targets: Sequence[Target]) -> None:
    for t in targets:
        if isinstance(t, JointTarget):
            if not robot.model.existJointName(t.joint):
                raise ConfigError(f"assembly target names unknown joint '{t.joint}'", key=t.joint)
            if robot.model.joints[robot.model.getJointId(t.joint)].nq != 1:
                raise ConfigError(
                    f"assembly target joint '{t.joint}' is not a 1-dof joint", key=t.joint
                )
        elif not robot.model.existBodyName(t.link):
            raise ConfigError(f"assembly target names unknown link '{t.link}'", key=t.link)


def assemble(
    robot: RobotModel,
    targets: Sequence[Target],
    q_guess: np.ndarray | None = None,
    max_iterations: int = 60,
    tolerance: float = ASSEMBLY_TOLERANCE,
) -> AssemblyResult:
    """Find q that closes every loop and meets the targets.

    Args:
        robot: the model.
        targets: coordinates to hold; with as many independent targets as the
            mechanism has degrees of freedom the solution is locally unique.
        q_guess: starting configuration (default: the extension's reference one).
        max_iterations: Newton iterations before giving up.
        tolerance: residual norm (inf) accepted [m].

    Raises:
        AssemblyError: no convergence (the targets may be unreachable).
    """
    _check_targets(robot, targets)
    data = robot.model.createData()
    cdatas = robot.new_constraint_datas()
    q = robot.q_reference.copy() if q_guess is None else np.asarray(q_guess, float).copy()
    damping = 1e-12
    norm = np.inf
    for it in range(max_iterations + 1):
        phi = closure_residual(robot, data, q)  # the joint placements of q
        res = np.concatenate([phi, _target_residuals(robot, data, q, targets)])
        norm = float(np.max(np.abs(res))) if res.size else 0.0
        if not np.isfinite(norm):
            break
        if norm <= tolerance:
            return AssemblyResult(q, norm, it)
        jac = closure_jacobian(robot, data, q, cdatas)  # the joint Jacobians of q
        full = np.vstack([jac, _target_jacobian(robot, data, targets)])
        # Levenberg-Marquardt step: (J^T J + mu I) dq = -J^T r
        jtj = full.T @ full
        mu = damping * max(1.0, float(np.trace(jtj)) / robot.nv)
        step = -np.linalg.solve(jtj + mu * np.eye(robot.nv), full.T @ res)
        q = pin.integrate(robot.model, q, step)
    raise AssemblyError(
        f"assembly did not converge in {max_iterations} iterations (residual {norm:.3g} m): "
        "the targets may be unreachable from the starting configuration"
    )
