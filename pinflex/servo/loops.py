"""The three servo chains without the mechanism (the paper's "without the mechanical subsystem").

Each motor drives its rigid lumped slider-side load through a rigid gearbox and
transmission (:meth:`~pinflex.servo.drives.ServoDrive.lumped_state_derivative`); gravity and
the gearbox spring play no part. ``loop`` chooses the servo configuration:

- ``"open"``: no controller; inputs ``motor_voltage_i`` [V].
- ``"velocity"``: PI velocity loops closed; inputs ``speed_ref_i`` [rad/s].
- ``"position"``: the full cascade; inputs ``position_ref_i`` [m].

Every configuration also has the disturbance inputs ``load_torque_i`` [N m on the
rotor], and the outputs ``motor_speed_i`` [rad/s], ``slider_i`` [m],
``motor_current_i`` [A] and ``armature_voltage_i`` [V] (i = 1, 2, 3).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np

from pinflex._checks import one_of
from pinflex.exceptions import ConfigError
from pinflex.linear.model import LinearModel, linearize
from pinflex.params_rotary import DeltaKind
from pinflex.servo.control import Block, Series, VelocityPI, VoltageLimit, cascade
from pinflex.servo.drives import DRIVE_STATES, ServoDrive
from pinflex.servo.names import LOOPS

N_CHAINS = 3
"""Number of actuated chains."""

REFERENCE_OF_LOOP = {"open": "motor_voltage", "velocity": "speed_ref", "position": "position_ref"}
"""The command input of each configuration (suffixed ``_1.._3``)."""

OUTPUT_SIGNALS = ("motor_speed", "slider", "motor_current", "armature_voltage")
"""Outputs of every configuration (suffixed ``_1.._3``)."""

MECHANISM_SIGNALS = ("platform_force_x", "platform_force_y", "platform_force_z",
                     "platform_x", "platform_y", "platform_z")
"""Contract signals that exist only with the mechanism."""


@dataclass(frozen=True)
class LumpedServoSystem:
    """Nonlinear closed-loop dynamics of the three lumped chains.

    Attributes:
        function: CasADi SX ``(x, u) -> (xdot, y)``.
        state_names, input_names, output_names: names of the entries of x, u and y.
        loop: the configuration (``"open"``, ``"velocity"`` or ``"position"``).
    """

    function: ca.Function
    state_names: tuple[str, ...]
    input_names: tuple[str, ...]
    output_names: tuple[str, ...]
    loop: str

    def linear_model(self) -> LinearModel:
        """The linearization at rest (all states and inputs zero) with named signals."""
        return linearize(self.function, None, None, self.state_names, self.input_names,
                         self.output_names)


def check_loop(loop: str) -> None:
    """Raise ConfigError unless ``loop`` is one of :data:`LOOPS`."""
    one_of("loop", loop, LOOPS)


def default_controller(params: DeltaKind, loop: str, saturation: str | None = "smooth"
                       ) -> Block | None:
    """The paper's controller of one chain for ``loop`` (None for ``"open"``).

    ``saturation`` is ``"smooth"`` (identity below 90 % of U_max, so linearizations at
    rest are exact), ``"hard"`` or ``None`` (no voltage limit).
    """
    c = params.control
    return chain_controller(c.kpp, c.kpv, c.tiv, params.drive.supply_voltage, loop, saturation)


def chain_controller(kpp: float, kpv: float, tiv: float, supply_voltage: float, loop: str,
                     saturation: str | None = "smooth") -> Block | None:
    """The cascade of one chain from its gains (see :func:`default_controller`).

    Args:
        kpp: position gain [(motor rad/s) per m or rad of the measured position error].
        kpv: velocity gain [V s/rad].
        tiv: integration time constant [s].
        supply_voltage: the voltage limit U_max [V].
        loop: ``"open"`` (None), ``"velocity"`` or ``"position"``.
        saturation: ``"smooth"``, ``"hard"`` or None.
    """
    check_loop(loop)
    if loop == "open":
        return None
    if loop == "position":
        return cascade(kpp, kpv, tiv, None if saturation is None else supply_voltage,
                       saturation or "hard")
    blocks: list[Block] = [VelocityPI(kpv, tiv)]
    if saturation is not None:
        blocks.append(VoltageLimit(supply_voltage, saturation))
    return Series(*blocks)


def lumped_servo_system(
    params: DeltaKind,
    loop: str = "position",
    saturation: str | None = "smooth",
    controller: Block | None = None,
    actuator_signal: str = "slider",
) -> LumpedServoSystem:
    """Build the three lumped chains with their controllers.

    Args:
        params: the robot (a Delta kind: ``drive``, ``control``, ``lumped_load_inertia``).
        loop: ``"open"``, ``"velocity"`` or ``"position"``.
        saturation: voltage limit of the default controller (see :func:`default_controller`).
        controller: a controller block for each chain instead of the paper's (not for
            ``"open"``). It must output ``voltage``; its inputs ``motor_speed``,
            ``slider_position`` and ``current`` are measured on the plant, every other
            input becomes an input of the system (suffixed ``_i``).
        actuator_signal: name stem of the actuator-position outputs (``slider``,
            ``arm`` for the rotary Delta: its lumped load turns with the motor).
    """
    check_loop(loop)
    if controller is not None and loop == "open":
        raise ConfigError("loop = 'open' has no controller; do not pass one")
    ctrl = controller if controller is not None else default_controller(params, loop, saturation)
    if ctrl is not None and ctrl.output_names[:1] != ("voltage",):
        raise ConfigError(
            f"the controller must output 'voltage' first, it outputs {ctrl.output_names}"
        )
    drive = ServoDrive.from_parameters(params)
    measured = ("motor_speed", "slider_position", "current")
    commands = ("motor_voltage",) if ctrl is None else tuple(
        name for name in ctrl.input_names if name not in measured
    )
    states, inputs, outputs = [], [], []
    xs, us, xdots, ys = [], [], [], []
    for i in range(1, N_CHAINS + 1):
        xd = ca.SX.sym(f"x_drive_{i}", drive.n_states)
        xc = ca.SX.sym(f"x_ctrl_{i}", 0 if ctrl is None else ctrl.n_states)
        cmd = ca.SX.sym(f"cmd_{i}", len(commands))
        torque = ca.SX.sym(f"load_torque_{i}")
        plant = {"current": xd[0], "motor_speed": xd[2],
                 "slider_position": drive.lumped_slider_position(xd)}
        if ctrl is None:
            voltage, xc_dot = cmd[0], ca.SX(0, 1)
        else:
            given = {name: cmd[k] for k, name in enumerate(commands)}
            w = ca.vertcat(*[given[n] if n in given else plant[n] for n in ctrl.input_names])
            voltage, xc_dot = ctrl.output(xc, w)[0], ctrl.derivative(xc, w)
        xs += [xd, xc]
        xdots += [drive.lumped_state_derivative(xd, voltage, torque), xc_dot]
        us += [cmd, torque]
        ys += [xd[2], plant["slider_position"], xd[0], voltage]
        states += [f"{n}_{i}" for n in DRIVE_STATES]
        states += [] if ctrl is None else [f"{n}_{i}" for n in ctrl.state_names]
        inputs += [f"{n}_{i}" for n in commands] + [f"load_torque_{i}"]
        outputs += [f"{actuator_signal if n == 'slider' else n}_{i}" for n in OUTPUT_SIGNALS]
    x, u = ca.vertcat(*xs), ca.vertcat(*us)
    f = ca.Function(f"lumped_servo_{loop}", [x, u], [ca.vertcat(*xdots), ca.vertcat(*ys)],
                    ["x", "u"], ["xdot", "y"])
    return LumpedServoSystem(f, tuple(states), tuple(inputs), tuple(outputs), loop)


def lumped_linear_model(params: DeltaKind, loop: str = "position",
                        actuator_signal: str = "slider") -> LinearModel:
    """The linearized no-mechanics model at rest for ``loop`` (see the module docstring)."""
    return lumped_servo_system(params, loop, actuator_signal=actuator_signal).linear_model()


def check_signals(model: LinearModel, input: str, output: str, loop: str) -> None:  # noqa: A002
    """Raise a ConfigError naming the valid signals if the model lacks ``input`` or ``output``."""
    for name, names, what in ((input, model.input_names, "input"),
                              (output, model.output_names, "output")):
        if name in names:
            continue
        if name in MECHANISM_SIGNALS:
            raise ConfigError(
                f"{what} '{name}' needs the mechanism; without it (--no-mechanics) there is no "
                f"platform. The {what}s are {', '.join(names)}", key=what)
        raise ConfigError(
            f"unknown {what} '{name}' for loop '{loop}'; the {what}s are {', '.join(names)}",
            key=what)


def lumped_frequency_response(
    params: DeltaKind, loop: str, input: str, output: str,  # noqa: A002
    freqs_hz: Sequence[float] | np.ndarray,
) -> np.ndarray:
    """Complex frequency response of the no-mechanics model from ``input`` to ``output``."""
    model = lumped_linear_model(params, loop)
    check_signals(model, input, output, loop)
    return model.frequency_response(freqs_hz, input, output)


def loop_transfer_model(params: DeltaKind, loop: str) -> LinearModel:
    """The loop transfer function of one chain, broken at its feedback (for margins).

    ``loop="velocity"``: input ``speed_error`` [rad/s] -> output ``motor_speed`` (PI x plant).
    ``loop="position"``: input ``position_error`` [m] -> output ``slider_position``
    (k_pp x closed velocity loop x n l / s). No saturation (linear).
    """
    if loop not in ("velocity", "position"):
        raise ConfigError(f"loop = {loop!r}: a loop transfer function exists for "
                          "'velocity' and 'position'", key="loop")
    c = params.control
    drive = ServoDrive.from_parameters(params)
    pi = VelocityPI(c.kpv, c.tiv)
    xd, z, e = ca.SX.sym("xd", 3), ca.SX.sym("z", 1), ca.SX.sym("e")
    if loop == "velocity":
        w = ca.vertcat(e, 0.0)
        out, name_in, name_out = xd[2], "speed_error", "motor_speed"
    else:
        w = ca.vertcat(c.kpp * e, xd[2])
        out = drive.lumped_slider_position(xd)
        name_in, name_out = "position_error", "slider_position"
    xdot = ca.vertcat(drive.lumped_state_derivative(xd, pi.output(z, w)[0]), pi.derivative(z, w))
    return LinearModel.from_casadi(
        ca.vertcat(xd, z), e, xdot, out, state_names=(*DRIVE_STATES, pi.state_names[0]),
        input_names=(name_in,), output_names=(name_out,))


__all__ = [
    "LOOPS",
    "check_loop",
    "MECHANISM_SIGNALS",
    "N_CHAINS",
    "OUTPUT_SIGNALS",
    "REFERENCE_OF_LOOP",
    "LumpedServoSystem",
    "check_signals",
    "default_controller",
    "loop_transfer_model",
    "lumped_frequency_response",
    "lumped_linear_model",
    "lumped_servo_system",
]
