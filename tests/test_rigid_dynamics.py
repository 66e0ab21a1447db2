"""Closed loops, assembly, statics and constrained rigid dynamics of the Delta."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from tolerances import ASSEMBLY_M, ENERGY_REL, FD_REL, LOOP_DRIFT_M, STATICS_REL

from pinflex.delta.robot import Delta
from pinflex.exceptions import AssemblyError, SingularConfigurationError
from pinflex.params import GRAVITY, parameters_from_dict
from pinflex.rigid.closures import closure_drift, closure_jacobian, closure_residual
from pinflex.rigid.dynamics import rk4_step

REFERENCE = Delta()
OTHER = Delta(
    parameters_from_dict(
        {
            "geometry": {"base_radius": 0.3, "platform_radius": 0.05, "rod_length": 0.4,
                         "rod_spacing": 0.06, "rail_angles_deg": [10.0, 140.0, 250.0]},
            "slider": {"mass": 1.1},
            "platform": {"mass": 0.7, "inertia": [2e-3, 3e-3, 4e-3]},
            "rod": {"mass": 0.05},
        }
    )
)
POSES = [np.zeros(3), np.array([0.03, 0.01, -0.02]), np.array([-0.02, 0.035, 0.05])]


@pytest.mark.parametrize("delta", [REFERENCE, OTHER], ids=["reference", "other"])
@pytest.mark.parametrize("pose", POSES, ids=["home", "off1", "off2"])
def test_closed_form_configuration_closes_the_loops(delta, pose):
    """The closed-form configuration closes every loop to 1e-15."""
    data = delta.robot.model.createData()
    assert np.max(np.abs(closure_residual(delta.robot, data, delta.configuration(pose)))) < 1e-15


@pytest.mark.parametrize("delta", [REFERENCE, OTHER], ids=["reference", "other"])
@pytest.mark.parametrize("pose", POSES[1:], ids=["off1", "off2"])
def test_general_assembly_agrees_with_closed_form(delta, pose):
    """Newton assembly from the pose or the sliders gives the closed form to ASSEMBLY_M."""
    exact = delta.configuration(pose)
    by_pose = delta.assemble_pose(pose)
    by_sliders = delta.assemble_sliders(delta.kinematics.inverse(pose))
    for res in (by_pose, by_sliders):
        diff = pin.difference(delta.robot.model, exact, res.q)
        assert np.max(np.abs(diff)) < ASSEMBLY_M


def test_assembly_reports_unreachable_targets():
    """Assembly of an unreachable pose reports that it did not converge."""
    with pytest.raises(AssemblyError, match="did not converge"):
        REFERENCE.assemble_pose([0.0, -0.3, 0.0], )


def test_closure_jacobian_and_drift_against_central_differences():
    """Closure Jacobian and drift equal central differences of the residual."""
    robot = REFERENCE.robot
    data = robot.model.createData()
    q = REFERENCE.configuration(POSES[1])
    rng = np.random.default_rng(3)
    dv = rng.standard_normal(robot.nv)
    h = 1e-6
    res = lambda t: closure_residual(robot, data, pin.integrate(robot.model, q, t * dv))  # noqa: E731
    jac = closure_jacobian(robot, data, q)
    fd = (res(h) - res(-h)) / (2 * h)
    assert np.max(np.abs(jac @ dv - fd)) < FD_REL * np.max(np.abs(fd))
    # along q(t) = q (+) t dv the tangent acceleration is zero: phi'' = gamma(q, dv)
    h = 1e-4
    fd2 = (res(h) - 2 * res(0) + res(-h)) / h**2
    gamma = closure_drift(robot, data, q, dv)
    assert np.max(np.abs(gamma - fd2)) < 1e-5 * np.max(np.abs(gamma))


@pytest.mark.parametrize("delta", [REFERENCE, OTHER], ids=["reference", "other"])
@pytest.mark.parametrize("pose", POSES, ids=["home", "off1", "off2"])
def test_statics_against_virtual_work(delta, pose):
    """F = dV/ds with V the potential energy as a function of the sliders (no Pinocchio).

    Rods are uniform, so a rod's centre of mass is at (s_i + p_z)/2 in height; then
    V = g [(m_s + m_rod) sum s_i + (m_p + 3 m_rod) p_z(s)] (two rods per chain),
    and dp/ds is the inverse of the closed-form IK Jacobian.
    """
    p = delta.params
    ms, mp, mr = p.slider.mass, p.platform.mass, p.rod.mass
    dpds = np.linalg.inv(delta.kinematics.jacobian(pose))
    expected = GRAVITY * ((ms + 2 * mr / 2 * 1) * np.ones(3) + (mp + 3 * mr) * dpds[2])
    st = delta.statics(pose, elastic=False)
    assert np.max(np.abs(st.slider_forces / expected - 1.0)) < STATICS_REL
    # holding signals follow the drive equations
    d = p.drive
    assert st.gear_torques == pytest.approx(st.slider_forces * d.transmission, rel=1e-15)
    currents = d.gear_ratio * st.gear_torques / d.torque_constant
    assert st.motor_currents == pytest.approx(currents, rel=1e-15)
    assert st.motor_voltages == pytest.approx(d.winding_resistance * currents, rel=1e-15)


def test_elastic_statics_differ_from_rigid_by_the_sag_only():
    """The rods' sag lowers their centres of mass by micrometres: slider forces barely move."""
    rigid = REFERENCE.statics(POSES[1], elastic=False)
    elastic = REFERENCE.statics(POSES[1])
    assert elastic.residual < 1e-10
    rel = np.abs(elastic.slider_forces / rigid.slider_forces - 1)
    assert np.max(rel) < 1e-4
    assert np.max(rel) > 0.0


