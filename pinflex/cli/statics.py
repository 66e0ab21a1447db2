"""``pinflex statics``: static equilibrium under gravity and the drives' holding signals."""

from __future__ import annotations

import argparse

from pinflex.cli.common import add_config, add_json, add_pose, emit, fmt, robot

FORCE_NAMES = {"slider": ("slider_forces", "N"), "arm": ("arm_torques", "N m")}
"""The name and unit of each kind's actuator forces (every robot also gives actuator_forces)."""


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``statics`` command."""
    p = sub.add_parser(
        "statics",
        description="Static equilibrium under gravity at a platform pose: the actuator "
        "forces exerted by the drives on their joints (linear Delta: slider_forces [N], "
        "positive up; rotary Delta: arm_torques [N m] about the motor axes; every robot: "
        "actuator_forces), holding motor currents [A] and armature voltages [V], gearbox "
        "torques [N m] and the loop-closure (rod) forces [N]; the flexible links' elastic "
        "sag included when they have modes.",
    )
    add_config(p)
    add_pose(p)
    add_json(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex statics``."""
    import numpy as np

    rob = robot(args)
    st = rob.robot_statics(np.asarray(args.pose, dtype=float))
    signal = rob.actuator_signal
    force_name, unit = FORCE_NAMES.get(signal, ("actuator_forces", "N or N m"))
    result = {"pose": list(args.pose), force_name: st.actuator_forces,
              "actuator_forces": st.actuator_forces, "motor_currents": st.motor_currents,
              "motor_voltages": st.motor_voltages}
    if signal in FORCE_NAMES:
        result[f"{signal}s"] = st.actuators
    result.update({"actuators": st.actuators, "gear_torques": st.gear_torques,
                   "rod_forces": st.constraint_forces, "residual": st.residual})
    text = "\n".join([
        f"pose           {fmt(args.pose)} m",
        f"{signal + 's':<14} {fmt(st.actuators)}",
        f"{force_name.replace('_', ' '):<14} {fmt(st.actuator_forces)} {unit}",
        f"gear torques   {fmt(st.gear_torques)} N m",
        f"motor currents {fmt(st.motor_currents)} A",
        f"motor voltages {fmt(st.motor_voltages)} V",
        "rod forces     on each closure's link, world axes [N] (|F| [N])",
    ] + [f"  {name:<12} {fmt(force)}  {np.linalg.norm(force):.6g}"
         for name, force in zip(_closure_links(rob), st.constraint_forces, strict=True)])
    emit(args, result, text)
    return 0


def _closure_links(rob: object) -> list[str]:
    """The link that carries each loop closure's force (a rod of a Delta), closure order."""
    closures = rob.robot.extension.loop_closures  # type: ignore[attr-defined]
    return [lc.link1 for lc in closures]
