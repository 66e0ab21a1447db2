"""The rotary Delta: closed-form kinematics, its URDF, the general assembly, statics.

Independent checks: IK and FK are each other's inverse (property-based, over the
workspace); the closed-form tree configuration equals the general Newton
assembly from the extension's reference configuration (no closed form used);
the holding torques equal the virtual-work derivative of the potential energy
written here from the spec's bodies (dV/dtheta by central differences).
"""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from pinflex.exceptions import ConfigError, SingularConfigurationError, UnreachablePoseError
from pinflex.flexible.robot import ParallelRobot, Robot
from pinflex.params import GRAVITY
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rigid.closures import closure_residual
from pinflex.rigid.extension import NAMESPACE
from pinflex.rigid.model import RobotModel
from pinflex.rotary.kinematics import RotaryDeltaKinematics
from pinflex.rotary.robot import RotaryDelta
from pinflex.rotary.urdf import urdf_string

PARAMS = RotaryDeltaParameters()
KIN = RotaryDeltaKinematics(PARAMS)
POSES = ((0.0, 0.0, -0.55), (0.10, -0.05, -0.60), (-0.12, 0.08, -0.48))
TOL_M = 1e-12


@pytest.fixture(scope="module")
def rotary() -> RotaryDelta:
    """The reference rotary Delta."""
    return RotaryDelta()


def test_home_angle_of_the_spec() -> None:
    """The home arm angle is the spec's 25.338 deg to 5e-4 deg."""
    assert np.degrees(KIN.inverse(POSES[0])) == pytest.approx([25.338] * 3, abs=5e-4)


@settings(max_examples=300, deadline=None)
@given(st.floats(-0.2, 0.2), st.floats(-0.2, 0.2), st.floats(-0.75, -0.35))
def test_fk_of_ik_is_identity(x, y, z) -> None:
    """FK of IK returns the pose to TOL_M over random reachable, non-singular poses."""
    pose = np.array([x, y, z])
    try:
        arms = KIN.inverse(pose)
    except UnreachablePoseError:
        assume(False)
    assume(float(np.min(np.abs(np.sum(KIN.chords(pose, arms) * _tangents(arms), axis=1)))) > 1e-3)
    assert np.max(np.abs(KIN.forward(arms) - pose)) <= TOL_M


@settings(max_examples=300, deadline=None)
@given(st.floats(-0.6, 1.4), st.floats(-0.6, 1.4), st.floats(-0.6, 1.4))
def test_ik_of_fk_is_identity(a1, a2, a3) -> None:
    """IK of FK returns the arm angles over random angles in IK's assembly mode."""
    arms = np.array([a1, a2, a3])
    try:
        pose = KIN.forward(arms)
    except (UnreachablePoseError, SingularConfigurationError):
        assume(False)
    # only the assembly mode IK chooses (elbows farther from the z axis), off singularities
    try:
        back = KIN.inverse(pose)
    except UnreachablePoseError:
        assume(False)
    assume(np.allclose(back, arms, atol=1e-6))
    assume(float(np.min(np.abs(np.sum(KIN.chords(pose, arms) * _tangents(arms), axis=1)))) > 1e-3)
    # the position the arms give back within 1e-12 m at the elbows
    assert np.max(np.abs(KIN.elbows(back) - KIN.elbows(arms))) <= TOL_M


def _tangents(arms: np.ndarray) -> np.ndarray:
    u = PARAMS.radial_units
    return -(np.sin(arms)[:, None] * u + np.cos(arms)[:, None] * np.array([0.0, 0.0, 1.0]))


def test_ik_chooses_the_elbow_farther_from_the_axis() -> None:
    """IK picks the root whose elbow lies farther from the z axis; both close the rod."""
    g = PARAMS.geometry
    for pose in POSES:
        arms = KIN.inverse(pose)
        for i, th in enumerate(arms):
            # the other root of rho cos(theta + delta) = K is -2 delta - theta
            e = np.asarray(pose) + (g.platform_radius - g.base_radius) * PARAMS.radial_units[i]
            other = -2.0 * math.atan2(e[2], e @ PARAMS.radial_units[i]) - th
            b = KIN.elbows(np.where(np.arange(3) == i, other, arms))[i]
            assert np.linalg.norm(b - (pose + g.platform_radius * PARAMS.radial_units[i])) == (
                pytest.approx(g.rod_length, rel=1e-12))
            assert abs(g.base_radius + g.arm_length * math.cos(th)) > abs(
                g.base_radius + g.arm_length * math.cos(other))


