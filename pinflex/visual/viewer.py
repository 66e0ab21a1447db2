"""The meshcat viewer: a robot's pose, mode shapes, simulated motions and workspace.

:class:`Viewer` draws a :class:`~pinflex.visual.scene.RobotScene` with
meshcat. Every command is recorded (:class:`~.recorder.SceneRecorder`), so
:meth:`Viewer.write_html` exports a self-contained page at any time; with a
live visualizer (:meth:`Viewer.serve`, or a ``meshcat.Visualizer`` from a
notebook) the same commands also reach the browser. Node paths are
``/meshcat/<prefix>/visuals|rods|joints|workspace/...``.
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from pathlib import Path

import meshcat
import meshcat.geometry as mg
import numpy as np

from pinflex.exceptions import ConfigError
from pinflex.flexible.modal import ModalResult
from pinflex.visual.animation import Frames, build_animation, mode_frames, trajectory_frames
from pinflex.visual.flexible import colour_scale
from pinflex.visual.recorder import SceneRecorder
from pinflex.visual.scene import JOINT_RGBA, RobotScene

COLOUR_FIELDS = ("strain", "deflection")
"""Fields the rods can be coloured by: bending strain [-] or elastic deflection [m]."""

REPETITIONS = 10_000
"""Loops of an animated mode shape (meshcat has no endless loop)."""

WORKSPACE_RGBA = (0.3, 0.55, 0.95, 0.18)
"""Colour and opacity of the workspace surface."""

WORLD_NODES = ("/meshcat", "/Grid", "/Axes")
"""meshcat's nodes of the drawn world (the robot, meshcat's grid and axes), shifted
together by :meth:`Viewer.set_camera` to bring its target to meshcat's orbit centre."""


@dataclass(frozen=True)
class ColourRange:
    """What the rod colours mean: ``field`` from 0 (dark blue) to ``vmax`` (red)."""

    field: str
    vmax: float  # [-] for strain, [m] for deflection

    @property
    def unit(self) -> str:
        """Unit of the field."""
        return "m" if self.field == "deflection" else "-"


def _hex(rgba: tuple[float, ...] | np.ndarray) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgba[:3])
    return (r << 16) + (g << 8) + b


_MESH_READERS = {
    ".stl": mg.StlMeshGeometry.from_file,
    ".obj": mg.ObjMeshGeometry.from_file,
    ".dae": mg.DaeMeshGeometry.from_file,
}
"""meshcat's reader of each mesh file type (:data:`pinflex.visual.scene.MESH_SUFFIXES`)."""


def _mesh(path: str | Path) -> mg.MeshGeometry:
    """A meshcat mesh of an STL, OBJ or DAE file."""
    return _MESH_READERS[Path(path).suffix.lower()](str(path))


def _material(rgba: tuple[float, ...] | np.ndarray) -> mg.MeshLambertMaterial:
    opacity = float(rgba[3]) if len(rgba) > 3 else 1.0
    return mg.MeshLambertMaterial(color=_hex(rgba), opacity=opacity)


