"""Flexible link in a floating frame: rigid limit, Lagrangian consistency, energy."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg as sl

from pinflex.exceptions import ConfigError
from pinflex.flexible.beam import SolidCircle, Tube
from pinflex.flexible.body import FlexibleBody, FlexibleLinkSpec

RIGID_M_TOL = 1e-14  # relative to the largest entry: quadrature of x^0..x^2 is exact
RIGID_H_TOL = 1e-12
REF_TOL = 1e-11  # structured assembly vs brute-force AD of T (same Lagrangian)
FD_RTOL = 1e-7  # central differences, step 1e-5 relative
ENERGY_RTOL = 1e-8  # RK4, omega_max h = 0.013, 2000 steps
MOMENTUM_RTOL = 2e-7  # same run; error of R on SO(3) embedded in R^9


def rod(**kw) -> FlexibleLinkSpec:
    """A Delta-sized steel tube link; keyword overrides."""
    base = dict(length=0.213, section=Tube(0.006, 0.002), density=7850.0, youngs_modulus=2e11)
    base.update(kw)
    return FlexibleLinkSpec(**base)


def soft(**kw) -> FlexibleLinkSpec:
    """Fat, soft beam: omega_1 = 14 rad/s, omega_2 = 90, axial 95 (RK4-friendly)."""
    base = dict(
        length=1.0, section=SolidCircle(0.3), density=1000.0, youngs_modulus=3e6,
        boundary="clamped-free", modes_per_plane=2, axial_mode=True,
    )  # fmt: skip
    base.update(kw)
    return FlexibleLinkSpec(**base)


def random_state(body: FlexibleBody, rng: np.random.Generator, scale: float = 1e-2):
    """Random twist, deflection (a fraction of L) and modal rates."""
    nu = rng.normal(size=6)
    eta = scale * body.spec.length * rng.normal(size=body.nf)
    etad = scale * 50 * rng.normal(size=body.nf)
    return nu, eta, etad


def reference_lagrangian(body: FlexibleBody, n_points: int = 60):
    """Brute force: T = 1/2 sum w rhoA |v + w x p + u'|^2 at independent Gauss points, then AD."""
    L, mu, nf = body.spec.length, body.mass_total / body.spec.length, body.nf
    x, w = np.polynomial.legendre.leggauss(n_points)
    x, w = 0.5 * L * (x + 1), 0.5 * L * w
    phi, g = body.shape_matrix(x), body.foreshortening_matrix(x)
    nu, eta, etad = ca.SX.sym("nu", 6), ca.SX.sym("eta", nf), ca.SX.sym("etad", nf)
    v, om = nu[:3], nu[3:]
    kin = 0.5 * ca.dot(om, ca.mtimes(ca.DM(body.section_inertia), om))
    for xq, wq, pq, gq in zip(x, w, phi, g, strict=True):
        u = ca.mtimes(ca.DM(pq), eta)
        u[0] -= 0.5 * ca.dot(eta, ca.mtimes(ca.DM(gq), eta))
        udot = ca.jtimes(u, eta, etad)
        vel = v + ca.cross(om, ca.DM([xq, 0, 0]) + u) + udot
        kin += 0.5 * wq * mu * ca.dot(vel, vel)
    qd = ca.vertcat(nu, etad)
    mom = ca.gradient(kin, qd)
    mass = ca.jacobian(mom, qd)
    pv, pw = mom[:3], mom[3:6]
    extra = ca.vertcat(ca.cross(om, pv), ca.cross(om, pw) + ca.cross(v, pv), -ca.gradient(kin, eta))
    bias = ca.jtimes(mom, eta, etad) + extra
    return ca.Function("ref", [nu, eta, etad], [mass, bias, kin])


