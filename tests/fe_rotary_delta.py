r"""Independent finite-element model of the rotary (Clavel) Delta, mechanism and servo loops.

A validation oracle for pinflex's modal analysis of the robot fixed in
``docs/spec/rotary-delta.md``, and (:class:`CoupledFE`, :func:`lumped_response`)
for its coupled system: the mechanism with the spec's drives and cascade
controllers, hand-assembled. It imports nothing from pinflex: the
parameters (:class:`RotaryDeltaSpec`), the closed-form kinematics, the statics
and the finite-element model are all written here with numpy/scipy.

Model: linear undamped vibration about the static equilibrium at the platform
pose ``p`` under gravity; the motors are free (a constant holding torque on
each rotor, no stiffness), so the mechanism plus rotors has 3 (near-)rigid-body
modes, which are left out (``|f| < 1 Hz``).

Coordinates
    arm (hub) angles ``theta_i`` (3), motor angles ``th_m_i`` (3), platform
    translation ``dp`` and small rotation vector ``dphi`` (6), the flexible
    arms' FE DOFs (on request), the rods' free FE DOFs. With axially rigid rods
    the six platform coordinates are eliminated by the six linearised chord
    constraints ``e1 . (dx_K - dx_H) = 0`` (master-slave, platform as slave).

Bodies and drives
    * Rigid arm ``i``: one body turning about its motor axis (through ``A_i``,
      direction ``w_i = -t_i``), inertia about that axis
      ``J_h + m_a L_a^2 / 3 + m_e L_a^2`` (hub + slender tube + yoke point mass
      at ``B_i``). Only that inertia enters: the arm has one DOF.
    * Flexible arm ``i``: ``J_h`` on the hub angle; the tube is a clamped-free
      Euler-Bernoulli beam from ``A_i`` to ``B_i`` (absolute nodal DOFs in the
      arm frame ``e1 = e_a`` (A -> B), ``e2 = t_i``, ``e3 = e1 x e2 = de_a/dtheta``;
      per node ``v, w, v', w'``), consistent translational mass (no rotary
      inertia), axially rigid (every axial DOF is zero: the clamp ``A_i`` lies
      on the motor axis), torsionally rigid (no twist). Clamp: ``v = w = v' = 0``
      and ``w' = theta_i``. The yoke (point mass ``m_e`` at the tip node, its
      two ball-joint centres at offsets ``c = +-(d/2) t_i``) moves rigidly
      with the tip: ``dx_J = dx_tip + psi x c``, tip rotation vector
      ``psi = v'_L e3 - w'_L e2``.
    * Platform: rigid, mass ``m_p``, inertia from the spec (all-zero = thin
      disc ``Ixx = Iyy = m r^2/4``, ``Izz = m r^2/2``), centre of mass at ``p``.
    * Drive ``i``: rotor inertia ``J_m``; gearbox spring
      ``1/2 k_g (n th_m - theta_i)^2``.

Rods
    ``n_elements`` straight 3D Euler-Bernoulli elements per rod in the frame of
    the chord H -> K (``e1`` along it, ``e2`` = ``t_i`` made normal to ``e1``,
    ``e3 = e1 x e2``); node DOFs ``(u, v, w, v', w')``. Torsion dropped (the
    spin about the chord carries no energy), consistent mass (Hermite
    transverse, linear axial), no rotary inertia. Ball joints at both ends:
    end translations slaved to the elbow joint point ``B_i+-`` and to the
    platform point ``p + dphi x a``; **both end slopes free** (pinned-pinned).
    Axial: ``"elastic"``: ``EA / h`` per element; ``"rigid"``: inextensible
    elements, every interior axial translation equal to the top end's, plus the
    chord constraint.

Second variation of the potential (gravity + gear springs + elastic) on the
constraint manifold, every term (``include_gravity=False`` drops all but the
elastic and gear terms). With ``q`` the coordinates and ``x(q)`` the points
that loads and constraints see, the stiffness is
``J^T (d^2 V / dx^2) J + sum (dV/dx) . d^2x/dq^2``:

1.  Rods: ``EI int (v''^2 + w''^2)`` and the geometric stiffness
    ``int T(s) (v'^2 + w'^2)`` (the exact second variation of the length; for
    inextensible elements ``T`` is the constraint's multiplier), ``T`` the
    static tension varying linearly by the rod's own weight:
    ``T_H - T_K = m_r g . e1``, mean value ``f`` from the statics.
    Rod gravity is linear in the nodal translations: no stiffness of its own.
2.  Rod-end loads on the nonlinear joint-point maps: with ``F`` the force of a
    rod on its joint (``F_H = f e1 + m_r g/2`` at the elbow,
    ``F_K = -f e1 + m_r g/2`` at the platform; two-force member with half its
    weight at each end) the rod's gradient at the joint is ``-F``.

    * platform point ``p + exp(dphi^) a``:
      ``d^2/dphi^2 = sym(gv a^T) - (gv . a) I`` with ``gv = -F_K``;
    * rigid arm: ``d^2 B_i+- / dtheta^2 = -(B_i - A_i)``, so
      ``K_theta,theta += F_H . (B_i - A_i)``.
3.  Gravity on a rigid arm: ``d^2/dtheta^2 (-g . (m_a x_cm + m_e B_i))
    = (m_a/2 + m_e) L_a g . e_a``.
4.  Flexible arm (replaces 2-rigid-arm and 3):

    * tip node and all arm nodes: axially inextensible, so the second-order
      axial shortening ``-1/2 int (v'^2 + w'^2)`` of every section works
      against the arm's axial force ``N(s) = e_a . (F_yoke + mu_a g (L_a - s))``
      (``F_yoke = F_H+ + F_H- + m_e g``): geometric stiffness
      ``int N (v'^2 + w'^2)``. For a rigid rotation ``w' = theta`` this is
      exactly items 2 (rigid arm) + 3.
    * yoke offsets turning with the tip: ``exp(psi^) c`` with, to second
      order, ``psi = (psi_1, -w'_L, v'_L)`` in ``(e1, e2, e3)``:
      ``sym(gv c^T) - (gv . c) I`` in ``psi`` (``gv = -F_H``), and the
      torsion-free (Bishop) frame's second-order twist of the tip
      ``psi_1 = 1/2 int_0^L (v' w'' - w' v'') ds``, loaded by
      ``gv . (e1 x c)`` (the rods' torque about the arm's axis).
5.  Gear springs: exact quadratic. Holding torques, platform weight: constant
    loads, no stiffness (the platform's centre of mass is its reference point).

Damping (``FEMatrices.damping``): the spec's modal ratio on each rod's own
pinned-pinned bending modes (its deflection relative to its chord, see
:func:`rod_own_mode_damping`); the motors' viscous friction is added by
:class:`CoupledFE`. The flexible arms' own modes are left undamped here.

Neglected (documented): static sag of rods and arms (micrometres; the members
are linearised about their straight reference lines), rotary inertia of tube
sections, rod torsion.

Units SI: m, kg, s, N, rad; frequencies in Hz.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.optimize

RIGID_BODY_HZ = 1.0
"""Modes below this |frequency| [Hz] are the 3 mechanism + rotor rigid-body modes."""

NODE_DOFS = 5
"""Per beam node: u, v, w (translations along e1, e2, e3 [m]) and v', w' (slopes [-])."""

EZ = np.array([0.0, 0.0, 1.0])

_GAUSS_X = np.array([0.5 - np.sqrt(0.15), 0.5, 0.5 + np.sqrt(0.15)])  # on [0, 1]
_GAUSS_W = np.array([5.0, 8.0, 5.0]) / 18.0


# ---------------------------------------------------------------------- spec
@dataclass(frozen=True)
class RotaryDeltaSpec:
    """Every parameter of the rotary Delta spec (SI units), defaults as in the spec.

    The electrical, control and damping constants serve the coupled oracle
    (:class:`CoupledFE`, :func:`lumped_response`); the mechanical modes do not use them.
    """

    # geometry
    base_radius: float = 0.150  # R: centre to motor axis [m]
    platform_radius: float = 0.050  # r: platform centre to the joint-pair midpoint [m]
    arm_length: float = 0.250  # L_a: motor axis to elbow centre [m]
    rod_length: float = 0.550  # L_b: joint centre to joint centre [m]
    rod_spacing: float = 0.060  # d: spacing of the two rods of a parallelogram [m]
    azimuths_deg: tuple[float, float, float] = (90.0, 210.0, 330.0)  # phi_i [deg]
    # bodies
    hub_inertia: float = 2.0e-4  # J_h about the motor axis [kg m^2]
    arm_youngs_modulus: float = 7.0e10  # [Pa]
    arm_density: float = 2700.0  # [kg/m^3]
    arm_outer_diameter: float = 0.030  # [m]
    arm_inner_diameter: float = 0.026  # [m]
    arm_flexible: bool = False
    yoke_mass: float = 0.060  # m_e, point mass at B_i [kg]
    rod_youngs_modulus: float = 1.1e11  # [Pa]
    rod_density: float = 1600.0  # [kg/m^3]
    rod_outer_diameter: float = 0.012  # [m]
    rod_inner_diameter: float = 0.010  # [m]
    rod_axial: str = "rigid"  # "rigid" | "elastic"
    platform_mass: float = 0.250  # [kg]
    platform_inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)  # Ixx, Iyy, Izz; 0 = disc
    # drive (mechanical)
    rotor_inertia: float = 1.3e-4  # J_m [kg m^2]
    gear_ratio: float = 0.04  # n: output speed / motor speed
    gear_stiffness: float = 3.0e4  # k_g at the gearbox output [N m/rad]
    gravity: float = 9.81  # [m/s^2], along -z
    # the coupled oracle's: damping, electrics, control
    damping_ratio: float = 0.005  # modal, each link's own bending modes
    winding_inductance: float = 2.6e-3  # L_w [H]
    winding_resistance: float = 0.9  # R_a [ohm]
    supply_voltage: float = 300.0  # U_max [V]
    torque_constant: float = 0.46  # K_t [N m/A]
    motor_friction: float = 1.0e-3  # b_m [N m s/rad]
    position_gain: float = 4000.0  # k_pp [(rad/s)/rad]
    velocity_gain: float = 1.0  # k_pv [V/(rad/s)]
    velocity_integral_time: float = 0.01  # T_iv [s]

    def __post_init__(self) -> None:
        if self.rod_axial not in ("rigid", "elastic"):
            raise ValueError(f"rod_axial must be 'rigid' or 'elastic', not {self.rod_axial!r}")

    # ---- derived: arm tube
    @property
    def arm_area(self) -> float:
        """Cross-section area of the arm tube [m^2]."""
        return np.pi / 4.0 * (self.arm_outer_diameter**2 - self.arm_inner_diameter**2)

    @property
    def arm_bending_stiffness(self) -> float:
        """EI of the arm tube [N m^2]."""
        i2 = np.pi / 64.0 * (self.arm_outer_diameter**4 - self.arm_inner_diameter**4)
        return self.arm_youngs_modulus * i2

    @property
    def arm_mass_per_length(self) -> float:
        """Mass per length rho A of the arm tube [kg/m]."""
        return self.arm_density * self.arm_area

    @property
    def arm_mass(self) -> float:
        """Mass of one arm tube [kg] (spec: 0.118752)."""
        return self.arm_mass_per_length * self.arm_length

    @property
    def arm_inertia(self) -> float:
        """Rigid arm about its motor axis: J_h + m_a L_a^2/3 + m_e L_a^2 [kg m^2] (6.42400e-3)."""
        la = self.arm_length
        return self.hub_inertia + self.arm_mass * la**2 / 3.0 + self.yoke_mass * la**2

    # ---- derived: rod tube
    @property
    def rod_area(self) -> float:
        """Cross-section area of a rod [m^2]."""
        return np.pi / 4.0 * (self.rod_outer_diameter**2 - self.rod_inner_diameter**2)

    @property
    def rod_bending_stiffness(self) -> float:
        """EI of a rod [N m^2] (57.9702)."""
        i2 = np.pi / 64.0 * (self.rod_outer_diameter**4 - self.rod_inner_diameter**4)
        return self.rod_youngs_modulus * i2

    @property
    def rod_axial_stiffness(self) -> float:
        """EA of a rod [N]."""
        return self.rod_youngs_modulus * self.rod_area

    @property
    def rod_mass_per_length(self) -> float:
        """Mass per length rho A of a rod [kg/m]."""
        return self.rod_density * self.rod_area

    @property
    def rod_mass(self) -> float:
        """Mass of one rod [kg] (0.0304106)."""
        return self.rod_mass_per_length * self.rod_length

    # ---- derived: platform, units, lumped load
    @property
    def platform_inertia_matrix(self) -> np.ndarray:
        """Platform inertia about its centre, world axes [kg m^2] (all-zero spec: thin disc)."""
        if all(v == 0.0 for v in self.platform_inertia):
            mr2 = self.platform_mass * self.platform_radius**2
            return np.diag([mr2 / 4.0, mr2 / 4.0, mr2 / 2.0])
        return np.diag(np.asarray(self.platform_inertia, float))

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity vector (0, 0, -gravity) [m/s^2]."""
        return np.array([0.0, 0.0, -self.gravity])

    @property
    def radial_units(self) -> np.ndarray:
        """u_i as rows (3, 3)."""
        phi = np.radians(np.asarray(self.azimuths_deg, float))
        return np.column_stack([np.cos(phi), np.sin(phi), np.zeros(3)])

    @property
    def tangential_units(self) -> np.ndarray:
        """t_i = u_i x e_z as rows (3, 3); the motor axis direction is w_i = -t_i."""
        return np.cross(self.radial_units, EZ)

    @property
    def lumped_load_inertia(self) -> float:
        """Rigid lumped load per arm of the spec's servo-only analysis [kg m^2] (1.35330e-2)."""
        la = self.arm_length
        extra = self.yoke_mass + self.rod_mass + self.platform_mass / 3.0
        return self.hub_inertia + self.arm_mass * la**2 / 3.0 + extra * la**2


