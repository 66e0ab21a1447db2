"""The robot file: defaults, derived quantities, and every validation rule."""

from __future__ import annotations

import math

import pytest

from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters, load_parameters, parameters_from_dict


def test_empty_file_is_reference_robot(tmp_path):
    """An empty robot file, or none, is the reference robot."""
    path = tmp_path / "empty.toml"
    path.write_text("")
    assert load_parameters(path) == DeltaParameters()
    assert load_parameters(None) == DeltaParameters()


def test_derived_quantities_of_reference_robot():
    """The numbers of docs/spec/reference-delta.md, to its printed digits."""
    p = DeltaParameters()
    assert p.home_slider_height == pytest.approx(0.140602, abs=5e-7)
    assert p.rod_area == pytest.approx(1.91382e-5, rel=5e-6)
    assert p.rod_outer_diameter == pytest.approx(4.9363e-3, rel=2e-5)
    assert p.rod_second_moment == pytest.approx(2.91468e-11, rel=5e-6)
    assert p.rod_bending_stiffness == pytest.approx(5.82937, rel=5e-6)
    assert p.rod_pinned_frequency_hz(1) == pytest.approx(215.668, abs=5e-4)
    assert p.rod_pinned_frequency_hz(2) == pytest.approx(862.673, abs=5e-4)
    assert p.rod_axial_stiffness == pytest.approx(1.79701e7, rel=5e-6)
    assert p.slider_gear_stiffness == pytest.approx(6.87549e6, rel=5e-6)
    assert p.motor_side_mass == pytest.approx(554.67, abs=5e-3)
    assert p.lumped_slider_load == pytest.approx(0.397 + 0.195 / 3 + 0.032)
    ixx, iyy, izz = p.platform_inertia.diagonal()
    assert (ixx, izz) == pytest.approx((0.195 * 0.073**2 / 4, 0.195 * 0.073**2 / 2))
    assert iyy == ixx


def test_frames_follow_the_paper():
    """Chain 1's radial unit is +y and its tangential unit +x, as in the paper."""
    p = DeltaParameters()
    assert p.radial_units[0] == pytest.approx([0.0, 1.0, 0.0], abs=1e-15)
    assert p.tangential_units[0] == pytest.approx([1.0, 0.0, 0.0], abs=1e-15)


def test_toml_round_trip(tmp_path):
    """Writing parameters to TOML and loading them back gives the same parameters."""
    p = parameters_from_dict(
        {"rod": {"mass": 0.04, "modes_per_plane": 3}, "control": {"kpp": 6000}}
    )
    path = tmp_path / "robot.toml"
    path.write_text(p.to_toml())
    assert load_parameters(path) == p


def test_tube_mass_follows_section():
    """A tube's mass and second moment follow its diameters; a close given mass is accepted."""
    p = parameters_from_dict(
        {"rod": {"section": "tube", "outer_diameter": 0.008, "inner_diameter": 0.006}}
    )
    area = math.pi * (0.008**2 - 0.006**2) / 4
    assert p.rod.mass == pytest.approx(7850.0 * area * 0.213, rel=1e-14)
    assert p.rod_second_moment == pytest.approx(math.pi * (0.008**4 - 0.006**4) / 64)
    ok = parameters_from_dict(
        {"rod": {"section": "tube", "outer_diameter": 0.008, "inner_diameter": 0.006,
                 "mass": 1.005 * p.rod.mass}}
    )
    assert ok.rod.mass == pytest.approx(1.005 * p.rod.mass)


def test_with_values():
    """with_values replaces a dotted key; an unknown key is refused."""
    p = DeltaParameters().with_values(**{"rod.mass": 0.05})
    assert p.rod.mass == 0.05
    with pytest.raises(ConfigError, match="unknown key 'rod.mas'"):
        DeltaParameters().with_values(**{"rod.mas": 0.05})


