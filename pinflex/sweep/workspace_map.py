r"""Workspace maps: natural frequencies on a grid of platform positions.

The grid is Cartesian over a box ``bounds`` [m]; by default the box of the
reachable workspace with rods at least ``margin`` high: chain ``i`` reaches
``p`` when ``|p_xy - (R - r) u_i| < L``, so the horizontal section is the
intersection of three discs of radius ``sqrt(L^2 - margin^2)``, whose bounding
box has its extremes at disc extremes or at pairwise circle intersections. The
rails have no length limit, so the workspace (and the robot's configuration up
to a vertical translation) does not depend on ``z``: the default ``z`` range
is :data:`DEFAULT_Z_RANGE`.

:func:`reachable_grid` keeps the points of a grid that a robot of any kind reaches
by its own kinematics (the linear Delta with its rods ``margin`` high, any other kind
with a clearance ``margin``), over :func:`working_box` by default: what ``pinflex
shape`` designs its shaper over.

Grid point ``(i, j, k)`` has id ``(i ny + j) nz + k``. Every point gets a row
(see :mod:`pinflex.sweep.modes`), unreachable ones included, with ``i, j, k``
and ``x, y, z`` [m].
"""

from __future__ import annotations

import itertools
import json
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from pinflex._checks import non_negative
from pinflex._display import short_repr, span
from pinflex.exceptions import ConfigError
from pinflex.flexible.reach import reachable
from pinflex.flexible.robot import robot_of
from pinflex.params import DeltaParameters
from pinflex.plotting import new_figure, save_figure
from pinflex.robot_file import RobotFile
from pinflex.sweep.defaults import DEFAULT_MARGIN, VOLUME_FRACTION
from pinflex.sweep.engine import RunOptions, SweepResult, Task, check_task_count, run_sweep
from pinflex.sweep.modes import ModesEvaluator

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from pinflex.flexible.robot import Robot

DEFAULT_Z_RANGE = (-0.05, 0.05)
"""Default platform height range [m] about the home pose (the rails have no length limit)."""


@dataclass(frozen=True, eq=False)
class Grid:
    """A Cartesian grid of platform positions.

    Attributes:
        shape: points along x, y, z.
        bounds: (3, 2) lower and upper bound per axis [m].
    """

    shape: tuple[int, int, int]
    bounds: np.ndarray

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Coordinates along x, y, z [m]; a single point sits at the middle of its range."""
        x, y, z = (
            np.linspace(lo, hi, n) if n > 1 else np.array([0.5 * (lo + hi)])
            for n, (lo, hi) in zip(self.shape, self.bounds, strict=True)
        )
        return x, y, z

    @property
    def size(self) -> int:
        """Number of grid points."""
        return math.prod(self.shape)

    def points(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices ``(n, 3)`` and positions ``(n, 3)`` [m] of every point, in id order."""
        index = np.array(list(itertools.product(*(range(n) for n in self.shape))), dtype=int)
        ax, ay, az = self.axes
        pos = np.stack([ax[index[:, 0]], ay[index[:, 1]], az[index[:, 2]]], axis=1)
        return index, pos


def workspace_box(params: DeltaParameters, margin: float = DEFAULT_MARGIN,
                  z_range: tuple[float, float] = DEFAULT_Z_RANGE) -> np.ndarray:
    """Bounds (3, 2) [m] of the workspace where every chain's rods stand ``margin`` [m] high.

    Raises:
        ConfigError: no position keeps the rods that high.
    """
    g = params.geometry
    if not (math.isfinite(margin) and 0.0 <= margin < g.rod_length):
        raise ConfigError(f"margin = {margin!r}: must lie in [0, rod length {g.rod_length}) m",
                          key="margin")
    rho = math.sqrt(g.rod_length**2 - margin**2)
    centres = (g.base_radius - g.platform_radius) * params.radial_units[:, :2]
    directions = np.array([[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]])
    candidates = [c + rho * d for c in centres for d in directions]
    for a, b in itertools.combinations(centres, 2):
        candidates.extend(_circle_intersections(a, b, rho))
    tol = 1e-12 * rho
    inside = [p for p in candidates
              if np.all(np.linalg.norm(p[None, :] - centres, axis=1) <= rho + tol)]
    if not inside:
        raise ConfigError(f"margin = {margin!r}: no platform position keeps every chain's rods "
                          "that high", key="margin")
    pts = np.array(inside)
    return np.array([[pts[:, 0].min(), pts[:, 0].max()], [pts[:, 1].min(), pts[:, 1].max()],
                     [float(z_range[0]), float(z_range[1])]])