# ---------------------------------------------------------------- kinematics
def arm_direction(spec: RotaryDeltaSpec, i: int, theta: float) -> np.ndarray:
    """Unit vector e_a = cos(theta) u_i - sin(theta) e_z along arm i (A_i -> B_i)."""
    return np.cos(theta) * spec.radial_units[i] - np.sin(theta) * EZ


def arm_normal(spec: RotaryDeltaSpec, i: int, theta: float) -> np.ndarray:
    """de_a/dtheta = -sin(theta) u_i - cos(theta) e_z = e_a x t_i."""
    return -np.sin(theta) * spec.radial_units[i] - np.cos(theta) * EZ


def elbow(spec: RotaryDeltaSpec, i: int, theta: float) -> np.ndarray:
    """Elbow centre B_i = A_i + L_a e_a [m]."""
    return spec.base_radius * spec.radial_units[i] + spec.arm_length * arm_direction(spec, i, theta)


def inverse(spec: RotaryDeltaSpec, p: np.ndarray) -> np.ndarray:
    """Arm angles [rad] closing the three chains at platform position ``p`` [m].

    Per chain ``|B_i(theta) - (p + r u_i)| = L_b`` (the +-(d/2) t_i offsets cancel):
    ``a cos(theta) + b sin(theta) = k`` with ``q = p + (r - R) u_i``,
    ``a = q . u_i``, ``b = -q_z``, ``k = (L_a^2 + |q|^2 - L_b^2) / (2 L_a)``. Of
    the two roots the one whose elbow lies farther from the z axis
    (``|R + L_a cos(theta)|`` larger).

    Raises:
        ValueError: naming the chain when it cannot reach the pose.
    """
    p = np.asarray(p, float)
    u = spec.radial_units
    la, lb = spec.arm_length, spec.rod_length
    theta = np.empty(3)
    for i in range(3):
        q = p + (spec.platform_radius - spec.base_radius) * u[i]
        a, b = float(q @ u[i]), -float(q[2])
        k = (la * la + float(q @ q) - lb * lb) / (2.0 * la)
        rho = np.hypot(a, b)
        if rho == 0.0 or abs(k) > rho:
            raise ValueError(f"pose {p.tolist()} is unreachable for chain {i + 1}")
        base, delta = np.arctan2(b, a), np.arccos(np.clip(k / rho, -1.0, 1.0))
        roots = [np.angle(np.exp(1j * (base + s * delta))) for s in (1.0, -1.0)]
        theta[i] = max(roots, key=lambda th: abs(spec.base_radius + la * np.cos(th)))
    return theta