def test_statics_home_pose_is_symmetric():
    """At home each slider carries the hand-computed gravity share to 1e-13."""
    st = REFERENCE.statics(np.zeros(3), elastic=False)
    p = REFERENCE.params
    share = p.slider.mass + p.rod.mass + (p.platform.mass + 3 * p.rod.mass) / 3
    assert st.slider_forces == pytest.approx([GRAVITY * share] * 3, rel=1e-13)


def test_inverse_then_forward_dynamics_returns_the_accelerations():
    """Forward dynamics of the inverse-dynamics forces returns the accelerations to 1e-9."""
    rng = np.random.default_rng(7)
    for delta in (REFERENCE, OTHER):
        for pose in POSES:
            vel, acc = rng.standard_normal(3), 20 * rng.standard_normal(3)
            q, v, a = delta.state(pose, vel, acc)
            res = delta.dynamics.inverse(q, v, a)
            assert res.residual < 1e-10
            a_fd, _ = delta.dynamics.forward_actuated(q, v, res.actuator_forces)
            assert np.max(np.abs(a_fd - a)) < 1e-9 * max(1.0, np.max(np.abs(a)))
            platform_acc = a_fd[delta.platform_v][:3]
            assert platform_acc == pytest.approx(acc, abs=1e-9)
            # the sliders follow the closed-form IK rates
            _, sd, sdd = delta.kinematics.inverse_rates(pose, vel, acc)
            assert v[delta.slider_v] == pytest.approx(sd, abs=1e-12)
            assert a[delta.slider_v] == pytest.approx(sdd, abs=1e-9)


def test_inverse_dynamics_at_rest_is_statics():
    """Inverse dynamics at rest equals the rigid statics to 1e-12."""
    res = REFERENCE.inverse_dynamics(POSES[1], np.zeros(3), np.zeros(3))
    rigid = REFERENCE.statics(POSES[1], elastic=False)
    assert res.actuator_forces == pytest.approx(rigid.slider_forces, rel=1e-12)


def test_free_motion_conserves_energy_and_keeps_loops_closed():
    """Drives removed, gravity on: RK4 at 1 ms over 1 s on the configuration manifold."""
    delta = REFERENCE
    robot, dyn = delta.robot, delta.dynamics
    q = delta.configuration(POSES[1])
    v = dyn.complete_velocity(q, delta.slider_v, np.array([0.05, -0.03, 0.02]))
    zero = np.zeros(robot.nv)
    accel = lambda q_, v_: dyn.forward(q_, v_, zero)[0]  # noqa: E731
    e0 = sum(dyn.energy(q, v))
    scale = max(abs(e0), 1.0)
    data = robot.model.createData()
    worst_drift, worst_energy = 0.0, 0.0
    for _ in range(1000):
        q, v = rk4_step(robot.model, accel, q, v, 1e-3)
        worst_drift = max(worst_drift, np.max(np.abs(closure_residual(robot, data, q))))
        kinetic, potential = dyn.energy(q, v)
        worst_energy = max(worst_energy, abs(kinetic + potential - e0))
    assert worst_drift < LOOP_DRIFT_M
    # the robot falls freely ~4.9 m: the scale is the energy exchanged, not the tiny internal motion
    exchanged = abs(dyn.energy(q, v)[0])
    assert worst_energy < ENERGY_REL * max(scale, exchanged)
    # the platform fell as a free body (no drives, no friction)
    fall = POSES[1][2] - delta.pose_of(q)[2]
    assert fall == pytest.approx(0.5 * GRAVITY, abs=0.1)  # + the small internal motion


def test_singular_inverse_dynamics_is_reported():
    """Velocities the closures forbid or leave undetermined are reported as singular."""
    delta = REFERENCE
    q = delta.configuration(np.zeros(3))
    sliders = delta.slider_v
    with pytest.raises(SingularConfigurationError, match="inconsistent with the loop closures"):
        # the platform's rotation is not free: it cannot be set beside the sliders
        delta.dynamics.complete_velocity(q, np.r_[sliders, delta.platform_v[3:]], np.ones(6))
    with pytest.raises(SingularConfigurationError, match="do not determine the motion"):
        delta.dynamics.complete_velocity(q, sliders[:2], np.ones(2))