# ---------------------------------------------------------------- 1. rigid limit
@pytest.mark.parametrize("section", [SolidCircle(0.005), Tube(0.006, 0.004)])
def test_zero_modes_gives_pinocchio_rigid_body(section) -> None:
    """Zero modes gives pinocchio rigid body."""
    spec = rod(section=section, modes_per_plane=0)
    body = FlexibleBody(spec)
    assert body.nf == 0 and body.coordinate_names == ()
    m, L = spec.mass, spec.length
    r2 = 2 * section.polar / section.area  # r_o^2 + r_i^2
    i_axial, i_trans = m * r2 / 2, m * (3 * r2 + L**2) / 12  # cylinder / tube about its COM
    inertia = pin.Inertia(m, np.array([L / 2, 0.0, 0.0]), np.diag([i_axial, i_trans, i_trans]))
    ref = inertia.matrix()
    mass = body.mass(np.zeros(0)).full()
    assert np.abs(mass - ref).max() <= RIGID_M_TOL * np.abs(ref).max()
    rng = np.random.default_rng(0)
    for _ in range(5):
        nu = rng.normal(size=6)
        h = body.bias(nu, np.zeros(0), np.zeros(0)).full().ravel()
        h_pin = pin.Motion(nu).cross(inertia * pin.Motion(nu)).vector
        assert np.abs(h - h_pin).max() <= RIGID_H_TOL * max(1.0, np.abs(h_pin).max())


# ---------------------------------------------------------------- 2. consistency
@pytest.mark.parametrize(("modes", "axial"), [(3, True), (2, False), (0, True)])
@pytest.mark.parametrize("stiffening", [True, False])
@pytest.mark.parametrize("boundary", ["clamped-free", "pinned-pinned", "free-free"])
def test_assembly_equals_brute_force_lagrangian(boundary: str, stiffening: bool, modes: int,
                                                axial: bool) -> None:
    """Structured M_b, h_b (moment contractions) equal AD of a brute-force Lagrangian.

    The quadrature Lagrangian is evaluated at independent Gauss points (also without
    bending modes: axial only).
    """
    body = FlexibleBody(rod(boundary=boundary, modes_per_plane=modes, axial_mode=axial,
                            geometric_stiffening=stiffening))
    ref = reference_lagrangian(body)
    rng = np.random.default_rng(1)
    for _ in range(3):
        nu, eta, etad = random_state(body, rng, scale=0.05)
        m_ref, h_ref, t_ref = (a.full() for a in ref(nu, eta, etad))
        mass = body.mass(eta).full()
        h = body.bias(nu, eta, etad).full().ravel()
        assert np.abs(mass - m_ref).max() <= REF_TOL * np.abs(m_ref).max()
        assert np.abs(h - h_ref.ravel()).max() <= REF_TOL * np.abs(h_ref).max()
        t = float(body.kinetic_energy(nu, eta, etad))
        assert t == pytest.approx(t_ref.item(), rel=REF_TOL)


def test_mass_symmetric_positive_definite_and_modal_block() -> None:
    """Mass symmetric positive definite and modal block."""
    body = FlexibleBody(rod(modes_per_plane=4, axial_mode=True))
    rng = np.random.default_rng(2)
    m0 = body.mass(np.zeros(body.nf)).full()
    np.testing.assert_allclose(m0[6:, 6:], np.diag(body.modal_mass), atol=1e-14 * body.mass_total)
    np.testing.assert_allclose(body.modal_mass[:-1], body.mass_total, rtol=1e-13)
    assert body.modal_mass[-1] == pytest.approx(body.mass_total / 3, rel=1e-13)
    for _ in range(5):
        mass = body.mass(0.05 * body.spec.length * rng.normal(size=body.nf)).full()
        np.testing.assert_array_equal(mass, mass.T)
        assert np.linalg.eigvalsh(mass).min() > 0


def _dt_momentum(body, nu, eta, etad, eps):
    """Time derivative of the momenta M(eta) q' at fixed q' (central differences)."""
    qd = np.concatenate([nu, etad])
    plus = body.mass(eta + eps * etad).full() @ qd
    minus = body.mass(eta - eps * etad).full() @ qd
    return (plus - minus) / (2 * eps)


def test_bias_is_euler_lagrange_by_finite_differences() -> None:
    """Bias is euler lagrange by finite differences."""
    body = FlexibleBody(rod(modes_per_plane=2, axial_mode=True))
    rng = np.random.default_rng(3)
    nu, eta, etad = random_state(body, rng, scale=0.05)
    eps = 1e-5
    t = lambda e: float(body.kinetic_energy(nu, e, etad))  # noqa: E731
    dt_deta = np.array([(t(eta + eps * d) - t(eta - eps * d)) / (2 * eps) for d in np.eye(body.nf)])
    mom = body.mass(eta).full() @ np.concatenate([nu, etad])
    pv, pw = mom[:3], mom[3:6]
    v, w = nu[:3], nu[3:]
    expected = _dt_momentum(body, nu, eta, etad, eps)
    expected[:3] += np.cross(w, pv)
    expected[3:6] += np.cross(w, pw) + np.cross(v, pv)
    expected[6:] -= dt_deta
    h = body.bias(nu, eta, etad).full().ravel()
    np.testing.assert_allclose(h, expected, rtol=FD_RTOL, atol=FD_RTOL * np.abs(h).max())