BAD = [
    ({"rod": {"mas": 1.0}}, "rod.mas", r"unknown key 'rod.mas'; \[rod\] takes mass"),
    ({"rods": {}}, "rods", r"unknown section \[rods\]"),
    ({"rod": {"mass": "heavy"}}, "rod.mass", "rod.mass = 'heavy': expected a number"),
    ({"rod": {"mass": True}}, "rod.mass", "expected a number"),
    ({"rod": {"modes_per_plane": 2.5}}, "rod.modes_per_plane", "expected a whole number"),
    ({"rod": {"section": 3}}, "rod.section", "expected a string"),
    ({"rod": {"mass": -0.1}}, "rod.mass", "rod.mass = -0.1: must be positive"),
    ({"slider": {"mass": 0.0}}, "slider.mass", "must be positive"),
    ({"platform": {"mass": -1}}, "platform.mass", "must be positive"),
    ({"geometry": {"rod_length": 0.15}}, "geometry.rod_length", r"longer than R - r = 0.16"),
    ({"geometry": {"rod_spacing": 0.2}}, "geometry.rod_spacing", "narrower than the platform"),
    ({"geometry": {"platform_radius": 0.3}}, "geometry.base_radius", "must exceed"),
    ({"geometry": {"rail_angles_deg": [0, 0.5, 180]}}, "geometry.rail_angles_deg", "distinct"),
    ({"geometry": {"rail_angles_deg": [0, 10, 20]}}, "geometry.rail_angles_deg", "surround"),
    ({"geometry": {"rail_angles_deg": [0, 10]}}, "geometry.rail_angles_deg", "list of 3"),
    ({"geometry": {"base_radius": float("nan")}}, "geometry.base_radius", "finite"),
    ({"platform": {"inertia": [1e-3, 1e-3, 3e-3]}}, "platform.inertia", "triangle"),
    ({"platform": {"inertia": [-1e-3, 0, 0]}}, "platform.inertia[0]", "must not be negative"),
    ({"rod": {"youngs_modulus": 0}}, "rod.youngs_modulus", "must be positive"),
    ({"rod": {"density": -1}}, "rod.density", "must be positive"),
    ({"rod": {"section": "square"}}, "rod.section", "solid_circle"),
    ({"rod": {"outer_diameter": 0.01}}, "rod.outer_diameter", 'for section = "tube" only'),
    ({"rod": {"section": "tube"}}, "rod.outer_diameter", "must be positive"),
    ({"rod": {"section": "tube", "outer_diameter": 0.006, "inner_diameter": 0.008}},
     "rod.inner_diameter", "smaller than rod.outer_diameter"),
    ({"rod": {"section": "tube", "outer_diameter": 0.008, "inner_diameter": 0.006,
              "mass": 0.05}}, "rod.mass", "disagrees with the tube section"),
    ({"rod": {"axial": "soft"}}, "rod.axial", '"rigid" or "elastic"'),
    ({"rod": {"modes_per_plane": -1}}, "rod.modes_per_plane", "0 \\(rigid rods\\) or more"),
    ({"rod": {"damping_ratio": 1.0}}, "rod.damping_ratio", r"\[0, 1\)"),
    ({"drive": {"gear_stiffness": 0.0}}, "drive.gear_stiffness", "must be positive"),
    ({"drive": {"transmission": -0.03}}, "drive.transmission", "must be positive"),
    ({"drive": {"friction": -0.1}}, "drive.friction", "must not be negative"),
    ({"control": {"tiv": 0}}, "control.tiv", "must be positive"),
    ({"control": {"kpp": -1}}, "control.kpp", "must not be negative"),
    ({"control": 3}, "control", "must be a table"),
]


@pytest.mark.parametrize(("data", "key", "message"), BAD)
def test_validation_names_key_and_rule(data, key, message):
    """Invalid values raise a ConfigError (a ValueError) naming key and rule."""
    with pytest.raises(ConfigError, match=message) as info:
        parameters_from_dict(data)
    assert info.value.key == key
    assert isinstance(info.value, ValueError)


def test_file_errors(tmp_path):
    """A missing or malformed TOML file is refused."""
    with pytest.raises(ConfigError, match="cannot read robot file"):
        load_parameters(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("[rod\nmass = 1")
    with pytest.raises(ConfigError, match="is not valid TOML"):
        load_parameters(bad)
