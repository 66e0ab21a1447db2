r"""The reachable workspace of a Delta kind as a closed triangle mesh.

Linear Delta: a platform position p is reachable with margin when every chain's
closed-form inverse kinematics (:mod:`pinflex.delta.kinematics`)

    s_i = p_z + h_i,   h_i = sqrt(L^2 - |p_xy + (r - R) u_i|^2),

has its rods at least ``margin_deg`` above horizontal (``h_i >= L sin margin``)
and its slider within the stroke ``lo <= s_i <= hi``.

Rotary Delta (``spec/rotary-delta.md``): with ``e_i = p + (r - R) u_i``,
``rho = |(e_i . u_i, e_z)|`` and ``K = (|e_i|^2 + L_a^2 - L_b^2) / (2 L_a)``, chain
``i`` reaches when ``|K| < rho`` (the arm angle ``theta = -atan2(e_z, e_u) +- acos(K /
rho)``, the elbow farther from the axis), the platform lies below its elbow, and
the rod keeps at least ``margin_deg`` from lining up with its arm: ``|c . B'| >=
L_a L_b sin margin``, ``c`` the rod's chord and ``B' = dB/dtheta`` (the
singularity of the chain's Jacobian).

The boundary of the set is found along rays from a reachable centre (march,
then bisect) and stitched into a UV-sphere mesh, drawn translucent by the viewer.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from pinflex.delta.robot import Delta
from pinflex.delta.urdf import RAIL_HEIGHT
from pinflex.exceptions import ConfigError
from pinflex.params_rotary import RotaryDeltaParameters

MARGIN_DEG = 10.0
"""Default least angle of the rods above horizontal at the boundary [deg]."""

MARCH_STEPS = 64
"""Steps of the outward march along each ray (then bisection)."""

Reachable = Callable[[np.ndarray], np.ndarray]
"""A vectorised predicate: points (m, 3) [m] -> reachable (m,) bool."""


def default_stroke(delta: Delta) -> tuple[float, float]:
    """Slider travel [m]: the drawn rails, centred on the home slider height."""
    home = float(delta.kinematics.inverse(np.zeros(3))[0])
    return home - RAIL_HEIGHT / 2.0, home + RAIL_HEIGHT / 2.0


def _check_margin(margin_deg: float) -> None:
    if not np.isfinite(margin_deg) or not 0.0 <= margin_deg < 90.0:
        raise ConfigError(f"margin {margin_deg!r} deg must lie in [0, 90)", key="margin_deg")


def delta_reachable(
    delta: Delta, margin_deg: float = MARGIN_DEG, stroke: tuple[float, float] | None = None
) -> Reachable:
    """The reach predicate of a Delta (closed-form IK, vectorised)."""
    _check_margin(margin_deg)
    lo, hi = default_stroke(delta) if stroke is None else (float(stroke[0]), float(stroke[1]))
    if not lo < hi:
        raise ConfigError(f"stroke ({lo}, {hi}) m must have lower < upper", key="stroke")
    g = delta.params.geometry
    length = g.rod_length
    offsets = (g.platform_radius - g.base_radius) * delta.params.radial_units[:, :2]
    h_min = length * math.sin(math.radians(margin_deg))

    def reachable(points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        horiz = p[:, None, :2] + offsets[None, :, :]
        rad = length**2 - np.sum(horiz**2, axis=2)
        h = np.sqrt(np.clip(rad, 0.0, None))
        s = p[:, 2:3] + h
        ok = (rad > 0.0) & (h >= h_min) & (s >= lo) & (s <= hi)
        return np.all(ok, axis=1)

    return reachable


def boundary_mesh(
    reachable: Reachable,
    centre: np.ndarray,
    extent_m: float,
    n_azimuth: int = 48,
    n_polar: int = 24,
    tolerance_m: float = 1e-4,
) -> tuple[np.ndarray, np.ndarray]:
    """Vertices (n, 3) [m] and triangles (m, 3) of a reach set's boundary (star-shaped).

    Args:
        reachable: vectorised predicate of the set.
        centre: a reachable point inside [m].
        extent_m: no boundary point is farther than this from the centre [m].
        n_azimuth: rays around the vertical.
        n_polar: ray rings from pole to pole (+1).
        tolerance_m: bisection tolerance on the boundary radius [m].
    """
    centre = np.asarray(centre, dtype=float).reshape(3)
    if not reachable(centre[None, :])[0]:
        raise ConfigError(f"workspace centre {centre.tolist()} m is not reachable", key="centre")
    polar = np.linspace(0.0, np.pi, n_polar + 1)[1:-1]
    azimuth = np.linspace(0.0, 2.0 * np.pi, n_azimuth, endpoint=False)
    pp, aa = np.meshgrid(polar, azimuth, indexing="ij")
    dirs = np.stack(
        [np.sin(pp) * np.cos(aa), np.sin(pp) * np.sin(aa), np.cos(pp)], axis=-1
    ).reshape(-1, 3)
    dirs = np.vstack([[0.0, 0.0, 1.0], dirs, [0.0, 0.0, -1.0]])
    inside = np.zeros(len(dirs))
    outside = np.full(len(dirs), np.nan)
    for r in np.linspace(0.0, extent_m, MARCH_STEPS + 1)[1:]:
        open_rays = np.isnan(outside)
        if not open_rays.any():
            break
        ok = reachable(centre + r * dirs[open_rays])
        idx = np.flatnonzero(open_rays)
        inside[idx[ok]] = r
        outside[idx[~ok]] = r
    outside = np.where(np.isnan(outside), inside, outside)
    while np.max(outside - inside) > tolerance_m:
        mid = 0.5 * (inside + outside)
        ok = reachable(centre + mid[:, None] * dirs)
        inside = np.where(ok, mid, inside)
        outside = np.where(ok, outside, mid)
    vertices = centre + inside[:, None] * dirs
    faces = []
    ring = lambda j, i: 1 + j * n_azimuth + (i % n_azimuth)  # noqa: E731
    last = len(dirs) - 1
    for i in range(n_azimuth):
        faces.append((0, ring(0, i), ring(0, i + 1)))
        for j in range(n_polar - 2):
            faces.append((ring(j, i), ring(j + 1, i), ring(j + 1, i + 1)))
            faces.append((ring(j, i), ring(j + 1, i + 1), ring(j, i + 1)))
        faces.append((ring(n_polar - 2, i), last, ring(n_polar - 2, i + 1)))
    return vertices, np.array(faces, dtype=np.uint32)


def delta_workspace(
    delta: Delta,
    margin_deg: float = MARGIN_DEG,
    stroke: tuple[float, float] | None = None,
    n_azimuth: int = 48,
    n_polar: int = 24,
) -> tuple[np.ndarray, np.ndarray]:
    """Boundary mesh (vertices [m], triangles) of the Delta's reachable workspace."""
    reachable = delta_reachable(delta, margin_deg, stroke)
    lo, hi = default_stroke(delta) if stroke is None else stroke
    g = delta.params.geometry
    h0 = math.sqrt(max(g.rod_length**2 - (g.base_radius - g.platform_radius) ** 2, 0.0))
    centre = np.array([0.0, 0.0, 0.5 * (lo + hi) - h0])
    extent = (hi - lo) + 2.0 * g.rod_length
    return boundary_mesh(reachable, centre, extent, n_azimuth, n_polar)


