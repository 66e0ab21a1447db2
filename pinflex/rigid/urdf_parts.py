"""Pieces of URDF trees that parallel robots share, built with yourdfpy.

A rod on a universal joint (two revolutes and a massless cross, so that it
cannot spin about its own axis), a platform hung from the world on three
prismatic and three revolute joints (a vector-space configuration), the
flexible-rod declaration of the extension, and small helpers. Frames are 4x4
homogeneous transforms, lengths in m, masses in kg.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yourdfpy
from lxml import etree

from pinflex.fileio import atomic_write_text
from pinflex.rigid.extension import (
    Actuator,
    Extension,
    FlexibleLinkDecl,
    LoopClosure,
    append_extension,
)

PLATFORM_LINK = "platform"
"""Name of the platform link (the end effector) of the Deltas' trees."""

PLATFORM_JOINTS = (
    ("platform_x", "prismatic", (1, 0, 0)),
    ("platform_y", "prismatic", (0, 1, 0)),
    ("platform_z", "prismatic", (0, 0, 1)),
    ("platform_rx", "revolute", (1, 0, 0)),
    ("platform_ry", "revolute", (0, 1, 0)),
    ("platform_rz", "revolute", (0, 0, 1)),
)
"""The platform's joints from the world: translation x, y, z then rotation about x, y, z."""

SIDES = (("a", 1.0), ("b", -1.0))
"""The two rods of a parallelogram: name suffix and sign of the +-d/2 t_i offset."""

CYLINDER_Z_TO_X = np.array([[0.0, 0.0, 1.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]])
"""Rotation that lays a URDF cylinder (axis z) along x."""


def rod_name(chain: int, side: str) -> str:
    """Link name of a rod, e.g. ``rod_1a`` (chain 1-based)."""
    return f"rod_{chain}{side}"


def origin(xyz: np.ndarray | tuple[float, ...], rot: np.ndarray | None = None) -> np.ndarray:
    """The 4x4 transform of a translation [m] and an optional rotation."""
    tf = np.eye(4)
    if rot is not None:
        tf[:3, :3] = rot
    tf[:3, 3] = xyz
    return tf


def tube_inertia(mass: float, length: float, r_out: float, r_in: float) -> np.ndarray:
    """Inertia of a tube about its centre, axis along x [kg m^2]."""
    rr = r_out**2 + r_in**2
    axial = mass * rr / 2.0
    transverse = mass * (3.0 * rr + length**2) / 12.0
    return np.diag([axial, transverse, transverse])


def universal_rod(
    links: list[yourdfpy.Link],
    joints: list[yourdfpy.Joint],
    parent: str,
    rod: str,
    placement: np.ndarray,
    params: Any,
) -> None:
    """Append a rod on a universal joint (``<rod>_u1`` about y', then ``<rod>_u2``) to a tree.

    Args:
        links: the tree's links (appended to).
        joints: the tree's joints (appended to).
        parent: link that carries the joint.
        rod: the rod's link name; its frame has x along the rod from the joint centre.
        placement: the universal joint's first frame in the parent (4x4).
        params: robot parameters with ``geometry.rod_length``, ``rod_mass``,
            ``rod_outer_diameter`` and ``rod_inner_diameter``.
    """
    length = params.geometry.rod_length
    r_out, r_in = params.rod_outer_diameter / 2.0, params.rod_inner_diameter / 2.0
    links.append(yourdfpy.Link(name=f"{rod}_cross"))
    joints.append(
        yourdfpy.Joint(
            name=f"{rod}_u1", type="revolute", parent=parent, child=f"{rod}_cross",
            origin=placement, axis=np.array([0.0, 1.0, 0.0]),
            limit=yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-math.pi, upper=math.pi),
        )
    )  # fmt: skip
    links.append(
        yourdfpy.Link(
            name=rod,
            inertial=yourdfpy.Inertial(
                origin=origin((length / 2.0, 0.0, 0.0)),
                mass=params.rod_mass,
                inertia=tube_inertia(params.rod_mass, length, r_out, r_in),
            ),
            visuals=[
                yourdfpy.Visual(
                    name=rod,
                    origin=origin((length / 2.0, 0.0, 0.0), CYLINDER_Z_TO_X),
                    geometry=yourdfpy.Geometry(
                        cylinder=yourdfpy.Cylinder(radius=r_out, length=length)
                    ),
                    material=yourdfpy.Material(name="rod"),
                )
            ],
        )
    )
    joints.append(
        yourdfpy.Joint(
            name=f"{rod}_u2", type="revolute", parent=f"{rod}_cross", child=rod,
            origin=np.eye(4), axis=np.array([0.0, 0.0, 1.0]),
            limit=yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-math.pi, upper=math.pi),
        )
    )  # fmt: skip