def forward(spec: RotaryDeltaSpec, theta: np.ndarray) -> np.ndarray:
    """Platform position [m] from the arm angles [rad]: three-sphere intersection.

    Spheres of radius L_b about ``c_i = B_i(theta_i) - r u_i``; of the two
    intersections the one with the platform below the base (lower z).

    Raises:
        ValueError: when the spheres do not intersect.
    """
    theta = np.asarray(theta, float)
    u = spec.radial_units
    c = np.array([elbow(spec, i, theta[i]) - spec.platform_radius * u[i] for i in range(3)])
    a = 2.0 * np.array([c[1] - c[0], c[2] - c[0]])
    rhs = np.array([c[1] @ c[1] - c[0] @ c[0], c[2] @ c[2] - c[0] @ c[0]])
    nrm = np.cross(c[1] - c[0], c[2] - c[0])
    p0 = a.T @ np.linalg.solve(a @ a.T, rhs)
    d0 = p0 - c[0]
    qa, qb, qc = nrm @ nrm, 2.0 * (nrm @ d0), d0 @ d0 - spec.rod_length**2
    disc = qb * qb - 4.0 * qa * qc
    if disc < 0.0:
        raise ValueError(f"arm angles {theta.tolist()} do not close the chains")
    qq = -0.5 * (qb + np.copysign(np.sqrt(disc), qb))
    sols = [p0 + s * nrm for s in (qq / qa, qc / qq if qq != 0.0 else -qb / (2 * qa))]
    return min(sols, key=lambda x: x[2])


# ------------------------------------------------------------------- statics
@dataclass(frozen=True)
class RodGeometry:
    """One rod at the reference configuration (world axes) [m]."""

    chain: int
    sign: float  # +1 / -1: joint at +(d/2) t_i or -(d/2) t_i
    top: np.ndarray  # elbow joint centre B_i+- (end H)
    bottom: np.ndarray  # platform joint centre P_i+- (end K)
    arm: np.ndarray  # P_i+- - p (platform lever)
    offset: np.ndarray  # B_i+- - B_i = +-(d/2) t_i (yoke lever)
    frame: np.ndarray  # (3, 3) columns e1 (H -> K), e2, e3


def rods(
    spec: RotaryDeltaSpec, p: np.ndarray, theta: np.ndarray | None = None
) -> list[RodGeometry]:
    """The six rods at platform position ``p`` (order: chain 1 +, 1 -, 2 +, 2 -, 3 +, 3 -)."""
    p = np.asarray(p, float)
    theta = inverse(spec, p) if theta is None else theta
    u, t = spec.radial_units, spec.tangential_units
    out = []
    for i in range(3):
        b = elbow(spec, i, theta[i])
        for sign in (1.0, -1.0):
            offset = sign * 0.5 * spec.rod_spacing * t[i]
            arm = spec.platform_radius * u[i] + offset
            top, bottom = b + offset, p + arm
            e1 = (bottom - top) / np.linalg.norm(bottom - top)
            e2 = t[i] - (t[i] @ e1) * e1
            e2 /= np.linalg.norm(e2)
            frame = np.column_stack([e1, e2, np.cross(e1, e2)])
            out.append(RodGeometry(i, sign, top, bottom, arm, offset, frame))
    return out


@dataclass(frozen=True)
class Statics:
    """Rigid-body statics at a pose (rods as two-force members, half their weight at each end)."""

    theta: np.ndarray  # arm angles [rad] (3,)
    rod_tensions: np.ndarray  # mid-rod tension f_j [N] (6,)
    elbow_forces: np.ndarray  # force of rod j on its elbow joint, f e1 + m_r g/2 [N] (6, 3)
    platform_forces: np.ndarray  # force of rod j on the platform, -f e1 + m_r g/2 [N] (6, 3)
    holding_torques: np.ndarray  # gearbox torque on arm i about w_i, k_g (n th_m - theta) [N m]


def statics(spec: RotaryDeltaSpec, p: np.ndarray, gravity: float | None = None) -> Statics:
    """Static rod forces and arm holding torques at platform position ``p``.

    Platform: ``sum_j (-f_j e1_j + m_r g/2) + m_p g = 0`` and the moments of
    the same forces about ``p`` vanish (6 equations, 6 tensions). Arm ``i``
    (virtual work on ``theta_i``, ``dB/dtheta = L_a de_a/dtheta``):
    ``tau_i + sum_+- F_H . dB/dtheta + (m_a/2 + m_e) g . dB/dtheta = 0``.

    Args:
        spec: the robot.
        p: platform position [m].
        gravity: override of ``spec.gravity`` (0 gives the unloaded state).
    """
    p = np.asarray(p, float)
    theta = inverse(spec, p)
    rr = rods(spec, p, theta)
    g = np.array([0.0, 0.0, -(spec.gravity if gravity is None else gravity)])
    m_r, m_p = spec.rod_mass, spec.platform_mass
    a = np.zeros((6, 6))
    b = np.zeros(6)
    for j, rod in enumerate(rr):
        e1 = rod.frame[:, 0]
        a[:3, j] = e1
        a[3:, j] = np.cross(rod.arm, e1)
        b[3:] += 0.5 * m_r * np.cross(rod.arm, g)
    b[:3] = (m_p + 3.0 * m_r) * g
    f = np.linalg.solve(a, b)
    e1s = np.array([rod.frame[:, 0] for rod in rr])
    f_top = f[:, None] * e1s + 0.5 * m_r * g
    f_bot = -f[:, None] * e1s + 0.5 * m_r * g
    tau = np.empty(3)
    for i in range(3):
        db = spec.arm_length * arm_normal(spec, i, theta[i])
        q = (f_top[2 * i] + f_top[2 * i + 1]) @ db
        q += (0.5 * spec.arm_mass + spec.yoke_mass) * (g @ db)
        tau[i] = -q
    return Statics(theta, f, f_top, f_bot, tau)


