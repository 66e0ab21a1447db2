r"""The linear Delta as a URDF, generated from its parameters with yourdfpy.

The tree: ``world`` carries three rails (fixed, visual only) and three prismatic
``slider_i`` joints along +z at ``R u_i``. Each slider carries two rods
``rod_ia`` (at ``+d/2 t_i``) and ``rod_ib`` (at ``-d/2 t_i``), each on a universal
joint made of two revolutes (``rod_ia_u1`` about ``t_i``, then ``rod_ia_u2``) with a
massless cross between them, so that the rod cannot spin about its own axis.
The rod's link frame has its origin at the slider joint centre H and its +x axis
along the chord H -> K. The platform hangs from the world on three prismatic and
three revolute joints (a vector-space configuration, unlike a free-flyer). The pinflex
extension closes the six loops (ball joints at K), declares the three drives,
the six flexible rods (pinned-pinned in the chord frame) and the assembled home
configuration.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pinflex.delta.kinematics import DeltaKinematics
from pinflex.params import DeltaParameters
from pinflex.rigid.extension import Actuator, Extension
from pinflex.rigid.geometry import universal_angles as universal_joint_angles
from pinflex.rigid.urdf_parts import (
    SIDES,
    ChainExtension,
    actuator_parameters,
    delta_extension,
    floating_platform,
    origin,
    rod_name,
    universal_rod,
    urdf_text,
    write_urdf_text,
)

if TYPE_CHECKING:  # imported where a URDF is built (trimesh behind it costs ~0.9 s)
    import yourdfpy

RAIL_HEIGHT = 0.6
"""Drawn length of a rail [m] (visual only)."""

_COLOURS = {
    "rail": (0.55, 0.57, 0.6, 1.0),
    "slider": (0.15, 0.35, 0.75, 1.0),
    "rod": (0.85, 0.45, 0.1, 1.0),
    "platform": (0.2, 0.65, 0.3, 1.0),
}


def universal_frame(params: DeltaParameters, chain: int) -> np.ndarray:
    """Rotation of the universal joint's first frame in the world, (3, 3), columns x', y', z'.

    x' points down (-e_z), y' = t_i is the first revolute axis, z' = -u_i.
    """
    u = params.radial_units[chain]
    t = params.tangential_units[chain]
    return np.column_stack([np.array([0.0, 0.0, -1.0]), t, -u])


def universal_angles(
    params: DeltaParameters, chain: int, chord: np.ndarray, frame: np.ndarray | None = None
) -> tuple[float, float]:
    """Angles (u1, u2) [rad] of a rod's universal joint that align its +x axis with ``chord``.

    The rod direction is ``Ry(u1) Rz(u2) e_x`` in the universal frame, that is
    ``(cos u1 cos u2, sin u2, -sin u1 cos u2)``. ``frame`` is
    :func:`universal_frame` of the chain, if already at hand.
    """
    if frame is None:
        frame = universal_frame(params, chain)
    return universal_joint_angles(frame, chord)


def _material(name: str) -> yourdfpy.Material:
    import yourdfpy

    return yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(_COLOURS[name])))


def build_urdf(params: DeltaParameters) -> yourdfpy.URDF:
    """The yourdfpy model of the Delta (without the pinflex extension)."""
    import yourdfpy

    g = params.geometry
    kin = DeltaKinematics(params)
    links: list[yourdfpy.Link] = [yourdfpy.Link(name="world")]
    joints: list[yourdfpy.Joint] = []
    materials = [_material(k) for k in _COLOURS]
    slider_size = np.array([0.04, max(g.rod_spacing + 0.02, 0.04), 0.03])
    home = kin.inverse(np.zeros(3))
    for i in range(3):
        n = i + 1
        u = params.radial_units[i]
        t = params.tangential_units[i]
        rail_rot = np.column_stack([u, t, np.array([0.0, 0.0, 1.0])])
        links.append(
            yourdfpy.Link(
                name=f"rail_{n}",
                visuals=[
                    yourdfpy.Visual(
                        name=f"rail_{n}",
                        origin=origin(
                            (g.base_radius + slider_size[0] / 2 + 0.01) * u
                            + np.array([0.0, 0.0, home[i]])
                        ),
                        geometry=yourdfpy.Geometry(
                            cylinder=yourdfpy.Cylinder(radius=0.008, length=RAIL_HEIGHT)
                        ),
                        material=yourdfpy.Material(name="rail"),
                    )
                ],
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=f"rail_{n}_fixed", type="fixed", parent="world", child=f"rail_{n}",
                origin=np.eye(4),
            )
        )
        links.append(
            yourdfpy.Link(
                name=f"slider_{n}",
                inertial=yourdfpy.Inertial(
                    origin=np.eye(4),
                    mass=params.slider.mass,
                    inertia=np.diag(
                        params.slider.mass / 12.0
                        * np.array(
                            [
                                slider_size[1] ** 2 + slider_size[2] ** 2,
                                slider_size[0] ** 2 + slider_size[2] ** 2,
                                slider_size[0] ** 2 + slider_size[1] ** 2,
                            ]
                        )
                    ),
                ),
                visuals=[
                    yourdfpy.Visual(
                        name=f"slider_{n}",
                        origin=origin(np.zeros(3), rail_rot),
                        geometry=yourdfpy.Geometry(box=yourdfpy.Box(size=slider_size)),
                        material=yourdfpy.Material(name="slider"),
                    )
                ],
            )
        )
        joints.append(
            yourdfpy.Joint(
                name=f"slider_{n}",
                type="prismatic",
                parent="world",
                child=f"slider_{n}",
                origin=origin(g.base_radius * u),
                axis=np.array([0.0, 0.0, 1.0]),
                limit=yourdfpy.Limit(effort=1e4, velocity=10.0, lower=-10.0, upper=10.0),
            )
        )
        uframe = universal_frame(params, i)
        for side, sign in SIDES:
            universal_rod(links, joints, f"slider_{n}", rod_name(n, side),
                          origin(sign * g.rod_spacing / 2.0 * t, uframe), params)
    floating_platform(links, joints, params)
    robot = yourdfpy.Robot(name="linear_delta", links=links, joints=joints, materials=materials)
    return yourdfpy.URDF(robot=robot, build_scene_graph=False, load_meshes=False)


def build_extension(params: DeltaParameters) -> Extension:
    """The pinflex extension of the Delta: closures, drives, flexible rods, home configuration."""
    kin = DeltaKinematics(params)
    home = np.zeros(3)
    sliders = kin.inverse(home)
    chords = kin.chords(home)
    chains = [
        ChainExtension(
            Actuator(
                name=f"drive_{i + 1}",
                joint=f"slider_{i + 1}",
                parameters=actuator_parameters(params.drive, params.control),
                measure="joint",  # the paper's position loop measures the slider height s
            ),
            float(sliders[i]),
            universal_angles(params, i, chords[i]),
        )
        for i in range(3)
    ]
    return delta_extension(params, chains, home)


def urdf_string(params: DeltaParameters) -> str:
    """The complete URDF text of the Delta, pinflex extension included."""
    return urdf_text(build_urdf(params), build_extension(params))


def write_urdf(params: DeltaParameters, path: str | Path) -> Path:
    """Write the Delta's URDF to ``path`` atomically; returns the path."""
    return write_urdf_text(urdf_string(params), path)
