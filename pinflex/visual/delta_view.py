"""Any robot in the viewer: equilibrium at a pose, its modes, a simulation file.

These are the steps behind ``pinflex view`` (the linear Delta, the rotary Delta
with rigid or flexible arms, a URDF robot), usable from a notebook::

        from pinflex.visual import delta_viewer, show_delta_mode

    delta = Delta()
    viewer = delta_viewer(delta)            # records; delta_viewer(delta, live=True) serves
    show_delta_mode(viewer, delta, pose=(0, 0, 0))   # first rod-bending mode, animated
    viewer.write_html("mode.html")          # self-contained, opens offline
"""

from __future__ import annotations

import logging
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from pinflex.exceptions import ConfigError
from pinflex.flexible.modal import ModalResult
from pinflex.flexible.robot import Robot, robot_of
from pinflex.results import read_simulation
from pinflex.robot_file import robot_file_from_dict
from pinflex.visual.scene import RobotScene
from pinflex.visual.viewer import ColourRange, Viewer
from pinflex.visual.workspace import MARGIN_DEG, robot_workspace

log = logging.getLogger(__name__)


PEAK_FRACTION = 0.12
"""Default drawn peak displacement of a mode, as a fraction of the longest flexible link."""

CAMERA_DIRECTION = np.array([1.0, 0.62, 0.5])
"""Default viewing direction from the robot's centre to the camera (world axes)."""

CAMERA_FOV_DEG = 75.0
"""meshcat's default camera: its vertical field of view [deg]."""

CAMERA_MARGIN = 1.0
"""Camera distance from the centre of the robot's bounding box (which it looks at), in
units of the distance at which the box's circumscribed sphere just fills the frame's
height: the robot fills most of the frame and stays in it seen from any direction."""


@dataclass(frozen=True)
class Simulation:
    """A simulated motion read from a file: the robot and its states."""

    delta: Robot  # the robot (any kind)
    t: np.ndarray  # [s], (n,)
    q: np.ndarray  # (n, nq)
    eta: np.ndarray  # [m], (n, nf)
    path: Path


def load_simulation(path: str | Path) -> Simulation:
    """Read a ``pinflex simulate`` result (NPZ) and rebuild its robot from the embedded file."""
    path = Path(path)
    data = read_simulation(path).data
    try:
        config = tomllib.loads(str(data["config_toml"][()]))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(
            f"simulation file '{path}': its robot file (config_toml) is not TOML: {exc}",
            key="config_toml",
        ) from exc
    delta = robot_of(robot_file_from_dict(config))
    t = np.asarray(data["t"], dtype=float).reshape(-1)
    q = np.asarray(data["q"], dtype=float)
    eta = np.asarray(data["eta"], dtype=float)
    nq, nf = delta.robot.nq, delta.flexible.nf
    if q.shape != (t.size, nq):
        raise ConfigError(
            f"simulation file '{path}': q has shape {q.shape}, expected ({t.size}, {nq})", key="q"
        )
    if eta.shape != (t.size, nf):
        raise ConfigError(
            f"simulation file '{path}': eta has shape {eta.shape}, expected ({t.size}, {nf})",
            key="eta",
        )
    return Simulation(delta, t, q, eta, path)


