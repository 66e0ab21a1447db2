r"""The rotary Delta as a URDF, generated from its parameters with yourdfpy.

The tree: ``world`` carries three revolute joints ``arm_i`` at ``A_i = R u_i``,
their frames ``(u_i, w_i, e_z)`` with the axis ``w_i = e_z x u_i`` (the joint's
+y), each turning the rigid link ``arm_i`` (hub, tube and elbow yoke in one body;
its +x axis along the arm, so ``theta_i = 0`` points the arm radially outward
and ``theta_i > 0`` lowers its tip). Each arm carries at its elbow
``B_i +- (d/2) t_i`` the two rods ``rod_ia``/``rod_ib`` on universal joints
(``rod_ia_u1`` about ``t_i``, then ``rod_ia_u2``), their frames along the chord.
The platform hangs from the world on three prismatic and three revolute joints,
as in the linear Delta. The pinflex extension closes the six loops (ball joints
at the platform), declares the three revolute drives (no transmission; the
position loops measure the motor encoders), the six flexible rods
(pinned-pinned in the chord frame), the end effector ``platform`` and the
assembled home configuration.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yourdfpy

from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rigid import urdf_parts
from pinflex.rigid.extension import Actuator, Extension, FlexibleLinkDecl
from pinflex.rigid.geometry import universal_angles
from pinflex.rigid.urdf_parts import (
    CYLINDER_Z_TO_X,
    SIDES,
    floating_platform,
    origin,
    rod_name,
    universal_rod,
)
from pinflex.rotary.kinematics import RotaryDeltaKinematics

UNIVERSAL_IN_ARM = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]]).T
"""The universal joint's first frame in the arm frame, columns x' = -z, y' = t = -y, z' = -x."""

_COLOURS = {
    "base": (0.55, 0.57, 0.6, 1.0),
    "arm": (0.15, 0.35, 0.75, 1.0),
    "rod": (0.85, 0.45, 0.1, 1.0),
    "platform": (0.2, 0.65, 0.3, 1.0),
}


def arm_joint(chain: int) -> str:
    """Joint name of an arm's motor axis, e.g. ``arm_1`` (chain 1-based; its link's name too)."""
    return f"arm_{chain}"


def motor_frame(params: RotaryDeltaParameters, chain: int) -> np.ndarray:
    """Rotation of motor ``chain`` (0-based)'s joint frame in the world: columns u_i, w_i, e_z."""
    u = params.radial_units[chain]
    ux, uy, uz = float(u[0]), float(u[1]), float(u[2])
    # w = e_z x u, with the products of np.cross (so the same bits, signed zeros too)
    w = (0.0 * uz - 1.0 * uy, 1.0 * ux - 0.0 * uz, 0.0 * uy - 0.0 * ux)
    return np.array([[ux, w[0], 0.0], [uy, w[1], 0.0], [uz, w[2], 1.0]])


def universal_frame(params: RotaryDeltaParameters, chain: int, theta: float) -> np.ndarray:
    """World rotation of chain ``chain``'s universal joints' first frame at arm angle theta."""
    c, s = np.cos(theta), np.sin(theta)
    turn = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])  # about the joint's +y
    return motor_frame(params, chain) @ turn @ UNIVERSAL_IN_ARM


def arm_inertia(params: RotaryDeltaParameters) -> tuple[float, float, np.ndarray]:
    """Mass [kg], centre along the arm [m] and inertia about the centre (arm axes) of an arm.

    Hub ``J_h`` about the motor axis (the arm frame's y), the tube as a slender
    beam (``m L_a^2/12`` about the two normal axes through its centre, none about
    its own axis), the yoke a point mass at the elbow.
    """
    la = params.geometry.arm_length
    m_a, m_e = params.arm_mass, params.elbow.mass
    mass = m_a + m_e
    centre = (m_a * la / 2.0 + m_e * la) / mass
    about_origin = m_a * la**2 / 3.0 + m_e * la**2
    normal = about_origin - mass * centre**2
    return mass, centre, np.diag([0.0, normal + params.hub.inertia, normal])


def flexible_arm_inertia(params: RotaryDeltaParameters) -> tuple[float, float, np.ndarray]:
    """Mass [kg], centre [m] and inertia about the centre of a flexible arm's link.

    The hub ``J_h`` about the motor axis and the tube as a slender beam (the flexible
    mechanism replaces the tube by its beam, leaving the hub); the yoke is its own
    link, fixed to the tip (:func:`elbow_link`).
    """
    la, m_a = params.geometry.arm_length, params.arm_mass
    normal = m_a * la**2 / 12.0
    return m_a, la / 2.0, np.diag([0.0, normal + params.hub.inertia, normal])


def elbow_link(chain: int) -> str:
    """Link name of a flexible arm's elbow yoke, e.g. ``elbow_1`` (chain 1-based)."""
    return f"elbow_{chain}"


