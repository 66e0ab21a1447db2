"""The rotary Delta with flexible upper arms (``[arm] flexible = true``).

Against the independent FE model (tests/fe_rotary_delta.py: Hermite elements on
the arms with the yoke's mass at the tip and the rod joints moved by the tip
rotation, frame elements on the rods; no pinflex code): the first twenty
natural frequencies at the spec's three poses with the default two shapes per
arm plane (the tip-loaded Ritz basis: the arm's static deflections under a tip
force and moment), measured within 4.5e-4. Then the command line on it and its
errors.
"""

from __future__ import annotations

import numpy as np
import pytest
from fe_rotary_delta import FERotaryDelta, RotaryDeltaSpec
from linearization_checks import manifold_difference_error

from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rotary.robot import RotaryDelta
from pinflex.rotary.urdf import urdf_string

POSES = ((0.0, 0.0, -0.55), (0.10, -0.05, -0.60), (-0.12, 0.08, -0.48))
N_COMPARED = 20
MODES_VS_FE_REL = 3e-3
"""The issue's tolerance per frequency (measured: <= 4.5e-4 with the default basis)."""

FLEXIBLE = RotaryDeltaParameters().with_values(**{"arm.flexible": True})


@pytest.fixture(scope="module")
def robot() -> RotaryDelta:
    """The rotary Delta with flexible arms (defaults otherwise)."""
    return RotaryDelta(FLEXIBLE)


@pytest.fixture(scope="module")
def fe() -> FERotaryDelta:
    """The independent FE oracle with flexible arms."""
    return FERotaryDelta(RotaryDeltaSpec(arm_flexible=True), n_elements=12)


@pytest.mark.parametrize("pose", POSES)
def test_first_twenty_modes_match_the_fe_model(robot, fe, pose) -> None:
    """20 modes within 0.3 % (measured <= 4.5e-4), three free rotors, arm modes labelled."""
    expected = fe.frequencies(np.array(pose), count=N_COMPARED)[:N_COMPARED]
    modes = robot.modes(np.array(pose))
    actual = modes.frequencies_hz[:N_COMPARED]
    assert np.max(np.abs(actual / expected - 1.0)) <= MODES_VS_FE_REL
    assert modes.rigid_body_modes == 3
    assert any("arm 1 bending" in label for label in modes.labels)


def test_default_basis_is_the_tip_loaded_one(robot) -> None:
    """Two shapes per arm plane (the static tip shapes), each arm a carrying section."""
    arms = [fl for fl in robot.flexible.links if fl.name.startswith("arm_")]
    assert len(arms) == 3 and {fl.body.nf for fl in arms} == {4}
    assert all(fl.body.spec.tip_loaded for fl in arms)
    assert len(robot.flexible.sections) == 3  # each arm carries its yoke and two rods


def test_arms_bend_under_gravity_and_the_rods_follow(robot) -> None:
    """Static sag: the yoke's joints move with the arm tip (closure exact at equilibrium)."""
    eq = robot.equilibrium(np.array(POSES[0]))
    mech = robot.flexible
    arm = next(fl for fl in mech.links if fl.name == "arm_1")
    tip = arm.body.shape_matrix(arm.body.spec.length) @ eq.eta[arm.eta]
    assert 1e-6 < np.max(np.abs(tip)) < 1e-3  # microns to a fraction of a millimetre
    residual = mech.constraints(*mech_state(mech, eq))[0]
    assert np.max(np.abs(residual)) < 1e-12


def mech_state(mech, eq):
    """The mechanism's state at rest at an equilibrium (its kinematics computed)."""
    mech.equations(eq.q, np.zeros(mech.nv), eq.eta, np.zeros(mech.nf))
    return eq.q, np.zeros(mech.nv), eq.eta, np.zeros(mech.nf)


def test_cli_modes(cli, tmp_path) -> None:
    """``[arm] flexible = true`` through the modes command."""
    robot_file = tmp_path / "flexible.toml"
    robot_file.write_text('[robot]\nkind = "rotary_delta"\n[arm]\nflexible = true\n')
    status, out, _ = cli("modes", "--config", robot_file, "--count", "3", "--json")
    assert status == 0 and '"frequencies_hz"' in out


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (('boundary="clamped-free" length="0.25"', 'boundary="pinned-pinned" length="0.25"'),
         "flexible link 'arm_1' carries other links, so its modes must be clamped"),
        (('<child link="elbow_1"/>\n    <origin xyz="0.25 0.0 0.0"',
          '<child link="elbow_1"/>\n    <origin xyz="0.27 0.0 0.0"'),
         "flexible link 'arm_1': its child joint 'rod_1a_u1' is attached at x = 0.27 m, "
         "off the beam's span 0 <= x <= 0.25 m"),
    ],
    ids=["boundary", "off-span"],
)
def test_cli_bad_flexible_arm_urdf_exits_2_naming_the_link(cli, tmp_path, edit, message):
    """A carrier that is not clamped, a child off the span: exit 2 naming the link."""
    text = urdf_string(FLEXIBLE)
    assert edit[0] in text
    urdf = tmp_path / "bad.urdf"
    urdf.write_text(text.replace(edit[0], edit[1], 1))
    robot_file = tmp_path / "bad.toml"
    robot_file.write_text(f'[robot]\nurdf = "{urdf}"\n')
    status, _, err = cli("modes", "--config", robot_file)
    assert status == 2
    assert message in err


