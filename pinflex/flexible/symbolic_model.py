r"""The whole flexible mechanism as exact CasADi SX expressions (the Pinocchio bridge).

PyPI's Pinocchio has no ``pinocchio.casadi``; for integrators and
linearizations that need the mechanism inside a CasADi graph, this module
rebuilds the equations of :class:`~pinflex.flexible.mechanism.FlexibleMechanism`
symbolically from the same Pinocchio model:

- rigid bodies (the Pinocchio inertias with the flexible links' rigid inertia
  removed, exactly as ``FlexibleMechanism`` does) by Lagrange's equations of
  ``T_r(q, v) = 1/2 sum (m |v_c|^2 + omega^T I_c omega)`` and their gravity
  potential, with ``v_c``, ``omega`` from
  :class:`~pinflex.rigid.symbolic_kinematics.SymbolicKinematics` by AD
  (``qdot = v`` holds exactly because every joint has one degree of freedom);
- each flexible link through its body equations
  (:attr:`FlexibleBody.dynamics <pinflex.flexible.body.FlexibleBody.dynamics>`)
  driven by its frame twist ``nu_b = J_b(q) v`` and ``nudot = J_b a + (dnu_b/dq) v``;
- closures ``phi(q, eta)`` (points on flexible links through
  :meth:`FlexibleBody.point`), ``J = dphi/dx`` and
  ``gamma = (d(J xd)/dx) xd``, so that ``J xdd + gamma = d^2 phi/dt^2``.

With ``x = (q, eta)``, ``xd = (v, etad)``: ``M(x) xdd + h(x, xd) = Q + J^T lambda``,
``h`` holding Coriolis, gravity, elastic and modal damping forces (SI units).
Only 1-dof joints are supported (:class:`~pinflex.exceptions.ConfigError` otherwise).
"""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from pinflex.exceptions import ConfigError
from pinflex.flexible.carried import (
    Mechanism,
    attachment_point,
    carried_kinematics,
    link_frame,
    rigid_bodies,
)


def drift(phi: ca.SX, x: ca.SX, xd: ca.SX) -> ca.SX:
    """``gamma = (d(J xd)/dx) xd`` of ``phi(x)``, ``J = dphi/dx``: ``d^2 phi/dt^2 - J xdd``.

    Two forward directional derivatives of ``phi`` along ``xd``, never through the
    Jacobian matrix: 60 % fewer operations than ``jtimes(J xd, x, xd)`` for the closures
    of the flexible-arm rotary Delta (4 565 against 11 531; 15 % of the mechanism's
    equations), the same value to round-off.
    """
    return ca.jtimes(ca.jtimes(phi, x, xd), x, xd)


def _vee(s: ca.SX) -> ca.SX:
    """Axial vector of the skew part of a 3x3 matrix."""
    return 0.5 * ca.vertcat(s[2, 1] - s[1, 2], s[0, 2] - s[2, 0], s[1, 0] - s[0, 1])


