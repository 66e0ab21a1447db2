"""Modal analysis of the mechanical subsystem: structure, symmetry, limits, oracles."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
import scipy.linalg
import scipy.optimize

from pinflex.delta.robot import Delta
from pinflex.flexible.beam import characteristic_roots
from pinflex.flexible.mechanism import FlexibleMechanism
from pinflex.flexible.modal import MechanicalModes
from pinflex.params import parameters_from_dict
from pinflex.rigid.model import RobotModel

REPO = Path(__file__).resolve().parents[1]
REFERENCE = Delta()
OFF = np.array([0.02, 0.01, -0.03])


def test_reference_spectrum_structure():
    """Reference spectrum: 3 rigid modes, 24 + 3 frequencies, bending near the lone rod's."""
    res = REFERENCE.modes(np.zeros(3))
    p = REFERENCE.params
    assert res.rigid_body_modes == 3  # sliders and rotors free: one per drive
    assert len(res.frequencies_hz) == 24 + 3  # 6 rods x 2 planes x 2 modes + 3 drive modes
    assert np.all(np.diff(res.frequencies_hz) >= 0)
    single = p.rod_pinned_frequency_hz(1)
    first = res.frequencies_hz[:12]
    # the rod-bending cluster: the coupling lowers the lowest modes below the lone rod's
    assert first.min() < single - 0.5 and first.min() > 0.98 * single
    assert np.all(np.abs(first / single - 1) < 0.01)
    assert all("bending" in label for label in res.labels[:12])
    assert all("slider" in label for label in res.labels[12:15])
    assert np.all(res.damping_ratios[:12] == pytest.approx(0.005, abs=2e-4))
    eq = res.equilibrium
    assert eq.residual < 1e-10 and eq.iterations <= 4
    # static sag of the rods under their own weight: micrometres, plane-2 dominated
    assert 1e-7 < np.max(np.abs(eq.eta)) < 1e-5


def test_spectrum_is_invariant_under_the_threefold_rotation():
    """Rotating the pose by 120 degrees about z leaves the spectrum unchanged to 1e-10."""
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    rotated = np.array([c * OFF[0] - s * OFF[1], s * OFF[0] + c * OFF[1], OFF[2]])
    f1 = REFERENCE.modes(OFF).frequencies_hz
    f2 = REFERENCE.modes(rotated).frequencies_hz
    assert np.max(np.abs(f1 / f2 - 1)) < 1e-10


def _chain_permutation(names: list[str]) -> np.ndarray:
    """The 120 deg rotation as an operator on (v, eta, theta_m): chain i -> i + 1."""
    index = {n: k for k, n in enumerate(names)}
    perm = np.zeros((len(names), len(names)))
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    for k, name in enumerate(names):
        if name.startswith("platform"):
            continue
        for i in "123":
            tag = {"slider_": "slider_", "rod_": "rod_", "drive_": "drive_"}
            for prefix in tag:
                if name.startswith(prefix + i):
                    j = str(int(i) % 3 + 1)
                    perm[index[prefix + j + name[len(prefix) + 1 :]], k] = 1.0
    for a, b in (("platform_x", "platform_y"), ("platform_rx", "platform_ry")):
        ia, ib = index[a], index[b]
        perm[np.ix_([ia, ib], [ia, ib])] = [[c, -s], [s, c]]
    for name in ("platform_z", "platform_rz"):
        perm[index[name], index[name]] = 1.0
    return perm


def test_home_pose_modes_have_the_multiplicities_of_the_symmetry():
    """Every eigenspace is invariant under the 120 deg rotation (C3 symmetry of the Delta)."""
    mm = REFERENCE.mechanical_modes
    eq = REFERENCE.equilibrium(np.zeros(3))
    mass, stiff, _, _ = mm.matrices(eq)
    perm = _chain_permutation(mm.coordinate_names)
    assert np.allclose(perm @ perm.T, np.eye(len(perm)), atol=1e-15)
    assert np.max(np.abs(perm @ mass @ perm.T - mass)) < 1e-12 * np.max(np.abs(mass))
    assert np.max(np.abs(perm @ stiff @ perm.T - stiff)) < 1e-9 * np.max(np.abs(stiff))
    res = mm.modes(eq)
    freq, shapes = res.frequencies_hz, res.shapes
    pairs = 0
    for k in range(len(freq)):
        cluster = np.flatnonzero(np.abs(freq / freq[k] - 1) < 1e-7)
        basis = shapes[:, cluster]
        moved = perm @ shapes[:, k]
        projected = basis @ (basis.T @ mass @ moved)
        assert np.linalg.norm(moved - projected) < 1e-6 * np.linalg.norm(moved)
        pairs += len(cluster) == 2
    assert pairs >= 8  # the E pairs (x/y-like motions of the platform)