def test_viewer_draws_the_arm_bending_and_the_rods_following(robot) -> None:
    """An arm-tip deflection and slope: the drawn arm bends, the rods' roots follow the yoke.

    Independent of the SX kinematics: to first order the joint at ``(L, -d/2, 0)`` of the
    arm frame moves by ``Phi(L) eta + theta x (0, -d/2, 0)``, ``theta`` the tip slopes
    (eta ~ 1e-6 m: the second-order terms, foreshortening included, are ~5e-11 m).
    """
    from pinflex.visual.scene import RobotScene

    mech = robot.flexible
    scene = RobotScene(robot.robot, mech)
    q = robot.configuration(np.array(POSES[0]))
    arm = next(fl for fl in mech.links if fl.name == "arm_1")
    eta = np.zeros(mech.nf)
    eta[arm.eta] = 1e-6 * np.array([1.0, -0.5, 0.7, 0.3])
    rigid, bent = scene.rod_points(q), scene.rod_points(q, eta)
    body = arm.body
    length = body.spec.length
    offset = np.array([0.0, -FLEXIBLE.geometry.rod_spacing / 2.0, 0.0])  # rod 1a's joint
    local = body.shape_matrix(length) @ eta[arm.eta] + np.cross(
        body.slope_jacobian(length) @ eta[arm.eta], offset)
    scene.update(q)
    rotation = scene.data.oMf[arm.frame].rotation
    np.testing.assert_allclose(bent["rod_1a"][0] - rigid["rod_1a"][0], rotation @ local,
                               atol=2e-10)
    tip_move = rotation @ body.shape_matrix(length) @ eta[arm.eta]
    np.testing.assert_allclose(bent["arm_1"][-1] - rigid["arm_1"][-1], tip_move, atol=2e-10)
    assert np.max(np.abs(bent["rod_2a"] - rigid["rod_2a"])) < 1e-15  # other chains stay


def test_coupled_linearization_matches_central_differences() -> None:
    """The coupled robot with flexible arms: its exact linearization vs the nonlinear rhs."""
    from pinflex.coupled.system import CoupledSystem

    cs = CoupledSystem(RotaryDelta(FLEXIBLE), "position")
    op = cs.operating_point(np.array(POSES[1]))
    assert manifold_difference_error(cs, op) <= 1e-6  # h = 1e-7 (truncation ~h^2)


def test_free_fall_conserves_energy_and_keeps_the_loops_closed() -> None:
    """No drives, no damping: the robot falls from rest with bending arms and rods (RK4).

    The energy error is RK4's (it falls ~16x when the step halves); the closures
    are kept by the exact constraint acceleration alone (no stabilisation).
    """
    params = FLEXIBLE.with_values(**{"arm.damping_ratio": 0.0, "rod.damping_ratio": 0.0})
    robot = RotaryDelta(params)
    mech = robot.flexible
    q0 = robot.configuration(np.array(POSES[2]))
    rng = np.random.default_rng(3)
    xd = np.r_[0.5 * rng.standard_normal(mech.nv), np.zeros(mech.nf)]
    mech.equations(q0, xd[: mech.nv], np.zeros(mech.nf), xd[mech.nv :])
    jac = mech.constraints(q0, xd[: mech.nv], np.zeros(mech.nf), xd[mech.nv :])[1][:, : mech.nv]
    xd[: mech.nv] -= np.linalg.pinv(jac) @ (jac @ xd[: mech.nv])  # rigid, consistent velocities
    start = (q0, xd[: mech.nv], np.zeros(mech.nf), xd[mech.nv :])
    kinetic0, potential0 = mech.energy(*start)

    def rate(state):
        q, v, eta, etad = state
        acc = mech.forward(q, v, eta, etad, np.zeros(mech.nv))[0]
        return v, acc[: mech.nv], etad, acc[mech.nv :]

    def step(state, dt):
        def moved(k, h):
            return tuple(s + h * d for s, d in zip(state, k, strict=True))
        k1 = rate(state)
        k2 = rate(moved(k1, dt / 2))
        k3 = rate(moved(k2, dt / 2))
        k4 = rate(moved(k3, dt))
        return tuple(s + dt / 6 * (a + 2 * b + 2 * c + d)
                     for s, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True))

    errors, drifts = [], []
    for dt in (4e-5, 2e-5):
        state, drift = start, 0.0
        for _ in range(int(round(4e-3 / dt))):
            state = step(state, dt)
            drift = max(drift, float(np.max(np.abs(mech.constraints(*state)[0]))))
        errors.append(abs(sum(mech.energy(*state)) - kinetic0 - potential0))
        drifts.append(drift)
    drift = drifts[1]
    assert errors[1] < 1e-7 * kinetic0  # measured 9e-9
    assert errors[0] / errors[1] > 12.0  # the integrator's error (measured 24), not the model's
    assert drift < 1e-9  # measured 7e-10
    arm = next(fl for fl in mech.links if fl.name == "arm_1")
    assert np.max(np.abs(state[2][arm.eta])) > 1e-8  # the arms bend (a free fall loads them little)


