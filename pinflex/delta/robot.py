"""The linear Delta: parameters, its generated URDF model, and its closed forms.

:class:`Delta` is the one place that knows the robot is a Delta. It builds the
URDF from the parameters, loads it as a generic :class:`~pinflex.rigid.model.RobotModel`,
and maps platform poses and slider heights to full tree configurations with the
closed-form kinematics (checked against the general Newton assembly).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pinflex._display import html_table, short_repr, vector
from pinflex.delta.kinematics import DeltaKinematics
from pinflex.delta.urdf import universal_angles, universal_frame, urdf_string
from pinflex.exceptions import ConfigError
from pinflex.flexible.closed_form import ClosedFormDelta
from pinflex.flexible.robot import RobotStatics
from pinflex.params import DeltaParameters, load_parameters
from pinflex.rigid.assembly import AssemblyResult
from pinflex.rigid.model import RobotModel
from pinflex.rigid.urdf_parts import PLATFORM_JOINTS, PLATFORM_LINK, SIDES, rod_name


class DeltaStatics(RobotStatics):
    """Static equilibrium of the Delta at a platform pose, with the Delta's names.

    ``sliders`` [m], ``slider_forces`` [N] (exerted by the drives on the sliders,
    positive up) and ``rod_forces`` [N] ((6, 3), the closure force on each rod's
    platform end, world axes) are :class:`RobotStatics`' ``actuators``,
    ``actuator_forces`` and ``constraint_forces``.
    """

    @property
    def sliders(self) -> np.ndarray:
        """Slider heights [m]."""
        return self.actuators

    @property
    def slider_forces(self) -> np.ndarray:
        """Forces [N] exerted by the drives on the sliders, positive up."""
        return self.actuator_forces

    @property
    def rod_forces(self) -> np.ndarray:
        """(6, 3) closure force [N] on each rod's platform end, world axes."""
        return self.constraint_forces

    @property
    def rod_names(self) -> list[str]:
        """The rods in the order of ``rod_forces`` (chain 1 to 3, sides a, b)."""
        return [rod_name(chain, side) for chain in (1, 2, 3) for side, _ in SIDES]

    def __repr__(self) -> str:
        return short_repr("DeltaStatics", pose=vector(self.pose), sliders=vector(self.sliders),
                          slider_forces=vector(self.slider_forces), residual=self.residual)

    def _repr_html_(self) -> str:
        drives = html_table(
            f"static equilibrium at pose {vector(self.pose)} m (residual {self.residual:.3g} N)",
            ["chain", "slider [m]", "force [N]", "current [A]", "voltage [V]", "gear torque [N m]"],
            [(i + 1, s, f, c, v, g) for i, (s, f, c, v, g) in enumerate(zip(
                self.sliders, self.slider_forces, self.motor_currents, self.motor_voltages,
                self.gear_torques, strict=True))])
        rods = html_table("closure force on each rod's platform end, world axes",
                          ["rod", "Fx [N]", "Fy [N]", "Fz [N]", "|F| [N]"],
                          [(n, *f, np.linalg.norm(f))
                           for n, f in zip(self.rod_names, self.rod_forces, strict=True)])
        return drives + rods


class Delta(ClosedFormDelta):
    """A linear Delta built from its parameters.

    Not thread-safe: it owns Pinocchio ``Data`` and CasADi evaluation buffers; use one
    instance per thread (results are immutable and may be shared).
    """

    actuator_signal = "slider"
    """Its actuator-position outputs are ``slider_i`` [m]."""

    def __init__(self, params: DeltaParameters | None = None) -> None:
        if params is not None and not isinstance(params, DeltaParameters):
            raise ConfigError(
                f"params = {params!r}: expected pinflex.params.DeltaParameters (use "
                "Delta.from_config(path) for a robot file)", key="params")
        self.params = params if params is not None else DeltaParameters()
        self._repr = short_repr("Delta", rod_modes_per_plane=self.params.rod.modes_per_plane,
                                rod_length=f"{self.params.geometry.rod_length:g} m")
        self.kinematics = DeltaKinematics(self.params)
        super().__init__(RobotModel(urdf_string(self.params), source="<generated linear Delta>"))
        self._platform_v = np.array(
            [self.robot.joint_v_slice(name).start for name, _, _ in PLATFORM_JOINTS]
        )
        self._slider_v = self.robot.actuated_v
        self._uframes = [universal_frame(self.params, i) for i in range(3)]

    def __repr__(self) -> str:
        return self._repr

    @classmethod
    def from_config(cls, path: str | Path | None = None) -> Delta:
        """The Delta of a robot file (``None``: the reference robot)."""
        return cls(load_parameters(path))

    @property
    def platform_v(self) -> np.ndarray:
        """Velocity indices of the platform's six joints (translation x, y, z, rotation x, y, z)."""
        return self._platform_v

    @property
    def slider_v(self) -> np.ndarray:
        """Velocity indices of the three sliders."""
        return self._slider_v

    @property
    def lumped_load_inertia(self) -> float:
        """``(n l)^2 m_load`` [kg m^2]: slider, a third of the platform, half of each rod."""
        return self.params.lumped_load_inertia

    # ----------------------------------------------------------- kinematics
    def configuration_from_sliders(self, sliders: np.ndarray) -> np.ndarray:
        """Tree configuration q for slider heights [m] (closed form)."""
        return self.configuration_from_actuators(sliders)

    def universal_angles(
        self, pose: np.ndarray, actuators: np.ndarray
    ) -> list[tuple[float, float]]:
        """The universal joints' ``(u1, u2)`` [rad] of each chain at a platform position [m]."""
        chords = self.kinematics.chords(pose)
        return [universal_angles(self.params, i, chords[i], self._uframes[i]) for i in range(3)]

    def sliders_of(self, q: np.ndarray) -> np.ndarray:
        """Slider heights [m] in a configuration."""
        return self.actuators_of(q)

    def assemble_sliders(
        self, sliders: np.ndarray, q_guess: np.ndarray | None = None
    ) -> AssemblyResult:
        """General Newton assembly for slider heights (no closed form used)."""
        return self.assemble_actuators(sliders, q_guess)

    def statics(self, pose: np.ndarray, elastic: bool | None = None) -> DeltaStatics:
        """Static equilibrium at a platform pose with the drives' holding signals.

        Args:
            pose: platform position [m].
            elastic: include the rods' elastic sag (default: when the rods have
                modes); the rigid equilibrium otherwise.
        """
        st = self.robot_statics(pose, elastic)
        return DeltaStatics(st.pose, st.actuators, st.actuator_forces, st.drives,
                            st.constraint_forces, st.residual)


__all__ = ["PLATFORM_LINK", "Delta", "DeltaStatics"]