def kind_box(params: RobotFile, margin: float = DEFAULT_MARGIN) -> np.ndarray:
    """The default grid box (3, 2) [m] of a robot kind.

    The linear Delta: :func:`workspace_box`. The rotary Delta: its home pose
    ``(0, 0, -L_b)`` +- ``L_a / 2`` along x, y and z (the spec's check poses lie
    inside; points outside the workspace are recorded as unreachable). A ``[robot]
    urdf`` robot has no box of its own.

    Raises:
        ConfigError: a URDF robot (give the bounds).
    """
    if params.kind == "linear_delta":
        return workspace_box(params, margin)  # type: ignore[arg-type]
    if params.kind == "rotary_delta":
        half = 0.5 * params.geometry.arm_length  # type: ignore[union-attr]
        home = params.home_pose  # type: ignore[union-attr]
        return np.column_stack([home - half, home + half])
    raise ConfigError(
        "a [robot] urdf robot has no default workspace box: give the grid's bounds "
        "(--bounds XMIN XMAX YMIN YMAX ZMIN ZMAX)", key="bounds",
    )  # fmt: skip


def working_box(params: RobotFile, margin: float = DEFAULT_MARGIN) -> np.ndarray:
    """The default box (3, 2) [m] of a robot's working grid (:func:`reachable_grid`).

    The linear Delta: the central :data:`VOLUME_FRACTION` of :func:`workspace_box` in x
    and y (a printer prints well inside its kinematic reach, whose box corners are the
    rods' singular edge), z over :data:`DEFAULT_Z_RANGE`. Any other kind:
    :func:`kind_box` (the rotary Delta: its home pose +- ``L_a / 2``).

    Raises:
        ConfigError: a URDF robot (give the bounds), or a margin out of range.
    """
    if params.kind != "linear_delta":
        return kind_box(params, margin)
    box = workspace_box(params, margin)  # type: ignore[arg-type]
    mid, half = box.mean(axis=1), 0.5 * (box[:, 1] - box[:, 0])
    half[:2] *= VOLUME_FRACTION
    return np.stack([mid - half, mid + half], axis=1)


def reachable_mask(params: RobotFile, poses: np.ndarray, margin: float = DEFAULT_MARGIN,
                   robot: Robot | None = None) -> np.ndarray:
    """Which positions ``poses`` (n, 3) [m] a robot reaches with ``margin`` [m]: a mask (n,).

    Reach is the robot's own kinematics (its ``actuator_motion``, in batches:
    :func:`pinflex.flexible.reach.reachable`). The margin is kind-specific:

    * the linear Delta: every chain's rods stand at least ``margin`` high (slider
      height minus platform height), as :func:`workspace_box`;
    * any other kind: a clearance, the six positions ``margin`` away along +-x,
      +-y and +-z are reachable too (0: the position alone).

    Args:
        params: the robot file (its kind picks the rule).
        poses: end-effector positions [m].
        margin: rod height (linear Delta) or clearance (any other kind) [m], >= 0.
        robot: the robot of ``params`` when already built (else built here).

    Raises:
        ConfigError: a margin that is negative or not finite.
    """
    non_negative("margin", margin)
    pts = np.asarray(poses, dtype=float).reshape(-1, 3)
    robot = robot_of(params) if robot is None else robot
    keep = reachable(robot, pts)
    if params.kind == "linear_delta":
        sliders = robot.actuator_motion(pts[keep], np.zeros_like(pts[keep]),
                                        np.zeros_like(pts[keep]))[0]
        keep[keep] = np.min(sliders - pts[keep, 2:3], axis=1) >= margin
        return keep
    if margin > 0.0 and keep.any():
        steps = margin * np.concatenate([np.eye(3), -np.eye(3)])
        around = reachable(robot, (pts[keep, None, :] + steps[None]).reshape(-1, 3))
        keep[keep] = around.reshape(-1, 6).all(axis=1)
    return keep