class Viewer:
    """A meshcat view of one robot.

    Args:
        scene: what to draw (a :class:`RobotScene`).
        visualizer: a live ``meshcat.Visualizer`` that also receives the scene
            (``None``: record only, for HTML export).
        prefix: name of the robot's node under ``/meshcat``.
        decorations: keep meshcat's background gradient, grid and axes.
    """

    def __init__(
        self,
        scene: RobotScene,
        visualizer: meshcat.Visualizer | None = None,
        prefix: str = "pinflex",
        decorations: bool = True,
    ) -> None:
        self.scene = scene
        self.live = visualizer
        self.recorder = SceneRecorder(forward=visualizer.window if visualizer is not None else None)
        self.vis = meshcat.Visualizer(window=self.recorder)
        self.root = self.vis[prefix]
        self.colours: ColourRange | None = None
        self.camera_position_m: np.ndarray | None = None  # None: meshcat's default camera
        self.camera_target_m = np.zeros(3)  # the world point the camera looks at [m]
        if not decorations:
            for path in ("/Background", "/Grid", "/Axes"):
                self.vis[path].set_property("visible", False)
        self._draw_objects()
        self.show(scene.robot.q_reference)

    @classmethod
    def serve(cls, scene: RobotScene, **kwargs) -> Viewer:
        """A viewer with its own meshcat server (a subprocess); see :attr:`url`, :meth:`close`."""
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
            live = meshcat.Visualizer()
        return cls(scene, live, **kwargs)

    @property
    def url(self) -> str | None:
        """Address of the live viewer, or ``None`` when only recording."""
        return self.recorder.web_url

    def close(self) -> None:
        """Stop the meshcat server this viewer started (if any)."""
        proc = getattr(getattr(self.live, "window", None), "server_proc", None)
        if proc is not None and proc.poll() is None:
            proc.kill()
            proc.wait()

    # ------------------------------------------------------------------ objects
    def _draw_objects(self, rod_colours: dict[str, np.ndarray] | None = None) -> None:
        scene = self.scene
        for prim in scene.primitives:
            if prim.kind == "box":
                geom = mg.Box(list(prim.size))
            elif prim.kind == "cylinder":
                geom = mg.Cylinder(prim.size[0], prim.size[1])
            elif prim.kind == "mesh":
                geom = _mesh(prim.path)
            else:
                geom = mg.Sphere(prim.size[0])
            self.root[f"visuals/{prim.name}"].set_object(geom, _material(prim.rgba))
        for mesh in scene.meshes:
            reader = _MESH_READERS[mesh.path.suffix.lower()]
            self.root[f"visuals/{mesh.name}"].set_object(reader(str(mesh.path)),
                                                         _material(mesh.rgba))
        self._draw_rods(rod_colours)
        sphere = mg.Sphere(scene.joint_radius)
        for marker in scene.joints:
            self.root[f"joints/{marker.name}"].set_object(sphere, _material(JOINT_RGBA))

    def _draw_rods(self, rod_colours: dict[str, np.ndarray] | None) -> None:
        for rod in self.scene.rods:
            geom = mg.Cylinder(rod.segment_length, rod.radius)
            colours = None if rod_colours is None else rod_colours[rod.name]
            for i in range(rod.stations.size - 1):
                rgba = rod.rgba if colours is None else (*colours[i], 1.0)
                self.root[f"rods/{rod.name}/{i:03d}"].set_object(geom, _material(rgba))

    def colour_rods(self, field: str | None, etas: np.ndarray) -> ColourRange | None:
        """Colour each rod segment by the largest ``field`` over the rows of ``etas`` ((n,) nf).

        ``field`` is ``"strain"`` (surface bending strain, -), ``"deflection"``
        (elastic displacement, m) or ``None`` (the URDF colours).
        """
        if field is None:
            self._draw_rods(None)
            self.colours = None
            return None
        if field not in COLOUR_FIELDS:
            raise ConfigError(
                f"colour field {field!r} is unknown; choose one of {', '.join(COLOUR_FIELDS)}",
                key="colour",
            )
        etas = np.atleast_2d(np.asarray(etas, dtype=float))
        values = {}
        for rod in self.scene.rods:
            fun = rod.bending_strain if field == "strain" else rod.deflection
            values[rod.name] = np.max(np.abs([fun(e) for e in etas]), axis=0)
        vmax = max((float(v.max()) for v in values.values()), default=0.0)
        self._draw_rods({k: colour_scale(v, vmax) for k, v in values.items()})
        self.colours = ColourRange(field, vmax)
        return self.colours

    # ------------------------------------------------------------------ states
    def show(self, q: np.ndarray, eta: np.ndarray | None = None) -> None:
        """Draw the robot at configuration ``q`` with modal coordinates ``eta`` [m]."""
        for path, tf in self.scene.transforms(q, eta).items():
            self.root[path].set_transform(tf)

    def animate(
        self, frames: Frames, fps: float = 30.0, play: bool = True, repetitions: int = 1
    ) -> None:
        """Play frames as a meshcat animation (time slider in the viewer's Animations panel)."""
        if len(frames) == 0:
            raise ConfigError("an animation needs at least one frame", key="frames")
        self.show(frames.q[0], frames.eta[0])
        anim = build_animation(self.scene, self.root, frames, fps)
        self.vis.set_animation(anim, play=play, repetitions=repetitions)

    def show_mode(
        self,
        modes: ModalResult,
        index: int,
        peak_m: float,
        period_s: float = 2.0,
        colour: str | None = None,
        play: bool = True,
    ) -> Frames:
        """Animate mode ``index`` (0-based) looping, its largest displacement ``peak_m`` [m].

        With ``colour`` the rods show the mode's strain or deflection
        distribution at the peak (a standing pattern, fixed over the cycle).
        """
        frames = mode_frames(self.scene, modes, index, peak_m, period_s)
        self.colour_rods(colour, frames.eta[0] - modes.equilibrium.eta)
        self.animate(frames, fps=len(frames) / period_s, play=play, repetitions=REPETITIONS)
        return frames

    def play(
        self,
        t: np.ndarray,
        q: np.ndarray,
        eta: np.ndarray | None = None,
        speed: float = 1.0,
        fps: float = 30.0,
        colour: str | None = None,
        play: bool = True,
        eta_gain: float = 1.0,
    ) -> Frames:
        """Animate a simulated motion (t [s], q, eta [m]) at ``speed`` (1 = real time).

        With ``colour`` each rod segment shows the largest field over the motion
        (true values). ``eta_gain`` exaggerates the drawn elastic deflection
        (micrometres in a real motion) by that factor.
        """
        if not np.isfinite(eta_gain) or eta_gain <= 0.0:
            raise ConfigError(f"eta_gain = {eta_gain!r} must be > 0", key="eta_gain")
        eta = np.zeros((np.size(t), 0)) if eta is None else np.asarray(eta, dtype=float)
        if eta.ndim != 2 or eta.shape[1] != self.scene.nf:
            raise ConfigError(
                f"eta has shape {eta.shape}; the drawn mechanism has {self.scene.nf} modal "
                "coordinates per sample",
                key="eta",
            )
        frames = trajectory_frames(self.scene.model, t, q, eta, speed, fps)
        self.colour_rods(colour, frames.eta)
        drawn = Frames(frames.times_s, frames.q, eta_gain * frames.eta)
        self.animate(drawn, fps=fps, play=play)
        return frames

    def show_mesh(
        self,
        name: str,
        vertices: np.ndarray,
        faces: np.ndarray,
        rgba: tuple[float, float, float, float] = WORKSPACE_RGBA,
    ) -> None:
        """Draw a (translucent) triangle mesh in world coordinates [m], e.g. the workspace."""
        geom = mg.TriangularMeshGeometry(np.asarray(vertices), np.asarray(faces))
        material = mg.MeshLambertMaterial(
            color=_hex(rgba), opacity=float(rgba[3]), transparent=rgba[3] < 1.0, depthWrite=False
        )
        self.root[name].set_object(geom, material)

    def set_camera(
        self, position_m: np.ndarray, target_m: np.ndarray | None = None
    ) -> None:
        """Put the camera at a world position [m], looking at ``target_m`` [m], z up.

        ``target_m`` defaults to the world origin.

        meshcat's orbit controls (its 0.3 viewer has no command to move their
        target) look at and orbit about the origin of its scene; so the drawn world,
        the robot with the grid and the axes at the world origin, is shifted by
        ``-target_m`` there and the camera put at ``position_m - target_m``. The
        static page replays the same transforms: it shows the same view.
        """
        position = np.array([float(v) for v in position_m])
        target = np.zeros(3) if target_m is None else np.array([float(v) for v in target_m])
        self.camera_position_m, self.camera_target_m = position, target
        shift = np.eye(4)
        shift[:3, 3] = -target
        for path in WORLD_NODES:
            self.vis[path].set_transform(shift)
        x, y, z = position - target
        # the camera lives in meshcat's y-up frame "rotated" (x, y, z)_world = (x, -z, y)_local
        self.vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])

    # ------------------------------------------------------------------ export
    def html(self, title: str = "pinflex", controls: bool = True) -> str:
        """The scene as a self-contained HTML page (opens offline in any browser).

        ``controls=False`` hides meshcat's control panel (for screenshots).
        """
        return self.recorder.static_html(title, controls)

    def write_html(self, path: str | Path, title: str = "pinflex", controls: bool = True) -> Path:
        """Write :meth:`html` to ``path`` atomically; returns the path."""
        return self.recorder.write_html(path, title, controls)

    def notebook(self, height_px: int = 480):
        """The page inline in a Jupyter cell (an ``IPython.display.HTML`` iframe, offline)."""
        from IPython.display import HTML  # meshcat depends on IPython

        page = self.html().replace("&", "&amp;").replace('"', "&quot;")
        return HTML(
            f'<div><iframe srcdoc="{page}" style="width: 100%; height: {int(height_px)}px; '
            'border: none"></iframe></div>'
        )