def test_power_identity() -> None:
    """q'^T h_b = 1/2 q'^T M' q', i.e. dT/dt equals the power of the applied forces."""
    body = FlexibleBody(soft())
    rng = np.random.default_rng(4)
    for _ in range(5):
        nu, eta, etad = random_state(body, rng, scale=0.05)
        qd = np.concatenate([nu, etad])
        h = body.bias(nu, eta, etad).full().ravel()
        half_mdot = 0.5 * qd @ _dt_momentum(body, nu, eta, etad, 1e-6)
        assert qd @ h == pytest.approx(half_mdot, rel=FD_RTOL, abs=FD_RTOL * np.abs(h).max())


def test_gravity_is_minus_gradient_of_potential() -> None:
    """Gravity is minus gradient of potential."""
    body = FlexibleBody(rod(modes_per_plane=2, axial_mode=True))
    rng = np.random.default_rng(5)
    rot = pin.exp3(rng.normal(size=3))
    x0, g = rng.normal(size=3), np.array([0.0, 0.0, -9.81])
    eta = 0.05 * body.spec.length * rng.normal(size=body.nf)
    q = body.gravity(rot.T @ g, eta).full().ravel()
    pot = lambda r, x, e: float(body.gravity_energy(r, x, e, g))  # noqa: E731
    eps, fd = 1e-6, np.zeros(6 + body.nf)
    for i, d in enumerate(np.eye(3)):
        fd[i] = -(pot(rot, x0 + eps * rot @ d, eta) - pot(rot, x0 - eps * rot @ d, eta)) / (2 * eps)
        plus, minus = rot @ pin.exp3(eps * d), rot @ pin.exp3(-eps * d)
        fd[3 + i] = -(pot(plus, x0, eta) - pot(minus, x0, eta)) / (2 * eps)
    for i, d in enumerate(np.eye(body.nf)):
        fd[6 + i] = -(pot(rot, x0, eta + eps * d) - pot(rot, x0, eta - eps * d)) / (2 * eps)
    np.testing.assert_allclose(q, fd, rtol=FD_RTOL, atol=FD_RTOL * np.abs(q).max())


def test_material_point_functions() -> None:
    """Material point functions."""
    body = FlexibleBody(rod(modes_per_plane=3, axial_mode=True))
    rng = np.random.default_rng(6)
    eta, etad = 0.05 * 0.213 * rng.normal(size=body.nf), rng.normal(size=body.nf)
    L = body.spec.length
    p, jac, drift = body.point(L), body.point_jacobian(L), body.point_drift(L)
    eps = 1e-6
    fd = np.column_stack(
        [(p(eta + eps * d) - p(eta - eps * d)).full().ravel() / (2 * eps) for d in np.eye(body.nf)]
    )
    np.testing.assert_allclose(jac(eta).full(), fd, atol=1e-8)
    big = 1e-2  # p is quadratic in eta: the second difference is exact up to rounding
    second = (p(eta + big * etad) - 2 * p(eta) + p(eta - big * etad)).full().ravel() / big**2
    np.testing.assert_allclose(drift(eta, etad).full().ravel(), second, rtol=1e-9, atol=1e-12)
    # tip of a clamped-free link: Y_n(L) = +-2, axial column moves the tip by eta_axial
    tip = p(np.zeros(body.nf)).full().ravel()
    np.testing.assert_allclose(tip, [L, 0, 0], atol=1e-15)
    np.testing.assert_allclose(jac(np.zeros(body.nf)).full()[1, :3], [2, -2, 2], atol=1e-12)
    assert jac(np.zeros(body.nf)).full()[0, -1] == pytest.approx(1.0)
    # geometric stiffness of a tip tension N is N int Phi'^T Phi'
    kg = body.point_load_stiffness(L, [3.0, 0.0, 0.0])
    np.testing.assert_allclose(kg[:3, :3], 3.0 * body.modes_y.gram(1, 1), rtol=1e-12, atol=1e-10)
    slope = body.slope_jacobian(L)
    np.testing.assert_allclose(slope[2, :3], body.modes_y.shapes(L, 1), rtol=1e-14)
    with pytest.raises(ConfigError, match="x must lie"):
        body.point(1.0)