def reachable_grid(params: RobotFile, shape: tuple[int, int, int],
                   bounds: np.ndarray | None = None, margin: float = DEFAULT_MARGIN,
                   robot: Robot | None = None) -> np.ndarray:
    """The positions (m, 3) [m] of a grid that the robot reaches with ``margin``, in id order.

    Any robot kind: the grid (:func:`make_grid`) over ``bounds`` (default
    :func:`working_box`), kept where :func:`reachable_mask` says so.

    Args:
        params: the robot file.
        shape: grid points along x, y, z.
        bounds: (3, 2) lower and upper bound per axis [m] (needed for a URDF robot).
        margin: rod height (linear Delta) or clearance (any other kind) [m], >= 0.
        robot: the robot of ``params`` when already built (else built here).

    Raises:
        ConfigError: a bad grid, bounds or margin; no bounds for a URDF robot; no grid
            position is reachable with the margin.
    """
    box = working_box(params, margin) if bounds is None else bounds
    grid = make_grid(params, shape, box, margin)
    pts = grid.points()[1]
    keep = reachable_mask(params, pts, margin, robot)
    if not keep.any():
        rule = "rods" if params.kind == "linear_delta" else "clearance"
        raise ConfigError(
            f"grid = {list(grid.shape)!r} over bounds {np.round(grid.bounds, 6).tolist()!r} m: "
            f"no point is reachable with the {rule} margin = {margin!r} m (widen or move the "
            "bounds, or lower the margin)", key="bounds",
        )  # fmt: skip
    return pts[keep]


def _circle_intersections(a: np.ndarray, b: np.ndarray, rho: float) -> list[np.ndarray]:
    """Intersections of two circles of radius ``rho`` centred at ``a`` and ``b``."""
    d = float(np.linalg.norm(b - a))
    if d == 0.0 or d > 2.0 * rho:
        return []
    mid = 0.5 * (a + b)
    h = math.sqrt(max(rho**2 - 0.25 * d * d, 0.0))
    n = np.array([-(b - a)[1], (b - a)[0]]) / d
    return [mid + h * n, mid - h * n]


def make_grid(params: RobotFile, shape: tuple[int, int, int],
              bounds: np.ndarray | None = None, margin: float = DEFAULT_MARGIN) -> Grid:
    """A grid of ``shape`` points over ``bounds`` (3, 2) [m] (default: :func:`kind_box`).

    Raises:
        ConfigError: a count is not a whole number >= 1, or a bound is not finite and
            ordered (lower < upper, or equal for a single point).
    """
    shape_t = tuple(shape)
    if len(shape_t) != 3 or any(isinstance(n, bool) or not isinstance(n, (int, np.integer))
                                or n < 1 for n in shape_t):
        raise ConfigError(f"grid = {list(shape_t)!r}: must be three whole numbers >= 1 "
                          "(points along x, y, z)", key="grid")
    check_task_count(math.prod(int(n) for n in shape_t),
                     "grid points", f"grid = {[int(n) for n in shape_t]!r}")
    box = kind_box(params, margin) if bounds is None else np.asarray(bounds, dtype=float)
    if box.shape != (3, 2) or not np.all(np.isfinite(box)):
        raise ConfigError(f"bounds = {np.asarray(bounds).tolist()!r}: must be three finite "
                          "(lower, upper) pairs [m] for x, y, z", key="bounds")
    for axis, n, (lo, hi) in zip("xyz", shape_t, box, strict=True):
        if not (lo < hi or (n == 1 and lo == hi)):
            raise ConfigError(f"bounds for {axis} = ({lo:g}, {hi:g}): the lower bound must be "
                              "below the upper one", key="bounds")
    return Grid((int(shape_t[0]), int(shape_t[1]), int(shape_t[2])), box)


def map_tasks(params: RobotFile, grid: Grid) -> list[Task]:
    """One sweep task per grid point, id ``(i ny + j) nz + k``."""
    robot = params.to_toml()
    index, pos = grid.points()
    return [
        Task(n, robot, (float(x), float(y), float(z)),
             (("i", int(i)), ("j", int(j)), ("k", int(k)),
              ("x", float(x)), ("y", float(y)), ("z", float(z))))
        for n, ((i, j, k), (x, y, z)) in enumerate(zip(index, pos, strict=True))
    ]


@dataclass(frozen=True, eq=False)
class MapResult:
    """A finished workspace map: its grid and its sweep result (``result.table``)."""

    grid: Grid
    result: SweepResult

    def frequencies(self, mode: int = 1) -> np.ndarray:
        """Frequency of ``mode`` over the grid [Hz], shape ``grid.shape``, NaN where none."""
        column = self.result.table[f"f{mode}"].to_numpy(zero_copy_only=False)
        return column.reshape(self.grid.shape)

    def minimum(self, mode: int = 1) -> tuple[np.ndarray, float, str]:
        """Pose [m], frequency [Hz] and mode-1 label of the lowest ``mode`` frequency."""
        f = self.result.table[f"f{mode}"].to_numpy(zero_copy_only=False)
        if np.all(np.isnan(f)):
            raise ConfigError("no grid point of the map is reachable: widen the bounds")
        n = int(np.nanargmin(f))
        table = self.result.table
        pose = np.array([table[c][n].as_py() for c in "xyz"])
        return pose, float(f[n]), table["label1"][n].as_py()

    def __repr__(self) -> str:
        f1 = self.result.table["f1"].to_numpy(zero_copy_only=False)
        reachable = int(np.sum(np.isfinite(f1)))
        return short_repr("MapResult", grid="x".join(map(str, self.grid.shape)),
                          reachable=reachable,
                          f1=span(f1[np.isfinite(f1)], "Hz"), path=str(self.result.path))

    def _repr_html_(self) -> str:
        return self.result._repr_html_()