class SymbolicMechanism:
    """Exact SX equations of motion, energies and closures of a flexible mechanism.

    Args:
        mech: the numeric flexible mechanism (its model, links and closures are reused).

    Attributes:
        q, eta, v, etad: SX symbols (nq = nv, nf, nv, nf).
        mass, bias: M (nx, nx) and h (nx) expressions.
        residual, jacobian, drift: phi (nc) [m], J (nc, nx), gamma (nc) [m/s^2].
        kinetic, potential: T and V (gravity + elastic) [J].
        function: ``(q, eta, v, etad) -> (M, h, phi, J, gamma)``.
    """

    def __init__(self, mech: Mechanism) -> None:
        model = mech.model
        for jid in range(1, model.njoints):
            joint = model.joints[jid]
            if joint.nq != 1 or joint.nv != 1:
                raise ConfigError(
                    f"joint '{model.names[jid]}' ({joint.shortname()}) has nq={joint.nq}, "
                    f"nv={joint.nv}; the symbolic model needs 1-dof joints only",
                    key=model.names[jid],
                )
        self.mech = mech
        nv, nf = model.nv, mech.nf
        self.nv, self.nf, self.nx = nv, nf, nv + nf
        q = self.q = ca.SX.sym("q", nv)
        v = self.v = ca.SX.sym("v", nv)
        eta = self.eta = ca.SX.sym("eta", nf)
        etad = self.etad = ca.SX.sym("etad", nf)
        kin, motions = carried_kinematics(mech, q, ca.SX.zeros(nv), eta)
        self.kinematics, self.motions = kin, motions
        gravity = ca.DM(mech.gravity)
        x = ca.vertcat(q, eta)
        xd = ca.vertcat(v, etad)

        # Without carried links nothing rigid depends on eta: the rigid Lagrangian and the
        # link frames are taken in (q, v) alone (the same expressions as before carrying).
        carried = bool(mech.sections)
        xr, xdr = (x, xd) if carried else (q, v)

        # rigid bodies (carried ones included): Lagrange in (xr, xdr)
        t_rigid = ca.SX(0.0)
        v_rigid = ca.SX(0.0)
        for rot, trans, inertia in rigid_bodies(mech, kin, motions):
            com = trans + rot @ ca.DM(inertia.lever)
            v_com = ca.jtimes(com, xr, xdr)
            omega = _vee(rot.T @ ca.jtimes(rot, xr, xdr))
            t_rigid += 0.5 * inertia.mass * ca.dot(v_com, v_com)
            t_rigid += 0.5 * ca.dot(omega, ca.DM(inertia.inertia) @ omega)
            v_rigid -= inertia.mass * ca.dot(gravity, com)
        p_v = ca.gradient(t_rigid, xdr)
        mass_r = ca.jacobian(p_v, xdr)
        bias_r = ca.jtimes(p_v, xr, xdr) - ca.gradient(t_rigid, xr) + ca.gradient(v_rigid, xr)
        if carried:
            mass, bias = mass_r, bias_r
        else:
            mass = ca.SX.zeros(self.nx, self.nx)
            mass[:nv, :nv] = mass_r
            bias = ca.vertcat(bias_r, ca.SX.zeros(nf))

        kinetic = t_rigid
        potential = v_rigid
        self.frames: dict[int, tuple[ca.SX, ca.SX]] = {}
        for k, fl in enumerate(mech.links):
            rot, trans = link_frame(kin, fl.frame)
            self.frames[k] = (rot, trans)
            nu = ca.vertcat(rot.T @ ca.jtimes(trans, xr, xdr),
                            _vee(rot.T @ ca.jtimes(rot, xr, xdr)))
            drift_b = ca.jtimes(nu, xr, xdr)
            e, ed = eta[fl.eta], etad[fl.eta]
            mb, rhs = fl.body.dynamics(nu, e, ed, rot.T @ gravity)
            sl = slice(nv + fl.eta.start, nv + fl.eta.stop)
            # nu = J_b xdr; carried, the frame moves with other links' modes too
            jac_b = ca.jacobian(nu, xdr)
            rows = slice(0, xdr.numel())
            m_rr, m_re, m_ee = mb[:6, :6], mb[:6, 6:], mb[6:, 6:]
            mass[rows, rows] += jac_b.T @ m_rr @ jac_b
            mass[rows, sl] += jac_b.T @ m_re
            mass[sl, rows] += m_re.T @ jac_b
            mass[sl, sl] += m_ee
            bias[rows] += jac_b.T @ (m_rr @ drift_b - rhs[:6])
            bias[sl] += m_re.T @ drift_b - rhs[6:]
            kinetic += fl.body.kinetic_energy(nu, e, ed)
            potential += fl.body.potential_energy(rot, trans, e, gravity)
        self.mass, self.bias = mass, bias
        self.kinetic, self.potential = kinetic, potential

        closures = [self._point(a1) - self._point(a2) for a1, a2 in mech.attachments]
        phi = ca.vertcat(*closures) if closures else ca.SX(0, 1)
        jac = ca.jacobian(phi, x)
        gamma = drift(phi, x, xd)
        self.residual, self.jacobian, self.drift = phi, jac, gamma
        self.function = ca.Function(
            "flexible_mechanism", [q, eta, v, etad], [mass, bias, phi, jac, gamma],
            ["q", "eta", "v", "etad"], ["M", "h", "phi", "J", "gamma"],
        )  # fmt: skip
        self.energy_function = ca.Function(
            "mechanism_energy", [q, eta, v, etad], [kinetic, potential],
            ["q", "eta", "v", "etad"], ["T", "V"],
        )  # fmt: skip

    def _point(self, att) -> ca.SX:
        return attachment_point(self.mech, self.kinematics, att, self.eta, self.frames,
                                self.motions)

    def point_function(self, att) -> ca.Function:
        """(q, eta, v, etad) -> (p [m], dp/dx (3, nx), d2p/dt2 - (dp/dx) xdd [m/s^2]) of a point."""
        x = ca.vertcat(self.q, self.eta)
        xd = ca.vertcat(self.v, self.etad)
        p = self._point(att)
        return ca.Function("attachment", [self.q, self.eta, self.v, self.etad],
                           [p, ca.jacobian(p, x), drift(p, x, xd)])

    def link_position(self, link: str) -> ca.SX:
        """World position of a link's origin [m], an SX expression of ``q``."""
        model = self.mech.model
        if not model.existBodyName(link):
            raise ConfigError(f"the model has no link '{link}'", key=link)
        return link_frame(self.kinematics, model.getFrameId(link, pin.FrameType.BODY))[1]

    def damping_matrix(self) -> np.ndarray:
        """Modal damping matrix over (v, etad) (nx, nx) [N s/m]; its force is inside ``h``."""
        out = np.zeros((self.nx, self.nx))
        for fl in self.mech.links:
            sl = slice(self.nv + fl.eta.start, self.nv + fl.eta.stop)
            out[sl, sl] = fl.body.damping_matrix
        return out


__all__ = ["SymbolicMechanism"]
