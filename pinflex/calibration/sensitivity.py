r"""Exact parameter sensitivities of a robot's mechanical modes at a moving equilibrium.

The robot is any :class:`~pinflex.flexible.robot.Robot` (a Delta kind, a URDF
robot). The mechanical subsystem (:mod:`pinflex.flexible.modal`) has full coordinates
``z = (v, eta, theta_m)`` (n), mass ``M``, stiffness ``K`` (the Hessian of
``V - lambda^T phi`` in the chart ``q = q0 (+) dq`` plus the gearbox springs) and
closure Jacobian ``J`` (zero rotor columns), all at the static equilibrium
``(x0, lambda0, f0)`` that holds the end effector at a pose. A mode satisfies
``K phi - w^2 M phi = J^T mu``, ``J phi = 0``, ``phi^T M phi = 1``; differentiating
these (the constrained basis ``N(p)`` moves with ``J``) gives exactly

    d w^2 / dp = phi^T (K' - w^2 M') phi - 2 mu^T J' phi,
    mu = least-squares solution of J^T mu = (K - w^2 M) phi,

with the TOTAL derivatives (primes)

    K' = dK/dp + D_x K[x'] + D_lambda K[lambda'],   M' = dM/dp + D_x M[x'],
    J' = dJ/dp + D_x J[x'].

``dK/dp``, ``dM/dp``, ``dg/dp`` are the analytic partials at fixed coordinates
(:meth:`ExactSensitivity.partials`); ``(x', lambda', f')`` is the equilibrium
shift from the implicit function theorem on the Newton system of
:meth:`MechanicalModes.equilibrium <pinflex.flexible.modal.MechanicalModes.equilibrium>`,

    [H  -J^T  -S] [x'     ]     [dg/dp  ]
    [J   0     0] [lambda'] = - [dphi/dp],     g = grad V - J^T lambda - S f,
    [P   0     0] [f'     ]     [dpos/dp]

(pose held, ``P`` the end-effector position Jacobian); and the directional
derivatives ``D_x``, ``D_lambda`` are CasADi forward derivatives of the exact
SX expressions of :class:`~pinflex.flexible.potential.StaticFunctions` (``H``, ``J``) and
:class:`~pinflex.flexible.symbolic_model.SymbolicMechanism` (``M``). Nothing is
differenced. The chart derivative equals the derivative in ``q0`` because every
joint has one degree of freedom (``q0 (+) dq = q0 + dq``; checked).

Which partial a key has is what it moves in the robot model
(:func:`pinflex.calibration.keys.key_effect`), not its name:

- ``drive`` (a gearbox/rotor parameter k_g [N m/rad], n [-], l [m] or J_m
  [kg m^2] of some actuators): the entries ``K_ss += k_g/l^2``,
  ``K_sr = K_rs -= k_g n/l``, ``K_rr += k_g n^2``, ``M_rr = J_m`` of those
  actuators (``l = 1`` for a revolute drive); the equilibrium does not depend
  on them.
- ``modulus`` (flexible links' E [Pa]): their modal stiffness (bending
  ``prop. to E I``, axial ``E A / L``) scaled by ``dE/dp / E``;
  ``dg/dp = (dK_el/dp) eta0``.
- ``section`` (:data:`~pinflex.calibration.keys.TUBE_AT_FIXED_MASS`, the outer
  diameter D [m] of a round tube of unchanged mass, hence fixed A):
  ``I = (A/16)(2 D^2 - 4 A/pi)``, ``dI/dD = A D / 4``, the bending stiffness and
  the section inertia ``J_sec = rho L diag(2 I, I, I)`` (entering ``M`` as
  ``J_w^T J_sec J_w`` with the link frame's angular Jacobian). The link
  inertia of the URDF also changes with D, but the flexible mechanism removes
  it together with the beam's own (the remainder is zero): no net effect.
- ``mass`` (rigid link inertias, affine in the key, on joints no flexible link
  carries): ``dM/dp``, ``dg/dp`` (gravity) and ``dK/dp`` (gravity Hessian) are
  Pinocchio's CRBA, generalized gravity and its derivatives on a model holding
  only the derivative inertias ``dI/dp``.
- ``unseen`` (winding, supply, torque constant, friction, limits, damping,
  controller gains): not part of the undamped mechanical subsystem; zero.

No exact key moves the closures or the end-effector position at fixed
coordinates (``dJ/dp = dphi/dp = dpos/dp = 0``). Units: derivatives are per unit
of the parameter (SI); eigenvalues ``w^2`` in rad^2/s^2.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import casadi as ca
import numpy as np
import pinocchio as pin

from pinflex.calibration import keys as _keys
from pinflex.calibration.keys import KeyEffect, key_effect, spatial_inertia
from pinflex.exceptions import ConfigError
from pinflex.flexible.modal import Equilibrium
from pinflex.flexible.potential import StaticTerms
from pinflex.flexible.robot import Robot
from pinflex.flexible.symbolic_model import SymbolicMechanism

TUBE_AT_FIXED_MASS = _keys.TUBE_AT_FIXED_MASS
"""Outer diameter [m] of a tube rod of unchanged mass (= calibration.TUBE_AT_FIXED_MASS)."""


@dataclass(frozen=True)
class Partials:
    """Partial derivatives w.r.t. one parameter at fixed coordinates ``(x, lambda, f)``.

    Attributes:
        key: the parameter.
        mass: dM/dp (n, n) over (v, eta, theta_m) [kg (or kg m, kg m^2) per unit].
        stiffness: dK/dp (n, n) [N/m (or N, N m) per unit].
        force: d(grad V)/dp (nx) at fixed x: the partial of the equilibrium residual
            ``g`` [N (or N m) per unit]. ``dphi/dp``, ``dJ/dp``, ``dpos/dp`` are zero.
    """

    key: str
    mass: np.ndarray
    stiffness: np.ndarray
    force: np.ndarray


@dataclass(frozen=True)
class EquilibriumShift:
    """Derivative of the equilibrium w.r.t. one parameter (pose held).

    Attributes:
        dx: tangent (dq, deta) (nx) [coordinate units per unit of p].
        constraint_forces: d lambda / dp (nc) [N per unit].
        actuator_forces: d f / dp (n_act) [N per unit].
    """

    dx: np.ndarray
    constraint_forces: np.ndarray
    actuator_forces: np.ndarray


@dataclass(frozen=True)
class TotalDerivatives:
    """Total derivatives of the mechanical matrices along the equilibrium, one parameter.

    Attributes:
        key: the parameter.
        shift: the equilibrium shift.
        mass, stiffness: M', K' (n, n) per unit of p.
        jacobian: J' (nc, n) per unit of p.
    """

    key: str
    shift: EquilibriumShift
    mass: np.ndarray
    stiffness: np.ndarray
    jacobian: np.ndarray


class ExactSensitivity:
    """Exact eigenvalue sensitivities of a robot's mechanical modes at one held pose.

    Builds two CasADi forward-derivative Functions (~0.15 s): of the static terms
    (H, J in ``(q0, eta0, lambda)``) and of the mass matrix ``M(q, eta)``.

    Args:
        robot: the robot (built from a robot file: ``robot.params``).
        equilibrium: its equilibrium at the pose (``robot.equilibrium(pose)``).
        effects: what each key moves (:func:`~pinflex.calibration.keys.key_effect`);
            a key not given is probed on ``robot.params`` when first needed.

    Attributes:
        mass, stiffness, jacobian: M, K (n, n) and J (nc, n) at the equilibrium.
        terms: the static terms there.
        nv, nx, n: sizes of v, (v, eta) and (v, eta, theta_m).

    Raises:
        ConfigError: a joint with more than one degree of freedom.
    """

    def __init__(self, robot: Robot, equilibrium: Equilibrium,
                 effects: Mapping[str, KeyEffect] | None = None) -> None:
        self.robot, self.equilibrium = robot, equilibrium
        modes = robot.mechanical_modes
        mech = self.mech = modes.mech
        if mech.model.nq != mech.model.nv:
            raise ConfigError("exact sensitivities need 1-dof joints (nq = nv)", key="joints")
        symbolic = SymbolicMechanism(mech)  # raises ConfigError for other joints
        self._mass_fwd = ca.Function(
            "mass", [symbolic.q, symbolic.eta], [symbolic.mass]).forward(1)
        self._static = modes.static.function
        self._static_fwd = self._static.forward(1)
        eq = equilibrium
        self._nominal = self._static(eq.q, eq.eta, eq.constraint_forces)
        self.terms: StaticTerms = modes.terms_at(eq)
        self.mass, self.stiffness, _, self.jacobian = modes.matrices(eq)
        self.nv, self.nx, self.n_act = mech.nv, mech.nx, modes.n_act
        self.n = self.nx + self.n_act
        self.selection = modes.selection
        self._effects: dict[str, KeyEffect] = dict(effects or {})
        self._cache: dict[str, TotalDerivatives] = {}

    def effect(self, key: str) -> KeyEffect:
        """What ``key`` moves in the robot (probed once on ``robot.params``)."""
        if key not in self._effects:
            params = getattr(self.robot, "params", None)
            if params is None:
                raise ConfigError(f"'{key}': the robot was not built from a robot file, so its "
                                  "keys cannot be probed", key=key)
            self._effects[key] = key_effect(params, key, self.robot)
        return self._effects[key]

    # --------------------------------------------------------------- partials
    def partials(self, key: str) -> Partials:
        """dM/dp, dK/dp and dg/dp at fixed coordinates (module docstring).

        Raises:
            ConfigError: the key has no exact partial on this robot (naming why).
        """
        mass = np.zeros((self.n, self.n))
        stiff = np.zeros((self.n, self.n))
        force = np.zeros(self.nx)
        effect = self.effect(key)
        if effect.kind == _keys.DRIVE:
            self._drive_partials(key.partition(".")[2], effect.actuators, mass, stiff)
        elif effect.kind in (_keys.MODULUS, _keys.SECTION):
            self._link_partials(effect, stiff, force, mass)
        elif effect.kind == _keys.MASS:
            self._body_mass_partials(effect, mass, stiff, force)
        elif effect.kind != _keys.UNSEEN:
            raise ConfigError(f"'{key}' has no exact sensitivities on this robot: "
                              f"{effect.reason}", key=key)
        return Partials(key, mass, stiff, force)

    def _drive_partials(self, name: str, actuators: Sequence[int], mass: np.ndarray,
                        stiff: np.ndarray) -> None:
        acts = self.robot.mechanical_modes.actuators
        for i in actuators:
            p = acts[i].drive
            k_g, ratio, ell = p["gear_stiffness"], p["gear_ratio"], p["transmission"]
            s, r = acts[i].idx_v, self.nx + i
            if name == "rotor_inertia":
                mass[r, r] += 1.0
                continue
            d_ss, d_sr, d_rr = {  # d/dp of (k_g/l^2, -k_g n/l, k_g n^2)
                "gear_stiffness": (1.0 / ell**2, -ratio / ell, ratio**2),
                "gear_ratio": (0.0, -k_g / ell, 2.0 * k_g * ratio),
                "transmission": (-2.0 * k_g / ell**3, k_g * ratio / ell**2, 0.0),
            }[name]
            stiff[s, s] += d_ss
            stiff[s, r] += d_sr
            stiff[r, s] += d_sr
            stiff[r, r] += d_rr

    def _link_partials(self, effect: KeyEffect, stiff: np.ndarray, force: np.ndarray,
                       mass: np.ndarray) -> None:
        mech, nv, eta0 = self.mech, self.nv, self.equilibrium.eta
        model = mech.model
        data = model.createData()
        tube = effect.kind == _keys.SECTION
        if tube:
            pin.computeJointJacobians(model, data, self.equilibrium.q)
            pin.updateFramePlacements(model, data)
        for fl in mech.links:
            if fl.name not in effect.moduli and fl.name not in effect.links:
                continue
            spec = fl.body.spec
            sec, n = spec.section, spec.modes_per_plane
            if tube:
                if not (np.isclose(sec.iy, sec.iz, rtol=1e-12, atol=0.0)
                        and np.isclose(sec.polar, 2.0 * sec.iy, rtol=1e-12, atol=0.0)):
                    raise ConfigError(f"'{effect.key}' needs a round section of flexible link "
                                      f"'{fl.name}'", key=effect.key)
                diameter = np.sqrt(8.0 * sec.iy / sec.area + 2.0 * sec.area / np.pi)
                d_second = sec.area * diameter / 4.0  # dI/dD at fixed A [m^3]
                d_ln_ei, d_ln_ea = d_second / sec.iy, 0.0
                d_jsec = spec.density * spec.length * np.diag(
                    [2.0 * d_second, d_second, d_second])
                jw = pin.getFrameJacobian(model, data, fl.frame, pin.ReferenceFrame.LOCAL)[3:]
                mass[:nv, :nv] += jw.T @ d_jsec @ jw
            else:
                d_ln_ei = d_ln_ea = effect.moduli[fl.name] / spec.youngs_modulus
            k = np.diag(fl.body.stiffness_matrix)
            scale = np.full(fl.body.nf, d_ln_ei)
            if spec.axial_mode:
                scale[2 * n] = d_ln_ea
            dk = k * scale
            sl = slice(nv + fl.eta.start, nv + fl.eta.stop)
            stiff[sl, sl] += np.diag(dk)
            force[sl] += dk * eta0[fl.eta]

    def _body_mass_partials(self, effect: KeyEffect, mass: np.ndarray, stiff: np.ndarray,
                            force: np.ndarray) -> None:
        model = pin.Model(self.mech.model)
        for jid in range(model.njoints):
            model.inertias[jid] = pin.Inertia.Zero()
        for jid, d_inertia in effect.inertias.items():
            model.inertias[jid] = spatial_inertia(d_inertia)
        data = model.createData()
        q, nv = self.equilibrium.q, self.nv
        m_vv = pin.crba(model, data, q)
        mass[:nv, :nv] = np.triu(m_vv) + np.triu(m_vv, 1).T
        force[:nv] = pin.computeGeneralizedGravity(model, data, q)
        d_grav = pin.computeGeneralizedGravityDerivatives(model, data, q)
        stiff[:nv, :nv] = 0.5 * (d_grav + d_grav.T)

    # ------------------------------------------------------------ equilibrium
    def equilibrium_shift(self, partials: Partials) -> EquilibriumShift:
        """(x', lambda', f') from the implicit function theorem (module docstring)."""
        t, nx = self.terms, self.nx
        nc = t.jacobian.shape[0]
        kkt = self.robot.mechanical_modes.static_kkt(t, held=True)
        rhs = -np.concatenate([partials.force, np.zeros(nc + 3)])
        square = kkt.shape[0] == kkt.shape[1]
        if square and (nc == 0 or np.linalg.matrix_rank(t.jacobian) == nc):
            step = np.linalg.solve(kkt, rhs)
        else:  # redundant closures, as in the equilibrium's Newton steps
            step = np.linalg.lstsq(kkt, rhs, rcond=1e-12)[0]
        return EquilibriumShift(step[:nx], step[nx : nx + nc], step[nx + nc :])

    # -------------------------------------------------------- total derivatives
    def static_derivative(self, dx: np.ndarray, dlam: np.ndarray) -> StaticTerms:
        """Directional derivative of every static term along ``(dx, dlambda)`` (CasADi, exact).

        ``gradient`` is then ``H dx - J^T dlambda``, ``hessian`` is ``D_x H[dx] +
        D_lambda H[dlambda]``, ``jacobian`` is ``D_x J[dx]``, ... (same units per unit of
        the direction).
        """
        eq, nv = self.equilibrium, self.nv
        dx = np.asarray(dx, float)
        fwd = self._static_fwd(eq.q, eq.eta, eq.constraint_forces, *self._nominal,
                               dx[:nv], dx[nv:], np.asarray(dlam, float))
        grad, hess, phi, jac, pos, pos_jac = (f.full() for f in fwd)
        return StaticTerms(grad.ravel(), hess, phi.ravel(), jac, pos.ravel(), pos_jac)

    def total_derivatives(self, key: str) -> TotalDerivatives:
        """M', K', J' along the equilibrium (cached per key)."""
        if key in self._cache:
            return self._cache[key]
        part = self.partials(key)
        shift = self.equilibrium_shift(part)
        eq, nv, nx = self.equilibrium, self.nv, self.nx
        dq, deta = shift.dx[:nv], shift.dx[nv:]
        fwd = self.static_derivative(shift.dx, shift.constraint_forces)
        d_hess, d_jac = fwd.hessian, fwd.jacobian
        d_mass = self._mass_fwd(eq.q, eq.eta, self.mass[:nx, :nx], dq, deta).full()
        stiff = part.stiffness.copy()
        stiff[:nx, :nx] += 0.5 * (d_hess + d_hess.T)
        mass = part.mass.copy()
        mass[:nx, :nx] += 0.5 * (d_mass + d_mass.T)
        jac = np.zeros_like(self.jacobian)
        jac[:, :nx] = d_jac
        out = TotalDerivatives(key, shift, mass, stiff, jac)
        self._cache[key] = out
        return out

    def eigenvalue_derivatives(self, shapes: np.ndarray, eigenvalues: np.ndarray,
                               keys: Sequence[str]) -> np.ndarray:
        """Derivatives d w^2 / dp (k, len(keys)) [rad^2/s^2 per unit] of simple modes.

        Args:
            shapes: full-space shapes (n, k) with ``J phi = 0`` (renormalised here to
                ``phi^T M phi = 1``).
            eigenvalues: their w^2 (k) [rad^2/s^2].
            keys: parameters, each with an exact partial on this robot.
        """
        phi = np.asarray(shapes, float).reshape(self.n, -1)
        lam = np.asarray(eigenvalues, float).ravel()
        phi = phi / np.sqrt(np.einsum("ik,ij,jk->k", phi, self.mass, phi))
        resid = self.stiffness @ phi - (self.mass @ phi) * lam
        mu = np.linalg.lstsq(self.jacobian.T, resid, rcond=None)[0]
        out = np.zeros((lam.size, len(keys)))
        for j, key in enumerate(keys):
            tot = self.total_derivatives(key)
            out[:, j] = (np.einsum("ik,ij,jk->k", phi, tot.stiffness, phi)
                         - lam * np.einsum("ik,ij,jk->k", phi, tot.mass, phi)
                         - 2.0 * np.einsum("ik,ij,jk->k", mu, tot.jacobian, phi))
        return out


__all__ = [
    "TUBE_AT_FIXED_MASS",
    "EquilibriumShift",
    "ExactSensitivity",
    "Partials",
    "TotalDerivatives",
]
