r"""What is drawn and where: the robot's visual geometry, flexible rods and joints.

:class:`RobotScene` reads the primitive visual geometry (boxes, cylinders,
spheres, capsules) of any URDF through Pinocchio's geometry model; the visuals
of flexible links are replaced by deformable rods (:mod:`.flexible`), and small
spheres mark the joints: every loop closure point, and every non-prismatic joint
whose parent body carries geometry (so the massless crosses and virtual
joints of a chain are not drawn). For a configuration ``q`` and modal
coordinates ``eta`` it gives the world transform of every drawn node;
:class:`~pinflex.visual.viewer.Viewer` sends them to meshcat. Nothing here is
specific to a Delta.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from pinflex.exceptions import ConfigError
from pinflex.flexible.mechanism import FlexibleMechanism
from pinflex.rigid.model import RobotModel
from pinflex.visual.flexible import RodDrawing

log = logging.getLogger(__name__)

ROD_POINTS = 33
"""Centreline points of a drawn rod: 32 segments, so a second bending mode is a smooth sine."""

JOINT_RADIUS_FACTOR = 2.2
"""Joint spheres are this many times the largest rod radius (without rods: half the smallest
visual dimension)."""

ROD_RGBA = (0.85, 0.45, 0.1, 1.0)
"""Colour of a flexible link whose URDF has no visual cylinder to take it from."""

JOINT_RGBA = (0.25, 0.25, 0.28, 1.0)
"""Colour of the joint spheres."""

_Z_TO_Y = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
"""Rotation taking meshcat's cylinder axis (+y) to URDF's cylinder axis (+z)."""


@dataclass(frozen=True)
class Primitive:
    """A rigid visual shape in meshcat's terms.

    Attributes:
        name: node name (the geometry object's name).
        kind: ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
        size: box edge lengths (3), cylinder (height, radius), sphere (radius,) [m];
            a mesh's scale (3).
        rgba: colour and opacity.
        geometry_id: index in the Pinocchio geometry model.
        offset: constant 4x4 transform from the geometry frame to the meshcat shape
            (a mesh's scale included).
        path: a mesh's file (``package://`` resolved by the robot's package directories).
    """

    name: str
    kind: str
    size: tuple[float, ...]
    rgba: tuple[float, float, float, float]
    geometry_id: int
    offset: np.ndarray
    path: str = ""


def half_extents(prim: Primitive) -> np.ndarray:
    """Half the edges [m] of a primitive's box in its meshcat shape's frame.

    meshcat's box is centred, its cylinder centred on its local y axis, its sphere
    centred; a mesh counts by its origin (zero).
    """
    if prim.kind == "box":
        return 0.5 * np.asarray(prim.size, dtype=float)
    if prim.kind == "cylinder":
        height, radius = prim.size
        return np.array([radius, 0.5 * height, radius])
    if prim.kind == "sphere":
        return np.full(3, prim.size[0])
    return np.zeros(3)


@dataclass(frozen=True)
class JointMarker:
    """A sphere at a joint centre or a loop-closure point.

    ``joint`` and ``point`` locate it (a point in the joint frame); a closure
    point on a flexible link follows the beam: ``rod`` and ``x`` then name it.
    """

    name: str
    joint: int
    point: np.ndarray
    rod: int | None = None
    x: float = 0.0
    shape: np.ndarray | None = None  # Phi(x) (3, nf_link) on a flexible link


@dataclass(frozen=True)
class MeshVisual:
    """A rigid visual mesh of the URDF (its file resolved by Pinocchio).

    Attributes:
        name: node name (the geometry object's name).
        path: the mesh file (``.stl``, ``.obj`` or ``.dae``).
        rgba: colour and opacity.
        geometry_id: index in the Pinocchio geometry model.
        offset: constant 4x4 transform from the geometry frame to the mesh: its scale.
    """

    name: str
    path: Path
    rgba: tuple[float, float, float, float]
    geometry_id: int
    offset: np.ndarray


MESH_SUFFIXES = (".stl", ".obj", ".dae")
"""Mesh files the viewer draws (those meshcat reads)."""


PRIMITIVE_SHAPES = ("Box", "Cylinder", "Capsule", "Sphere")
"""Geometry types drawn as primitives (Pinocchio names their ``meshPath`` ``CYLINDER`` etc.)."""


def _mesh(obj: pin.GeometryObject, gid: int) -> MeshVisual | None:
    if not obj.meshPath or type(obj.geometry).__name__ in PRIMITIVE_SHAPES:
        return None
    path = Path(obj.meshPath)
    if path.suffix.lower() not in MESH_SUFFIXES:
        log.warning("visual '%s' is a %s mesh: the viewer draws %s; left out", obj.name,
                    path.suffix, ", ".join(MESH_SUFFIXES))
        return None
    offset = np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])
    rgba = tuple(float(c) for c in obj.meshColor)
    return MeshVisual(obj.name, path, rgba, gid, offset)  # type: ignore[arg-type]


def _primitive(obj: pin.GeometryObject, gid: int) -> Primitive | None:
    geom = obj.geometry
    kind = type(geom).__name__
    rgba = tuple(float(c) for c in obj.meshColor)
    scale = np.asarray(obj.meshScale, dtype=float)
    offset = np.eye(4)
    if kind == "Box":
        size = tuple(float(v) for v in 2.0 * np.asarray(geom.halfSide) * scale)
        return Primitive(obj.name, "box", size, rgba, gid, offset)  # type: ignore[arg-type]
    if kind in ("Cylinder", "Capsule"):
        offset[:3, :3] = _Z_TO_Y
        radius = float(geom.radius)
        height = 2.0 * float(geom.halfLength) + (2.0 * radius if kind == "Capsule" else 0.0)
        return Primitive(obj.name, "cylinder", (height, radius), rgba, gid, offset)  # type: ignore[arg-type]
    if kind == "Sphere":
        return Primitive(obj.name, "sphere", (float(geom.radius),), rgba, gid, offset)  # type: ignore[arg-type]
    path = str(getattr(obj, "meshPath", "") or "")
    if path and Path(path).suffix.lower() in MESH_SUFFIXES and Path(path).is_file():
        offset[:3, :3] = np.diag(scale)
        return Primitive(obj.name, "mesh", tuple(float(v) for v in scale),
                         rgba, gid, offset, path)  # type: ignore[arg-type]
    log.warning("visual '%s' is a %s: only primitive shapes are drawn; left out", obj.name, kind)
    return None


class RobotScene:
    """Drawable geometry of a robot and its world placements at (q, eta).

    Args:
        robot: the robot model (its URDF supplies the visual geometry).
        mechanism: its flexible mechanism, whose links are drawn deformed
            (``None``: every link rigid, as in the URDF).
        rod_points: centreline points per flexible link (>= 3).
    """

    def __init__(
        self,
        robot: RobotModel,
        mechanism: FlexibleMechanism | None = None,
        rod_points: int = ROD_POINTS,
    ) -> None:
        self.robot = robot
        self.mechanism = mechanism
        self.model = robot.model
        self.data = self.model.createData()
        self.geometry = robot.visual_model
        self.geometry_data = self.geometry.createData()
        links = mechanism.links if mechanism is not None else []
        rod_frames = {fl.frame: k for k, fl in enumerate(links)}
        rod_visuals: dict[int, pin.GeometryObject] = {}
        self.primitives: list[Primitive] = []
        self.meshes: list[MeshVisual] = []
        for gid, obj in enumerate(self.geometry.geometryObjects):
            if obj.parentFrame in rod_frames:
                rod_visuals.setdefault(rod_frames[obj.parentFrame], obj)
                continue
            mesh = _mesh(obj, gid)
            if mesh is not None:
                self.meshes.append(mesh)
                continue
            prim = _primitive(obj, gid)
            if prim is not None:
                self.primitives.append(prim)
        self.rods: list[RodDrawing] = []
        for k, fl in enumerate(links):
            visual = rod_visuals.get(k)
            if visual is not None and hasattr(visual.geometry, "radius"):
                radius = float(visual.geometry.radius)
                rgba = tuple(float(c) for c in visual.meshColor)
            else:
                radius = float(np.sqrt(fl.body.spec.section.area / np.pi))
                rgba = ROD_RGBA
            self.rods.append(RodDrawing.build(fl, radius, rgba, rod_points))  # type: ignore[arg-type]
        self.joint_radius = self._joint_radius()
        self.joints = self._joint_markers()

    # ------------------------------------------------------------------ layout
    def _joint_radius(self) -> float:
        if self.rods:
            return JOINT_RADIUS_FACTOR * max(r.radius for r in self.rods)
        sizes = [min(p.size) for p in self.primitives if p.size]
        return 0.5 * min(sizes) if sizes else 0.005

    def _joint_markers(self) -> list[JointMarker]:
        model = self.model
        carrying = {int(obj.parentJoint) for obj in self.geometry.geometryObjects}
        carrying |= {fl.joint for fl in (self.mechanism.links if self.mechanism else [])}
        markers = []
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            parent = int(model.parents[jid])
            prismatic = joint.shortname().startswith("JointModelP")  # PX, PY, PZ, unaligned
            if prismatic or parent not in carrying:
                continue
            markers.append(JointMarker(model.names[jid], jid, np.zeros(3)))
        attachments = self.mechanism.attachments if self.mechanism is not None else None
        for k, (name, p1, p2) in enumerate(self.robot.closures):
            for side, point in ((1, p1), (2, p2)):
                att = attachments[k][side - 1] if attachments is not None else None
                if att is not None and att.link is not None:
                    body = self.rods[att.link].link.body
                    markers.append(
                        JointMarker(
                            f"{name}_{side}", att.joint, np.zeros(3), att.link, att.x,
                            body.shape_matrix(att.x),
                        )
                    )
                else:
                    where = np.array(point.placement.translation)
                    markers.append(JointMarker(f"{name}_{side}", point.joint, where))
        return markers

    @property
    def nf(self) -> int:
        """Number of modal coordinates drawn (0 without a flexible mechanism)."""
        return self.mechanism.nf if self.mechanism is not None else 0

    # -------------------------------------------------------------- placements
    def _check(self, q: np.ndarray, eta: np.ndarray | None) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(q, dtype=float).reshape(-1)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise ConfigError(
                f"q has shape {q.shape}; the model takes {self.model.nq} finite values", key="q"
            )
        eta = np.zeros(self.nf) if eta is None else np.asarray(eta, dtype=float).reshape(-1)
        if eta.shape != (self.nf,) or not np.all(np.isfinite(eta)):
            raise ConfigError(
                f"eta has shape {eta.shape}; the mechanism has {self.nf} finite modal coordinates",
                key="eta",
            )
        return q, eta

    def update(self, q: np.ndarray, eta: np.ndarray | None = None) -> None:
        """Forward kinematics of joints, frames and geometry at ``q`` (and ``eta``).

        Links carried by flexible ones (e.g. the rods on a flexible arm's yoke)
        follow the carrier's deformation.
        """
        if self.mechanism is not None and self.mechanism.sections:
            eta = np.zeros(self.nf) if eta is None else eta
            self.mechanism.deformed_placements(self.data, q, eta)
        else:
            pin.forwardKinematics(self.model, self.data, q)
            pin.updateFramePlacements(self.model, self.data)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data)

    def transforms(self, q: np.ndarray, eta: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """World 4x4 transform of every drawn node at (q, eta), keyed by node path.

        Paths: ``visuals/<geometry>``, ``rods/<link>/<segment>``, ``joints/<name>``.
        """
        q, eta = self._check(q, eta)
        self.update(q, eta)
        out: dict[str, np.ndarray] = {}
        shapes: list[Primitive | MeshVisual] = [*self.primitives, *self.meshes]
        for shape in shapes:
            out[f"visuals/{shape.name}"] = (
                self.geometry_data.oMg[shape.geometry_id].homogeneous @ shape.offset
            )
        for rod in self.rods:
            placement = self.data.oMf[rod.link.frame]
            for i, tf in enumerate(rod.segment_transforms(placement, eta)):
                out[f"rods/{rod.name}/{i:03d}"] = tf
        for marker, position in zip(
            self.joints, self.joint_positions(q, eta, update=False), strict=True
        ):
            tf = np.eye(4)
            tf[:3, 3] = position
            out[f"joints/{marker.name}"] = tf
        return out

    def rod_points(self, q: np.ndarray, eta: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """World centreline points of every flexible link, (n_points, 3) [m], by link name."""
        q, eta = self._check(q, eta)
        self.update(q, eta)
        return {r.name: r.world_points(self.data.oMf[r.link.frame], eta) for r in self.rods}

    def joint_positions(
        self, q: np.ndarray, eta: np.ndarray | None = None, update: bool = True
    ) -> np.ndarray:
        """World positions of the joint markers, (n_markers, 3) [m]."""
        if update:
            q, eta = self._check(q, eta)
            self.update(q, eta)
        eta = np.zeros(self.nf) if eta is None else eta
        out = np.zeros((len(self.joints), 3))
        for i, marker in enumerate(self.joints):
            if marker.rod is not None:
                if marker.shape is None:
                    raise ConfigError(
                        f"joint marker '{marker.name}' on rod {marker.rod}: shape is None,"
                        " need the beam's shape matrix Phi(x)"
                    )
                rod = self.rods[marker.rod]
                local = np.array([marker.x, 0.0, 0.0]) + marker.shape @ eta[rod.link.eta]
                oMf = self.data.oMf[rod.link.frame]
                out[i] = oMf.rotation @ local + oMf.translation
            else:
                oMi = self.data.oMi[marker.joint]
                out[i] = oMi.rotation @ marker.point + oMi.translation
        return out

    def bounds(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Axis-aligned box [m] around the drawn shapes at ``q`` (lower, upper corners).

        The primitives' own boxes (:func:`half_extents`) are included; a mesh, a rod
        segment and a joint marker count by their origin.
        """
        tfs = self.transforms(q)
        pts = [tf[:3, 3] for tf in tfs.values()]
        signs = np.array(np.meshgrid([-1, 1], [-1, 1], [-1, 1])).reshape(3, -1).T
        for prim in self.primitives:
            tf = tfs[f"visuals/{prim.name}"]
            pts.extend((tf[:3, :3] @ (signs * half_extents(prim)).T + tf[:3, 3:4]).T)
        cloud = np.array(pts)
        return cloud.min(axis=0), cloud.max(axis=0)
