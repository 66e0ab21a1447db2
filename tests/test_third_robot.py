"""A third robot that exists only as a hand-written URDF: an orthogonal 3-PUU (Orthoglide-like).

Three sliders on the x, y and z axes, each joined to the platform by a
parallelogram of two rigid rods along its axis at the home pose; the platform
hangs from the world on x, y, z prismatic and three revolute joints. Nothing of
pinflex's Delta kinds is used: the generic pipeline (``[robot] urdf``, the
Newton assembly from the reference configuration, mechanical and coupled
modes) must handle it.

Closed form at home (the rods along the slider axes, the Jacobian the
identity): along axis k the platform, slider k and leg k's two rods translate
together, the other four rods turn about their slider ends (``m_r / 3`` each at
the platform), so ``M = m_p + m_s + 2 m_r + 4 m_r / 3``; with the rotor ``J_m``
behind the gearbox spring ``k_g (n theta_m - s / l)``, the free motor leaves one
rigid-body mode and one at ``omega^2 = k_g (1 / (l^2 M) + n^2 / J_m)`` per axis.
Gravity's geometric stiffness (the z rods' compression, ~1e-6 of ``k_g / l^2``)
is left out of it: the tolerance is 1e-5.

With its rods declared flexible (``urdf_text(flexible=True)``, pinned-pinned
links of the extension), the x leg's antisymmetric rod pairs are the exact
pinned-pinned rod (see the test).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from pinflex.coupled.linearization import coupled_modes
from pinflex.coupled.system import CoupledSystem
from pinflex.rigid.extension import NAMESPACE
from pinflex.robots import UrdfRobot, load_robot

D, A, L, SPACING = 0.5, 0.05, 0.3, 0.04  # base offset, platform radius, rod length, d [m]
M_P, M_S, M_R = 0.3, 0.4, 0.02  # platform, slider, rod masses [kg]
DRIVE = {"winding_inductance": 1.58e-3, "winding_resistance": 0.32, "supply_voltage": 200.0,
         "rotor_inertia": 3.12e-4, "torque_constant": 0.34, "friction": 0.003,
         "gear_ratio": 0.025, "gear_stiffness": 6187.94, "transmission": 0.030,
         "kpp": 10000.0, "kpv": 2.0, "tiv": 0.02}
ROD = {"youngs_modulus": 1.1e11, "density": 1600.0, "area": 3.4557519e-05, "iy": 5.2700217e-10,
       "iz": 5.2700217e-10, "polar": 1.0540043e-09, "modes_per_plane": 2,
       "damping_ratio": 0.005, "axial": "rigid"}
"""The flexible variant's rod tube (carbon fibre, 12/10 mm; 0.0166 kg of each rod's M_R)."""
AXES = np.eye(3)
SIDE = np.array([[0, 1, 0], [0, 0, 1], [1, 0, 0]], dtype=float)  # w_k: the rods' offsets
HOME_SLIDER = D - A - L


def _vec(v) -> str:
    return " ".join(repr(float(x)) for x in v)


def _rpy(rot: np.ndarray) -> str:
    """URDF roll-pitch-yaw of a rotation matrix (no gimbal lock here)."""
    pitch = math.asin(-rot[2, 0])
    roll = math.atan2(rot[2, 1], rot[2, 2])
    yaw = math.atan2(rot[1, 0], rot[0, 0])
    return _vec((roll, pitch, yaw))


def _inertial(mass: float, ixx: float, iyy: float, izz: float, xyz=(0.0, 0.0, 0.0)) -> str:
    return (f'<inertial><origin xyz="{_vec(xyz)}"/><mass value="{mass!r}"/><inertia '
            f'ixx="{ixx!r}" ixy="0" ixz="0" iyy="{iyy!r}" iyz="0" izz="{izz!r}"/></inertial>')


def urdf_text(flexible: bool = False) -> str:
    """The robot, written out joint by joint (no pinflex writer involved).

    ``flexible``: the six rods are declared flexible (:data:`ROD`, pinned-pinned).
    """
    limit = '<limit effort="100" velocity="10" lower="-3" upper="3"/>'
    parts = ['<?xml version="1.0"?>', f'<robot name="orthoglide" xmlns:pinflex="{NAMESPACE}">',
             '<link name="world"/>']
    closures, reference = [], {}
    for k in range(3):
        e, w = AXES[k], SIDE[k]
        frame = np.column_stack([e, w, np.cross(e, w)])
        parts += [f'<link name="slider_{k + 1}">{_inertial(M_S, 1e-4, 1e-4, 1e-4)}</link>',
                  f'<joint name="slider_{k + 1}" type="prismatic"><parent link="world"/>'
                  f'<child link="slider_{k + 1}"/><origin xyz="{_vec(-D * e)}"/>'
                  f'<axis xyz="{_vec(e)}"/>{limit}</joint>']
        reference[f"slider_{k + 1}"] = HOME_SLIDER
        for side, sign in (("a", 1.0), ("b", -1.0)):
            rod = f"rod_{k + 1}{side}"
            transverse = M_R * L**2 / 12.0
            parts += [
                f'<link name="{rod}_cross"/>',
                f'<joint name="{rod}_u1" type="revolute"><parent link="slider_{k + 1}"/>'
                f'<child link="{rod}_cross"/><origin xyz="{_vec(sign * SPACING / 2 * w)}" '
                f'rpy="{_rpy(frame)}"/><axis xyz="0 1 0"/>{limit}</joint>',
                f'<link name="{rod}">{_inertial(M_R, 1e-8, transverse, transverse, (L / 2, 0, 0))}'
                "</link>",
                f'<joint name="{rod}_u2" type="revolute"><parent link="{rod}_cross"/>'
                f'<child link="{rod}"/><axis xyz="0 0 1"/>{limit}</joint>',
            ]
            anchor = -A * e + sign * SPACING / 2 * w
            closures.append(f'<pinflex:loop_closure name="loop_{k + 1}{side}" link1="{rod}" '
                            f'xyz1="{L!r} 0 0" link2="platform" xyz2="{_vec(anchor)}"/>')
    parent = "world"
    for name, kind, axis in (("px", "prismatic", "1 0 0"), ("py", "prismatic", "0 1 0"),
                             ("pz", "prismatic", "0 0 1"), ("rx", "revolute", "1 0 0"),
                             ("ry", "revolute", "0 1 0"), ("rz", "revolute", "0 0 1")):
        child = "platform" if name == "rz" else f"{name}_link"
        if child != "platform":
            parts.append(f'<link name="{child}"/>')
        parts.append(f'<joint name="{name}" type="{kind}"><parent link="{parent}"/>'
                     f'<child link="{child}"/><axis xyz="{axis}"/>{limit}</joint>')
        parent = child
    parts.append(f'<link name="platform">{_inertial(M_P, 1e-3, 1e-3, 2e-3)}</link>')
    drive = " ".join(f'{key}="{value!r}"' for key, value in DRIVE.items())
    actuators = [f'<pinflex:actuator name="drive_{k + 1}" joint="slider_{k + 1}" measure="joint" '
                 f"{drive}/>" for k in range(3)]
    ref = "".join(f'<pinflex:joint name="{j}" value="{v!r}"/>' for j, v in reference.items())
    rods = [f"rod_{k + 1}{side}" for k in range(3) for side in "ab"]
    beams = [f'<pinflex:flexible_link link="{rod}" boundary="pinned-pinned" length="{L!r}" '
             + " ".join(f'{key}="{value}"' for key, value in ROD.items()) + "/>"
             for rod in rods] if flexible else []
    parts += ["<pinflex:extension>", '<pinflex:end_effector link="platform"/>', *closures,
              *actuators, *beams, f"<pinflex:reference_configuration>{ref}"
              "</pinflex:reference_configuration>", "</pinflex:extension>", "</robot>"]
    return "\n".join(parts)


@pytest.fixture(scope="module")
def robot(tmp_path_factory) -> UrdfRobot:
    """The third robot, a three-axis linear parallel robot, loaded from its URDF robot file."""
    d = tmp_path_factory.mktemp("orthoglide")
    (d / "orthoglide.urdf").write_text(urdf_text())
    (d / "robot.toml").write_text('[robot]\nurdf = "orthoglide.urdf"\n')
    rob = load_robot(d / "robot.toml")
    assert isinstance(rob, UrdfRobot)
    return rob


def test_assembles_from_the_reference_configuration(robot) -> None:
    """The third robot assembles at a pose; sliders equal the closed form to 1e-12 m."""
    assert np.max(np.abs(robot.home_pose)) <= 1e-15
    pose = np.array([0.03, -0.02, 0.01])
    q = robot.configuration(pose)
    assert np.max(np.abs(robot.pose_of(q) - pose)) <= 1e-12
    # each slider follows its own axis: s_k = p_k + (D - A) - sqrt(L^2 - |p_perp|^2)
    perp = np.array([np.sum(np.delete(pose, k) ** 2) for k in range(3)])
    expected = pose + D - A - np.sqrt(L**2 - perp)
    assert np.max(np.abs(robot.actuators_of(q) - expected)) <= 1e-12


def test_modes_match_the_closed_form(robot) -> None:
    """The three drive modes equal the closed-form gear-stiffness frequency to 1e-5."""
    modes = robot.modes(robot.home_pose)
    assert modes.rigid_body_modes == 3
    d = DRIVE
    mass = M_P + M_S + 2 * M_R + 4 * M_R / 3
    omega2 = d["gear_stiffness"] * (1 / (d["transmission"] ** 2 * mass)
                                    + d["gear_ratio"] ** 2 / d["rotor_inertia"])
    expected = math.sqrt(omega2) / (2 * math.pi)
    np.testing.assert_allclose(modes.frequencies_hz[:3], expected, rtol=1e-5)
    # the z rods carry the weight in compression: x and y soften a little (measured 8.5e-7)
    f = sorted(modes.frequencies_hz[:3])
    assert f[0] < f[2] and f[2] == pytest.approx(expected, rel=1e-9)


def test_coupled_system_of_the_third_robot(robot) -> None:
    """The third robot's position-loop coupled modes are damped and stable."""
    cs = CoupledSystem(robot, "position")
    assert cs.output_names[3:6] == ("actuator_1", "actuator_2", "actuator_3")
    cm = coupled_modes(cs, robot.home_pose)
    assert np.all(cm.damping_ratios > 0.0) and np.all(np.real(cm.real_poles) < 0.0)