def rod_forces(spec: RotaryDeltaSpec, p: np.ndarray) -> np.ndarray:
    """Mid-rod tensions f_j [N] at platform position ``p`` (rod order of :func:`rods`)."""
    return statics(spec, p).rod_tensions


def holding_torques(spec: RotaryDeltaSpec, p: np.ndarray) -> np.ndarray:
    """Gearbox torques [N m] on the arms (about w_i) holding the pose ``p`` statically."""
    return statics(spec, p).holding_torques


def potential(spec: RotaryDeltaSpec, theta: np.ndarray) -> float:
    """Gravity potential [J] of the rigid mechanism at arm angles ``theta`` (platform by FK).

    Arm tube (centre at ``L_a/2``), yoke at ``B_i``, each rod at the midpoint of
    its ends, platform at ``p``; zero at ``z = 0``. Its gradient is
    :attr:`Statics.holding_torques`.
    """
    theta = np.asarray(theta, float)
    p = forward(spec, theta)
    g = spec.gravity
    v = spec.platform_mass * g * p[2]
    for i in range(3):
        zb = elbow(spec, i, theta[i])[2]
        v += (0.5 * spec.arm_mass + spec.yoke_mass) * g * zb
        v += 2.0 * spec.rod_mass * g * 0.5 * (zb + p[2])
    return float(v)


# ------------------------------------------------------------------ elements
def _dshape(xi: float, h: float) -> np.ndarray:
    """First derivatives d/ds of the Hermite shape functions (v1, v1', v2, v2')."""
    return np.array(
        [
            (-6 * xi + 6 * xi**2) / h,
            1 - 4 * xi + 3 * xi**2,
            (6 * xi - 6 * xi**2) / h,
            -2 * xi + 3 * xi**2,
        ]
    )


def _ddshape(xi: float, h: float) -> np.ndarray:
    """Second derivatives d^2/ds^2 of the Hermite shape functions (v1, v1', v2, v2')."""
    return np.array(
        [(-6 + 12 * xi) / h**2, (-4 + 6 * xi) / h, (6 - 12 * xi) / h**2, (-2 + 6 * xi) / h]
    )