def test_linearization_matches_finite_differences() -> None:
    """Linearization matches finite differences."""
    body = FlexibleBody(rod(modes_per_plane=2, axial_mode=True, damping_ratio=0.01))
    rng = np.random.default_rng(7)
    nu, eta, etad = random_state(body, rng, scale=0.02)
    nudot, g_b = rng.normal(size=6), rng.normal(size=3)
    mass, dr_deta, dr_dvel = (a.full() for a in body.linearization(nu, nudot, g_b, eta, etad))

    def resid(nu_, eta_, etad_):
        m, rhs = body.evaluate(nu_, eta_, etad_, g_b)
        return m[:, :6] @ nudot - rhs

    eps = 1e-6
    fd_eta = np.column_stack(
        [(resid(nu, eta + eps * d, etad) - resid(nu, eta - eps * d, etad)) / (2 * eps)
         for d in np.eye(body.nf)]
    )  # fmt: skip
    np.testing.assert_allclose(dr_deta, fd_eta, rtol=1e-6, atol=1e-6 * np.abs(dr_deta).max())
    vel = np.concatenate([nu, etad])
    fd_vel = np.column_stack(
        [(resid(*np.split(vel + eps * d, [6]) [:1], eta, np.split(vel + eps * d, [6])[1])
          - resid(*np.split(vel - eps * d, [6])[:1], eta, np.split(vel - eps * d, [6])[1]))
         / (2 * eps) for d in np.eye(6 + body.nf)]
    )  # fmt: skip
    np.testing.assert_allclose(dr_dvel, fd_vel, rtol=1e-6, atol=1e-6 * np.abs(dr_dvel).max())
    np.testing.assert_allclose(mass, body.mass(eta).full(), rtol=0, atol=0)


# ---------------------------------------------------------------- 3. energy
def _rk4(f, y, h, steps):
    """Classic fixed-step Runge-Kutta 4."""
    for _ in range(steps):
        k1 = f(y)
        k2 = f(y + 0.5 * h * k1)
        k3 = f(y + 0.5 * h * k2)
        k4 = f(y + h * k3)
        y = y + (h / 6) * (k1 + 2 * k2 + 2 * k3 + k4)
    return y


def test_free_floating_beam_conserves_energy_and_momentum() -> None:
    """Free floating beam conserves energy and momentum."""
    body = FlexibleBody(soft())
    nf = body.nf
    rng = np.random.default_rng(8)
    nu0 = np.array([0.3, -0.2, 0.5, 2.0, -1.5, 3.0])
    eta0 = 0.05 * rng.normal(size=nf)
    etad0 = 0.5 * rng.normal(size=nf)

    def f(y):
        rot, nu, eta, etad = y[3:12].reshape(3, 3), y[12:18], y[18 : 18 + nf], y[18 + nf :]
        mass, rhs = body.evaluate(nu, eta, etad)
        acc = np.linalg.solve(mass, rhs)
        w = nu[3:]
        rdot = rot @ np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate([rot @ nu[:3], rdot.ravel(), acc[:6], etad, acc[6:]])

    def invariants(y):
        rot, nu, eta, etad = y[3:12].reshape(3, 3), y[12:18], y[18 : 18 + nf], y[18 + nf :]
        mom = body.mass(eta).full() @ np.concatenate([nu, etad])
        energy = float(body.kinetic_energy(nu, eta, etad)) + float(body.elastic_energy(eta))
        lin = rot @ mom[:3]
        ang = rot @ mom[3:6] + np.cross(y[:3], lin)
        return energy, lin, ang

    y0 = np.concatenate([np.zeros(3), np.eye(3).ravel(), nu0, eta0, etad0])
    e0, l0, a0 = invariants(y0)
    y1 = _rk4(f, y0, 1e-4, 2000)
    e1, l1, a1 = invariants(y1)
    assert abs(e1 - e0) <= ENERGY_RTOL * e0
    np.testing.assert_allclose(l1, l0, atol=MOMENTUM_RTOL * np.linalg.norm(l0))
    # R is integrated embedded in R^9 by RK4: its O(h^4) error (checked: 16x per halving of h)
    # dominates the momentum drift, hence the looser bound there
    np.testing.assert_allclose(a1, a0, atol=MOMENTUM_RTOL * np.linalg.norm(a0))
    assert np.abs(y1[18 : 18 + nf] - eta0).max() > 0.01  # it did move