def delta_viewer(
    delta: Robot,
    live: bool = False,
    visualizer=None,
    decorations: bool = True,
    workspace: bool = False,
    margin_deg: float = MARGIN_DEG,
) -> Viewer:
    """A viewer of a robot (any kind) with its flexible links, the camera framing the robot.

    Args:
        delta: the robot.
        live: start a meshcat server (see ``viewer.url``; ``viewer.close()`` stops it).
        visualizer: an existing ``meshcat.Visualizer`` to draw into (e.g. in a notebook).
        decorations: keep meshcat's background, grid and axes.
        workspace: draw the reachable workspace as a translucent surface (a kind with a
            workspace rule: the linear and the rotary Delta).
        margin_deg: the boundary's margin from the chains' singularity [deg] (linear
            Delta: least rod angle above horizontal; rotary Delta: least angle between a
            rod and its arm).

    Raises:
        ConfigError: ``workspace`` for a robot without a workspace rule (a URDF robot).
    """
    mesh = robot_workspace(delta, margin_deg) if workspace else None
    scene = RobotScene(delta.robot, delta.flexible)
    if live and visualizer is None:
        viewer = Viewer.serve(scene, decorations=decorations)
    else:
        viewer = Viewer(scene, visualizer, decorations=decorations)
    lower, upper = scene.bounds(delta.robot.q_reference)
    centre, radius = 0.5 * (lower + upper), 0.5 * float(np.linalg.norm(upper - lower))
    distance = CAMERA_MARGIN * radius / np.sin(np.radians(CAMERA_FOV_DEG) / 2.0)
    direction = CAMERA_DIRECTION / np.linalg.norm(CAMERA_DIRECTION)
    viewer.set_camera(centre + distance * direction, centre)
    if mesh is not None:
        viewer.show_mesh("workspace", *mesh)
    return viewer


def show_equilibrium(
    viewer: Viewer,
    delta: Robot,
    pose: np.ndarray,
    colour: str | None = None,
    eta_gain: float = 1.0,
) -> ColourRange | None:
    """Draw the static equilibrium under gravity at a platform pose [m] (elastic sag included).

    ``eta_gain`` exaggerates the drawn sag (micrometres) by that factor; colours show
    the true values.
    """
    if not np.isfinite(eta_gain) or eta_gain <= 0.0:
        raise ConfigError(f"eta_gain = {eta_gain!r} must be > 0", key="eta_gain")
    eq = delta.equilibrium(np.asarray(pose, dtype=float))
    colours = viewer.colour_rods(colour, eq.eta)
    viewer.show(eq.q, eta_gain * eq.eta)
    return colours


def first_bending_mode(modes: ModalResult) -> int:
    """Index (0-based) of the lowest mode whose kinetic energy is mostly rod bending."""
    for k, shares in enumerate(modes.energy_shares):
        if sum(v for key, v in shares.items() if "bending" in key) > 0.5:
            return k
    return 0


def show_delta_mode(
    viewer: Viewer,
    delta: Robot,
    pose: ArrayLike = (0.0, 0.0, 0.0),
    index: int | None = None,
    peak_m: float | None = None,
    period_s: float = 2.0,
    colour: str | None = None,
    play: bool = True,
    modes: ModalResult | None = None,
) -> tuple[ModalResult, int]:
    """Animate a mode of a robot at a pose; returns the modal result and the mode's index.

    Args:
        viewer: where to draw.
        delta: the robot.
        pose: platform position [m].
        index: mode (0-based; ``None``: the first rod-bending mode).
        peak_m: largest drawn displacement [m] (default 12 % of the rod length).
        period_s: playback time of one cycle [s].
        colour: ``"strain"``, ``"deflection"`` or ``None``.
        play: start playing (else the page opens at the peak, frame 0).
        modes: the modal result at ``pose`` if already computed.
    """
    if modes is None:
        modes = delta.modes(np.asarray(pose, dtype=float))
    k = first_bending_mode(modes) if index is None else index
    if peak_m is None:
        lengths = [fl.body.spec.length for fl in delta.flexible.links]
        peak_m = PEAK_FRACTION * (max(lengths) if lengths else 1.0)
    viewer.show_mode(modes, k, peak_m, period_s, colour, play)
    return modes, k


def play_simulation(
    viewer: Viewer,
    sim: Simulation,
    speed: float = 1.0,
    fps: float = 30.0,
    colour: str | None = None,
    play: bool = True,
    eta_gain: float = 1.0,
) -> int:
    """Animate a simulation file's motion (1 = real time); returns the number of frames.

    ``eta_gain`` exaggerates the drawn elastic deflection by that factor.
    """
    return len(viewer.play(sim.t, sim.q, sim.eta, speed, fps, colour, play, eta_gain))
