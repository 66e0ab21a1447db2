"""C code of one chain's servo drive and cascade controller (CasADi code generation).

:func:`servo_functions` builds the pure-SX Functions, :func:`generate_servo_code`
writes them as ``<name>.c`` and ``<name>.h``. The C functions follow CasADi's
calling convention (``name(arg, res, iw, w, mem)``; see the header comment).
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca

from pinflex.exceptions import ConfigError
from pinflex.params_rotary import DeltaKind
from pinflex.rigid.model import ActuatedJoint
from pinflex.servo.control import Block, cascade
from pinflex.servo.drives import ServoDrive
from pinflex.servo.names import DEFAULT_NAME


@dataclass(frozen=True)
class ChainServo:
    """One chain's servo as the generated C holds it: drive, cascade gains, position unit.

    Attributes:
        drive: the drive with its gearbox spring and lumped load.
        kpp: position gain [(rad/s)/m or (rad/s)/rad]; kpv [V s/rad]; tiv [s].
        revolute: the actuator turns (positions in rad, torques in N m) or slides (m, N).
        member: what it moves, for the header's comment (``slider``, ``arm``, ``joint``).
    """

    drive: ServoDrive
    kpp: float
    kpv: float
    tiv: float
    revolute: bool
    member: str

    @classmethod
    def of_parameters(cls, params: DeltaKind) -> ChainServo:
        """The chain of a Delta kind's robot file (every chain is equal)."""
        c = params.control
        revolute = not hasattr(params.drive, "transmission")
        return cls(ServoDrive.from_parameters(params), c.kpp, c.kpv, c.tiv, revolute,
                   "arm" if revolute else "slider")

    @classmethod
    def of_actuator(cls, act: ActuatedJoint, load_inertia: float | None) -> ChainServo:
        """The chain of one actuator of any robot.

        Its drive and gains come from the extension with the robot file's overrides
        applied; ``load_inertia`` [kg m^2] None or 0: no lumped load (the rotor alone).
        """
        drive = ServoDrive.from_actuator(act.drive, load_inertia or 0.0, act.actuator.name)
        revolute = act.kind == "revolute"
        return cls(drive, act.parameter("kpp"), act.parameter("kpv"), act.parameter("tiv"),
                   revolute, "joint" if revolute else "slider")

    def controller(self, saturation: str) -> Block:
        """The cascade with these gains, the voltage limited at the drive's supply."""
        return cascade(self.kpp, self.kpv, self.tiv, self.drive.voltage_limit, saturation)


def _chain(source: DeltaKind | ChainServo) -> ChainServo:
    return source if isinstance(source, ChainServo) else ChainServo.of_parameters(source)


def servo_functions(
    params: DeltaKind | ChainServo,
    saturation: str = "hard",
    prefix: str = DEFAULT_NAME,
    controller: Block | None = None,
) -> list[ca.Function]:
    """The Functions of one chain that the generated C contains.

    - ``<prefix>_controller(z[1], position_ref, slider_position, motor_speed)
      -> (zdot[1], voltage)``: the cascade (continuous time; integrate ``z``).
    - ``<prefix>_drive(x[3], voltage, slider_position) -> (xdot[3], slider_force)``:
      the drive with its gearbox spring, coupled to a slider.
    - ``<prefix>_lumped(x[4], position_ref, load_torque) -> (xdot[4], motor_speed,
      slider_position, voltage)``: controller and drive on the lumped no-mechanics load,
      ``x = (current, rotor_angle, rotor_speed, z)`` (the rotor alone for a robot
      without a lumped load, :attr:`Robot.lumped_load_inertia
      <pinflex.flexible.robot.Robot.lumped_load_inertia>` None).

    Args:
        params: the robot file of a Delta kind, or one chain of any robot
            (:meth:`ChainServo.of_actuator`).
        saturation: ``"hard"`` (clip at +-U_max) or ``"smooth"``.
        prefix: prefix of the Function (and C function) names.
        controller: a cascade to use instead of the robot file's (inputs
            ``position_ref, slider_position, motor_speed``, output ``voltage``).
    """
    chain = _chain(params)
    ctrl = controller if controller is not None else chain.controller(saturation)
    drive = chain.drive
    expected = ("position_ref", "slider_position", "motor_speed")
    if tuple(ctrl.input_names) != expected or ctrl.output_names[:1] != ("voltage",):
        raise ConfigError(
            f"the controller for code generation must take {expected} and output 'voltage'; "
            f"it takes {ctrl.input_names} and outputs {ctrl.output_names}"
        )
    nz = ctrl.n_states
    z = ca.SX.sym("z", nz)
    r, s, w = ca.SX.sym("position_ref"), ca.SX.sym("slider_position"), ca.SX.sym("motor_speed")
    inp = ca.vertcat(r, s, w)
    f_ctrl = ca.Function(
        f"{prefix}_controller", [z, r, s, w],
        [ctrl.derivative(z, inp), ctrl.output(z, inp)[0]],
        ["z", "position_ref", "slider_position", "motor_speed"], ["zdot", "voltage"])
    x = ca.SX.sym("x", 3)
    u = ca.SX.sym("voltage")
    f_drive = ca.Function(
        f"{prefix}_drive", [x, u, s], [drive.state_derivative(x, u, s), drive.slider_force(x, s)],
        ["x", "voltage", "slider_position"], ["xdot", "slider_force"])
    xl = ca.SX.sym("x", 3 + nz)
    tl = ca.SX.sym("load_torque")
    sl = drive.lumped_slider_position(xl)
    inl = ca.vertcat(r, sl, xl[2])
    ul = ctrl.output(xl[3:], inl)[0]
    f_lumped = ca.Function(
        f"{prefix}_lumped", [xl, r, tl],
        [ca.vertcat(drive.lumped_state_derivative(xl[:3], ul, tl), ctrl.derivative(xl[3:], inl)),
         xl[2], sl, ul],
        ["x", "position_ref", "load_torque"], ["xdot", "motor_speed", "slider_position", "voltage"])
    return [f_ctrl, f_drive, f_lumped]


