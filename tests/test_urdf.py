"""The generated URDF, its pinflex extension, and the generic loader."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest
from lxml import etree

from pinflex.cli.main import main
from pinflex.delta.urdf import urdf_string
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters, parameters_from_dict
from pinflex.rigid.extension import NAMESPACE, read_extension
from pinflex.rigid.model import RobotModel

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "urdf" / "linear_delta.urdf"


def _same_xml(a: etree._Element, b: etree._Element, path: str = "") -> None:
    """Assert two XML trees are equal, numbers to 1e-12 relative."""
    here = f"{path}/{etree.QName(a).localname}[{a.get('name', '')}]"
    assert a.tag == b.tag, here
    assert set(a.attrib) == set(b.attrib), here
    for key in a.attrib:
        va, vb = a.get(key), b.get(key)
        try:
            na = np.array([float(x) for x in va.split()])
            nb = np.array([float(x) for x in vb.split()])
        except ValueError:
            assert va == vb, f"{here}@{key}"
            continue
        assert na.shape == nb.shape and np.allclose(na, nb, rtol=1e-12, atol=1e-15), (
            f"{here}@{key}: {va} != {vb}"
        )
    ca = [c for c in a if isinstance(c.tag, str)]
    cb = [c for c in b if isinstance(c.tag, str)]
    assert len(ca) == len(cb), here
    for x, y in zip(ca, cb, strict=True):
        _same_xml(x, y, here)


def test_committed_urdf_is_not_stale():
    """Regenerate with `pinflex urdf --out urdf/linear_delta.urdf` when this fails."""
    fresh = etree.fromstring(urdf_string(DeltaParameters()).encode())
    committed = etree.fromstring(COMMITTED.read_bytes())
    _same_xml(fresh, committed)


def test_urdf_command_writes_the_same_file(tmp_path):
    """`pinflex urdf` writes the same XML as the committed URDF."""
    out = tmp_path / "d.urdf"
    assert main(["urdf", "--out", str(out)]) == 0
    _same_xml(etree.fromstring(out.read_bytes()), etree.fromstring(COMMITTED.read_bytes()))


def test_pinocchio_tree_and_masses():
    """The committed URDF has 21 coordinates, 18 constraints and the parameters' inertias."""
    p = DeltaParameters()
    robot = RobotModel.from_file(COMMITTED)
    model = robot.model
    assert (model.nq, model.nv) == (21, 21)  # 3 sliders + 12 U-joint angles + 6 platform
    assert robot.n_constraints == 18
    total = sum(inertia.mass for inertia in model.inertias)
    assert total == pytest.approx(3 * p.slider.mass + 6 * p.rod.mass + p.platform.mass, rel=1e-14)
    rod = model.inertias[model.getJointId("rod_2b_u2")]
    r = p.rod_outer_diameter / 2
    assert rod.lever == pytest.approx([p.geometry.rod_length / 2, 0, 0], abs=1e-15)
    # inertia about the centre: a solid cylinder along x
    assert rod.inertia.diagonal() == pytest.approx(
        [p.rod.mass * r**2 / 2, p.rod.mass * (3 * r**2 + 0.213**2) / 12,
         p.rod.mass * (3 * r**2 + 0.213**2) / 12], rel=1e-12
    )
    plat = model.inertias[model.getJointId("platform_rz")]
    assert plat.inertia.diagonal() == pytest.approx(p.platform_inertia.diagonal(), rel=1e-12)
    assert [a.actuator.joint for a in robot.actuated] == ["slider_1", "slider_2", "slider_3"]
    assert robot.actuated[0].actuator.parameters["transmission"] == p.drive.transmission


def test_extension_declares_closures_drives_and_flexible_rods():
    """The extension declares 6 loop closures, 3 drives and the rods' modes and axial model."""
    ext = read_extension(COMMITTED.read_bytes())
    assert len(ext.loop_closures) == 6 and len(ext.actuators) == 3
    assert {f.boundary for f in ext.flexible_links} == {"pinned-pinned"}
    assert ext.flexible_links[0].modes_per_plane == 2
    p = parameters_from_dict({"rod": {"modes_per_plane": 0, "axial": "elastic"}})
    ext0 = read_extension(urdf_string(p))
    assert ext0.flexible_links[0].modes_per_plane == 0
    assert ext0.flexible_links[0].axial == "elastic"