def floating_platform(
    links: list[yourdfpy.Link], joints: list[yourdfpy.Joint], params: Any
) -> None:
    """Append the platform on :data:`PLATFORM_JOINTS` from the world to a tree.

    The parallelograms keep its rotation near zero, far from the Cardan
    singularity at +-90 deg. ``params`` has ``platform.mass``,
    ``platform_inertia`` and ``geometry.platform_radius``.
    """
    links.append(
        yourdfpy.Link(
            name=PLATFORM_LINK,
            inertial=yourdfpy.Inertial(
                origin=np.eye(4), mass=params.platform.mass, inertia=params.platform_inertia
            ),
            visuals=[
                yourdfpy.Visual(
                    name="platform",
                    origin=np.eye(4),
                    geometry=yourdfpy.Geometry(
                        cylinder=yourdfpy.Cylinder(
                            radius=params.geometry.platform_radius, length=0.008
                        )
                    ),
                    material=yourdfpy.Material(name="platform"),
                )
            ],
        )
    )
    parent = "world"
    for name, kind, axis in PLATFORM_JOINTS:
        child = PLATFORM_LINK if name == PLATFORM_JOINTS[-1][0] else f"{name}_link"
        if child != PLATFORM_LINK:
            links.append(yourdfpy.Link(name=child))
        joints.append(
            yourdfpy.Joint(
                name=name, type=kind, parent=parent, child=child, origin=np.eye(4),
                axis=np.array(axis, dtype=float),
                limit=yourdfpy.Limit(effort=0.0, velocity=100.0, lower=-10.0, upper=10.0),
            )
        )  # fmt: skip
        parent = child


def rod_declaration(params: Any, rod: str) -> FlexibleLinkDecl:
    """The extension's declaration of a two-force rod: pinned-pinned in its chord frame."""
    return FlexibleLinkDecl(
        link=rod,
        boundary="pinned-pinned",
        length=params.geometry.rod_length,
        youngs_modulus=params.rod.youngs_modulus,
        density=params.rod.density,
        area=params.rod_area,
        iy=params.rod_second_moment,
        iz=params.rod_second_moment,
        polar=2.0 * params.rod_second_moment,
        modes_per_plane=params.rod.modes_per_plane,
        damping_ratio=params.rod.damping_ratio,
        axial=params.rod.axial,
    )


@dataclass(frozen=True)
class ChainExtension:
    """What the extension says of one chain of a Delta's tree.

    Attributes:
        actuator: its drive.
        position: the actuated joint's position [m or rad] in the reference configuration.
        angles: its rods' universal-joint ``(u1, u2)`` [rad] in the reference configuration.
        links: flexible links of the chain besides its rods (declared after them).
    """

    actuator: Actuator
    position: float
    angles: tuple[float, float]
    links: tuple[FlexibleLinkDecl, ...] = ()


def delta_extension(params: Any, chains: list[ChainExtension], pose: np.ndarray) -> Extension:
    """The extension of a Delta's tree, its reference configuration at the platform ``pose``.

    Chain by chain (``chains[i]`` is chain ``i + 1``): its drive; each rod's loop,
    closed at the rod's far end ``(L_b, 0, 0)`` in its chord frame on the platform's
    joint centre ``r u_i +- (d/2) t_i``; the rods declared flexible
    (:func:`rod_declaration`), then the chain's other flexible links. The platform
    (the end effector) on :data:`PLATFORM_JOINTS` at ``pose`` [m] with no rotation.

    Args:
        params: robot parameters with ``geometry`` (``platform_radius``, ``rod_spacing``,
            ``rod_length`` [m]), ``radial_units``, ``tangential_units`` and the rod's tables.
        chains: the three chains.
        pose: the platform's position [m] in the reference configuration.
    """
    g = params.geometry
    closures: list[LoopClosure] = []
    flexible: list[FlexibleLinkDecl] = []
    reference: dict[str, tuple[float, ...]] = {}
    for i, chain in enumerate(chains):
        u, t = params.radial_units[i], params.tangential_units[i]
        reference[chain.actuator.joint] = (chain.position,)
        for side, sign in SIDES:
            rod = rod_name(i + 1, side)
            anchor = g.platform_radius * u + sign * g.rod_spacing / 2.0 * t
            closures.append(
                LoopClosure(name=f"loop_{i + 1}{side}", link1=rod,
                            xyz1=(g.rod_length, 0.0, 0.0), link2=PLATFORM_LINK,
                            xyz2=tuple(float(v) for v in anchor))  # type: ignore[arg-type]
            )  # fmt: skip
            reference[f"{rod}_u1"] = (chain.angles[0],)
            reference[f"{rod}_u2"] = (chain.angles[1],)
            flexible.append(rod_declaration(params, rod))
        flexible.extend(chain.links)
    for (name, _, _), value in zip(PLATFORM_JOINTS, (*pose, 0.0, 0.0, 0.0), strict=True):
        reference[name] = (float(value),)
    return Extension(
        loop_closures=tuple(closures),
        actuators=tuple(chain.actuator for chain in chains),
        flexible_links=tuple(flexible),
        reference_configuration=reference,
        end_effector=PLATFORM_LINK,
    )


def actuator_parameters(drive: Any, control: Any) -> dict[str, float]:
    """The ``<pinflex:actuator>`` attributes of a drive and a control table (dataclasses)."""
    out = {k: float(getattr(drive, k)) for k in drive.__dataclass_fields__}
    out.update({k: float(getattr(control, k)) for k in control.__dataclass_fields__})
    return out


def urdf_text(model: yourdfpy.URDF, extension: Extension) -> str:
    """The URDF text of a yourdfpy model with the pinflex extension appended."""
    tree = model.write_xml()
    root = tree.getroot() if hasattr(tree, "getroot") else tree
    append_extension(root, extension)
    etree.indent(root, space="  ")
    text = etree.tostring(root, xml_declaration=True, encoding="utf-8", pretty_print=True)
    return text.decode("utf-8")


def write_urdf_text(text: str, path: str | Path) -> Path:
    """Write a URDF's text to ``path`` atomically; returns the path."""
    return atomic_write_text(path, text)