def rotary_reachable(params: RotaryDeltaParameters, margin_deg: float = MARGIN_DEG) -> Reachable:
    """The reach predicate of a rotary Delta (module docstring; vectorised)."""
    _check_margin(margin_deg)
    g, units = params.geometry, params.radial_units
    la, lb = g.arm_length, g.rod_length
    least = la * lb * math.sin(math.radians(margin_deg))
    e_z = np.array([0.0, 0.0, 1.0])

    def reachable(points: np.ndarray) -> np.ndarray:
        p = np.atleast_2d(points)
        ok = np.ones(len(p), dtype=bool)
        for u in units:
            e = p + (g.platform_radius - g.base_radius) * u
            eu, ez = e @ u, e[:, 2]
            rho = np.hypot(eu, ez)
            k = (np.sum(e * e, axis=1) + la**2 - lb**2) / (2.0 * la)
            inside = np.abs(k) < rho
            half = np.arccos(np.clip(k / np.where(rho > 0.0, rho, 1.0), -1.0, 1.0))
            roots = -np.arctan2(ez, eu)[:, None] + np.stack([half, -half], axis=1)
            far = np.argmax(np.abs(g.base_radius + la * np.cos(roots)), axis=1)
            theta = roots[np.arange(len(p)), far]
            elbow = (g.base_radius + la * np.cos(theta))[:, None] * u - (
                la * np.sin(theta))[:, None] * e_z
            chord = p + g.platform_radius * u - elbow
            tangent = -la * (np.sin(theta)[:, None] * u + np.cos(theta)[:, None] * e_z)
            ok &= inside & (p[:, 2] < elbow[:, 2]) & (
                np.abs(np.sum(chord * tangent, axis=1)) >= least)
        return ok

    return reachable


def robot_workspace(
    robot: object, margin_deg: float = MARGIN_DEG, n_azimuth: int = 48, n_polar: int = 24
) -> tuple[np.ndarray, np.ndarray]:
    """Boundary mesh (vertices [m], triangles) of a robot kind's reachable workspace.

    The linear Delta: :func:`delta_workspace`. The rotary Delta: :func:`rotary_reachable`
    from its home pose, out to ``L_a + L_b``.

    Raises:
        ConfigError: a robot without a workspace rule of its own (a ``[robot] urdf`` one).
    """
    if isinstance(robot, Delta):
        return delta_workspace(robot, margin_deg, n_azimuth=n_azimuth, n_polar=n_polar)
    params = getattr(robot, "params", None)
    if isinstance(params, RotaryDeltaParameters):
        g = params.geometry
        return boundary_mesh(rotary_reachable(params, margin_deg), params.home_pose,
                             g.arm_length + g.rod_length, n_azimuth, n_polar)
    raise ConfigError(
        "the workspace surface is drawn for the robot kinds with a workspace rule (linear "
        "and rotary Delta); a [robot] urdf robot has none", key="workspace",
    )  # fmt: skip
