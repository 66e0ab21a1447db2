r"""Closed-form kinematics of the linear Delta: the fast path and the test oracle.

Chain ``i`` has its rail at ``R u_i``; its two rods join ``H_i\pm = R u_i + s_i e_z \pm (d/2) t_i``
to ``K_i\pm = p + r u_i \pm (d/2) t_i``. Both rods of a chain are parallel, with the
chord ``c_i = p + (r - R) u_i - s_i e_z`` of length ``L``; the sliders sit above
the platform, so

    s_i = p_z + sqrt(L^2 - |p_xy + (r - R) u_i|^2).

Units: metres, seconds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pinflex._checks import real_vector
from pinflex.exceptions import SingularConfigurationError, UnreachablePoseError
from pinflex.params import SINGULAR_HEIGHT, DeltaParameters
from pinflex.rigid.geometry import as_point, three_spheres


@dataclass(frozen=True)
class DeltaKinematics:
    """Inverse and forward kinematics of one linear Delta, with their derivatives."""

    params: DeltaParameters

    @property
    def _offsets(self) -> np.ndarray:
        """(r - R) u_i, shape (3, 3): horizontal offset of each chain's rod chord."""
        g = self.params.geometry
        return (g.platform_radius - g.base_radius) * self.params.radial_units

    # ------------------------------------------------------------------ IK
    def rod_heights(self, pose: np.ndarray) -> np.ndarray:
        """Vertical extent s_i - p_z of each chain's rods [m], shape (3,).

        Raises:
            UnreachablePoseError: naming the first chain whose rods cannot reach.
        """
        pose = as_point(pose, "pose")
        length = self.params.geometry.rod_length
        horiz = pose[None, :2] + self._offsets[:, :2]
        rad = length**2 - np.sum(horiz**2, axis=1)
        for i in range(3):
            if rad[i] <= SINGULAR_HEIGHT**2:
                reach = math.sqrt(float(np.sum(horiz[i] ** 2)))
                raise UnreachablePoseError(
                    f"pose {_fmt(pose)} is outside the workspace: the rods of chain {i + 1} "
                    f"cannot reach (horizontal distance {reach:.6g} m, rod length {length:.6g} m)",
                    chain=i + 1,
                )
        return np.sqrt(rad)

    def inverse(self, pose: np.ndarray) -> np.ndarray:
        """Slider heights s [m], shape (3,), for the platform position ``pose`` [m]."""
        pose = as_point(pose, "pose")
        return pose[2] + self.rod_heights(pose)

    def chords(self, pose: np.ndarray) -> np.ndarray:
        """Unit chord directions H -> K of each chain, shape (3, 3), one per row."""
        pose = as_point(pose, "pose")
        heights = self.rod_heights(pose)
        vec = pose[None, :] + self._offsets
        vec[:, 2] = -heights
        return vec / self.params.geometry.rod_length

    def jacobian(self, pose: np.ndarray) -> np.ndarray:
        """ds/dp, shape (3, 3): slider velocities per platform velocity."""
        pose = as_point(pose, "pose")
        heights = self.rod_heights(pose)
        horiz = pose[None, :2] + self._offsets[:, :2]
        jac = np.ones((3, 3))
        jac[:, :2] = -horiz / heights[:, None]
        return jac

    def inverse_rates(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Slider positions, velocities and accelerations for a platform motion [m, m/s, m/s^2]."""
        pose = as_point(pose, "pose")
        vel = as_point(velocity, "velocity")
        acc = as_point(acceleration, "acceleration")
        s = self.inverse(pose)
        heights = s - pose[2]
        horiz = pose[None, :2] + self._offsets[:, :2]
        # h^2 = L^2 - |w|^2, w = p_xy + offset:  h hdot = -w.wdot;
        # h hddot + hdot^2 = -wdot.wdot - w.wddot
        hdot = -(horiz @ vel[:2]) / heights
        hddot = -(vel[:2] @ vel[:2] + horiz @ acc[:2] + hdot**2) / heights
        return s, vel[2] + hdot, acc[2] + hddot

    def inverse_motion(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Slider positions, velocities and accelerations along a platform motion.

        Vectorised :meth:`inverse_rates`: every argument (n, 3) [m, m/s, m/s^2], every
        result (n, 3) (samples by chains).

        Raises:
            UnreachablePoseError: a sample leaves the workspace (a rod cannot reach).
        """
        pose, vel, acc = (np.asarray(a, dtype=float).reshape(-1, 3)
                          for a in (pose, velocity, acceleration))
        g = self.params.geometry
        w = pose[:, None, :2] + self._offsets[None, :, :2]  # (n, chains, 2)
        h2 = g.rod_length**2 - np.sum(w * w, axis=2)
        if np.any(h2 <= SINGULAR_HEIGHT**2):
            k = int(np.argmax(np.any(h2 <= SINGULAR_HEIGHT**2, axis=1)))
            raise UnreachablePoseError(
                f"pose {_fmt(pose[k])} is outside the workspace: a rod cannot reach"
            )
        h = np.sqrt(h2)
        hd = -np.einsum("nij,nj->ni", w, vel[:, :2]) / h
        hdd = -(np.sum(vel[:, :2] ** 2, axis=1)[:, None]
                + np.einsum("nij,nj->ni", w, acc[:, :2]) + hd**2) / h
        return pose[:, 2:3] + h, vel[:, 2:3] + hd, acc[:, 2:3] + hdd

    # ------------------------------------------------------------------ FK
    def forward(self, sliders: np.ndarray) -> np.ndarray:
        """Platform position p [m] for slider heights ``sliders`` [m] (platform below the sliders).

        Raises:
            UnreachablePoseError: the rods cannot meet (the three spheres do not intersect).
            SingularConfigurationError: the intersection is degenerate (rods horizontal).
        """
        s = real_vector("sliders", sliders, 3, "m")
        if not np.all(np.isfinite(s)):
            raise UnreachablePoseError(f"sliders must be three finite heights, got {s.tolist()}")
        length = self.params.geometry.rod_length
        centres = -self._offsets.copy()
        centres[:, 2] = s  # |p - c_i| = L with c_i = (R - r) u_i + s_i e_z
        candidates = three_spheres(centres, length)
        if candidates is None:
            raise UnreachablePoseError(
                f"sliders {_fmt(s)} are not reachable: the rods of the three chains cannot meet "
                "at one platform position"
            )
        pose = min(candidates, key=lambda p: p[2])
        heights = s - pose[2]
        if np.min(heights) <= SINGULAR_HEIGHT:
            chain = int(np.argmin(heights)) + 1
            raise SingularConfigurationError(
                f"sliders {_fmt(s)}: the rods of chain {chain} would be horizontal or point "
                "downwards from the platform (singular configuration)"
            )
        return pose


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"