def test_beam_on_spherical_joint_with_gravity_conserves_energy() -> None:
    """Beam on spherical joint with gravity conserves energy."""
    body = FlexibleBody(soft(axial_mode=False, boundary="clamped-free"))
    nf = body.nf
    g = np.array([0.0, 0.0, -9.81])
    rng = np.random.default_rng(9)

    def f(y):
        rot, w, eta, etad = y[:9].reshape(3, 3), y[9:12], y[12 : 12 + nf], y[12 + nf :]
        nu = np.concatenate([np.zeros(3), w])
        mass, rhs = body.evaluate(nu, eta, etad, rot.T @ g)
        acc = np.linalg.solve(mass[3:, 3:], rhs[3:])  # v = 0: the joint force takes rows 0-2
        rdot = rot @ np.array([[0, -w[2], w[1]], [w[2], 0, -w[0]], [-w[1], w[0], 0]])
        return np.concatenate([rdot.ravel(), acc[:3], etad, acc[3:]])

    def energy(y):
        rot, w, eta, etad = y[:9].reshape(3, 3), y[9:12], y[12 : 12 + nf], y[12 + nf :]
        nu = np.concatenate([np.zeros(3), w])
        return float(body.kinetic_energy(nu, eta, etad)) + float(
            body.potential_energy(rot, np.zeros(3), eta, g)
        )

    rot0 = pin.exp3(np.array([1.2, 0.3, 0.0]))
    y0 = np.concatenate([rot0.ravel(), [0.5, -1.0, 2.0], 0.05 * rng.normal(size=nf), np.zeros(nf)])
    e0 = energy(y0)
    y1 = _rk4(f, y0, 1e-4, 2000)
    scale = abs(
        float(body.kinetic_energy(np.r_[0, 0, 0, 0.5, -1.0, 2.0], y0[12 : 12 + nf], y0[12 + nf :]))
    )
    assert abs(energy(y1) - e0) <= ENERGY_RTOL * (abs(e0) + scale)


# ---------------------------------------------------------------- input checks
@pytest.mark.parametrize(
    ("kw", "key"),
    [
        (dict(length=-1.0), "length"),
        (dict(density=0.0), "density"),
        (dict(youngs_modulus=float("inf")), "youngs_modulus"),
        (dict(section="round"), "section"),
        (dict(boundary="hinged"), "boundary"),
        (dict(modes_per_plane=1.5), "modes_per_plane"),
        (dict(damping_ratio=-0.1), "damping_ratio"),
        (dict(quadrature_points=0), "quadrature_points"),
    ],
)
def test_spec_validation_names_the_key(kw, key: str) -> None:
    """Spec validation names the key."""
    with pytest.raises(ConfigError) as info:
        rod(**kw)
    assert info.value.key == key


def test_damping_and_stiffness_matrices() -> None:
    """Damping and stiffness matrices."""
    body = FlexibleBody(rod(modes_per_plane=2, axial_mode=True, damping_ratio=0.005))
    k = np.diag(body.stiffness_matrix)
    m = body.modal_mass
    omega = np.concatenate([body.modes_y.omega_rad_s, body.modes_z.omega_rad_s])
    np.testing.assert_allclose(k[:4], m[:4] * omega**2, rtol=1e-12)
    spec = body.spec
    assert k[4] == pytest.approx(spec.youngs_modulus * spec.section.area / spec.length)
    np.testing.assert_allclose(
        np.diag(body.damping_matrix)[:4], 2 * 0.005 * m[:4] * omega, rtol=1e-12
    )
    assert body.damping_matrix[4, 4] == 0.0
    assert body.coordinate_names == ("y1", "y2", "z1", "z2", "axial")