def test_stiff_rods_tend_to_the_rigid_model():
    """Very stiff rods give the rigid model's modes to 1e-6 and push rod modes above 100 kHz."""
    rigid = Delta(parameters_from_dict({"rod": {"modes_per_plane": 0}})).modes(np.zeros(3))
    stiff = Delta(parameters_from_dict({"rod": {"youngs_modulus": 2e17}})).modes(np.zeros(3))
    assert rigid.rigid_body_modes == stiff.rigid_body_modes == 3
    assert len(rigid.frequencies_hz) == 3
    assert np.max(np.abs(stiff.frequencies_hz[:3] / rigid.frequencies_hz - 1)) < 1e-6
    assert stiff.frequencies_hz[3] > 1e5  # the rod modes went to infinity (215 kHz)


def _minimal_fd(delta: Delta, pose: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Accelerations of (sliders, eta, rotors) by central differences of the nonlinear model.

    The nonlinear model: FlexibleMechanism's constrained forward dynamics with
    the gearbox springs and rotors added by hand, the motor torques held at the
    equilibrium values; configurations re-assembled on the constraint manifold
    by Newton's method at each perturbed minimal coordinate.
    """
    mech, mm = delta.flexible, delta.mechanical_modes
    eq = delta.equilibrium(pose)
    nv, nf = mech.nv, mech.nf
    sv = delta.slider_v
    free = np.setdiff1d(np.arange(nv), sv)
    drives = [a.drive for a in delta.robot.actuated]
    kg = np.array([d["gear_stiffness"] for d in drives])
    ratio = np.array([d["gear_ratio"] for d in drives])
    ell = np.array([d["transmission"] for d in drives])
    jm = np.array([d["rotor_inertia"] for d in drives])
    s0 = eq.q[delta.robot.actuated_q]
    theta0 = (s0 / ell + eq.actuator_forces * ell / kg) / ratio
    torque0 = ratio * eq.actuator_forces * ell
    y0 = np.concatenate([s0, eq.eta, theta0])

    def accel(y):
        s, eta, theta = y[:3], y[3 : 3 + nf], y[3 + nf :]
        q = eq.q.copy()
        q[delta.robot.actuated_q] = s
        for _ in range(20):
            mech.equations(q, np.zeros(nv), eta, np.zeros(nf))
            res, jac, _ = mech.constraints(q, np.zeros(nv), eta, np.zeros(nf))
            if np.max(np.abs(res)) < 1e-15:
                break
            step = np.zeros(nv)
            step[free] = -np.linalg.lstsq(jac[:, free], res, rcond=None)[0]
            q = pin.integrate(mech.model, q, step)
        tau_g = kg * (ratio * theta - s / ell)
        tau = np.zeros(nv)
        tau[sv] = tau_g / ell
        xdd, _ = mech.forward(q, np.zeros(nv), eta, np.zeros(nf), tau)
        return np.concatenate([xdd[sv], xdd[nv:], (torque0 - ratio * tau_g) / jm])

    steps = np.concatenate([np.full(3, 1e-7), np.full(nf, 1e-8), np.full(3, 1e-5)])
    fd = np.column_stack(
        [
            (accel(y0 + h * e) - accel(y0 - h * e)) / (2 * h)
            for h, e in zip(steps, np.eye(len(y0)), strict=True)
        ]
    )
    mass, stiff, _, jac = mm.matrices(eq)
    basis = scipy.linalg.null_space(jac)
    select = np.concatenate([sv, nv + np.arange(nf), mech.nx + np.arange(3)])
    t = basis @ np.linalg.inv(basis[select])
    lin = -np.linalg.solve(t.T @ mass @ t, t.T @ stiff @ t)
    return fd, lin


@pytest.mark.parametrize("axial", ["rigid", "elastic"])
def test_linearization_matches_central_differences_in_minimal_coordinates(axial):
    """The linearized stiffness in minimal coordinates equals central differences to 1e-6."""
    delta = Delta(parameters_from_dict({"rod": {"axial": axial}}))
    fd, lin = _minimal_fd(delta, OFF)
    assert np.max(np.abs(fd - lin)) < 1e-6 * np.max(np.abs(lin))
    # and the blocks that carry the geometric stiffness are not empty
    assert np.max(np.abs(lin[:3, :3])) > 1.0


FOUR_BAR_SPRING = """<?xml version="1.0"?>
<robot name="four_bar_spring" xmlns:pinflex="urn:pinflex:urdf:1">
  <link name="ground"/>
  <link name="crank"><inertial><origin xyz="{ha} 0 0"/><mass value="{ma}"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="{ia}" iyz="0" izz="{ia}"/></inertial></link>
  <link name="coupler"><inertial><origin xyz="{hb} 0 0"/><mass value="{mb}"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="{ib}" iyz="0" izz="{ib}"/></inertial></link>
  <link name="rocker"><inertial><origin xyz="{hc} 0 0"/><mass value="{mc}"/>
    <inertia ixx="1e-6" ixy="0" ixz="0" iyy="{ic}" iyz="0" izz="{ic}"/></inertial></link>
  <joint name="crank" type="revolute"><parent link="ground"/><child link="crank"/>
    <axis xyz="0 1 0"/><limit effort="0" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="coupler" type="revolute"><parent link="crank"/><child link="coupler"/>
    <origin xyz="{a} 0 0"/><axis xyz="0 1 0"/>
    <limit effort="0" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="rocker" type="revolute"><parent link="ground"/><child link="rocker"/>
    <origin xyz="{d} 0 0"/><axis xyz="0 1 0"/>
    <limit effort="0" velocity="10" lower="-10" upper="10"/></joint>
  <pinflex:extension>
    <pinflex:loop_closure name="pin" link1="coupler" xyz1="{b} 0 0" link2="rocker" xyz2="{c} 0 0"/>
    <pinflex:spring name="diagonal" link1="crank" xyz1="{a} 0 0" link2="ground" xyz2="{d} 0 0"
      stiffness="{k}" rest_length="{l0}" damping="0"/>
    <pinflex:reference_configuration>
      <pinflex:joint name="crank" value="{t2}"/><pinflex:joint name="coupler" value="{t3}"/>
      <pinflex:joint name="rocker" value="{t4}"/>
    </pinflex:reference_configuration>
  </pinflex:extension>
</robot>
"""


def test_four_bar_with_diagonal_spring_against_closed_form():
    """A planar four-bar in a vertical plane, a spring on the crank-tip-to-rocker-pivot diagonal.

    The oracle is independent of pinflex and Pinocchio: closed-form position
    analysis as a function of the crank angle t (rotation about +y takes x to
    (cos t, -sin t) in the x-z plane), the energies T = M(t) t'^2 / 2 and V(t),
    the equilibrium V'(t0) = 0 and omega^2 = V''(t0) / M(t0), derivatives by
    6th-order central differences of the closed forms.
    """
    a, b, c, d = 0.1, 0.3, 0.2, 0.25
    ma, mb, mc = 0.2, 0.3, 0.25
    k, l0, g = 200.0, 0.12, 9.81
    ia, ib, ic = (m * length**2 / 12 for m, length in ((ma, a), (mb, b), (mc, c)))

    def point(t):
        return np.array([math.cos(t), -math.sin(t)])

    def config(t):
        B, D = a * point(t), np.array([d, 0.0])
        e = D - B
        dist = np.linalg.norm(e)
        along = (b**2 - c**2 + dist**2) / (2 * dist)
        h = math.sqrt(b**2 - along**2)
        C = B + along * e / dist + h * np.array([e[1], -e[0]]) / dist  # one assembly branch
        ang = lambda u: math.atan2(-u[1], u[0])  # noqa: E731
        return B, C, D, ang(C - B), ang(C - D)

    def energy(t):
        B, C, D, _, _ = config(t)
        z = [0.5 * B[1], 0.5 * (B[1] + C[1]), 0.5 * (C[1] + D[1])]
        return g * (ma * z[0] + mb * z[1] + mc * z[2]) + 0.5 * k * (np.linalg.norm(B - D) - l0) ** 2

    def coms(t):
        B, C, D, t3, t4 = config(t)
        return np.concatenate([0.5 * B, 0.5 * (B + C), 0.5 * (C + D)]), np.array([t, t3, t4])

    weights = np.array([-1, 9, -45, 0, 45, -9, 1]) / 60.0
    h = 1e-3

    def deriv(f, t, order=1):
        if order == 1:
            return sum(w * f(t + (i - 3) * h) for i, w in enumerate(weights)) / h
        return deriv(lambda u: deriv(f, u), t)

    t0 = scipy.optimize.brentq(lambda t: deriv(energy, t), -0.4, 0.6, xtol=1e-15)
    dpos = deriv(lambda t: coms(t)[0], t0)
    dang = deriv(lambda t: coms(t)[1], t0)
    masses = np.repeat([ma, mb, mc], 2)
    m_eff = float(masses @ dpos**2 + np.array([ia, ib, ic]) @ dang**2)
    omega_ref = math.sqrt(deriv(energy, t0, 2) / m_eff)

    _, _, _, t3, t4 = config(t0)
    urdf = FOUR_BAR_SPRING.format(
        a=a, b=b, c=c, d=d, ha=a / 2, hb=b / 2, hc=c / 2, ma=ma, mb=mb, mc=mc,
        ia=ia, ib=ib, ic=ic, k=k, l0=l0, t2=t0 + 0.05, t3=t3 - t0 - 0.02, t4=t4 + 0.03,
    )
    robot = RobotModel(urdf)
    mm = MechanicalModes(FlexibleMechanism(robot))
    eq = mm.equilibrium(robot.q_reference)
    assert eq.q[0] == pytest.approx(t0, abs=1e-9)
    res = mm.modes(eq)
    assert len(res.frequencies_hz) == 1
    assert 2 * math.pi * res.frequencies_hz[0] == pytest.approx(omega_ref, rel=1e-8)


def _hinged_beam_roots(length: float, ei: float, rho_a: float, hinge_inertia: float, n: int):
    """Roots betaL of an Euler-Bernoulli beam on a free hinge carrying a rotary inertia at x = 0.

    w(0) = 0, EI w''(0) = -J omega^2 w'(0) ... written as det = 0 of the 4x4 system,
    free end at x = L (w'' = w''' = 0). J = 0 gives the pinned-free roots.
    """

    def det(beta):
        om2 = beta**4 * ei / rho_a
        bl = beta * length
        rows = [
            [1, 0, 1, 0],
            [-ei * beta**2, hinge_inertia * om2 * beta, ei * beta**2, hinge_inertia * om2 * beta],
            [-math.cos(bl), -math.sin(bl), math.cosh(bl), math.sinh(bl)],
            [math.sin(bl), -math.cos(bl), math.sinh(bl), math.cosh(bl)],
        ]
        return np.linalg.det(np.array(rows, dtype=float))

    grid = np.linspace(1.0 / length, 12.0 / length, 4000)
    vals = [det(x) for x in grid]
    roots = [
        scipy.optimize.brentq(det, grid[i], grid[i + 1], xtol=1e-14)
        for i in range(len(grid) - 1)
        if np.sign(vals[i]) != np.sign(vals[i + 1])
    ]
    return np.array(roots[:n]) * length


def test_clamped_free_link_on_a_revolute_joint():
    """The paper's Figure 4 pair (urdf/link_pair.urdf) with a near-immovable link i.

    Out of the plane joint B admits no rotation: clamped-free, whose exact shapes
    are the assumed ones (1e-12). In the plane joint B is a hinge: the floating
    frame rotates with the root slope, so the link's section rotary inertia
    rho L I_z sits on the hinge; the oracle is the exact frequency equation of
    that beam (pinned-free at J = 0), reached by the Ritz series of 8
    clamped-free modes plus the frame rotation from above.
    """
    text = (REPO / "urdf" / "link_pair.urdf").read_text()
    text = text.replace('<mass value="20.0"/>', '<mass value="2e9"/>')
    text = text.replace('iyy="1.0" iyz="0" izz="1.0"', 'iyy="1e8" iyz="0" izz="1e8"')
    robot = RobotModel(text)
    robot.model.gravity = pin.Motion.Zero()
    mm = MechanicalModes(FlexibleMechanism(robot))
    res = mm.modes(mm.equilibrium(robot.q_reference))
    assert res.rigid_body_modes == 2
    length, rho_a = 0.5, 7850.0 * 9.0e-5
    ei_y, ei_z = 2e11 * 6.75e-9, 2e11 * 6.75e-11
    to_hz = lambda bl, ei: bl**2 / length**2 * math.sqrt(ei / rho_a) / (2 * math.pi)  # noqa: E731
    labelled = list(zip(res.frequencies_hz, res.labels, strict=True))
    in_plane = [f for f, lab in labelled if "plane 1" in lab]
    out_plane = [f for f, lab in labelled if "plane 2" in lab]
    flap = to_hz(characteristic_roots("clamped-free", 4), ei_y)
    assert np.max(np.abs(np.array(out_plane[:4]) / flap - 1)) < 1e-12
    hinge = _hinged_beam_roots(length, ei_z, rho_a, 7850.0 * length * 6.75e-11, 3)
    pinned_free = _hinged_beam_roots(length, ei_z, rho_a, 0.0, 1)[0]
    assert pinned_free == pytest.approx(3.926602312, abs=1e-9)
    exact = to_hz(hinge, ei_z)
    errors = np.array(in_plane[:3]) / exact - 1
    assert np.all(errors > -1e-12)  # Ritz: from above
    assert errors[0] < 1e-6 and errors[1] < 1e-5 and errors[2] < 1e-4


def test_count_limits_the_modes():
    """A count of 5 returns five frequencies, labels and shapes."""
    res = REFERENCE.modes(OFF, count=5)
    assert len(res.frequencies_hz) == len(res.labels) == res.shapes.shape[1] == 5


def _shares_one_by_one(modes: MechanicalModes, q: np.ndarray, mass: np.ndarray,
                       shapes: np.ndarray) -> list[dict[str, float]]:
    """The kinetic-energy shares written out term by term (body by body, block by block)."""
    mech, model = modes.mech, modes.mech.model
    data = model.createData()
    pin.computeJointJacobians(model, data, q)
    energies: dict[str, np.ndarray] = {}
    for jid, name in modes._bodies:
        inertia = model.inertias[jid]
        twist = pin.getJointJacobian(model, data, jid, pin.ReferenceFrame.LOCAL) @ shapes[:mech.nv]
        energy = 0.5 * np.einsum("ik,ij,jk->k", twist, inertia.matrix(), twist)
        com = data.oMi[jid].rotation @ (twist[:3] + np.cross(twist[3:].T, inertia.lever).T)
        axis = np.argmax(np.abs(com), axis=0)
        for k in range(3):
            energies[f"{name} {'xyz'[k]}"] = np.where(axis == k, energy, 0.0)
    for fl in mech.links:
        n = fl.body.shapes_per_plane
        first = mech.nv + fl.eta.start
        for plane in (1, 2):
            sl = slice(first + (plane - 1) * n, first + plane * n)
            e = shapes[sl]
            energies[f"{fl.name.replace('_', ' ')} bending plane {plane}"] = 0.5 * np.einsum(
                "ik,ij,jk->k", e, mass[sl, sl], e)
    for i, act in enumerate(modes.actuators):
        r = mech.nx + i
        energies[act.actuator.name.replace("_", " ")] = 0.5 * mass[r, r] * shapes[r] ** 2
    total = sum(energies.values())
    return [{name: float(e[k] / total[k]) for name, e in energies.items()}
            for k in range(shapes.shape[1])]


def test_energy_shares_against_the_terms_one_by_one():
    """The vectorized shares equal the body-by-body sums to round-off, and sum to <= 1."""
    modes = REFERENCE.mechanical_modes
    res = REFERENCE.modes(OFF)
    mass = modes.matrices(res.equilibrium)[0]
    direct = _shares_one_by_one(modes, res.equilibrium.q, mass, res.shapes)
    assert len(res.energy_shares) == len(direct) == len(res.frequencies_hz)
    for kept, full in zip(res.energy_shares, direct, strict=True):
        assert 0 < len(kept) <= 6 and sum(kept.values()) <= 1.0 + 1e-12
        largest = sorted(full.values(), reverse=True)[:len(kept)]
        np.testing.assert_allclose(sorted(kept.values(), reverse=True), largest, atol=1e-14)
        for name, share in kept.items():
            assert share == pytest.approx(full[name], abs=1e-14)
