"""meshcat visualization: the robot, its motion and its mode shapes with the rods bending.

Importing this package imports meshcat; the rest of pinflex does not.

- :class:`RobotScene`: the drawable geometry of any pinflex URDF (primitive
  visuals, flexible links as deformable rods, joint spheres).
- :class:`Viewer`: draws a scene at (q, eta), animates mode shapes and
  simulations (meshcat animations with a time slider), and exports a
  self-contained offline HTML page.
- :func:`delta_viewer`, :func:`show_equilibrium`, :func:`show_delta_mode`,
  :func:`play_simulation`, :func:`load_simulation`: the views of any robot
  (the linear and rotary Delta, a URDF robot), as used by ``pinflex view``.
- :func:`robot_workspace`: the reachable workspace surface of a robot kind.
- :func:`screenshot`: a PNG of an exported page from headless Chromium.
"""

from pinflex.visual.animation import Frames, mode_amplitude, mode_frames, trajectory_frames
from pinflex.visual.browser import screenshot
from pinflex.visual.delta_view import (
    Simulation,
    delta_viewer,
    first_bending_mode,
    load_simulation,
    play_simulation,
    show_delta_mode,
    show_equilibrium,
)
from pinflex.visual.flexible import RodDrawing, colour_scale
from pinflex.visual.recorder import SceneRecorder
from pinflex.visual.scene import RobotScene
from pinflex.visual.viewer import COLOUR_FIELDS, ColourRange, Viewer
from pinflex.visual.workspace import (
    boundary_mesh,
    delta_reachable,
    delta_workspace,
    robot_workspace,
    rotary_reachable,
)

__all__ = [
    "COLOUR_FIELDS",
    "ColourRange",
    "Frames",
    "RobotScene",
    "RodDrawing",
    "SceneRecorder",
    "Simulation",
    "Viewer",
    "boundary_mesh",
    "colour_scale",
    "delta_reachable",
    "delta_viewer",
    "delta_workspace",
    "first_bending_mode",
    "load_simulation",
    "mode_amplitude",
    "mode_frames",
    "play_simulation",
    "robot_workspace",
    "rotary_reachable",
    "screenshot",
    "show_delta_mode",
    "show_equilibrium",
    "trajectory_frames",
]
