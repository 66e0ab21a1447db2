"""The rotary Delta: parameters, its generated URDF model, and its closed forms.

:class:`RotaryDelta` is the one place that knows the robot is a rotary Delta.
It builds the URDF from the parameters (:mod:`pinflex.rotary.urdf`), loads it as
a generic :class:`~pinflex.rigid.model.RobotModel`, and maps platform positions
and arm angles to full tree configurations with the closed-form kinematics
(:mod:`pinflex.rotary.kinematics`), checked against the general Newton assembly
of :class:`~pinflex.flexible.robot.ParallelRobot`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pinflex.flexible.closed_form import ClosedFormDelta
from pinflex.flexible.robot import RobotStatics
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rigid.geometry import universal_angles
from pinflex.rigid.model import RobotModel
from pinflex.robot_file import load_robot_file
from pinflex.rotary.kinematics import RotaryDeltaKinematics
from pinflex.rotary.urdf import universal_frame, urdf_string


class RotaryDelta(ClosedFormDelta):
    """A rotary Delta built from its parameters (``None``: the robot of the spec)."""

    actuator_signal = "arm"
    """Its actuator-position outputs are ``arm_i`` [rad]."""

    def __init__(self, params: RotaryDeltaParameters | None = None) -> None:
        self.params = params if params is not None else RotaryDeltaParameters()
        self.kinematics = RotaryDeltaKinematics(self.params)
        super().__init__(RobotModel(urdf_string(self.params), source="<generated rotary Delta>"))

    @classmethod
    def from_config(cls, path: str | Path | None = None) -> RotaryDelta:
        """The rotary Delta of a robot file (``None``: the spec's robot)."""
        params = load_robot_file(path) if path is not None else RotaryDeltaParameters()
        if not isinstance(params, RotaryDeltaParameters):
            raise TypeError(f"robot file {path} is not a rotary Delta's")
        return cls(params)

    @property
    def lumped_load_inertia(self) -> float:
        """``n^2 J_load`` [kg m^2]: hub, arm, yoke, half of each rod and a third of the platform."""
        return self.params.lumped_load_inertia

    @property
    def home_pose(self) -> np.ndarray:
        """The home pose (0, 0, -L_b) [m]."""
        return self.params.home_pose.copy()

    # ----------------------------------------------------------- kinematics
    def configuration_from_arms(self, arms: np.ndarray) -> np.ndarray:
        """Tree configuration q for arm angles [rad] (closed form)."""
        return self.configuration_from_actuators(arms)

    def universal_angles(
        self, pose: np.ndarray, actuators: np.ndarray
    ) -> list[tuple[float, float]]:
        """The universal joints' ``(u1, u2)`` [rad] of each chain at a pose [m] and arm angles."""
        chords = self.kinematics.chords(pose, actuators)
        return [universal_angles(universal_frame(self.params, i, float(actuators[i])), chords[i])
                for i in range(3)]  # fmt: skip

    def arms_of(self, q: np.ndarray) -> np.ndarray:
        """Arm angles [rad] in a configuration."""
        return self.actuators_of(q)

    def statics(self, pose: np.ndarray, elastic: bool | None = None) -> RobotStatics:
        """Static equilibrium at a platform pose: arm torques [N m] and holding signals."""
        return self.robot_statics(pose, elastic)


__all__ = ["RotaryDelta"]