def test_rk4_resolves_the_output_band_and_the_free_vibration_holds() -> None:
    """The arms' second shapes lie above the output's Nyquist rate: RK4 keeps them stable only.

    The step then comes from the fastest resolved mode (6 steps per 0.2 ms sample, not the
    8 that every mode to 0.1 % needs); the platform's free vibration still has the linear
    model's frequency to 0.1 % and the loops stay closed.
    """
    import math

    from pinflex.coupled import fixed_step
    from pinflex.coupled.free_vibration import free_vibration
    from pinflex.coupled.system import CoupledSystem

    cs = CoupledSystem(RotaryDelta(FLEXIBLE), "position", baumgarte_rate=500.0)
    op = cs.operating_point(np.array(POSES[0]))
    nyquist = math.pi * 5000.0
    rates = fixed_step.step_rates(cs, op, nyquist=nyquist)
    assert rates.resolved < nyquist < rates.spectral_radius
    assert fixed_step.substeps_for(rates.spectral_radius, 2e-4, resolved=rates.resolved) == 6
    fv = free_vibration(cs, op, duration=0.02, method="rk4")
    assert fv.result.rk4_step == pytest.approx(2e-4 / 6)
    assert abs(fv.simulated_hz / fv.linear_hz - 1.0) <= 1e-3
    assert float(np.max(fv.result.loop_residual)) <= 1e-9


ENERGY_BALANCE_REL = 1e-5
"""Energy balance of the driven free vibration, of the vibration's energy (measured 5e-7 with
both integrators: Simpson's rule on the 20 kHz samples of the electrical power)."""

UNDAMPED = FLEXIBLE.with_values(**{"arm.damping_ratio": 0.0, "rod.damping_ratio": 0.0,
                                   "drive.friction": 0.0})


@pytest.fixture(scope="module")
def open_drives():
    """The undamped coupled robot, drives open (voltage inputs), and a kicked start."""
    from pinflex.coupled.linearization import coupled_linear_model, manifold_basis
    from pinflex.coupled.system import CoupledSystem, OperatingPoint

    cs = CoupledSystem(RotaryDelta(UNDAMPED), "open", baumgarte_rate=500.0)
    op = cs.operating_point(np.array(POSES[1]))
    lam, vec = np.linalg.eig(coupled_linear_model(cs, op=op).A)
    lowest = [k for k in np.argsort(np.abs(lam)) if lam[k].imag > 1.0][:6]
    shape = sum(np.real(vec[:, k]) / np.max(np.abs(vec[:, k])) for k in lowest)
    x0 = op.x + 1e-3 * manifold_basis(cs, op).transform @ shape
    return cs, op, OperatingPoint(x0, op.u, op.pose, op.mechanical)


@pytest.mark.parametrize(("method", "options"), [
    ("rk4", {}),
    ("bdf", {"rtol": 1e-8, "atol": 1e-11}),
])
def test_free_vibration_keeps_the_energy_balance_with_both_integrators(
    open_drives, method, options
) -> None:
    """Free vibration with flexible arms keeps its energy balance, both integrators.

    No damping, no friction, drives open at their holding voltages: the nonlinear free
    vibration of the coupled robot (arms and rods bending, rotors on their gearbox springs,
    windings) keeps ``E(t) - E(0) = int sum_i (u_i - R_a i_i) i_i dt`` (the supply's work
    less the windings' heat; E: mechanism, rotors, gearbox springs, windings), and the
    loops stay closed to 1e-9 m.
    """
    from scipy.integrate import cumulative_simpson

    from pinflex.coupled.simulate import simulate

    cs, op, start = open_drives

    def energy(x):
        return sum(float(e) for e in cs.energy(x))

    kick = energy(start.x) - energy(op.x)
    res = simulate(cs, 0.006, start, sample_rate_hz=20000.0, method=method, **options)
    current = np.column_stack([res.output(f"motor_current_{i}") for i in (1, 2, 3)])
    voltage = np.column_stack([res.output(f"armature_voltage_{i}") for i in (1, 2, 3)])
    power = np.sum((voltage - UNDAMPED.drive.winding_resistance * current) * current, axis=1)
    work = cumulative_simpson(power, x=res.t, initial=0.0)
    balance = np.array([energy(x) for x in res.x]) - energy(start.x) - work
    assert np.max(np.abs(balance)) <= ENERGY_BALANCE_REL * kick
    assert abs(work[-1]) > 0.1 * kick  # the windings do take energy: the balance is tested
    assert np.max(res.loop_residual) <= 1e-9
    arm = np.column_stack([res.output(f"arm_{i}.midspan_{a}") for i in (1, 2, 3) for a in "yz"])
    assert np.ptp(arm) > 1e-9  # the arms vibrate