def _readme(chain: ChainServo, saturation: str, name: str, nz: int) -> str:
    d, c = chain.drive.drive, chain
    # a revolute drive has no transmission: its positions are angles
    unit, what = ("rad" if chain.revolute else "m"), chain.member
    force = "N m" if unit == "rad" else "N"
    return f"""/*
 * {name}: servo drive and cascade controller of one pinflex chain (generated by pinflex).
 *
 * Continuous time, SI units. Every function follows the CasADi convention
 *   int f(const casadi_real** arg, casadi_real** res, casadi_int* iw, casadi_real* w, int mem);
 * with the work sizes from f_work(); arg[k] / res[k] point to the k-th input / output.
 *
 * {name}_controller  arg: z[{nz}] (speed error integral [rad]), position_ref [{unit}],
 *                         slider_position [{unit}] (the measured {what} position),
 *                         motor_speed [rad/s]
 *                    res: zdot[{nz}], voltage [V]
 *                         (saturated, {saturation}, at +-{d.supply_voltage:g} V)
 * {name}_drive       arg: x[3] = (current [A], rotor_angle [rad], rotor_speed [rad/s]),
 *                         voltage [V], slider_position [{unit}]
 *                    res: xdot[3], slider_force [{force}] (on the {what})
 * {name}_lumped      arg: x[{3 + nz}] = (current, rotor_angle, rotor_speed, z),
 *                         position_ref [{unit}],
 *                         load_torque [N m]
 *                    res: xdot[{3 + nz}], motor_speed [rad/s], slider_position [{unit}],
 *                         voltage [V]
 *
 * Gains baked in: kpp = {c.kpp:g} (rad/s)/{unit}, kpv = {c.kpv:g} V/(rad/s), tiv = {c.tiv:g} s.
 * In a real-time loop, call {name}_controller each period and integrate z, e.g.
 * z += T * zdot.
 */
"""


def generate_servo_code(
    params: DeltaKind | ChainServo,
    out_dir: str | Path,
    name: str = DEFAULT_NAME,
    saturation: str = "hard",
) -> tuple[Path, Path]:
    """Write ``<name>.c`` and ``<name>.h`` into ``out_dir`` (created if missing).

    ``params``: the robot file of a Delta kind, or one chain of any robot.

    Returns:
        The paths of the C source and the header.
    """
    if not name.isidentifier() or "__" in name:
        raise ConfigError(f"name = {name!r}: must be a C identifier without double underscores",
                          key="name")
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ConfigError(f"--out {out}: exists and is not a directory", key="out")
    out.mkdir(exist_ok=True)
    funcs = servo_functions(params, saturation, prefix=name)
    nz = funcs[0].numel_in(0)
    with tempfile.TemporaryDirectory(dir=out) as tmp:
        gen = ca.CodeGenerator(f"{name}.c", {"with_header": True, "with_export": True})
        for f in funcs:
            gen.add(f)
        gen.generate(str(Path(tmp)) + os.sep)
        readme = _readme(_chain(params), saturation, name, nz)
        c_src = (Path(tmp) / f"{name}.c").read_text()
        h_src = readme + (Path(tmp) / f"{name}.h").read_text()
        paths = []
        for fname, text in ((f"{name}.c", c_src), (f"{name}.h", h_src)):
            staged = Path(tmp) / f"staged_{fname}"
            staged.write_text(text)
            os.replace(staged, out / fname)
            paths.append(out / fname)
    return paths[0], paths[1]


__all__ = ["DEFAULT_NAME", "ChainServo", "generate_servo_code", "servo_functions"]
