r"""Servo drive of one actuated joint as CasADi SX expressions, and voltage saturation.

Per chain (all SI, angles of the motor shaft in rad):

.. math::

    L_a \dot i = u - R_a i - K_t \omega_m, \qquad
    J_m \dot\omega_m = K_t i - b_m \omega_m - n \tau_g, \qquad
    \dot\theta_m = \omega_m,

with the gearbox spring :math:`\tau_g = k_g (n \theta_m - s/\ell)` between the
gearbox output :math:`n\theta_m` and the pulley angle :math:`s/\ell`, and the force
:math:`F = \tau_g/\ell` that the drive exerts on its slider (positive up).

"Without the mechanical subsystem" the gearbox and transmission are rigid and the
slider-side load is lumped onto the motor (:meth:`ServoDrive.lumped_state_derivative`):
:math:`(J_m + J_{load}) \dot\omega_m = K_t i - b_m \omega_m + \tau_{ext}`, slider
position :math:`s = n \ell \theta_m`.

State order everywhere: :data:`DRIVE_STATES` = ``("current", "rotor_angle",
"rotor_speed")`` in [A, rad, rad/s].
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import ClassVar, TypeAlias

import casadi as ca
import numpy as np

from pinflex.exceptions import ConfigError
from pinflex.params import LIMIT_KEYS, Drive
from pinflex.params_rotary import DeltaKind

Expr: TypeAlias = "ca.SX | ca.MX | ca.DM | float | np.ndarray"
"""A scalar or vector that CasADi arithmetic accepts."""

StateVector: TypeAlias = "ca.SX | ca.MX | ca.DM | np.ndarray"
"""A drive state vector (current [A], rotor angle [rad], rotor speed [rad/s])."""

LIMIT_FIELDS = LIMIT_KEYS
"""Operating limits of a drive (checked by motion and tuning), not part of its dynamics."""

DRIVE_FIELDS = tuple(f.name for f in fields(Drive) if f.name not in LIMIT_FIELDS)
"""The drive parameters of one actuator's dynamics (the robot file's ``[drive]`` keys)."""

DRIVE_STATES: tuple[str, str, str] = ("current", "rotor_angle", "rotor_speed")
"""Names of the drive states [A, rad, rad/s], in state-vector order."""

SMOOTH_SATURATION_KNEE = 0.9
"""Fraction of the limit below which :func:`saturate_smooth` is exactly the identity."""


@dataclass(frozen=True)
class ServoDrive:
    """Motor electrics, rotor, gearbox and transmission of one actuated joint.

    Attributes:
        drive: the drive parameters (``DeltaParameters.drive``).
        load_inertia: rigid slider-side load seen at the motor [kg m^2], used only by
            the lumped (no-mechanics) plant; :meth:`from_parameters` sets it to
            ``(n l)^2 m_load``.
    """

    drive: Drive
    load_inertia: float = 0.0

    def __post_init__(self) -> None:
        if not isinstance(self.drive, Drive):
            raise ConfigError(
                f"ServoDrive needs a pinflex.params.Drive, got {type(self.drive).__name__}"
            )
        if not (np.isfinite(self.load_inertia) and self.load_inertia >= 0.0):
            raise ConfigError(
                f"load_inertia = {self.load_inertia!r}: must be a finite number >= 0 [kg m^2]",
                key="load_inertia",
            )

    @classmethod
    def from_parameters(cls, params: DeltaKind) -> ServoDrive:
        """The drive of the robot file, with the lumped load ``params.lumped_load_inertia``.

        A kind whose ``[drive]`` has no ``transmission`` (a revolute drive, the rotary
        Delta) gets ``transmission = 1``: the gearbox output is the joint.
        """
        drive = params.drive
        if not isinstance(drive, Drive):
            values = {f: getattr(drive, f) for f in DRIVE_FIELDS if hasattr(drive, f)}
            drive = Drive(**{"transmission": 1.0, **values})
        return cls(drive, params.lumped_load_inertia)

    @classmethod
    def from_actuator(cls, drive: Mapping[str, float], load_inertia: float = 0.0,
                      name: str = "actuator") -> ServoDrive:
        """The drive of an actuator's parameters.

        ``drive`` is :attr:`ActuatedJoint.drive <pinflex.rigid.model.ActuatedJoint.drive>`
        (a revolute drive's transmission is 1).

        Raises:
            ConfigError: a drive parameter is missing or not physical (naming it).
        """
        values = {}
        for key in DRIVE_FIELDS:
            if key not in drive:
                raise ConfigError(
                    f"actuator '{name}' lacks the drive parameter '{key}' (an attribute of its "
                    "<pinflex:actuator>, or the robot file's [drive])", key=key,
                )  # fmt: skip
            value = float(drive[key])
            if not (np.isfinite(value) and (value >= 0.0 if key == "friction" else value > 0.0)):
                raise ConfigError(
                    f"actuator '{name}' {key} = {value!r}: must be "
                    f"{'>= 0' if key == 'friction' else 'positive'}", key=key,
                )  # fmt: skip
            values[key] = value
        return cls(Drive(**values), load_inertia)

    # ----------------------------------------------------------------- names
    state_names: ClassVar[tuple[str, ...]] = DRIVE_STATES
    """Names of the states [A, rad, rad/s]."""

    @property
    def n_states(self) -> int:
        """Number of states (3)."""
        return len(DRIVE_STATES)

    @property
    def speed_to_slider(self) -> float:
        """Slider metres per motor radian n l [m/rad] (rigid gearbox)."""
        return self.drive.gear_ratio * self.drive.transmission

    @property
    def lumped_inertia(self) -> float:
        """Total inertia at the motor of the lumped plant J_m + J_load [kg m^2]."""
        return self.drive.rotor_inertia + self.load_inertia

    @property
    def voltage_limit(self) -> float:
        """Supply voltage U_max [V]: the armature voltage saturates at +-U_max."""
        return self.drive.supply_voltage

    # ------------------------------------------------------------- equations
    def gearbox_torque(self, x: StateVector, slider_position: Expr) -> Expr:
        """Gearbox output torque tau_g = k_g (n theta_m - s/l) [N m]."""
        d = self.drive
        return d.gear_stiffness * (d.gear_ratio * x[1] - slider_position / d.transmission)

    def slider_force(self, x: StateVector, slider_position: Expr) -> Expr:
        """Force of the drive on its slider F = tau_g / l [N], positive up."""
        return self.gearbox_torque(x, slider_position) / self.drive.transmission

    def state_derivative(self, x: StateVector, voltage: Expr, slider_position: Expr) -> ca.SX:
        """dx/dt of the drive coupled to the mechanism through the gearbox spring.

        Args:
            x: drive state (current [A], rotor angle [rad], rotor speed [rad/s]).
            voltage: armature voltage u [V] (saturate it before, if wanted).
            slider_position: slider height s [m] (a mechanism coordinate).

        The slider velocity does not enter: the gearbox is a pure spring.
        """
        d = self.drive
        current, _, speed = x[0], x[1], x[2]
        tau_g = self.gearbox_torque(x, slider_position)
        di = (voltage - d.winding_resistance * current - d.torque_constant * speed) / (
            d.winding_inductance
        )
        dw = (
            d.torque_constant * current - d.friction * speed - d.gear_ratio * tau_g
        ) / d.rotor_inertia
        return ca.vertcat(di, speed, dw)

    def lumped_state_derivative(
        self, x: StateVector, voltage: Expr, load_torque: Expr = 0.0
    ) -> ca.SX:
        """dx/dt of the no-mechanics plant: rigid gearbox, lumped load, no gravity.

        Args:
            x: drive state (current [A], rotor angle [rad], rotor speed [rad/s]).
            voltage: armature voltage u [V].
            load_torque: external torque on the rotor [N m] (a disturbance; 0 by default).
        """
        d = self.drive
        current, speed = x[0], x[2]
        di = (voltage - d.winding_resistance * current - d.torque_constant * speed) / (
            d.winding_inductance
        )
        dw = (d.torque_constant * current - d.friction * speed + load_torque) / (
            self.lumped_inertia
        )
        return ca.vertcat(di, speed, dw)

    def lumped_slider_position(self, x: StateVector) -> Expr:
        """Slider position of the lumped plant s = n l theta_m [m]."""
        return self.speed_to_slider * x[1]

    def function(self, lumped: bool = False) -> ca.Function:
        """The drive as a CasADi Function.

        ``lumped=False``: ``(x[3], voltage, slider_position) -> (xdot[3], slider_force)``;
        ``lumped=True``: ``(x[3], voltage, load_torque) -> (xdot[3], slider_position)``.
        """
        x = ca.SX.sym("x", 3)
        u = ca.SX.sym("voltage")
        if lumped:
            t = ca.SX.sym("load_torque")
            return ca.Function(
                "servo_drive_lumped",
                [x, u, t],
                [self.lumped_state_derivative(x, u, t), self.lumped_slider_position(x)],
                ["x", "voltage", "load_torque"],
                ["xdot", "slider_position"],
            )
        s = ca.SX.sym("slider_position")
        return ca.Function(
            "servo_drive",
            [x, u, s],
            [self.state_derivative(x, u, s), self.slider_force(x, s)],
            ["x", "voltage", "slider_position"],
            ["xdot", "slider_force"],
        )


# ---------------------------------------------------------------- saturation
def _check_limit(limit: float) -> None:
    if not (np.isfinite(limit) and limit > 0.0):
        raise ConfigError(f"saturation limit = {limit!r}: must be a positive finite number [V]")


def _is_casadi(value: object) -> bool:
    return isinstance(value, (ca.SX, ca.MX, ca.DM))


def saturate_hard(u: Expr, limit: float) -> Expr:
    """Clip ``u`` to [-limit, limit] (not differentiable at the limits)."""
    _check_limit(limit)
    if _is_casadi(u):
        return ca.fmin(ca.fmax(u, -limit), limit)
    return np.clip(u, -limit, limit)


def saturate_smooth(u: Expr, limit: float, knee: float = SMOOTH_SATURATION_KNEE) -> Expr:
    r"""A smooth saturation: exactly ``u`` for ``|u| <= knee*limit``, then a tanh shoulder.

    For :math:`|u| > a = \text{knee}\cdot U`:
    :math:`\operatorname{sign}(u)\,[a + (U-a)\tanh((|u|-a)/(U-a))]`, which has slope 1
    and curvature 0 at :math:`|u| = a` (so it is C^2) and tends to ``±limit`` without
    reaching it. A linearization at rest is unaffected.
    """
    _check_limit(limit)
    if not 0.0 < knee < 1.0:
        raise ConfigError(f"knee = {knee!r}: must lie in (0, 1)")
    a = knee * limit
    w = limit - a
    if _is_casadi(u):
        mag = ca.fabs(u)
        shoulder = ca.sign(u) * (a + w * ca.tanh((mag - a) / w))
        return ca.if_else(mag <= a, u, shoulder)
    arr = np.asarray(u, dtype=float)
    mag = np.abs(arr)
    out = np.where(mag <= a, arr, np.sign(arr) * (a + w * np.tanh((mag - a) / w)))
    return out if out.ndim else float(out)


SATURATIONS = {"hard": saturate_hard, "smooth": saturate_smooth}
"""Saturation functions by name, as accepted by the controllers' ``saturation`` option."""


__all__ = [
    "DRIVE_STATES",
    "SATURATIONS",
    "SMOOTH_SATURATION_KNEE",
    "ServoDrive",
    "saturate_hard",
    "saturate_smooth",
]
