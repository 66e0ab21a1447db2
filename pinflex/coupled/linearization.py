r"""Linearization of the coupled system on the constraint manifold, and its modes.

At an operating point (:meth:`CoupledSystem.operating_point`) the mechanical
subsystem's matrices over ``(v, eta, theta_m)`` come from
:meth:`MechanicalModes.matrices <pinflex.flexible.modal.MechanicalModes.matrices>`:
mass ``M``, stiffness ``K`` (the Hessian of ``V - lambda^T phi`` plus the gearbox
springs: the closure forces' geometric stiffness included), damping ``C`` and
closure Jacobian ``J``. With ``N = blockdiag(null(J_x), I)`` (orthonormal, the
rotor angles unconstrained) the mechanical states are ``r`` (``x = x0 + N r``)
and ``rd``:

    N^T M N rdd + N^T C N rd + N^T K N r = N^T (E_rotor (K_t i + tau_load) + E_platform f),

so no constraint direction appears as a spurious mode. The electrics
``L di/dt = u - R i - K_t omega_m`` and the controller (its exact CasADi
Jacobian at the operating signals) close the loops. The result equals the exact
Jacobian of the nonlinear right-hand side :attr:`CoupledSystem.rhs` restricted to
the manifold (tested against it and against central differences).

State names: ``manifold_k`` [mixed m/rad], ``rotor_angle_i`` [rad],
``manifold_rate_k``, ``rotor_speed_i`` [rad/s], ``current_i`` [A], controller
states ``<name>_i``; inputs and outputs as :class:`~pinflex.coupled.system.CoupledSystem`
(deviations from the operating point).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pinflex._display import modes_html, short_repr, span, vector
from pinflex.coupled.system import MEASURED, CoupledSystem, OperatingPoint
from pinflex.linear.analysis import modal_summary
from pinflex.linear.model import LinearModel
from pinflex.linear.nullspace import null_space
from pinflex.linear.stability import Stability, stability
from pinflex.robot_file import RobotFile

REAL_POLE_IMAG_TOLERANCE = 1e-9
"""An eigenvalue is real when |Im| <= this times max(|lambda|, 1)."""


@dataclass(frozen=True)
class ManifoldBasis:
    """The reduced coordinates: x = x0 + T s for the full state, s = T^T (x - x0)."""

    null: np.ndarray  # N (nx + n_act, nr): (v, eta, theta_m) from r
    transform: np.ndarray  # T (n_states_full, n_states_reduced)


def _controller_jacobians(cs: CoupledSystem, op: OperatingPoint, i: int) -> list[np.ndarray]:
    """(dz'/dz, dz'/dw, dy/dz, dy/dw) of chain ``i``'s controller at ``op``."""
    ctrl, nz = cs.require_controller(i), cs.nz
    n_cmd = len(cs.commands)
    x = op.x
    drive_state = x[cs.idx_current[i]: cs.idx_current[i] + 3]
    plant = {"motor_speed": x[cs.idx_rotor_speed[i]],
             "slider_position": float(cs.measured_position(i, x[cs.idx_q], drive_state)),
             "current": x[cs.idx_current[i]]}
    given = {name: op.u[i * n_cmd + k] for k, name in enumerate(cs.commands)}
    w0 = [plant[n] if n in plant else given[n] for n in ctrl.input_names]
    z0 = x[cs.idx_controller[i]] if nz else np.zeros(0)
    shapes = [(nz, nz), (nz, ctrl.n_inputs), (1, nz), (1, ctrl.n_inputs)]
    values = cs.chain_controller_jacobians(i)(z0, w0)
    return [np.array(m).reshape(s) for m, s in zip(values, shapes, strict=True)]


def coupled_linear_model(
    cs: CoupledSystem, pose: np.ndarray | None = None, op: OperatingPoint | None = None
) -> LinearModel:
    """The linear model of ``cs`` at the static equilibrium at ``pose`` [m] (or at ``op``)."""
    if op is None:
        op = cs.operating_point(np.zeros(3) if pose is None else pose)
    return _assemble(cs, op)[0]