def test_gravity_and_acceleration_stiffness_of_a_hanging_cantilever() -> None:
    """Hanging along gravity (g_b = g e_x): K_geo = int rhoA g (L - x) Phi'^T Phi' dx.

    The tension N(x) = rhoA g (L - x) stiffens bending; a frame accelerating at -a e_x
    is equivalent to gravity a e_x (same eta-stiffness, to rounding).
    """
    body = FlexibleBody(rod(modes_per_plane=3))
    z, zero6, g = np.zeros(body.nf), np.zeros(6), 9.81
    _, k_grav, _ = (a.full() for a in body.linearization(zero6, zero6, [g, 0, 0], z, z))
    _, k_acc, _ = (
        a.full() for a in body.linearization(zero6, np.r_[-g, 0, 0, 0, 0, 0], np.zeros(3), z, z)
    )
    k_grav = k_grav[6:] - body.stiffness_matrix  # the residual's eta-Jacobian includes K
    k_acc = k_acc[6:] - body.stiffness_matrix
    L, mu = body.spec.length, body.mass_total / body.spec.length
    x, w = body.modes_y.quadrature()
    d = body.modes_y.shapes(x, 1)
    expected = (d * (w * mu * g * (L - x))) @ d.T
    tol = 1e-9 * expected.max()  # K is ~1e5 x larger: rounding of K eta in the residual
    np.testing.assert_allclose(k_grav[:3, :3], expected, rtol=1e-9, atol=tol)
    np.testing.assert_allclose(k_grav[3:, 3:], expected, rtol=1e-9, atol=tol)
    np.testing.assert_allclose(k_grav[:3, 3:], 0.0, atol=tol)
    np.testing.assert_allclose(k_acc, k_grav, rtol=1e-9, atol=tol)
    assert np.all(np.linalg.eigvalsh(expected) > 0)  # tension stiffens


def test_prescribed_frame_motion_helpers() -> None:
    """modal_acceleration(_jacobian) agree with the symbolic Functions and with FD."""
    body = FlexibleBody(rod(modes_per_plane=2, axial_mode=True, damping_ratio=0.02))
    rng = np.random.default_rng(10)
    nu, eta, etad = random_state(body, rng, scale=0.02)
    nudot, g_b = rng.normal(size=6), rng.normal(size=3)
    acc = body.modal_acceleration(nu, nudot, eta, etad, g_b)
    ref = body.frame_driven(nu, nudot, g_b, eta, etad).full().ravel()
    np.testing.assert_allclose(acc, ref, rtol=1e-12, atol=1e-12 * np.abs(ref).max())
    mass, rhs = body.evaluate(nu, eta, etad, g_b)
    np.testing.assert_allclose(mass[6:] @ np.r_[nudot, acc], rhs[6:], rtol=1e-10, atol=1e-9)
    jac = body.modal_acceleration_jacobian(nu, nudot, eta, etad, g_b)
    ref_jac = body.frame_driven_jacobian(nu, nudot, g_b, eta, etad).full()
    np.testing.assert_allclose(jac, ref_jac, rtol=1e-9, atol=1e-9 * np.abs(ref_jac).max())
    state, eps = np.r_[eta, etad], 1e-7
    fd = np.column_stack(
        [
            (
                body.modal_acceleration(nu, nudot, *np.split(state + eps * d, 2), g_b)
                - body.modal_acceleration(nu, nudot, *np.split(state - eps * d, 2), g_b)
            )
            / (2 * eps)
            for d in np.eye(2 * body.nf)
        ]
    )
    np.testing.assert_allclose(jac, fd, rtol=1e-5, atol=1e-6 * np.abs(jac).max())


def test_axial_load_stiffness_gives_euler_buckling_loads() -> None:
    """K - P G(L) turns singular at P = n^2 pi^2 EI / L^2 (pinned-pinned, exact modes)."""
    body = FlexibleBody(rod(boundary="pinned-pinned", modes_per_plane=3))
    L, ei = body.spec.length, body.spec.youngs_modulus * body.spec.section.iz
    kg = body.point_load_stiffness(L, [1.0, 0.0, 0.0])  # per newton of tension
    loads = sl.eigh(body.stiffness_matrix[:3, :3], kg[:3, :3], eigvals_only=True)
    np.testing.assert_allclose(loads, (np.arange(1, 4) * np.pi / L) ** 2 * ei, rtol=1e-12)
