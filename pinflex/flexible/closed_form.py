"""The Delta kinds' shared facade: their generated tree filled in by closed forms.

Both built-in kinds (the linear and the rotary Delta) generate the same kind of
tree (:mod:`pinflex.rigid.urdf_parts`): three actuated chains, each carrying a
parallelogram of two rods ``rod_ia``/``rod_ib`` on universal joints
(``<rod>_u1``, ``<rod>_u2``), and the platform on :data:`PLATFORM_JOINTS` from
the world. :class:`ClosedFormDelta` maps a platform position or the actuator
positions to that tree's configuration with the kind's closed-form kinematics;
a kind gives the kinematics and its universal-joint angles per chain.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

import numpy as np
import pinocchio as pin

from pinflex.flexible.robot import ParallelRobot
from pinflex.rigid.geometry import as_point
from pinflex.rigid.model import RobotModel
from pinflex.rigid.urdf_parts import PLATFORM_JOINTS, PLATFORM_LINK, SIDES, rod_name


class ClosedFormDelta(ParallelRobot, ABC):
    """A Delta of the generated tree whose configurations come from closed forms.

    A subclass sets :attr:`kinematics` (``inverse(pose)``, ``forward(actuators)``,
    ``inverse_motion(pose, velocity, acceleration)``) before calling ``__init__``
    and implements :meth:`universal_angles`.

    Args:
        robot: the loaded model of the generated tree (its end effector the platform).
    """

    kinematics: Any
    """The kind's closed-form kinematics."""

    def __init__(self, robot: RobotModel) -> None:
        super().__init__(robot, PLATFORM_LINK)
        model = self.robot.model
        self._platform_q = np.array(
            [self.robot.joint_q_slice(name).start for name, _, _ in PLATFORM_JOINTS]
        )
        self._actuator_q = self.robot.actuated_q
        self._rod_q = [
            [(model.joints[model.getJointId(f"{rod_name(i + 1, s)}_u1")].idx_q,
              model.joints[model.getJointId(f"{rod_name(i + 1, s)}_u2")].idx_q)
             for s, _ in SIDES]
            for i in range(3)
        ]  # fmt: skip

    @abstractmethod
    def universal_angles(
        self, pose: np.ndarray, actuators: np.ndarray
    ) -> list[tuple[float, float]]:
        """The universal joints' ``(u1, u2)`` [rad] of each chain (both rods alike).

        Args:
            pose: platform position [m].
            actuators: actuator positions [m or rad] that place it there.
        """

    def configuration(self, pose: np.ndarray) -> np.ndarray:
        """Tree configuration q for a platform position [m] (closed form)."""
        pose = as_point(pose, "pose")
        return self._configuration(pose, self.kinematics.inverse(pose))

    def configuration_from_actuators(self, values: np.ndarray) -> np.ndarray:
        """Tree configuration q for actuator positions [m or rad] (closed form)."""
        actuators = np.asarray(values, dtype=float)
        return self._configuration(self.kinematics.forward(actuators), actuators)

    def _configuration(self, pose: np.ndarray, actuators: np.ndarray) -> np.ndarray:
        q = pin.neutral(self.robot.model)
        q[self._actuator_q] = actuators
        for rods, (u1, u2) in zip(self._rod_q, self.universal_angles(pose, actuators),
                                  strict=True):  # fmt: skip
            for iq1, iq2 in rods:
                q[iq1] = u1
                q[iq2] = u2
        q[self._platform_q] = np.concatenate([pose, np.zeros(3)])
        return q

    def actuator_motion(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Actuator positions and their rates along a platform motion (closed form, (n, 3) each)."""
        return self.kinematics.inverse_motion(pose, velocity, acceleration)

    def pose_of(self, q: np.ndarray) -> np.ndarray:
        """Platform position [m] in a configuration."""
        return np.asarray(q)[self._platform_q][:3].copy()


__all__ = ["ClosedFormDelta"]