def frf_linear_model(params: RobotFile | None, pose: np.ndarray, loop: str) -> LinearModel:
    """The coupled linear model of the robot ``params`` (any kind) at a pose [m], servo ``loop``."""
    return coupled_linear_model(CoupledSystem(params, loop), pose)


def manifold_basis(cs: CoupledSystem, op: OperatingPoint) -> ManifoldBasis:
    """The reduced coordinates of :func:`coupled_linear_model` at ``op``."""
    return _assemble(cs, op)[1]


@dataclass(frozen=True)
class _Reduced:
    """The undamped-mechanics part of the reduced state space, and its index sets.

    The reduced state is ``s = (r, r', current, controller states)`` with
    ``r = (manifold coordinates, rotor angles)``: ``nr = nm + na`` of them.
    """

    null_x: np.ndarray  # (nx, nm) basis of the loops' tangent space over (q, eta)
    null: np.ndarray  # (nx + na, nr): (v, eta, theta_m) from r
    minv: np.ndarray  # (nr, nr) inverse reduced mass
    k_r: np.ndarray  # reduced stiffness
    c_r: np.ndarray  # reduced damping
    nm: int
    nz: int
    n_u: int

    @property
    def nr(self) -> int:
        return self.null.shape[1]

    @property
    def na(self) -> int:
        return self.nr - self.nm

    @property
    def n_s(self) -> int:
        return 2 * self.nr + self.na + self.na * self.nz

    @property
    def i_r(self) -> np.ndarray:
        return np.arange(self.nr)

    @property
    def i_rd(self) -> np.ndarray:
        return self.nr + np.arange(self.nr)

    @property
    def i_cur(self) -> np.ndarray:
        return 2 * self.nr + np.arange(self.na)

    @property
    def i_z(self) -> np.ndarray:
        return 2 * self.nr + self.na + np.arange(self.na * self.nz).reshape(self.na, self.nz)


def _assemble(cs: CoupledSystem, op: OperatingPoint) -> tuple[LinearModel, ManifoldBasis]:
    """The reduced linear model at ``op``: mechanics, plant inputs, controllers, electrics."""
    red = _reduce_mechanics(cs, op)
    a = np.zeros((red.n_s, red.n_s))
    b = np.zeros((red.n_s, red.n_u))
    a[np.ix_(red.i_r, red.i_rd)] = np.eye(red.nr)
    a[np.ix_(red.i_rd, red.i_r)] = -red.minv @ red.k_r
    a[np.ix_(red.i_rd, red.i_rd)] = -red.minv @ red.c_r
    _add_plant_inputs(cs, op, red, a, b)
    rows = _measured_rows(cs, red)
    volt_x, volt_u = _add_controllers(cs, op, red, rows, a, b)
    _add_electrics(cs, red, volt_x, volt_u, a, b)
    c, dmat = _outputs(cs, op, red, rows, volt_x, volt_u)
    ctrl, chains = cs.controller, range(1, red.na + 1)
    names = (
        [f"manifold_{k}" for k in range(red.nm)] + [f"rotor_angle_{i}" for i in chains]
        + [f"manifold_rate_{k}" for k in range(red.nm)] + [f"rotor_speed_{i}" for i in chains]
        + [f"current_{i}" for i in chains]
        + [f"{s}_{i}" for i in chains for s in (ctrl.state_names if ctrl else ())]
    )  # fmt: skip
    model = LinearModel(a, b, c, dmat, tuple(names), cs.input_names, cs.output_names)
    return model, ManifoldBasis(red.null, _embedding(cs, red))


def _reduce_mechanics(cs: CoupledSystem, op: OperatingPoint) -> _Reduced:
    """Project the mechanical matrices at ``op`` on the loops' tangent space (+ rotors)."""
    mass, stiff, damp, jac = cs.robot.mechanical_modes.matrices(op.mechanical)
    nx, na = cs.nx, cs.n_chains
    null_x = null_space(jac[:, :nx])
    nm = null_x.shape[1]
    null = np.zeros((nx + na, nm + na))
    null[:nx, :nm] = null_x
    null[nx:, nm:] = np.eye(na)
    m_r = null.T @ mass @ null
    m_r = 0.5 * (m_r + m_r.T)
    return _Reduced(null_x, null, np.linalg.inv(m_r), null.T @ stiff @ null,
                    null.T @ damp @ null, nm, cs.nz, cs.n_inputs)


