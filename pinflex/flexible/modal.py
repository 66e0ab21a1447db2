r"""Static equilibrium and modal analysis of the mechanical subsystem.

The mechanical subsystem is the closed-loop mechanism with its flexible links,
plus, per actuator, the gearbox spring and the motor rotor (servo loops open,
no electrics): coordinates ``x = (dq, deta, theta_m)``. About a static
equilibrium under gravity (the drives holding it with constant motor torques)
the undamped linearization on the constraint manifold is

    N^T M N r'' + N^T K N r = 0,      N = null(J),

with ``K`` the Hessian of ``V - lambda^T phi`` (gravity, elastic energy,
gearbox springs, and the geometric stiffness of the closure forces). Its
eigenvalues are the natural frequencies; the motors being free, the mechanism
has as many rigid-body modes as actuators, left out of the result.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
import scipy.linalg

from pinflex._display import modes_html, short_repr, span
from pinflex.exceptions import AssemblyError, ConfigError
from pinflex.flexible.mechanism import FlexibleMechanism
from pinflex.flexible.potential import StaticFunctions, StaticTerms
from pinflex.linear.nullspace import null_space

log = logging.getLogger(__name__)

RIGID_BODY_HZ = 1.0
"""Modes below this frequency [Hz] are rigid-body modes and left out."""

SHARES_KEPT = 6
"""How many of the largest kinetic-energy shares each mode keeps (for labels and reports)."""

EQUILIBRIUM_TOLERANCE = 1e-10
"""Force balance accepted at the static equilibrium [N]."""


@dataclass(frozen=True)
class Equilibrium:
    """Static equilibrium of the flexible mechanism under gravity."""

    q: np.ndarray
    eta: np.ndarray
    constraint_forces: np.ndarray  # lambda [N], 3 per closure
    actuator_forces: np.ndarray  # [N] or [N m], actuator order
    iterations: int
    residual: float  # [N]
    terms: StaticTerms | None = None  # gradient, Hessian, closures at the solution


@dataclass(frozen=True)
class ModalResult:
    """Natural frequencies and mode shapes of the mechanical subsystem at one pose."""

    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray  # modal damping estimate phi^T C phi / (2 omega)
    labels: list[str]
    shapes: np.ndarray  # (n_coords, n_modes) in (v, eta, theta_m), mass-normalised
    coordinate_names: list[str]
    rigid_body_modes: int
    equilibrium: Equilibrium
    energy_shares: list[dict[str, float]] = field(default_factory=list)

    def __repr__(self) -> str:
        return short_repr("ModalResult", modes=len(self.frequencies_hz),
                          frequencies=span(self.frequencies_hz, "Hz"),
                          rigid_body_modes=self.rigid_body_modes,
                          coordinates=len(self.coordinate_names))

    def _repr_html_(self) -> str:
        return modes_html(f"{len(self.frequencies_hz)} mechanical modes",
                          self.frequencies_hz, self.damping_ratios, self.labels)


class MechanicalModes:
    """Static equilibrium and modal analysis of a flexible mechanism with its drives.

    Not thread-safe: it owns Pinocchio ``Data`` and CasADi evaluation buffers; use one
    instance per thread (results are immutable and may be shared).

    Args:
        mech: the flexible mechanism.
        tracked_link: link whose origin can be held at a pose (e.g. ``"platform"``).
    """

    def __init__(self, mech: FlexibleMechanism, tracked_link: str | None = None) -> None:
        self.mech = mech
        self.tracked_link = tracked_link
        self.static = StaticFunctions(mech, tracked_link)
        self.robot = mech.robot
        self.actuators = self.robot.actuated
        for act in self.actuators:
            for key in ("gear_stiffness", "gear_ratio", "transmission", "rotor_inertia"):
                if key not in act.drive:
                    raise ConfigError(
                        f"actuator '{act.actuator.name}' lacks the drive parameter '{key}'",
                        key=key,
                    )
        self.n_act = len(self.actuators)
        self.selection = np.zeros((mech.nx, self.n_act))
        for i, act in enumerate(self.actuators):
            self.selection[act.idx_v, i] = 1.0
        model = self.robot.model
        self._bodies = [
            (jid, _body_name(model, jid))
            for jid in range(1, model.njoints)
            if mech.model.inertias[jid].mass > 0.0
        ]
        inertias = [mech.model.inertias[jid] for jid, _ in self._bodies]
        self._body_inertia = np.array([i.matrix() for i in inertias]).reshape(-1, 6, 6)
        self._com_velocity = np.array([_com_velocity_map(i.lever) for i in inertias]).reshape(
            -1, 3, 6)
        self._share_names, self._share_groups, self._share_mask = self._share_layout()
        self.coordinate_names = (
            self.robot.velocity_names()
            + mech.coordinate_names()
            + [f"{a.actuator.name}.rotor" for a in self.actuators]
        )

    # ------------------------------------------------------------- equilibrium
    def equilibrium(
        self,
        q_guess: np.ndarray,
        pose: np.ndarray | None = None,
        lam_guess: np.ndarray | None = None,
        force_guess: np.ndarray | None = None,
        max_iterations: int = 20,
    ) -> Equilibrium:
        """Static equilibrium under gravity, springs and elastic forces.

        With ``pose`` [m] the tracked link's origin is held there by the actuator
        forces (unknowns, returned); without it the mechanism is passive (no
        actuator force) and finds its own rest position. Newton's method on
        ``grad V - J^T lambda - S f = 0``, ``phi = 0`` (and ``p(link) = pose``)
        with the exact Hessian; redundant closures are handled by least squares.

        Raises:
            AssemblyError: no convergence.
        """
        mech = self.mech
        nx, nc = mech.nx, mech.n_constraints
        held = pose is not None
        if held and self.tracked_link is None:
            raise ConfigError(
                "a pose needs a tracked link: MechanicalModes(mech, tracked_link=...)"
            )
        q = np.asarray(q_guess, float).copy()
        eta = np.zeros(mech.nf)
        lam = np.zeros(nc) if lam_guess is None else np.asarray(lam_guess, float).copy()
        force = np.zeros(self.n_act) if force_guess is None else np.asarray(force_guess, float)
        force = force.copy() if held else np.zeros(self.n_act)
        sel = self.selection
        norm = np.inf
        redundant: bool | None = None
        for it in range(max_iterations + 1):
            t = self.static(q, eta, lam)
            parts = [t.gradient - sel @ force, t.residual]
            if held:
                parts.append(t.position - np.asarray(pose, float))
            res = np.concatenate(parts)
            norm = float(np.max(np.abs(res)))
            if not np.isfinite(norm):
                break
            if norm <= EQUILIBRIUM_TOLERANCE:
                return Equilibrium(q, eta, lam, force, it, norm, t)
            kkt = self.static_kkt(t, held)
            if redundant is None:
                redundant = nc > 0 and np.linalg.matrix_rank(t.jacobian) < nc
            if redundant or not held:
                # redundant closures, or neutral directions of a passive mechanism
                step = np.linalg.lstsq(kkt, -res, rcond=1e-12)[0]
            else:
                step = np.linalg.solve(kkt, -res)
            q = pin.integrate(mech.model, q, step[: mech.nv])
            eta = eta + step[mech.nv : nx]
            lam = lam + step[nx : nx + nc]
            if held:
                force = force + step[nx + nc :]
        raise AssemblyError(
            f"the static equilibrium did not converge in {max_iterations} Newton iterations "
            f"(force residual {norm:.3g} N)"
        )

    def terms_at(self, eq: Equilibrium) -> StaticTerms:
        """The static terms at an equilibrium.

        Its own (evaluated at the same q, eta, lambda when it converged), else evaluated now.
        """
        if eq.terms is not None:
            return eq.terms
        return self.static(eq.q, eq.eta, eq.constraint_forces)

    def static_kkt(self, terms: StaticTerms, held: bool) -> np.ndarray:
        """Jacobian of the static balance in (dx, dlambda[, df]) (the Newton matrix).

        Rows ``grad V - J^T lambda - S f`` (nx), ``phi`` (nc) and, with the pose ``held``,
        the tracked link's position (3); columns x, lambda and the actuator forces f.
        """
        nx, nc = self.mech.nx, self.mech.n_constraints
        na = self.n_act if held else 0
        kkt = np.zeros((nx + nc + (3 if held else 0), nx + nc + na))
        kkt[:nx, :nx] = terms.hessian
        kkt[:nx, nx : nx + nc] = -terms.jacobian.T
        kkt[nx : nx + nc, :nx] = terms.jacobian
        if held:
            kkt[:nx, nx + nc :] = -self.selection
            kkt[nx + nc :, :nx] = terms.position_jacobian
        return kkt

    # ------------------------------------------------------------------ modes
    def matrices(self, eq: Equilibrium) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Mass, stiffness, damping and constraint Jacobian of (v, eta, theta_m) at ``eq``."""
        mech = self.mech
        nx, na = mech.nx, self.n_act
        n = nx + na
        zeros_v, zeros_f = np.zeros(mech.nv), np.zeros(mech.nf)
        mass_x = mech.mass_matrix(eq.q, eq.eta)
        terms = self.terms_at(eq)
        mass = np.zeros((n, n))
        stiff = np.zeros((n, n))
        damp = np.zeros((n, n))
        mass[:nx, :nx] = mass_x
        stiff[:nx, :nx] = terms.hessian
        for fl in mech.links:
            sl = slice(mech.nv + fl.eta.start, mech.nv + fl.eta.stop)
            damp[sl, sl] = fl.body.damping_matrix
        if mech.springs:
            mech.equations(eq.q, zeros_v, eq.eta, zeros_f)
            for spring, att1, att2 in mech.springs:
                x1, j1, _ = mech._point_terms(att1, zeros_v, eq.eta, zeros_f)
                x2, j2, _ = mech._point_terms(att2, zeros_v, eq.eta, zeros_f)
                u = (x1 - x2) / np.linalg.norm(x1 - x2)
                jd = u @ (j1 - j2)
                damp[:nx, :nx] += spring.damping * np.outer(jd, jd)
        for i, act in enumerate(self.actuators):
            p = act.drive
            k_g, ratio, ell = p["gear_stiffness"], p["gear_ratio"], p["transmission"]
            s, r = act.idx_v, nx + i
            mass[r, r] = p["rotor_inertia"]
            damp[r, r] = p.get("friction", 0.0)
            stiff[s, s] += k_g / ell**2
            stiff[s, r] -= k_g * ratio / ell
            stiff[r, s] -= k_g * ratio / ell
            stiff[r, r] += k_g * ratio**2
        jac = np.zeros((mech.n_constraints, n))
        jac[:, :nx] = terms.jacobian
        return mass, 0.5 * (stiff + stiff.T), damp, jac

    def modes(self, eq: Equilibrium, count: int | None = None) -> ModalResult:
        """Undamped natural frequencies and mass-normalised shapes at an equilibrium."""
        mass, stiff, damp, jac = self.matrices(eq)
        basis = null_space(jac)
        m_r = basis.T @ mass @ basis
        k_r = basis.T @ stiff @ basis
        lam, vec = scipy.linalg.eigh(k_r, 0.5 * (m_r + m_r.T), check_finite=False)
        omega = np.sqrt(np.clip(lam, 0.0, None))
        freq = omega / (2.0 * np.pi)
        if np.any(lam < -((2 * np.pi * RIGID_BODY_HZ) ** 2)):
            log.warning("negative stiffness eigenvalue: the equilibrium is unstable")
        elastic = freq >= RIGID_BODY_HZ
        n_rigid = int(np.count_nonzero(~elastic))
        shapes = basis @ vec[:, elastic]
        freq = freq[elastic]
        omega = omega[elastic]
        if count is not None:
            freq, omega, shapes = freq[:count], omega[:count], shapes[:, :count]
        zeta = np.sum(shapes * (damp @ shapes), axis=0) / (2.0 * omega)
        shares = self._energy_shares(eq.q, mass, shapes)
        labels = [_label(s) for s in shares]
        return ModalResult(
            freq, zeta, labels, shapes, self.coordinate_names, n_rigid, eq, shares
        )

    def _share_layout(self) -> tuple[list[str], np.ndarray, np.ndarray]:
        """What the kinetic-energy shares are of, and the blocks of the coordinates they sum.

        Returns the share names in table order (bodies x, y, z; flexible-link blocks, each
        a bending plane or the axial mode; rotors), then for the blocks and rotors a 0/1
        matrix (blocks, n_coords) of the coordinates (v, eta, theta_m) of each, and the
        0/1 mask (n_coords, n_coords) of the mass entries within one block.
        """
        mech = self.mech
        n = mech.nx + self.n_act
        names = [f"{name} {axis}" for _, name in self._bodies for axis in "xyz"]
        blocks: list[range] = []
        for fl in mech.links:
            first = mech.nv + fl.eta.start
            per_plane = fl.body.shapes_per_plane
            name = fl.name.replace("_", " ")
            names += [f"{name} bending plane 1", f"{name} bending plane 2"]
            blocks += [range(first, first + per_plane),
                       range(first + per_plane, first + 2 * per_plane)]
            if fl.body.spec.axial_mode:
                names.append(f"{name} axial")
                blocks.append(range(first + 2 * per_plane, first + 2 * per_plane + 1))
        for i, act in enumerate(self.actuators):
            names.append(act.actuator.name.replace("_", " "))
            blocks.append(range(mech.nx + i, mech.nx + i + 1))
        groups = np.zeros((len(blocks), n))
        for k, block in enumerate(blocks):
            groups[k, list(block)] = 1.0
        return names, groups, groups.T @ groups

    def _energy_shares(
        self, q: np.ndarray, mass: np.ndarray, shapes: np.ndarray
    ) -> list[dict[str, float]]:
        """Per mode, fractions of the kinetic energy by what moves (bodies, rod planes, rotors).

        A body's energy is ``1/2 t^T I t`` with ``t`` its twist (LOCAL) in the mode; it
        counts for the world axis along which its centre of mass moves most. A link
        block's is ``1/2 e^T M_ee e`` over its own coordinates, a rotor's
        ``1/2 J_m theta_m^2``.
        """
        mech, model = self.mech, self.mech.model
        data = mech.data_kin
        nv = mech.nv
        n_modes = shapes.shape[1]
        pin.computeJointJacobians(model, data, q)
        ref = pin.ReferenceFrame.LOCAL
        jac = np.array([pin.getJointJacobian(model, data, jid, ref) for jid, _ in self._bodies])
        twist = (jac.reshape(-1, nv) @ shapes[:nv]).reshape(len(self._bodies), 6, n_modes)
        energy = 0.5 * np.sum(twist * (self._body_inertia @ twist), axis=1)  # (bodies, modes)
        rotation = np.array([data.oMi[jid].rotation for jid, _ in self._bodies])
        lin = (rotation.reshape(-1, 3, 3) @ self._com_velocity) @ twist  # world, at the CoM
        axis = np.argmax(np.abs(lin), axis=1)  # (bodies, modes)
        body_rows = np.where(axis[:, None, :] == np.arange(3)[None, :, None],
                             energy[:, None, :], 0.0).reshape(-1, n_modes)
        block_rows = 0.5 * self._share_groups @ (shapes * ((self._share_mask * mass) @ shapes))
        table = np.vstack([body_rows, block_rows])
        table = table / np.maximum(table.sum(axis=0), 1e-300)
        names = self._share_names
        top = np.argsort(-table, axis=0)[:SHARES_KEPT]
        values = np.take_along_axis(table, top, axis=0).T.tolist()  # plain floats: fast
        return [
            {names[i]: value for i, value in zip(rows, vals, strict=True) if value > 1e-6}
            for rows, vals in zip(top.T.tolist(), values, strict=True)
        ]


def _com_velocity_map(lever: np.ndarray) -> np.ndarray:
    """``(3, 6)``: a twist (linear, angular) at a body's origin -> its CoM velocity ``v + w x c``.

    ``lever``: the CoM ``c`` in the body frame [m].
    """
    cx, cy, cz = (float(c) for c in lever)
    return np.array([[1.0, 0.0, 0.0, 0.0, cz, -cy],
                     [0.0, 1.0, 0.0, -cz, 0.0, cx],
                     [0.0, 0.0, 1.0, cy, -cx, 0.0]])


def _body_name(model: pin.Model, jid: int) -> str:
    for frame in model.frames:
        if frame.parentJoint == jid and frame.type == pin.FrameType.BODY:
            return frame.name.replace("_", " ")
    return model.names[jid].replace("_", " ")  # pragma: no cover


def _label(shares: dict[str, float]) -> str:
    """'what moves most' in words: the largest share, and the second if comparable."""
    items = list(shares.items())
    if not items:
        return "?"
    label = items[0][0]
    if len(items) > 1 and items[1][1] >= 0.3 * items[0][1]:
        label = f"{label} / {items[1][0]}"
    return label