def test_unreachable_pose_names_the_chain() -> None:
    """An unreachable pose is refused, naming the chain."""
    with pytest.raises(UnreachablePoseError, match="chain 1 cannot reach"):
        KIN.inverse((0.0, 0.0, -1.0))
    with pytest.raises(UnreachablePoseError, match="chain 1"):
        KIN.inverse((0.0, 0.9, -0.5))


def test_inverse_along_a_path_is_the_pose_by_pose_inverse() -> None:
    """The vectorized closed form of a trajectory equals the pose-by-pose one, wrap included."""
    rng = np.random.default_rng(3)
    poses = np.array(POSES[0]) + rng.uniform(-0.12, 0.12, (400, 3))
    path = KIN.inverse_path(poses)
    # the scalar closed form (math functions, math.remainder): the same angles to round-off
    np.testing.assert_allclose(path, np.array([KIN.inverse(p) for p in poses]), rtol=0.0,
                               atol=1e-15)
    assert np.all(np.abs(path) <= math.pi)
    for arms, pose in zip(path[::40], poses[::40], strict=True):
        assert np.linalg.norm(KIN.forward(arms) - pose) < TOL_M
    bad = poses[:5].copy()
    bad[3] = (0.0, 0.9, -0.5)
    with pytest.raises(UnreachablePoseError, match=r"pose \(0, 0\.9, -0\.5\).*chain 1"):
        KIN.inverse_path(bad)
    bad[3] = (0.0, np.nan, -0.5)
    with pytest.raises(UnreachablePoseError, match="finite"):
        KIN.inverse_path(bad)


def test_jacobian_against_central_differences() -> None:
    """The Jacobian equals central differences of IK to 1e-8."""
    for pose in POSES:
        h = 1e-6
        num = np.column_stack([(KIN.inverse(pose + h * e) - KIN.inverse(pose - h * e)) / (2 * h)
                               for e in np.eye(3)])
        assert np.max(np.abs(KIN.jacobian(pose) - num)) <= 1e-8


def test_closed_form_equals_general_assembly(rotary) -> None:
    """The closed-form tree configuration is the Newton assembly's (pose and arm targets)."""
    model = rotary.robot.model
    data = model.createData()
    for pose in POSES:
        q = rotary.configuration(pose)
        assert np.max(np.abs(closure_residual(rotary.robot, data, q))) <= 1e-13
        by_pose = rotary.assemble_pose(pose)
        assert np.max(np.abs(pin.difference(model, q, by_pose.q))) <= 1e-10
        by_arms = rotary.assemble_actuators(rotary.arms_of(q))
        assert np.max(np.abs(pin.difference(model, q, by_arms.q))) <= 1e-10
        q_fk = rotary.configuration_from_arms(rotary.arms_of(q))
        assert np.max(np.abs(pin.difference(model, q, q_fk))) <= 1e-12
        assert np.max(np.abs(rotary.pose_of(q) - pose)) <= TOL_M


def test_generic_robot_of_the_same_urdf(rotary) -> None:
    """A ParallelRobot of the rotary Delta's URDF: the same configuration by Newton's method."""
    generic = ParallelRobot(RobotModel(urdf_string(PARAMS)))
    assert isinstance(generic, Robot) and isinstance(rotary, Robot)
    assert generic.end_effector == "platform"
    np.testing.assert_array_equal(generic.platform_v, rotary.platform_v)
    for pose in POSES:
        q = generic.configuration(pose)
        assert np.max(np.abs(pin.difference(rotary.robot.model, q, rotary.configuration(pose))))\
            <= 1e-10


def _potential(arms: np.ndarray) -> float:
    """Gravity potential [J] of the rotary Delta at arm angles, from the spec's bodies."""
    g, p = PARAMS.geometry, PARAMS
    pose = KIN.forward(arms)
    elbows = KIN.elbows(arms)
    ends = pose + g.platform_radius * p.radial_units
    z_arm = np.sum(-g.arm_length / 2.0 * np.sin(arms))  # arm centres (A_i at z = 0)
    z_rods = np.sum(0.5 * (elbows[:, 2] + ends[:, 2]))  # per chain: two rods, same midpoints
    height = (p.arm_mass * z_arm + p.elbow.mass * np.sum(elbows[:, 2])
              + 2.0 * p.rod_mass * z_rods + p.platform.mass * pose[2])
    return GRAVITY * float(height)