def _add_plant_inputs(cs: CoupledSystem, op: OperatingPoint, red: _Reduced, a: np.ndarray,
                      b: np.ndarray) -> None:
    """Generalized forces over (v, eta, theta_m) from the currents, loads and platform force."""
    nx, na = cs.nx, red.na
    n_cmd = len(cs.commands)
    i_force = na * n_cmd + np.arange(3)
    i_load = na * n_cmd + 3 + np.arange(na)
    e_rotor = np.zeros((nx + na, na))
    e_rotor[nx + np.arange(na), np.arange(na)] = 1.0
    e_plat = np.zeros((nx + na, 3))
    if cs.robot.platform_v is not None:  # the end effector on world x, y, z joints: J^T f = f
        e_plat[cs.robot.platform_v[:3], np.arange(3)] = 1.0
    else:
        e_plat[:nx] = cs.robot.mechanical_modes.terms_at(op.mechanical).position_jacobian.T
    g_rotor = red.minv @ red.null.T @ e_rotor
    a[np.ix_(red.i_rd, red.i_cur)] = g_rotor * _drive_constants(cs, "torque_constant")
    b[np.ix_(red.i_rd, i_load)] = g_rotor
    b[np.ix_(red.i_rd, i_force)] = red.minv @ red.null.T @ e_plat


def _drive_constants(cs: CoupledSystem, key: str) -> np.ndarray:
    """One drive constant of every chain, (na,) (the actuators' own: they may differ)."""
    return np.array([getattr(d.drive, key) for d in cs.drives])


def _joint_rows(cs: CoupledSystem, red: _Reduced) -> np.ndarray:
    """The actuated joints' positions, (na, n_s) over the reduced state."""
    rows = np.zeros((red.na, red.n_s))
    rows[:, red.i_r] = red.null[cs.actuated_v]
    return rows


def _measured_rows(cs: CoupledSystem, red: _Reduced) -> dict[str, np.ndarray]:
    """The signals a controller may measure, each (na, n_s) over the reduced state.

    ``slider_position`` is what each position loop measures: the joint, or the motor
    encoder ``n l theta_m`` (:meth:`CoupledSystem.measured_position`).
    """
    na, n_s = red.na, red.n_s
    slider = _joint_rows(cs, red)
    for i, act in enumerate(cs.robot.robot.actuated):
        if act.measure == "motor_encoder":
            slider[i] = 0.0
            slider[i, red.i_r[red.nm + i]] = cs.drives[i].speed_to_slider
    speed = np.zeros((na, n_s))
    speed[:, red.i_rd[red.nm:]] = np.eye(na)
    current = np.zeros((na, n_s))
    current[np.arange(na), red.i_cur] = 1.0
    return {"motor_speed": speed, "slider_position": slider, "current": current}