def hermite_element(
    ei: float, mu: float, length: float, t0: float, t1: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Plane Euler-Bernoulli element, DOFs (v1, v1', v2, v2').

    Args:
        ei: bending stiffness [N m^2].
        mu: mass per length [kg/m].
        length: element length [m].
        t0: axial force at the first node [N] (linear along the element).
        t1: axial force at the second node [N].

    Returns:
        Elastic stiffness, consistent mass, geometric stiffness ``int T N'^T N' ds``.
    """
    h = length
    k = np.zeros((4, 4))
    for xi, wt in zip(_GAUSS_X, _GAUSS_W, strict=True):
        dd = _ddshape(xi, h)
        k += wt * h * ei * np.outer(dd, dd)  # exact: integrand quadratic
    c = mu * h / 420.0
    m = c * np.array(
        [
            [156.0, 22 * h, 54.0, -13 * h],
            [22 * h, 4 * h * h, 13 * h, -3 * h * h],
            [54.0, 13 * h, 156.0, -22 * h],
            [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
        ]
    )
    kg = np.zeros((4, 4))
    for xi, wt in zip(_GAUSS_X, _GAUSS_W, strict=True):
        dn = _dshape(xi, h)
        kg += wt * h * ((1 - xi) * t0 + xi * t1) * np.outer(dn, dn)  # exact for linear T
    return k, m, kg


def beam_matrices(
    ei: float,
    ea: float | None,
    mu: float,
    length: float,
    n: int,
    t_start: float,
    t_end: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Stiffness (elastic + geometric) and consistent mass of a straight beam, local frame.

    Node ``k`` (0 at the start) has DOFs ``5k + (0..4) = (u, v, w, v', w')``.
    ``ea=None``: no axial stiffness (axial rigidity imposed by the caller).
    Axial force [N] linear from ``t_start`` to ``t_end``.
    """
    nd = NODE_DOFS * (n + 1)
    kk = np.zeros((nd, nd))
    mm = np.zeros((nd, nd))
    h = length / n
    for e in range(n):
        a, b = NODE_DOFS * e, NODE_DOFS * (e + 1)
        t0 = t_start + (t_end - t_start) * e / n
        t1 = t_start + (t_end - t_start) * (e + 1) / n
        kb, mb, kgb = hermite_element(ei, mu, h, t0, t1)
        for trans, slope in ((1, 3), (2, 4)):
            idx = [a + trans, a + slope, b + trans, b + slope]
            kk[np.ix_(idx, idx)] += kb + kgb
            mm[np.ix_(idx, idx)] += mb
        ax = [a, b]
        if ea is not None:
            kk[np.ix_(ax, ax)] += ea / h * np.array([[1.0, -1.0], [-1.0, 1.0]])
        mm[np.ix_(ax, ax)] += mu * h / 6.0 * np.array([[2.0, 1.0], [1.0, 2.0]])
    return kk, mm


def twist_form(length: float, n: int) -> np.ndarray:
    """Symmetric S with ``1/2 q^T S q = 1/2 int_0^L (v' w'' - w' v'') ds`` (beam DOF layout).

    The second-order twist of the tip section of a torsion-free (Bishop-framed)
    inextensible beam, in the rotation-vector parametrisation of the tip's
    orientation: ``psi_1(L) = 1/2 int (v' w'' - w' v'') ds`` (with
    ``psi' = omega - 1/2 psi x psi'``, ``omega = t x t'``).
    """
    h = length / n
    nd = NODE_DOFS * (n + 1)
    s = np.zeros((nd, nd))
    g = np.zeros((4, 4))
    for xi, wt in zip(_GAUSS_X, _GAUSS_W, strict=True):
        g += wt * h * np.outer(_dshape(xi, h), _ddshape(xi, h))  # int N'^T N'' (cubic: exact)
    block = 0.5 * (g - g.T)  # d^2/da db of 1/2 (a^T G b - b^T G a)
    for e in range(n):
        a, b = NODE_DOFS * e, NODE_DOFS * (e + 1)
        iv = [a + 1, a + 3, b + 1, b + 3]
        iw = [a + 2, a + 4, b + 2, b + 4]
        s[np.ix_(iv, iw)] += block
        s[np.ix_(iw, iv)] += block.T
    return s


def load_rotation_stiffness(gv: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Hessian in the rotation vector psi of ``gv . (exp(psi^) c)``: ``sym(gv c^T) - (gv.c) I``."""
    return 0.5 * (np.outer(gv, c) + np.outer(c, gv)) - (gv @ c) * np.eye(3)


def pinned_rod_frequencies(spec: RotaryDeltaSpec, n_elements: int = 12) -> np.ndarray:
    """Bending frequencies [Hz] of one rod alone, pinned-pinned, unloaded (each plane twice)."""
    k, m = beam_matrices(
        spec.rod_bending_stiffness,
        None,
        spec.rod_mass_per_length,
        spec.rod_length,
        n_elements,
        0.0,
        0.0,
    )
    nd = k.shape[0]
    fixed = {0, 1, 2, nd - 5, nd - 4, nd - 3} | {NODE_DOFS * j for j in range(n_elements + 1)}
    keep = [i for i in range(nd) if i not in fixed]
    lam = scipy.linalg.eigh(k[np.ix_(keep, keep)], m[np.ix_(keep, keep)], eigvals_only=True)
    return np.sqrt(lam) / (2 * np.pi)


def pinned_rod_frequency_exact(spec: RotaryDeltaSpec, mode: int = 1) -> float:
    """``f_n = n^2 pi / (2 L_b^2) sqrt(EI / (rho A))`` [Hz] (n = 1: 168.138 Hz)."""
    return (
        mode**2
        * np.pi
        / (2 * spec.rod_length**2)
        * np.sqrt(spec.rod_bending_stiffness / spec.rod_mass_per_length)
    )


def clamped_tip_mass_frequency(spec: RotaryDeltaSpec, n_elements: int = 16) -> float:
    """First bending frequency [Hz] of one arm alone by FE: clamped, yoke mass at the tip.

    No gravity, nothing else attached (both planes give the same value; spec: 258.55 Hz).
    """
    n = n_elements
    k, m = beam_matrices(
        spec.arm_bending_stiffness, None, spec.arm_mass_per_length, spec.arm_length, n, 0.0, 0.0
    )
    tip = NODE_DOFS * n
    m[tip + 1, tip + 1] += spec.yoke_mass
    m[tip + 2, tip + 2] += spec.yoke_mass
    keep = [NODE_DOFS * j + d for j in range(1, n + 1) for d in (1, 2, 3, 4)]
    lam = scipy.linalg.eigh(k[np.ix_(keep, keep)], m[np.ix_(keep, keep)], eigvals_only=True)
    return float(np.sqrt(lam[0]) / (2 * np.pi))


def clamped_tip_mass_frequency_exact(spec: RotaryDeltaSpec) -> tuple[float, float]:
    """The same from the frequency equation: (f [Hz], beta).

    ``1 + cos b cosh b + (m_e / (rho A L_a)) b (cos b sinh b - sin b cosh b) = 0``,
    ``f = b^2 / (2 pi L_a^2) sqrt(EI / (rho A))`` (spec: b = 1.41746, 258.55 Hz).
    """
    ratio = spec.yoke_mass / spec.arm_mass

    def eq(b: float) -> float:
        return (
            1
            + np.cos(b) * np.cosh(b)
            + ratio * b * (np.cos(b) * np.sinh(b) - np.sin(b) * np.cosh(b))
        )

    beta = scipy.optimize.brentq(eq, 0.5, 1.875104068711961, xtol=1e-15)
    la = spec.arm_length
    root = np.sqrt(spec.arm_bending_stiffness / spec.arm_mass_per_length)
    f = beta**2 / (2 * np.pi * la**2) * root
    return float(f), float(beta)


# --------------------------------------------------------------------- model
@dataclass(frozen=True)
class FEMatrices:
    """Stiffness and mass in independent coordinates, with the coordinate layout.

    Index arrays refer to rows of ``stiffness``; ``platform`` is ``None`` when the
    platform coordinates were eliminated (axially rigid rods). ``arms`` is empty
    with rigid arms; otherwise arm ``i``'s DOFs ``arms[i]`` are, node by node
    from the hub outward (nodes 1..n), ``(v, w, v', w')`` in the arm frame.
    """

    stiffness: np.ndarray
    mass: np.ndarray
    theta: np.ndarray  # indices of the arm angles (3,)
    motor: np.ndarray  # indices of the motor angles (3,)
    platform: np.ndarray | None  # indices of (dp, dphi) (6,) or None
    arms: list[np.ndarray]
    rods: list[np.ndarray]
    statics: Statics
    damping: np.ndarray  # each rod's own bending modes at spec.damping_ratio [N m s]
    platform_map: np.ndarray  # (3, ndof): the platform translation dp = platform_map @ q


@dataclass(frozen=True)
class FEResult:
    """Frequencies of the FE model at one pose."""

    frequencies_hz: np.ndarray  # elastic modes, ascending [Hz]
    rigid_body_hz: np.ndarray  # the modes below RIGID_BODY_HZ (signed: sign(lambda) sqrt|lambda|)
    n_dofs: int


class FERotaryDelta:
    """FE model of the rotary Delta's mechanical subsystem (see the module docstring).

    Args:
        spec: the robot (``spec.arm_flexible``, ``spec.rod_axial`` select the variant).
        n_elements: beam elements per rod (default for :meth:`frequencies`).
        arm_elements: beam elements per flexible arm; ``None``: same as the rods'.
        rod_bending_scale: factor on the rods' EI (checks: 1e4 makes them practically rigid).
        arm_bending_scale: factor on the flexible arms' EI.
    """

    N_BODY = 12  # theta (3), th_m (3), dp (3), dphi (3)

    def __init__(
        self,
        spec: RotaryDeltaSpec | None = None,
        n_elements: int = 12,
        arm_elements: int | None = None,
        rod_bending_scale: float = 1.0,
        arm_bending_scale: float = 1.0,
    ) -> None:
        self.spec = RotaryDeltaSpec() if spec is None else spec
        self.n_elements = int(n_elements)
        self.arm_elements = arm_elements
        self.rod_bending_scale = rod_bending_scale
        self.arm_bending_scale = arm_bending_scale

    # ---------------------------------------------------------- assembly
    def matrices(
        self,
        pose: np.ndarray,
        n_elements: int | None = None,
        include_gravity: bool = True,
    ) -> FEMatrices:
        """Stiffness and mass at platform position ``pose`` [m] in independent coordinates.

        Coordinates before elimination: ``theta`` (0..2), ``th_m`` (3..5),
        ``dp`` (6..8), ``dphi`` (9..11), flexible arms' DOFs, rods' free DOFs.
        With axially rigid rods the platform rows are replaced through the chord
        constraints (platform = slave).
        """
        sp = self.spec
        n = self.n_elements if n_elements is None else int(n_elements)
        na = (self.arm_elements or n) if sp.arm_flexible else 0
        rigid_axial = sp.rod_axial == "rigid"
        st = statics(sp, pose, gravity=None if include_gravity else 0.0)
        g = np.array([0.0, 0.0, -sp.gravity]) if include_gravity else np.zeros(3)
        rr = rods(sp, pose, st.theta)
        m_r, m_e = sp.rod_mass, sp.yoke_mass

        # ---- layout
        nd = NODE_DOFS * (n + 1)
        slaved = set(range(3)) | set(range(nd - 5, nd - 2))
        if rigid_axial:
            slaved |= {NODE_DOFS * k for k in range(1, n)}
        free_local = [i for i in range(nd) if i not in slaved]
        nr = len(free_local)
        n_arm = 4 * na
        arm0 = self.N_BODY
        rod0 = arm0 + 3 * n_arm
        ndof = rod0 + 6 * nr
        kg = np.zeros((ndof, ndof))
        mg = np.zeros((ndof, ndof))
        cg = np.zeros((ndof, ndof))
        arm_cols = [np.arange(arm0 + i * n_arm, arm0 + (i + 1) * n_arm) for i in range(3)]
        rod_cols = [np.arange(rod0 + j * nr, rod0 + (j + 1) * nr) for j in range(6)]

        # ---- arms, drives
        frames = []
        for i in range(3):
            ea = arm_direction(sp, i, st.theta[i])
            t = sp.tangential_units[i]
            frames.append(np.column_stack([ea, t, np.cross(ea, t)]))
        arm_maps = []  # per arm: (3 x ndof) map of the elbow centre and (2 x ndof) tip slopes
        for i in range(3):
            ea = frames[i][:, 0]
            f_yoke = st.elbow_forces[2 * i] + st.elbow_forces[2 * i + 1] + m_e * g
            if not sp.arm_flexible:
                # d^2/dtheta^2 of the rod-end loads' and the arm's gravity potential
                mg[i, i] += sp.arm_inertia
                kg[i, i] += sp.arm_length * (f_yoke + 0.5 * sp.arm_mass * g) @ ea
                tip = np.zeros((3, ndof))
                tip[:, i] = sp.arm_length * frames[i][:, 2]  # dB/dtheta = L_a de_a/dtheta
                arm_maps.append((tip, None))
                continue
            mg[i, i] += sp.hub_inertia
            nda = NODE_DOFS * (na + 1)
            tm = np.zeros((nda, ndof))
            tm[4, i] = 1.0  # clamp slope w'(0) = theta_i
            for k in range(1, na + 1):
                for d in range(4):
                    tm[NODE_DOFS * k + 1 + d, arm_cols[i][4 * (k - 1) + d]] = 1.0
            n_tip = ea @ f_yoke
            n_root = ea @ (f_yoke + sp.arm_mass * g)
            k_arm, m_arm = beam_matrices(
                sp.arm_bending_stiffness * self.arm_bending_scale,
                None,
                sp.arm_mass_per_length,
                sp.arm_length,
                na,
                n_root,
                n_tip,
            )
            tip_l = NODE_DOFS * na
            m_arm[tip_l + 1, tip_l + 1] += m_e
            m_arm[tip_l + 2, tip_l + 2] += m_e
            # yoke offsets turning with the tip; tip rotation psi = v'_L e3 - w'_L e2
            e_psi = np.column_stack([frames[i][:, 2], -frames[i][:, 1]])  # psi = e_psi @ (v', w')
            k_tw = 0.0
            for j in (2 * i, 2 * i + 1):
                gv = -st.elbow_forces[j]
                c = rr[j].offset
                sl = [tip_l + 3, tip_l + 4]
                k_arm[np.ix_(sl, sl)] += e_psi.T @ load_rotation_stiffness(gv, c) @ e_psi
                k_tw += gv @ np.cross(ea, c)
            k_arm += k_tw * twist_form(sp.arm_length, na)
            _add_congruent(kg, tm, k_arm)
            _add_congruent(mg, tm, m_arm)
            # elbow centre B and the tip slopes (v', w') as maps from the coordinates
            tip = frames[i][:, 1:3] @ tm[[tip_l + 1, tip_l + 2]]
            arm_maps.append((tip, tm[[tip_l + 3, tip_l + 4]]))
        kgear, ratio = sp.gear_stiffness, sp.gear_ratio
        for i in range(3):  # 1/2 k_g (n th_m - theta)^2, rotor inertia
            mth = 3 + i
            mg[mth, mth] += sp.rotor_inertia
            kg[i, i] += kgear
            kg[mth, mth] += kgear * ratio**2
            kg[i, mth] -= kgear * ratio
            kg[mth, i] -= kgear * ratio

        # ---- platform
        mg[6:9, 6:9] += sp.platform_mass * np.eye(3)
        mg[9:12, 9:12] += sp.platform_inertia_matrix

        # ---- rods
        ei = sp.rod_bending_stiffness * self.rod_bending_scale
        ea_rod = None if rigid_axial else sp.rod_axial_stiffness
        rel, c_rel = rod_own_mode_damping(ei, sp.rod_mass_per_length, sp.rod_length, n,
                                          sp.damping_ratio)
        chord_rows = []
        for j, rod in enumerate(rr):
            q = rod.frame
            e1 = q[:, 0]
            dt = 0.5 * m_r * (g @ e1)
            f = st.rod_tensions[j]
            k_rod, m_rod = beam_matrices(
                ei, ea_rod, sp.rod_mass_per_length, sp.rod_length, n, f + dt, f - dt
            )
            tm = np.zeros((nd, ndof))
            tip, slopes = arm_maps[rod.chain]
            x_top = tip.copy()
            if slopes is not None:  # psi x c with psi = v' e3 - w' e2, c = offset
                fr = frames[rod.chain]
                x_top += np.outer(np.cross(fr[:, 2], rod.offset), slopes[0])
                x_top += np.outer(np.cross(-fr[:, 1], rod.offset), slopes[1])
            tm[0:3] = q.T @ x_top
            tm[nd - 5 : nd - 2, 6:12] = q.T @ np.hstack([np.eye(3), -_skew(rod.arm)])
            tm[free_local, rod_cols[j]] = 1.0
            if rigid_axial:
                for k in range(1, n):
                    tm[NODE_DOFS * k] = tm[0]
                chord_rows.append(tm[nd - 5] - tm[0])
            _add_congruent(kg, tm, k_rod)
            _add_congruent(mg, tm, m_rod)
            _add_congruent(cg, rel @ tm, c_rel)
            # rod-end load on the platform point turning with dphi
            kg[9:12, 9:12] += load_rotation_stiffness(-st.platform_forces[j], rod.arm)

        theta_idx, motor_idx = np.arange(3), np.arange(3, 6)
        plat_idx: np.ndarray | None = np.arange(6, 12)
        platform_map = np.eye(ndof)[6:9]
        if rigid_axial:
            c = np.array(chord_rows)
            keep = np.r_[0:6, 12:ndof]
            zp = -np.linalg.solve(c[:, 6:12], c[:, keep])  # dplat = zp @ q_kept
            kg, mg, cg = (_eliminate(a, keep, np.arange(6, 12), zp) for a in (kg, mg, cg))
            platform_map = zp[:3]
            plat_idx = None
            arm_cols = [a - 6 for a in arm_cols]
            rod_cols = [r - 6 for r in rod_cols]
        return FEMatrices(
            0.5 * (kg + kg.T),
            0.5 * (mg + mg.T),
            theta_idx,
            motor_idx,
            plat_idx,
            arm_cols if sp.arm_flexible else [],
            rod_cols,
            st,
            0.5 * (cg + cg.T),
            platform_map,
        )

    def modes(
        self,
        pose: np.ndarray,
        n_elements: int | None = None,
        include_gravity: bool = True,
        count: int | None = None,
    ) -> FEResult:
        """Natural frequencies [Hz] at the pose, the rigid-body modes split off.

        ``count``: only the lowest ``count`` elastic modes (LAPACK subset; faster).
        """
        fm = self.matrices(pose, n_elements, include_gravity)
        subset = None if count is None else [0, min(count + 2, fm.stiffness.shape[0] - 1)]
        lam = scipy.linalg.eigh(fm.stiffness, fm.mass, eigvals_only=True, subset_by_index=subset)
        freq = np.sort(np.sign(lam) * np.sqrt(np.abs(lam)) / (2 * np.pi))
        rigid = np.abs(freq) < RIGID_BODY_HZ
        return FEResult(freq[~rigid], freq[rigid], fm.stiffness.shape[0])

    def frequencies(
        self,
        pose: np.ndarray,
        n_elements: int | None = None,
        include_gravity: bool = True,
        count: int | None = None,
    ) -> np.ndarray:
        """Natural frequencies [Hz] of the non-rigid modes at the pose, ascending.

        Args:
            pose: platform position [m].
            n_elements: beam elements per rod (and per arm unless ``arm_elements`` is set).
            include_gravity: ``False`` drops every prestress term (geometric stiffness,
                load stiffness, gravity stiffness): the unloaded linearisation.
            count: return only the lowest ``count`` (``None``: all).

        Raises:
            RuntimeError: if the number of modes below 1 Hz is not the expected 3.
        """
        res = self.modes(pose, n_elements, include_gravity, count)
        if res.rigid_body_hz.size != 3:
            raise RuntimeError(f"{res.rigid_body_hz.size} modes below {RIGID_BODY_HZ} Hz, not 3")
        return res.frequencies_hz


def rod_own_mode_damping(
    ei: float, mu: float, length: float, n: int, zeta: float
) -> tuple[np.ndarray, np.ndarray]:
    """Modal damping ``zeta`` on a rod's own pinned-pinned bending modes, in its FE DOFs.

    The rod's own deflection is its transverse motion relative to its chord:
    ``v_rel(s) = v(s) - ((1 - s/L) v_H + (s/L) v_K)`` and the slopes less the chord's
    rotation ``(v_K - v_H)/L`` (the same in w). Its own modes are those of the rod
    pinned at both ends (no prestress); each gets ``2 zeta omega_k`` per unit modal mass:
    ``C_rel = M Phi diag(2 zeta omega) Phi^T M`` (``Phi`` mass-normalised).

    Returns:
        ``(rel, c_rel)``: the map from the rod's local nodal DOFs (``NODE_DOFS`` per
        node) to its own-deflection DOFs, and the damping in those [N s/m].
    """
    nd = NODE_DOFS * (n + 1)
    k, m = beam_matrices(ei, None, mu, length, n, 0.0, 0.0)
    own = [NODE_DOFS * k_ + d for k_ in range(n + 1) for d in (1, 2, 3, 4)
           if not ((k_ == 0 or k_ == n) and d in (1, 2))]
    rel = np.zeros((len(own), nd))
    top, bottom = 0, NODE_DOFS * n
    for row, dof in enumerate(own):
        node, d = divmod(dof, NODE_DOFS)
        rel[row, dof] = 1.0
        if d in (1, 2):  # translation: less the chord's, linear along the rod
            xi = node / n
            rel[row, top + d] -= 1.0 - xi
            rel[row, bottom + d] -= xi
        else:  # slope: less the chord's rotation
            rel[row, bottom + d - 2] -= 1.0 / length
            rel[row, top + d - 2] += 1.0 / length
    kr, mr = k[np.ix_(own, own)], m[np.ix_(own, own)]
    lam, phi = scipy.linalg.eigh(kr, mr)
    mphi = mr @ phi
    return rel, mphi @ np.diag(2.0 * zeta * np.sqrt(lam)) @ mphi.T


def _add_congruent(glob: np.ndarray, tm: np.ndarray, local: np.ndarray) -> None:
    """Add tm^T local tm to glob, touching only the columns tm uses."""
    cols = np.flatnonzero(np.any(tm != 0.0, axis=0))
    t = tm[:, cols]
    glob[np.ix_(cols, cols)] += t.T @ local @ t


def _eliminate(a: np.ndarray, keep: np.ndarray, slave: np.ndarray, zs: np.ndarray) -> np.ndarray:
    """Z^T a Z for q_slave = zs @ q_keep (Z: identity on ``keep``, ``zs`` on ``slave``)."""
    aks = a[np.ix_(keep, slave)] @ zs
    return a[np.ix_(keep, keep)] + aks + aks.T + zs.T @ a[np.ix_(slave, slave)] @ zs


def _skew(v: np.ndarray) -> np.ndarray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


# ------------------------------------------------------------------ coupled
class CoupledFE:
    """The FE mechanism with the spec's drives and cascade controllers, hand-assembled.

    Per chain ``i`` (Laplace variable ``s``; ``E`` picks the motor angle ``th_m_i``):

    * mechanism: ``(s^2 M + s C + K) q = P^T F + E (K_t I - b_m s th_m)``, ``P`` the
      platform translation map, ``F`` the platform force [N];
    * armature: ``(L_w s + R_a) I = U - K_t s th_m``;
    * velocity PI: ``U = k_pv (1 + 1/(T_iv s)) (W_ref - s th_m)``;
    * position P on the motor encoder: ``W_ref = k_pp (theta_ref - n th_m)``.

    ``loop``: ``"position"`` closes both (input ``position_ref_i`` [rad]),
    ``"velocity"`` only the velocity loops (``speed_ref_i`` [rad/s] is ``W_ref``),
    ``"open"`` neither (``motor_voltage_i`` [V] is ``U``).

    The frequency response solves that complex system at each frequency; the
    poles are the eigenvalues of the same equations in first-order form
    (states ``q, dq/dt, I`` and the PI integral ``int e dt``).

    Args:
        fe: the mechanical FE model (its spec carries the drive and control constants).
        pose: platform position [m].
        loop: the servo configuration.
    """

    REFERENCES = {"position": "position_ref", "velocity": "speed_ref", "open": "motor_voltage"}

    def __init__(self, fe: FERotaryDelta, pose: np.ndarray, loop: str = "position") -> None:
        if loop not in self.REFERENCES:
            raise ValueError(f"loop must be one of {sorted(self.REFERENCES)}, not {loop!r}")
        self.loop = loop
        self.spec = sp = fe.spec
        self.fm = fm = fe.matrices(np.asarray(pose, float))
        ndof = fm.stiffness.shape[0]
        self.ndof = ndof
        self.select = np.zeros((ndof, 3))
        self.select[fm.motor, np.arange(3)] = 1.0
        self.friction = fm.damping + sp.motor_friction * self.select @ self.select.T

    def _pi(self, s: complex) -> complex:
        sp = self.spec
        if self.loop == "open":
            return 0.0
        return sp.velocity_gain * (1.0 + 1.0 / (sp.velocity_integral_time * s))

    def _reference_gain(self, s: complex) -> complex:
        """``U`` per unit reference: ``C k_pp``, ``C`` or 1."""
        return {"position": self._pi(s) * self.spec.position_gain, "velocity": self._pi(s),
                "open": 1.0}[self.loop]

    def frequency_response(
        self, freqs_hz: np.ndarray, inputs: list[str], outputs: list[str]
    ) -> np.ndarray:
        """H(j 2 pi f), shape ``(len(outputs), len(inputs), len(freqs_hz))``.

        Inputs ``platform_force_x|y|z`` [N] and the loop's reference (``position_ref_i``
        [rad], ``speed_ref_i`` [rad/s] or ``motor_voltage_i`` [V]); outputs
        ``platform_x|y|z`` [m], ``arm_i`` [rad] and ``motor_speed_i`` [rad/s].
        """
        sp, fm, e = self.spec, self.fm, self.select
        n, nq = sp.gear_ratio, self.ndof
        rhs = np.zeros((nq + 3, len(inputs)), complex)
        ref = np.zeros(len(inputs), bool)
        for col, name in enumerate(inputs):
            kind, _, index = name.rpartition("_")
            if kind == "platform_force":
                rhs[:nq, col] = fm.platform_map["xyz".index(index)]
            elif kind == self.REFERENCES[self.loop]:
                rhs[nq + int(index) - 1, col] = 1.0
                ref[col] = True
            else:
                raise ValueError(f"unknown input {name!r}")
        picks, speed = np.zeros((len(outputs), nq)), np.zeros(len(outputs), bool)
        for row, name in enumerate(outputs):
            kind, _, index = name.rpartition("_")
            if kind == "platform":
                picks[row] = fm.platform_map["xyz".index(index)]
            elif kind in ("arm", "motor_speed"):
                picks[row, (fm.theta if kind == "arm" else fm.motor)[int(index) - 1]] = 1.0
                speed[row] = kind == "motor_speed"
            else:
                raise ValueError(f"unknown output {name!r}")
        out = np.empty((len(outputs), len(inputs), len(freqs_hz)), complex)
        for k, f in enumerate(np.asarray(freqs_hz, float)):
            s = 2j * np.pi * f
            c = self._pi(s)
            a = np.zeros((nq + 3, nq + 3), complex)
            a[:nq, :nq] = s * s * fm.mass + s * self.friction + fm.stiffness
            a[:nq, nq:] = -sp.torque_constant * e
            kpp_n = sp.position_gain * n if self.loop == "position" else 0.0
            a[nq:, :nq] = (sp.torque_constant * s + c * (kpp_n + s)) * e.T
            a[nq:, nq:] = (sp.winding_inductance * s + sp.winding_resistance) * np.eye(3)
            b = rhs.copy()
            b[:, ref] *= self._reference_gain(s)  # the reference enters the armature equation
            y = picks @ np.linalg.solve(a, b)[:nq]
            y[speed] *= s
            out[:, :, k] = y
        return out

    def poles(self) -> np.ndarray:
        """Eigenvalues [1/s] (states q, dq/dt, I, int e dt; open: three more zeros)."""
        sp, fm, e = self.spec, self.fm, self.select
        nq, n = self.ndof, sp.gear_ratio
        kpv = sp.velocity_gain if self.loop != "open" else 0.0
        tiv = sp.velocity_integral_time
        kpp = sp.position_gain if self.loop == "position" else 0.0
        minv = np.linalg.inv(fm.mass)
        a = np.zeros((2 * nq + 6, 2 * nq + 6))
        q, v, i, z = (slice(0, nq), slice(nq, 2 * nq), slice(2 * nq, 2 * nq + 3),
                      slice(2 * nq + 3, 2 * nq + 6))
        a[q, v] = np.eye(nq)
        a[v, q] = -minv @ fm.stiffness
        a[v, v] = -minv @ self.friction
        a[v, i] = sp.torque_constant * minv @ e
        # e = -kpp n th_m - w_m (no reference; kpp = 0 without the position loop)
        de_dq, de_dv = -kpp * n * e.T, -e.T
        lw = sp.winding_inductance
        a[i, q] = kpv * de_dq / lw
        a[i, v] = (kpv * de_dv - sp.torque_constant * e.T) / lw
        a[i, i] = -sp.winding_resistance / lw * np.eye(3)
        a[i, z] = kpv / (tiv * lw) * np.eye(3)
        a[z, q], a[z, v] = de_dq, de_dv
        return np.linalg.eigvals(a)


def lumped_response(
    spec: RotaryDeltaSpec, freqs_hz: np.ndarray, output: str
) -> np.ndarray:
    """The spec's servo loop without the mechanism, ``n^2 J_load`` at the motor.

    From ``position_ref_i`` [rad] to ``arm_i`` [rad] or ``motor_speed_i`` [rad/s]:
    ``(J s + b_m) W = K_t I``, ``(L_w s + R_a) I = U - K_t W``,
    ``U = k_pv (1 + 1/(T_iv s)) (k_pp (theta_ref - n W/s) - W)``; ``arm = n W / s``.
    """
    s = 2j * np.pi * np.asarray(freqs_hz, float)
    sp = spec
    j = sp.rotor_inertia + sp.gear_ratio**2 * sp.lumped_load_inertia
    c = sp.velocity_gain * (1.0 + 1.0 / (sp.velocity_integral_time * s))
    plant = sp.torque_constant / ((j * s + sp.motor_friction)
                                  * (sp.winding_inductance * s + sp.winding_resistance)
                                  + sp.torque_constant**2)  # W / U
    # W = plant c (kpp (ref - n W / s) - W)  ->  W / ref
    w = plant * c * sp.position_gain / (1.0 + plant * c * (1.0 + sp.position_gain
                                                             * sp.gear_ratio / s))
    return w if output.startswith("motor_speed") else sp.gear_ratio * w / s


POSES = {
    "home": (0.0, 0.0, -0.55),
    "p2": (0.10, -0.05, -0.60),
    "p3": (-0.12, 0.08, -0.48),
}
"""The spec's check poses [m]."""


def _main() -> None:  # pragma: no cover - report printer
    base = RotaryDeltaSpec()
    print("IK home [deg]:", np.degrees(inverse(base, np.array(POSES["home"]))))
    print(
        "pinned rod f1 FE(16) / exact:",
        pinned_rod_frequencies(base, 16)[0],
        pinned_rod_frequency_exact(base),
    )
    print(
        "clamped arm + tip mass FE(16) / exact:",
        clamped_tip_mass_frequency(base, 16),
        clamped_tip_mass_frequency_exact(base),
    )
    for flex in (False, True):
        for axial in ("rigid", "elastic"):
            sp = RotaryDeltaSpec(arm_flexible=flex, rod_axial=axial)
            model = FERotaryDelta(sp, n_elements=24)
            print(f"\narms {'flexible' if flex else 'rigid'}, rods axially {axial}")
            for name, pose in POSES.items():
                f = model.frequencies(np.array(pose), count=20)
                print(f"  {name} {pose}:")
                print("   ", " ".join(f"{x:8.3f}" for x in f[:10]))
                print("   ", " ".join(f"{x:8.3f}" for x in f[10:20]))


if __name__ == "__main__":  # pragma: no cover
    _main()