def test_statics_by_virtual_work(rotary) -> None:
    """Holding torques tau = dV/dtheta (rigid rods), and the drives' signals from them."""
    for pose in POSES:
        st_ = rotary.statics(pose, elastic=False)
        arms = KIN.inverse(pose)
        h = 1e-6
        dv = np.array([(_potential(arms + h * e) - _potential(arms - h * e)) / (2 * h)
                       for e in np.eye(3)])
        np.testing.assert_allclose(st_.actuator_forces, dv, rtol=1e-7, atol=1e-9)
        d = PARAMS.drive
        np.testing.assert_allclose(st_.motor_currents, d.gear_ratio * dv / d.torque_constant,
                                   rtol=1e-7)
        # no transmission: the rotor angle is (theta + wind-up) / n
        angles = np.array([s.motor_angle for s in st_.drives])
        np.testing.assert_allclose(angles, (arms + dv / d.gear_stiffness) / d.gear_ratio,
                                   rtol=1e-7)
        assert st_.residual <= 1e-9
    # the elastic sag of the rods moves the torques only a little
    sag = rotary.statics(POSES[1])
    assert np.max(np.abs(sag.actuator_forces / rotary.statics(POSES[1], False).actuator_forces
                         - 1.0)) < 1e-3


# ------------------------------------------------------------------ extension
def _robot(body: str, joints: str = "") -> str:
    return (
        f'<robot name="x" xmlns:pinflex="{NAMESPACE}"><link name="a"/><link name="b">'
        '<inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/>'
        f"</inertial></link>{joints}<pinflex:extension>{body}</pinflex:extension></robot>"
    )


_HINGE = ('<joint name="j" type="{kind}"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/>'
          '<limit effort="1" velocity="1" lower="-1" upper="1"/></joint>')


@pytest.mark.parametrize(("body", "kind", "match"), [
    ('<pinflex:end_effector link="nowhere"/><pinflex:actuator name="d" joint="j"/>', "revolute",
     "end_effector link='nowhere'"),
    ('<pinflex:end_effector link="b"/><pinflex:end_effector link="b"/>', "revolute",
     "more than one <pinflex:end_effector>"),
    ('<pinflex:end_effector/>', "revolute", "lacks the attribute 'link'"),
    ('<pinflex:actuator name="d" joint="j" measure="tacho"/>', "revolute", "measure='tacho'"),
    ('<pinflex:actuator name="d" joint="j" type="hydraulic"/>', "revolute", "only 'servo'"),
    ('<pinflex:actuator name="d" joint="j" transmission="0.03"/>', "revolute",
     "revolute joint 'j', which has no transmission"),
    ('<pinflex:actuator name="d" joint="j"/>', "continuous", "prismatic or revolute"),
])
def test_extension_element_errors(body, kind, match) -> None:
    """Malformed rotary extension elements are refused with their messages."""
    with pytest.raises(ConfigError, match=match):
        RobotModel(_robot(body, _HINGE.format(kind=kind)))


def test_revolute_actuator_without_transmission_and_overrides() -> None:
    """A revolute actuator has unit transmission and takes overrides; others are refused."""
    robot = RobotModel(_robot('<pinflex:end_effector link="b"/>'
                              '<pinflex:actuator name="d" joint="j" gear_ratio="0.1"/>',
                              _HINGE.format(kind="revolute")), overrides={"gear_ratio": 0.2})
    act = robot.actuated[0]
    assert act.kind == "revolute" and act.measure == "motor_encoder"
    assert act.drive == {"gear_ratio": 0.2, "transmission": 1.0}
    with pytest.raises(ConfigError, match="actuator 'd' lacks the attribute 'kpp'"):
        act.parameter("kpp")
    with pytest.raises(ConfigError, match="remove it from the robot file's"):
        RobotModel(_robot('<pinflex:actuator name="d" joint="j"/>', _HINGE.format(kind="revolute")),
                   overrides={"transmission": 0.5})


def test_generic_robot_needs_an_end_effector_and_actuators() -> None:
    """A generic robot without end effector or actuators is refused."""
    hinge = _HINGE.format(kind="revolute")
    with pytest.raises(ConfigError, match="no <pinflex:end_effector"):
        ParallelRobot(RobotModel(_robot('<pinflex:actuator name="d" joint="j"/>', hinge)))
    with pytest.raises(ConfigError, match="declares no <pinflex:actuator>"):
        ParallelRobot(RobotModel(_robot('<pinflex:end_effector link="b"/>', hinge)))