def _add_controllers(
    cs: CoupledSystem, op: OperatingPoint, red: _Reduced, rows: dict[str, np.ndarray],
    a: np.ndarray, b: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """Close each chain's controller; returns its armature voltage rows over (s, u)."""
    nz, na = red.nz, red.na
    n_cmd = len(cs.commands)
    volt_x = np.zeros((na, red.n_s))
    volt_u = np.zeros((na, red.n_u))
    for i in range(na):
        ctrl = cs.controllers[i]
        if ctrl is None:
            volt_u[i, i * n_cmd] = 1.0
            continue
        az, bz, cz, dz = _controller_jacobians(cs, op, i)
        w_x = np.zeros((ctrl.n_inputs, red.n_s))
        w_u = np.zeros((ctrl.n_inputs, red.n_u))
        for k, name in enumerate(ctrl.input_names):
            if name in MEASURED:
                w_x[k] = rows[name][i]
            else:
                w_u[k, i * n_cmd + cs.commands.index(name)] = 1.0
        i_z = red.i_z[i]
        if nz:
            a[i_z] += bz @ w_x
            a[np.ix_(i_z, i_z)] += az
            b[i_z] += bz @ w_u
            volt_x[i, i_z] += cz[0]
        volt_x[i] += dz[0] @ w_x
        volt_u[i] += dz[0] @ w_u
    return volt_x, volt_u


def _add_electrics(
    cs: CoupledSystem, red: _Reduced, volt_x: np.ndarray, volt_u: np.ndarray,
    a: np.ndarray, b: np.ndarray,
) -> None:
    """The armature circuits ``L di/dt = u - R i - K_t w_m``."""
    i_cur = red.i_cur
    ind = _drive_constants(cs, "winding_inductance")
    a[i_cur] += volt_x / ind[:, None]
    b[i_cur] += volt_u / ind[:, None]
    a[i_cur, i_cur] -= _drive_constants(cs, "winding_resistance") / ind
    a[np.ix_(i_cur, red.i_rd[red.nm:])] -= np.diag(_drive_constants(cs, "torque_constant") / ind)


def _outputs(
    cs: CoupledSystem, op: OperatingPoint, red: _Reduced, rows: dict[str, np.ndarray],
    volt_x: np.ndarray, volt_u: np.ndarray,
) -> tuple[np.ndarray, np.ndarray]:
    """C and D in the order of ``cs.output_names``."""
    nx, na, n_s = cs.nx, red.na, red.n_s
    terms = cs.robot.mechanical_modes.terms_at(op.mechanical)
    pos_j = np.zeros((3, nx + na))
    pos_j[:, :nx] = terms.position_jacobian
    plat = np.zeros((3, n_s))
    plat[:, red.i_r] = pos_j @ red.null
    k_g, ratio = _drive_constants(cs, "gear_stiffness"), _drive_constants(cs, "gear_ratio")
    ell = _drive_constants(cs, "transmission")
    gear = np.zeros((na, n_s))
    gear[:, red.i_r] = k_g[:, None] * (
        ratio[:, None] * red.null[nx:] - red.null[cs.actuated_v] / ell[:, None]
    )
    rows_out = [plat, _joint_rows(cs, red), rows["motor_speed"], rows["current"], volt_x, gear]
    for name, xm in cs.midspan + cs.deflection_points:
        bend = np.zeros((2, n_s))
        bend[:, red.i_r] = cs.rod_deflection_matrix(name, xm) @ red.null[cs.nv:nx]
        rows_out.append(bend)
    c = np.vstack(rows_out)
    dmat = np.zeros((c.shape[0], red.n_u))
    dmat[3 + 3 * na: 3 + 4 * na] = volt_u
    return c, dmat


def _embedding(cs: CoupledSystem, red: _Reduced) -> np.ndarray:
    """T of the full-state embedding ``x - x0 = T s``."""
    nm = red.nm
    tr = np.zeros((cs.n_states, red.n_s))
    tr[np.ix_(np.concatenate([cs.idx_q, cs.idx_eta]), red.i_r[:nm])] = red.null_x
    tr[np.ix_(np.concatenate([cs.idx_v, cs.idx_etad]), red.i_rd[:nm])] = red.null_x
    tr[cs.idx_rotor_angle, red.i_r[nm:]] = 1.0
    tr[cs.idx_rotor_speed, red.i_rd[nm:]] = 1.0
    tr[cs.idx_current, red.i_cur] = 1.0
    for i in range(red.na):
        tr[cs.idx_controller[i], red.i_z[i]] = 1.0
    return tr


@dataclass(frozen=True)
class CoupledModes:
    """Oscillatory pairs and real poles of the coupled linear model at one pose."""

    pose: np.ndarray
    frequencies_hz: np.ndarray
    damping_ratios: np.ndarray
    labels: list[str]
    real_poles: np.ndarray  # [1/s]
    eigenvalues: np.ndarray  # one per pair, Im > 0 [1/s]
    stability: Stability | None = None  # the growing eigenvalues of the whole model

    @property
    def negative_damping(self) -> np.ndarray:
        """Per reported pair: True where it grows (negative damping ratio)."""
        return self.damping_ratios < 0.0

    @property
    def stable(self) -> bool:
        """No eigenvalue of the coupled model grows (reported or not)."""
        return self.stability.stable if self.stability is not None else bool(
            np.all(self.damping_ratios >= 0.0) and np.all(self.real_poles <= 0.0))

    def __repr__(self) -> str:
        return short_repr("CoupledModes", pose=vector(self.pose), modes=len(self.frequencies_hz),
                          frequencies=span(self.frequencies_hz, "Hz"),
                          real_poles=len(self.real_poles))

    def _repr_html_(self) -> str:
        caption = (f"{len(self.frequencies_hz)} coupled modes at pose {vector(self.pose)} m; "
                   f"real poles {vector(self.real_poles, 4)} 1/s")
        return modes_html(caption, self.frequencies_hz, self.damping_ratios, self.labels)


def coupled_modes(cs: CoupledSystem, pose: np.ndarray, count: int | None = None) -> CoupledModes:
    """Every oscillatory eigenvalue pair of the coupled linear model, ascending by |lambda|.

    Labels name what moves most (mechanical kinetic energy shares of the eigenvector,
    as :meth:`MechanicalModes.modes <pinflex.flexible.modal.MechanicalModes.modes>` does); a
    mode with no mechanical motion is ``"drive electrics / controller"``.
    """
    op = cs.operating_point(pose)
    model, basis = _assemble(cs, op)
    summary = modal_summary(model, REAL_POLE_IMAG_TOLERANCE)
    lam, vec = np.linalg.eig(model.A)
    mass, _, _, _ = cs.robot.mechanical_modes.matrices(op.mechanical)
    nr = basis.null.shape[1]
    labels = []
    pairs = summary.eigenvalues if count is None else summary.eigenvalues[:count]
    for ev in pairs:
        k = int(np.argmin(np.abs(lam - ev)))
        labels.append(_label(cs, op, mass, basis.null, vec[:, k], nr))
    n = len(pairs)
    return CoupledModes(np.asarray(op.pose), summary.frequencies_hz[:n], summary.damping_ratios[:n],
                        labels, summary.real_poles, pairs, stability(model))


def _groups(cs: CoupledSystem) -> list[tuple[str, np.ndarray]]:
    """Coordinate groups over (v, eta, theta_m) with the words that name them."""
    groups: dict[str, list[int]] = {}
    names = [n.split(".", 1)[1] for n in cs.state_names[: cs.nx]]
    plat = [] if cs.robot.platform_v is None else [int(k) for k in cs.robot.platform_v]
    for k, name in enumerate(names):
        if k < cs.nv:
            if k in plat[:3]:
                key = f"platform {'xyz'[plat[:3].index(k)]}"
            elif k in plat:
                key = "platform rotation"
            else:
                key = name.rsplit("_u", 1)[0].replace("_", " ")
        else:
            link, mode = name.split(".")
            plane = {"y": "bending plane 1", "z": "bending plane 2"}.get(mode[0], mode)
            key = f"{link.replace('_', ' ')} {plane}"
        groups.setdefault(key, []).append(k)
    for i in range(cs.n_chains):
        groups[f"drive {i + 1}"] = [cs.nx + i]
    return [(key, np.array(idx)) for key, idx in groups.items()]


def _label(cs, op, mass, null, vec, nr) -> str:
    """What moves most in one eigenvector: block kinetic energies of its velocity part."""
    rate = null @ vec[nr:2 * nr]
    ind = _drive_constants(cs, "winding_inductance")
    magnetic = 0.5 * float(np.sum(ind * np.abs(vec[2 * nr:2 * nr + cs.n_chains]) ** 2))
    shares = {key: 0.5 * float(np.real(np.conj(rate[idx]) @ mass[np.ix_(idx, idx)] @ rate[idx]))
              for key, idx in _groups(cs)}
    kinetic = sum(shares.values())
    if kinetic <= 1e-6 * max(magnetic, 1e-300):
        return "drive electrics / controller"
    items = sorted(shares.items(), key=lambda kv: -kv[1])
    label = items[0][0]
    if len(items) > 1 and items[1][1] >= 0.3 * items[0][1]:
        label = f"{label} / {items[1][0]}"
    return label


__all__ = ["CoupledModes", "ManifoldBasis", "coupled_linear_model", "coupled_modes",
           "frf_linear_model", "manifold_basis"]
