"""Robot-file kinds: ``[robot] kind = "linear_delta" | "rotary_delta"`` and ``[robot] urdf``."""

from __future__ import annotations

import math

import pytest

from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import UrdfRobotFile, load_robot_file, robot_file_from_dict

ROTARY = {"robot": {"kind": "rotary_delta"}}


def test_kinds_and_defaults(tmp_path) -> None:
    """Robot-file kinds give their default parameters and the rotary spec's derived numbers."""
    assert robot_file_from_dict({}) == DeltaParameters()
    assert robot_file_from_dict({"robot": {"kind": "linear_delta"}}) == DeltaParameters()
    p = robot_file_from_dict(ROTARY)
    assert p == RotaryDeltaParameters()
    # the spec's derived numbers (rotary-delta.md)
    assert p.rod_mass == pytest.approx(0.0304106, rel=2e-6)
    assert p.arm_mass == pytest.approx(0.118752, rel=2e-6)
    assert p.arm_inertia_about_axis == pytest.approx(6.42400e-3, rel=1e-5)
    assert p.lumped_arm_load == pytest.approx(1.35330e-2, rel=1e-5)
    assert p.rod_bending_stiffness == pytest.approx(57.9702, rel=1e-5)
    assert p.arm_bending_stiffness == pytest.approx(1213.03, rel=1e-5)
    assert p.rod_pinned_frequency_hz(1) == pytest.approx(168.138, rel=1e-5)
    # a rotary file round-trips through its TOML
    f = tmp_path / "r.toml"
    changed = p.with_values(**{"rod.axial": "elastic", "geometry.arm_length": 0.24})
    f.write_text(changed.to_toml())
    assert load_robot_file(f) == changed


def test_urdf_kind(tmp_path) -> None:
    """A [robot] urdf file resolves its URDF and package dirs and keeps its overrides."""
    (tmp_path / "meshes").mkdir()
    (tmp_path / "robot.urdf").write_text("<robot name='x'/>")
    f = tmp_path / "robot.toml"
    f.write_text('[robot]\nurdf = "robot.urdf"\npackage_dirs = ["meshes"]\n'
                 "[drive]\ngear_ratio = 0.05\n[control]\nkpp = 100\n")
    r = load_robot_file(f)
    assert isinstance(r, UrdfRobotFile)
    assert r.urdf == (tmp_path / "robot.urdf").resolve()
    assert r.package_dirs == ((tmp_path / "meshes").resolve(),)
    assert r.drive == {"gear_ratio": 0.05} and r.control == {"kpp": 100.0}
    assert math.isclose(r.control["kpp"], 100.0)


@pytest.mark.parametrize(("data", "match"), [
    ({"robot": {"kind": "scara"}}, "robot.kind = 'scara'"),
    ({"robot": {"kind": 3}}, "robot.kind = 3"),
    ({"robot": {"kinds": "rotary_delta"}}, "unknown key 'robot.kinds'"),
    ({"robot": {"kind": "rotary_delta", "urdf": "a.urdf"}}, "both kind and urdf"),
    ({"robot": "rotary"}, r"\[robot\] must be a table"),
    ({"robot": {"kind": "rotary_delta", "package_dirs": ["."]}}, "robot.package_dirs"),
    # keys of the other kind name it
    ({**ROTARY, "slider": {"mass": 1.0}}, 'slider belongs to .robot. kind = "linear_delta"'),
    ({**ROTARY, "drive": {"transmission": 0.03}}, "drive.transmission belongs to"),
    ({**ROTARY, "geometry": {"rail_angles_deg": [0, 120, 240]}}, "rail_angles_deg belongs"),
    ({"geometry": {"arm_length": 0.2}}, 'arm_length belongs to .robot. kind = "rotary_delta"'),
    ({"hub": {"inertia": 1.0}}, 'hub belongs to .robot. kind = "rotary_delta"'),
    # rotary ranges
    ({**ROTARY, "geometry": {"arm_length": 0.0}}, "geometry.arm_length = 0.0: must be positive"),
    ({**ROTARY, "geometry": {"rod_length": 0.2}}, "geometry.rod_length = 0.2: must be longer"),
    ({**ROTARY, "geometry": {"rod_spacing": 0.2}}, "geometry.rod_spacing"),
    ({**ROTARY, "geometry": {"base_radius": 0.04}}, "geometry.base_radius"),
    ({**ROTARY, "geometry": {"motor_angles_deg": [0, 0.5, 90]}}, "geometry.motor_angles_deg"),
    ({**ROTARY, "hub": {"inertia": -1.0}}, "hub.inertia"),
    ({**ROTARY, "arm": {"inner_diameter": 0.04}}, "arm.inner_diameter"),
    ({**ROTARY, "arm": {"outer_diameter": -0.04}}, "arm.outer_diameter"),
    ({**ROTARY, "arm": {"flexible": 1}}, "arm.flexible = 1: expected true or false"),
    ({**ROTARY, "arm": {"damping_ratio": 1.0}}, "arm.damping_ratio"),
    ({**ROTARY, "elbow": {"mass": -0.1}}, "elbow.mass"),
    ({**ROTARY, "rod": {"mass": 0.05}}, "rod.mass = 0.05 disagrees with the tube"),
    ({**ROTARY, "drive": {"gear_stiffness": 0.0}}, "drive.gear_stiffness"),
    ({**ROTARY, "control": {"tiv": 0.0}}, "control.tiv"),
    # urdf kind
    ({"robot": {"urdf": "robot.txt"}}, "must name a .urdf file"),
    ({"robot": {"urdf": "missing.urdf"}}, "no such file"),
    ({"robot": {"urdf": 5}}, "robot.urdf = 5: expected a path"),
])
def test_bad_robot_files(data, match) -> None:
    """Bad robot files are refused with their messages."""
    with pytest.raises(ConfigError, match=match):
        robot_file_from_dict(data)


def test_bad_urdf_files(tmp_path) -> None:
    """Bad URDF robot files (sections, keys, values, package dirs) are refused."""
    (tmp_path / "r.urdf").write_text("<robot name='x'/>")
    base = {"robot": {"urdf": "r.urdf"}}
    cases = [
        ({**base, "rod": {"mass": 1.0}}, r"unknown section \[rod\]; a \[robot\] urdf file"),
        ({**base, "drive": {"gear": 1.0}}, "unknown key 'drive.gear'"),
        ({**base, "drive": {"gear_ratio": -1.0}}, "drive.gear_ratio = -1.0: must be positive"),
        ({**base, "control": {"kpp": "big"}}, "control.kpp = 'big': expected a number"),
        ({"robot": {"urdf": "r.urdf", "package_dirs": ["nowhere"]}}, "is not a directory"),
        ({"robot": {"urdf": "r.urdf", "package_dirs": "x"}}, "expected a list"),
    ]
    for data, match in cases:
        with pytest.raises(ConfigError, match=match):
            robot_file_from_dict(data, tmp_path)


def test_the_kinds_module_registers_every_shipped_kind():
    """robot_of's plug-in module exists and registers every kind a robot file can name."""
    import importlib

    from pinflex.flexible import robot as generic
    from pinflex.params import ROBOT_KINDS

    importlib.import_module(generic.KINDS_MODULE)
    assert set(ROBOT_KINDS) <= set(generic._BUILDERS)