def test_flexible_rods_have_the_pinned_pinned_modes(tmp_path) -> None:
    """The x leg's rods, flexible: their antisymmetric pairs are the exact pinned-pinned rod.

    At home the x leg's rods carry no axial force (nothing else makes a moment about z;
    their weight only loads them across). When its two rods bend opposite ways, in
    the parallelogram's plane or across it, their end forces cancel and their couple
    is taken by the platform's other parallelograms (rigid rods) and by the slider's
    joint: neither end moves, so the pair vibrates at ``f_1 = pi / (2 L^2)
    sqrt(EI / (rho A))``: the assumed sine modes are its exact shapes. Bending in the
    plane (horizontal, across gravity) is exact to round-off (measured 9e-16); bending
    across it, in the vertical plane of the rods' sag under their own weight, is
    moved by the weight's second-order terms (measured 1.4e-6; bound 1e-5).
    """
    (tmp_path / "flex.urdf").write_text(urdf_text(flexible=True))
    (tmp_path / "robot.toml").write_text('[robot]\nurdf = "flex.urdf"\n')
    robot = load_robot(tmp_path / "robot.toml")
    assert robot.flexible.nf == 6 * 2 * ROD["modes_per_plane"]
    modes = robot.modes(robot.home_pose)
    rho_a, ei = ROD["density"] * ROD["area"], ROD["youngs_modulus"] * ROD["iy"]
    f1 = math.pi / (2.0 * L**2) * math.sqrt(ei / rho_a)
    near = np.sort(np.abs(modes.frequencies_hz / f1 - 1.0))
    assert near[0] <= 1e-12 and near[1] <= 1e-5, near[:4]


def test_calibration_of_the_third_robot_inverts_the_closed_form(robot) -> None:
    """Calibration on a URDF robot recovers the transmission behind a closed-form z mode.

    Its transmission (read from the extension, exact sensitivity) fitted to the
    closed-form z mode of another transmission comes back.
    """
    from pinflex.calibration.fit import calibrate, parameter_value

    spec = robot.params
    assert parameter_value(spec, "drive.transmission") == DRIVE["transmission"]
    d, ell = DRIVE, 0.033
    mass = M_P + M_S + 2 * M_R + 4 * M_R / 3
    target = math.sqrt(d["gear_stiffness"] * (1 / (ell**2 * mass) + d["gear_ratio"] ** 2
                                             / d["rotor_inertia"])) / (2 * math.pi)
    res = calibrate(spec, [target], ["drive.transmission"])
    assert res.sensitivity_methods == {"drive.transmission": "exact"}
    # the closed form leaves out gravity's geometric stiffness, ~1e-9 on z (test above)
    assert res.values[0] == pytest.approx(ell, rel=1e-8)
    assert res.params.drive == {"transmission": res.values[0]}