def arm_declaration(params: RotaryDeltaParameters, chain: int) -> FlexibleLinkDecl:
    """The extension's declaration of a flexible upper arm: clamped at its hub, free."""
    a, second = params.arm, params.arm_second_moment
    return FlexibleLinkDecl(
        link=arm_joint(chain), boundary="clamped-free", length=params.geometry.arm_length,
        youngs_modulus=a.youngs_modulus, density=a.density, area=params.arm_area,
        iy=second, iz=second, polar=2.0 * second, modes_per_plane=a.modes_per_plane,
        damping_ratio=a.damping_ratio, axial="rigid",
    )  # fmt: skip


def build_urdf(params: RotaryDeltaParameters) -> yourdfpy.URDF:
    """The yourdfpy model of the rotary Delta (without the pinflex extension)."""
    g = params.geometry
    links: list[yourdfpy.Link] = [yourdfpy.Link(name="world")]
    joints: list[yourdfpy.Joint] = []
    materials = [
        yourdfpy.Material(name=k, color=yourdfpy.Color(rgba=np.array(v)))
        for k, v in _COLOURS.items()
    ]
    links.append(
        yourdfpy.Link(
            name="base",
            visuals=[
                yourdfpy.Visual(
                    name="base", origin=np.eye(4),
                    geometry=yourdfpy.Geometry(
                        cylinder=yourdfpy.Cylinder(radius=g.base_radius, length=0.01)),
                    material=yourdfpy.Material(name="base"),
                )
            ],
        )
    )  # fmt: skip
    joints.append(yourdfpy.Joint(name="base_fixed", type="fixed", parent="world", child="base",
                                 origin=np.eye(4)))
    flexible = params.arm.flexible
    mass, centre, inertia = flexible_arm_inertia(params) if flexible else arm_inertia(params)
    r_arm = params.arm.outer_diameter / 2.0
    for i in range(3):
        n = i + 1
        links.append(
            yourdfpy.Link(
                name=f"arm_{n}",
                inertial=yourdfpy.Inertial(origin=origin((centre, 0.0, 0.0)), mass=mass,
                                           inertia=inertia),
                visuals=[
                    yourdfpy.Visual(
                        name=f"arm_{n}",
                        origin=origin((g.arm_length / 2.0, 0.0, 0.0), CYLINDER_Z_TO_X),
                        geometry=yourdfpy.Geometry(
                            cylinder=yourdfpy.Cylinder(radius=r_arm, length=g.arm_length)),
                        material=yourdfpy.Material(name="arm"),
                    )
                ],
            )
        )  # fmt: skip
        joints.append(
            yourdfpy.Joint(
                name=arm_joint(n), type="revolute", parent="world", child=f"arm_{n}",
                origin=origin(g.base_radius * params.radial_units[i], motor_frame(params, i)),
                axis=np.array([0.0, 1.0, 0.0]),
                limit=yourdfpy.Limit(effort=1e4, velocity=100.0, lower=-np.pi, upper=np.pi),
            )
        )  # fmt: skip
        carrier, tip = f"arm_{n}", g.arm_length
        if flexible:  # the yoke: its own link, fixed to the tube's tip
            carrier, tip = elbow_link(n), 0.0
            links.append(yourdfpy.Link(
                name=carrier,
                inertial=yourdfpy.Inertial(origin=np.eye(4), mass=params.elbow.mass,
                                           inertia=np.zeros((3, 3)))))
            joints.append(yourdfpy.Joint(name=f"{carrier}_fixed", type="fixed", parent=f"arm_{n}",
                                         child=carrier, origin=origin((g.arm_length, 0.0, 0.0))))
        for side, sign in SIDES:
            place = origin((tip, -sign * g.rod_spacing / 2.0, 0.0), UNIVERSAL_IN_ARM)
            universal_rod(links, joints, carrier, rod_name(n, side), place, params)
    floating_platform(links, joints, params)
    robot = yourdfpy.Robot(name="rotary_delta", links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def build_extension(params: RotaryDeltaParameters) -> Extension:
    """The pinflex extension: closures, revolute drives, flexible rods, end effector, home."""
    kin = RotaryDeltaKinematics(params)
    home = params.home_pose
    arms = kin.inverse(home)
    chords = kin.chords(home, arms)
    chains = [
        urdf_parts.ChainExtension(
            Actuator(name=f"drive_{i + 1}", joint=arm_joint(i + 1),
                     parameters=urdf_parts.actuator_parameters(params.drive, params.control),
                     measure="motor_encoder"),
            float(arms[i]),
            universal_angles(universal_frame(params, i, float(arms[i])), chords[i]),
            (arm_declaration(params, i + 1),) if params.arm.flexible else (),
        )
        for i in range(3)
    ]  # fmt: skip
    return urdf_parts.delta_extension(params, chains, home)


def urdf_string(params: RotaryDeltaParameters) -> str:
    """The complete URDF text of the rotary Delta, pinflex extension included."""
    return urdf_parts.urdf_text(build_urdf(params), build_extension(params))


def write_urdf(params: RotaryDeltaParameters, path: str | Path) -> Path:
    """Write the rotary Delta's URDF to ``path`` atomically; returns the path."""
    return urdf_parts.write_urdf_text(urdf_string(params), path)