def workspace_map(
    params: RobotFile,
    grid: Grid,
    evaluator: ModesEvaluator | None = None,
    options: RunOptions | None = None,
) -> MapResult:
    """Natural frequencies at every grid point (see :func:`pinflex.sweep.engine.run_sweep`).

    Args:
        params: the robot.
        grid: the grid (:func:`make_grid`).
        evaluator: what each point computes (default: ``ModesEvaluator()``: six
            mechanical modes; :class:`~pinflex.sweep.modes.ModesEvaluator`).
        options: output, executor, workers, chunks, progress
            (:class:`~pinflex.sweep.engine.RunOptions`).
    """
    evaluator = evaluator if evaluator is not None else ModesEvaluator()
    metadata = {
        "pinflex.kind": "workspace_map",
        "pinflex.grid": json.dumps(list(grid.shape)),
        "pinflex.bounds": json.dumps(grid.bounds.tolist()),
        "pinflex.robot": params.to_toml(),
    }
    result = run_sweep(map_tasks(params, grid), evaluator, options, metadata)
    return MapResult(grid, result)


def map_figure(result: MapResult, mode: int = 1) -> Figure:
    """Slices of one frequency over x, y at a few z, the lowest point marked.

    Draws the first, middle and last z (the minimum's slice instead of the
    middle one when it is elsewhere); unreachable points are left blank.
    """
    f = result.frequencies(mode)
    pose, f_min, label = result.minimum(mode)
    ax_x, ax_y, ax_z = result.grid.axes
    k_min = int(np.argmin(np.abs(ax_z - pose[2])))
    slices = sorted({0, len(ax_z) // 2, len(ax_z) - 1})
    if k_min not in slices:
        slices[1] = k_min
    fig = new_figure(4.2 * len(slices) + 1.2, 4.4)
    axes = np.atleast_1d(fig.subplots(1, len(slices), squeeze=False)[0])
    vmin, vmax = np.nanmin(f), np.nanmax(f)
    for ax, k in zip(axes, slices, strict=True):
        data = np.ma.masked_invalid(f[:, :, k].T)
        mesh = ax.pcolormesh(ax_x * 1e3, ax_y * 1e3, data, shading="nearest", vmin=vmin,
                             vmax=vmax, cmap="viridis")
        ax.set_aspect("equal")
        ax.set_xlabel("x [mm]")
        ax.set_title(f"z = {ax_z[k] * 1e3:.1f} mm")
        if k == k_min:
            ax.plot(pose[0] * 1e3, pose[1] * 1e3, marker="*", color="red", markersize=14,
                    markeredgecolor="white")
            ax.annotate(f"min {f_min:.1f} Hz", (pose[0] * 1e3, pose[1] * 1e3),
                        textcoords="offset points", xytext=(6, 6), color="red", fontsize=9)
    axes[0].set_ylabel("y [mm]")
    fig.colorbar(mesh, ax=list(axes), label=f"f{mode} [Hz]")
    fig.suptitle(f"f{mode} over the workspace; lowest {f_min:.2f} Hz at "
                 f"({pose[0] * 1e3:.1f}, {pose[1] * 1e3:.1f}, {pose[2] * 1e3:.1f}) mm: {label}",
                 fontsize=9)
    return fig


def save_map_figure(result: MapResult, path: str | Path, mode: int = 1) -> Path:
    """Write :func:`map_figure` as a PNG atomically; returns the path."""
    return save_figure(map_figure(result, mode), path)


__all__ = [
    "DEFAULT_MARGIN",
    "DEFAULT_Z_RANGE",
    "Grid",
    "MapResult",
    "VOLUME_FRACTION",
    "make_grid",
    "map_tasks",
    "map_figure",
    "reachable_grid",
    "reachable_mask",
    "save_map_figure",
    "working_box",
    "workspace_box",
    "workspace_map",
]
