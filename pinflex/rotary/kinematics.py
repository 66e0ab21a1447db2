r"""Closed-form kinematics of the rotary Delta (``spec/rotary-delta.md``).

Chain ``i``: motor axis through ``A_i = R u_i`` along ``w_i = e_z x u_i``; the arm
angle ``theta_i`` puts the elbow at ``B_i = A_i + L_a (cos theta_i u_i - sin theta_i e_z)``.
Both rods of a parallelogram are parallel, with the chord
``c_i = p + r u_i - B_i`` of length ``L_b``. With ``e_i = p + (r - R) u_i``,
``|e_i|^2 - 2 L_a (e_u cos theta - e_z sin theta) + L_a^2 = L_b^2``, so

    rho cos(theta + delta) = K,   rho = |(e_u, e_z)|,  delta = atan2(e_z, e_u),
    K = (|e_i|^2 + L_a^2 - L_b^2) / (2 L_a),

two roots ``theta = -delta +- acos(K / rho)``; the one whose elbow lies farther
from the z axis (larger ``|R + L_a cos theta|``) is taken. The forward
kinematics intersects the three spheres of radius ``L_b`` about ``B_i - r u_i``
and keeps the lower point. Units: metres and radians.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from pinflex.exceptions import SingularConfigurationError, UnreachablePoseError
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rigid.geometry import as_point, three_spheres

SINGULAR_MARGIN = 1e-9
"""Smallest |sin| of the angle between arm and rod accepted (else the chain is singular)."""

E_Z = np.array([0.0, 0.0, 1.0])


def _out_of_reach(pose: np.ndarray, chain: int, e_squared: float, la: float,
                  lb: float) -> UnreachablePoseError:
    """The error for chain ``chain`` (0-based) whose arm and rods cannot reach ``pose``."""
    return UnreachablePoseError(
        f"pose {_fmt(pose)} is outside the workspace: the arm and rods of chain "
        f"{chain + 1} cannot reach (its platform joints lie {math.sqrt(e_squared):.6g} m "
        f"from its motor axis' centre, arm {la:.6g} m, rods {lb:.6g} m)",
        chain=chain + 1,
    )


@dataclass(frozen=True)
class RotaryDeltaKinematics:
    """Inverse and forward kinematics of one rotary Delta."""

    params: RotaryDeltaParameters

    def elbows(self, arms: np.ndarray) -> np.ndarray:
        """Elbow centres B_i [m], shape (3, 3), for arm angles [rad]."""
        g, u = self.params.geometry, self.params.radial_units
        th = np.asarray(arms, dtype=float).reshape(3)
        return (g.base_radius + g.arm_length * np.cos(th))[:, None] * u - (
            g.arm_length * np.sin(th)
        )[:, None] * E_Z

    # ------------------------------------------------------------------ IK
    def inverse(self, pose: np.ndarray) -> np.ndarray:
        """Arm angles theta [rad], shape (3,), for the platform position ``pose`` [m].

        Raises:
            UnreachablePoseError: naming the first chain whose arm and rods cannot reach.
        """
        pose = as_point(pose, "pose")
        g, u = self.params.geometry, self.params.radial_units
        la, lb = g.arm_length, g.rod_length
        out = np.empty(3)
        for i in range(3):
            e = pose + (g.platform_radius - g.base_radius) * u[i]
            e_u, e_z = float(e @ u[i]), float(e[2])
            rho = math.hypot(e_u, e_z)
            k = (float(e @ e) + la**2 - lb**2) / (2.0 * la)
            if rho <= 0.0 or abs(k) > rho * (1.0 - SINGULAR_MARGIN):
                raise _out_of_reach(pose, i, float(e @ e), la, lb)
            delta, half = math.atan2(e_z, e_u), math.acos(k / rho)
            roots = (-delta + half, -delta - half)
            theta = max(roots, key=lambda t: abs(g.base_radius + la * math.cos(t)))
            out[i] = math.remainder(theta, 2.0 * math.pi)
        return out

    def inverse_path(self, poses: np.ndarray) -> np.ndarray:
        """Arm angles [rad], shape (n, 3), for platform positions ``poses`` (n, 3) [m].

        Vectorised :meth:`inverse` (the same closed form, all samples at once: a
        trajectory's references without a Python loop; equal to it to round-off).

        Raises:
            UnreachablePoseError: a non-finite sample, or naming the first sample and chain
                whose arm and rods cannot reach.
        """
        poses = np.asarray(poses, dtype=float).reshape(-1, 3)
        if not np.isfinite(poses).all():
            bad = int(np.argmin(np.isfinite(poses).all(axis=1)))
            as_point(poses[bad], "pose")  # raises, naming the sample
        g, u = self.params.geometry, self.params.radial_units
        la, lb = g.arm_length, g.rod_length
        e = poses[:, None, :] + (g.platform_radius - g.base_radius) * u  # (n, 3, 3)
        e_u, e_z = np.einsum("nik,ik->ni", e, u), e[..., 2]
        rho = np.hypot(e_u, e_z)
        k = (np.einsum("nik,nik->ni", e, e) + (la**2 - lb**2)) / (2.0 * la)
        out_of_reach = np.abs(k) > rho * (1.0 - SINGULAR_MARGIN)
        out_of_reach |= rho <= 0.0
        if out_of_reach.any():
            n, i = (int(j) for j in np.argwhere(out_of_reach)[0])
            raise _out_of_reach(poses[n], i, float(e[n, i] @ e[n, i]), la, lb)
        delta, half = np.arctan2(e_z, e_u), np.arccos(k / rho)
        roots = np.stack((half - delta, -delta - half))  # (2, n, 3)
        reach = np.abs(g.base_radius + la * np.cos(roots))
        theta = np.where(reach[0] >= reach[1], roots[0], roots[1])  # in [-2 pi, 2 pi]
        # theta -/+ 2 pi is exact there (Sterbenz): math.remainder(theta, 2 pi) to the bit
        wrap = np.abs(theta) > math.pi
        theta[wrap] -= np.copysign(2.0 * math.pi, theta[wrap])
        return theta

    def chords(self, pose: np.ndarray, arms: np.ndarray | None = None) -> np.ndarray:
        """Unit rod directions B_i -> P_i, shape (3, 3), one per row."""
        pose = as_point(pose, "pose")
        arms = self.inverse(pose) if arms is None else arms
        p = self.params
        vec = pose[None, :] + p.geometry.platform_radius * p.radial_units - self.elbows(arms)
        return vec / p.geometry.rod_length

    def jacobian(self, pose: np.ndarray) -> np.ndarray:
        """D theta / d p, shape (3, 3) [rad/m].

        Differentiating ``|c_i|^2 = L_b^2`` with ``c_i = p + r u_i - B_i(theta_i)``:
        ``c_i . dp = c_i . (dB_i/dtheta_i) dtheta_i``.

        Raises:
            SingularConfigurationError: a rod is aligned with its arm's tangent.
        """
        pose = as_point(pose, "pose")
        arms = self.inverse(pose)
        chords = self.chords(pose, arms)
        g, u = self.params.geometry, self.params.radial_units
        tangent = -g.arm_length * (np.sin(arms)[:, None] * u + np.cos(arms)[:, None] * E_Z)
        den = np.sum(chords * tangent, axis=1)
        if np.min(np.abs(den)) <= SINGULAR_MARGIN * g.arm_length:
            raise SingularConfigurationError(
                f"pose {_fmt(pose)}: chain {int(np.argmin(np.abs(den))) + 1} is singular"
            )
        return chords / den[:, None]

    def inverse_motion(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Arm angles, rates and accelerations along a platform motion.

        Each argument (n, 3) [m, m/s, m/s^2], each result (n, 3) [rad, rad/s, rad/s^2].
        From ``|c|^2 = L_b^2`` with ``c = p + r u - B(theta)``, ``B' = dB/dtheta``,
        ``B'' = -(B - A)``: ``theta' = c.p' / c.B'`` and
        ``theta'' = (|p' - B' theta'|^2 + c.p'' - c.B'' theta'^2) / c.B'``.

        Raises:
            UnreachablePoseError: a sample leaves the workspace.
            SingularConfigurationError: a chain is singular (a rod along its arm's tangent).
        """
        pose, vel, acc = (np.asarray(a, dtype=float).reshape(-1, 3)
                          for a in (pose, velocity, acceleration))
        g, u = self.params.geometry, self.params.radial_units
        arms = self.inverse_path(pose)  # (n, 3)
        c, s = np.cos(arms)[..., None], np.sin(arms)[..., None]
        arm = g.arm_length * (c * u[None] - s * E_Z)  # B - A, (n, 3, 3)
        tangent = -g.arm_length * (s * u[None] + c * E_Z)  # B'
        chord = pose[:, None, :] + g.platform_radius * u[None] - (g.base_radius * u[None] + arm)
        den = np.einsum("nik,nik->ni", chord, tangent)
        if np.min(np.abs(den)) <= SINGULAR_MARGIN * g.arm_length:
            raise SingularConfigurationError("the motion passes a singular configuration")
        rate = np.einsum("nik,nk->ni", chord, vel) / den
        rel = vel[:, None, :] - tangent * rate[..., None]
        accel = (np.einsum("nik,nik->ni", rel, rel) + np.einsum("nik,nk->ni", chord, acc)
                 + np.einsum("nik,nik->ni", chord, arm) * rate**2) / den
        return arms, rate, accel

    # ------------------------------------------------------------------ FK
    def forward(self, arms: np.ndarray) -> np.ndarray:
        """Platform position p [m] for arm angles [rad] (the platform below the elbows).

        Raises:
            UnreachablePoseError: the rods of the three chains cannot meet.
        """
        th = np.asarray(arms, dtype=float).reshape(-1)
        if th.shape != (3,) or not np.all(np.isfinite(th)):
            raise UnreachablePoseError(f"arms must be three finite angles [rad], got {arms!r}")
        p = self.params
        centres = self.elbows(th) - p.geometry.platform_radius * p.radial_units
        candidates = three_spheres(centres, p.geometry.rod_length)
        if candidates is None:
            raise UnreachablePoseError(
                f"arm angles {_fmt(th)} rad are not reachable: the rods of the three chains "
                "cannot meet at one platform position"
            )
        pose = min(candidates, key=lambda q: q[2])
        if float(pose[2]) >= float(np.min(centres[:, 2])):
            raise SingularConfigurationError(
                f"arm angles {_fmt(th)} rad: the platform would not lie below the elbows"
            )
        return pose


def _fmt(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in v) + ")"