def _with_extension(body: str) -> str:
    return (
        f'<robot name="x" xmlns:pinflex="{NAMESPACE}"><link name="a"/>'
        f"<pinflex:extension>{body}</pinflex:extension></robot>"
    )


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("<pinflex:gear/>", "unknown element"),
        (
            '<pinflex:spring name="s" link1="a" xyz1="0 0 0" link2="a" xyz2="0 0 0" '
            'stiffness="-1" rest_length="0"/>',
            "stiffness, rest_length and damping >= 0",
        ),
        (
            '<pinflex:loop_closure name="c" link1="a" xyz1="0 0 0" link2="a"/>',
            "lacks the attribute 'xyz2'",
        ),
        (
            '<pinflex:loop_closure name="c" link1="a" xyz1="0 0" link2="a" xyz2="0 0 0"/>',
            "needs 3 numbers",
        ),
        (
            '<pinflex:loop_closure name="c" type="weld" link1="a" xyz1="0 0 0" link2="a" '
            'xyz2="0 0 0"/>',
            "only 'point'",
        ),
        ('<pinflex:actuator name="d" joint="j" gear_ratio="fast"/>', "is not a number"),
    ],
)
def test_extension_errors(body, message):
    """Malformed extension elements are refused with their messages."""
    with pytest.raises(ConfigError, match=message):
        read_extension(_with_extension(body))


def test_loader_errors(tmp_path):
    """Malformed XML, unknown links or joints and a missing file are refused."""
    with pytest.raises(ConfigError, match="not well-formed"):
        read_extension("<robot")
    with pytest.raises(ConfigError, match="names link 'nowhere'"):
        RobotModel(_with_extension(
            '<pinflex:loop_closure name="c" link1="a" xyz1="0 0 0" link2="nowhere" xyz2="0 0 0"/>'
        ))
    with pytest.raises(ConfigError, match="names joint 'j'"):
        RobotModel(_with_extension('<pinflex:actuator name="d" joint="j"/>'))
    with pytest.raises(ConfigError, match="cannot read URDF"):
        RobotModel.from_file(tmp_path / "none.urdf")


FOUR_BAR = f"""<?xml version="1.0"?>
<robot name="four_bar" xmlns:pinflex="{NAMESPACE}">
  <link name="ground"/>
  <link name="crank"><inertial><origin xyz="0.05 0 0"/><mass value="0.2"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-4" iyz="0" izz="2e-4"/></inertial></link>
  <link name="coupler"><inertial><origin xyz="0.15 0 0"/><mass value="0.3"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="2e-3" iyz="0" izz="2e-3"/></inertial></link>
  <link name="rocker"><inertial><origin xyz="0.1 0 0"/><mass value="0.25"/>
    <inertia ixx="1e-5" ixy="0" ixz="0" iyy="8e-4" iyz="0" izz="8e-4"/></inertial></link>
  <joint name="crank" type="revolute"><parent link="ground"/><child link="crank"/>
    <axis xyz="0 0 1"/><limit effort="10" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="coupler" type="revolute"><parent link="crank"/><child link="coupler"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 1"/>
    <limit effort="0" velocity="10" lower="-10" upper="10"/></joint>
  <joint name="rocker" type="revolute"><parent link="ground"/><child link="rocker"/>
    <origin xyz="0.25 0 0"/><axis xyz="0 0 1"/>
    <limit effort="0" velocity="10" lower="-10" upper="10"/></joint>
  <pinflex:extension>
    <pinflex:loop_closure name="pin" link1="coupler" xyz1="0.3 0 0" link2="rocker" xyz2="0.2 0 0"/>
    <pinflex:actuator name="motor" joint="crank" transmission="1" gear_ratio="1"
      gear_stiffness="1e4" torque_constant="0.1" winding_resistance="1"/>
    <pinflex:reference_configuration>
      <pinflex:joint name="crank" value="1.2"/><pinflex:joint name="coupler" value="-0.9"/>
      <pinflex:joint name="rocker" value="1.9"/>
    </pinflex:reference_configuration>
  </pinflex:extension>
</robot>
"""


def test_generic_loader_assembles_a_four_bar():
    """Nothing in the loader is specific to the Delta: a planar four-bar, checked in closed form."""
    from pinflex.rigid.assembly import JointTarget, assemble

    robot = RobotModel(FOUR_BAR)
    a, b, c, d = 0.1, 0.3, 0.2, 0.25  # crank, coupler, rocker, ground
    for theta in (0.6, 1.2, 1.8):
        res = assemble(robot, [JointTarget("crank", theta)])
        q = res.q
        # closed form: the rocker tip is at distance b from the crank tip
        crank_tip = a * np.array([math.cos(theta), math.sin(theta)])
        rocker_tip = np.array([d, 0.0]) + c * np.array([math.cos(q[2]), math.sin(q[2])])
        assert np.linalg.norm(rocker_tip - crank_tip) == pytest.approx(b, abs=1e-12)
        assert q[0] + q[1] == pytest.approx(
            math.atan2(*(rocker_tip - crank_tip)[::-1]), abs=1e-12
        )
        assert res.residual < 1e-13
    data = robot.model.createData()
    assert pin.computeTotalMass(robot.model, data) == pytest.approx(0.75)
