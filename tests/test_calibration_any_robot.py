"""Calibration on robots other than the linear Delta: the rotary Delta and a ``[robot] urdf``.

What a key moves is found on the robot model (:func:`pinflex.calibration.keys.key_effect`);
the exact sensitivities it gives are checked against central differences of the
frequencies of rebuilt robots, as ``tests/test_sensitivity.py`` does for the linear Delta,
and a calibration recovers a known perturbation.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from elastic_modes import assert_exact_matches_differences

from pinflex.calibration.fit import (
    TUBE_AT_FIXED_MASS,
    calibrate,
    parameter_value,
    platform_z_modes,
    sensitivities,
    sensitivity_methods,
)
from pinflex.calibration.keys import MASS, MODULUS, NONE, SECTION, UNSEEN, key_effect
from pinflex.cli.main import main
from pinflex.exceptions import ConfigError
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import load_robot_file
from pinflex.robots import build_robot

ROTARY = RotaryDeltaParameters()
"""The rotary Delta of the spec (carbon tube rods, rigid arms)."""

FLEXIBLE_ARMS = RotaryDeltaParameters().with_values(**{"arm.flexible": True,
                                                       "rod.axial": "elastic"})
"""The same with flexible upper arms (their own modes) and axially elastic rods."""

HOME = (0.0, 0.0, -0.55)
OFF_CENTRE = (0.06, -0.04, -0.60)
"""An off-centre pose [m] inside the rotary workspace: no repeated modes there."""

STEP = 1e-4
"""Relative step of the central differences."""

FREQUENCY_TOLERANCE = 1e-6
"""|exact - central difference| of d ln f / d ln p, relative to the largest over the modes:
truncation (h^2/6) f'''/f' ~ 1e-9 at h = 1e-4, round-off eps (f_max / f) / h ~ 1e-9 (as in
tests/test_sensitivity.py, measured there below 1e-8); a dropped equilibrium-shift or
closure term is ~1e-4."""


CASES = (
    [(ROTARY, HOME, k) for k in ("drive.gear_stiffness", "drive.gear_ratio",
                                 "drive.rotor_inertia", TUBE_AT_FIXED_MASS)]
    + [(ROTARY, OFF_CENTRE, k) for k in ("rod.youngs_modulus", TUBE_AT_FIXED_MASS,
                                         "platform.mass", "hub.inertia", "elbow.mass",
                                         "arm.density")]
    + [(FLEXIBLE_ARMS, OFF_CENTRE, k) for k in ("arm.youngs_modulus", "rod.youngs_modulus",
                                                "platform.mass")]
)


def _case_id(case) -> str:
    params, pose, key = case
    return f"{'flexarm' if params is FLEXIBLE_ARMS else 'rotary'}-" \
           f"{'home' if pose == HOME else 'off'}-{key}"


@pytest.mark.parametrize("case", CASES, ids=_case_id)
def test_rotary_exact_sensitivities_match_differences_of_the_frequencies(case):
    """Exact d f / d p of every elastic mode against differences of rebuilt rotary Deltas."""
    assert_exact_matches_differences(*case, STEP, FREQUENCY_TOLERANCE)


def test_what_the_rotary_keys_move():
    """What the rotary keys move, found on the model (exact or fallback, with the reason).

    The rigid arm's modulus is unseen, the flexible arm's a modulus; masses carried by a
    flexible arm, geometry and a tube's mass fall back to differences.
    """
    robot = build_robot(ROTARY)
    kinds = {k: key_effect(ROTARY, k, robot).kind for k in (
        "arm.youngs_modulus", "hub.inertia", "elbow.mass", "rod.youngs_modulus",
        TUBE_AT_FIXED_MASS, "geometry.arm_length", "rod.mass", "control.kpp")}
    assert kinds == {"arm.youngs_modulus": UNSEEN, "hub.inertia": MASS, "elbow.mass": MASS,
                     "rod.youngs_modulus": MODULUS, TUBE_AT_FIXED_MASS: SECTION,
                     "geometry.arm_length": NONE, "rod.mass": NONE, "control.kpp": UNSEEN}
    flexible = build_robot(FLEXIBLE_ARMS)
    assert key_effect(FLEXIBLE_ARMS, "arm.youngs_modulus", flexible).kind == MODULUS
    carried = key_effect(FLEXIBLE_ARMS, "elbow.mass", flexible)
    assert carried.kind == NONE and "carried by a flexible link" in carried.reason
    methods = sensitivity_methods(FLEXIBLE_ARMS, ["elbow.mass", "arm.youngs_modulus"])
    assert methods == {"elbow.mass": "central differences", "arm.youngs_modulus": "exact"}


def test_exact_and_fallback_paths_agree_on_the_rotary_delta():
    """calibration.sensitivities: exact vs the matrix central differences, per key."""
    keys = ["drive.gear_stiffness", "elbow.mass", TUBE_AT_FIXED_MASS]
    f_exact, d_exact = sensitivities(ROTARY, keys, OFF_CENTRE)
    f_fd, d_fd = sensitivities(ROTARY, keys, OFF_CENTRE, exact=False)
    assert np.array_equal(f_exact, f_fd)
    scale = np.max(np.abs(d_exact), axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(d_exact - d_fd) / scale) < 1e-7  # O(h^2) of the fallback


def test_rotary_calibration_recovers_a_known_perturbation():
    """Targets from a robot with a stiffer gearbox and a heavier yoke: both recovered."""
    true = ROTARY.with_values(**{"drive.gear_stiffness": 3.6e4, "elbow.mass": 0.075})
    targets = platform_z_modes(true, OFF_CENTRE).frequencies_hz
    res = calibrate(ROTARY, targets, ["drive.gear_stiffness", "elbow.mass"], OFF_CENTRE)
    assert res.max_relative_residual < 1e-9
    assert res.sensitivity_methods == {"drive.gear_stiffness": "exact", "elbow.mass": "exact"}
    np.testing.assert_allclose(res.values, [3.6e4, 0.075], rtol=1e-6)
    assert res.identifiable


@pytest.fixture(scope="module")
def urdf_robot(tmp_path_factory):
    """The rotary Delta's URDF written by ``pinflex urdf``, as a ``[robot] urdf`` file."""
    d = tmp_path_factory.mktemp("urdf_calibration")
    (d / "rotary.toml").write_text('[robot]\nkind = "rotary_delta"\n')
    assert main(["urdf", "--config", str(d / "rotary.toml"), "--out", str(d / "r.urdf")]) == 0
    (d / "generic.toml").write_text('[robot]\nurdf = "r.urdf"\n')
    return d


def test_urdf_robot_calibration_recovers_its_drive(urdf_robot, capsys):
    """A [robot] urdf robot's drive key: read from the extension, identified, written back.

    Its frequencies equal the rotary kind's; the key is exact and becomes an override.
    """
    generic = load_robot_file(urdf_robot / "generic.toml")
    assert parameter_value(generic, "drive.gear_stiffness") == ROTARY.drive.gear_stiffness
    np.testing.assert_allclose(platform_z_modes(generic, HOME).frequencies_hz,
                               platform_z_modes(ROTARY, HOME).frequencies_hz, rtol=1e-9)
    targets = platform_z_modes(ROTARY.with_values(**{"drive.gear_stiffness": 2.5e4}),
                               HOME, count=1).frequencies_hz
    out = urdf_robot / "calibrated.toml"
    status = main(["calibrate", "--config", str(urdf_robot / "generic.toml"), "--target-hz",
                   *map(str, targets), "--free", "drive.gear_stiffness", "--out", str(out),
                   "--no-progress", "--json"])
    result = json.loads(capsys.readouterr().out)
    assert status == 0
    assert result["sensitivity_methods"] == {"drive.gear_stiffness": "exact"}
    assert abs(result["parameters"]["drive.gear_stiffness"] / 2.5e4 - 1.0) < 1e-6
    calibrated = load_robot_file(out)
    assert abs(calibrated.drive["gear_stiffness"] / 2.5e4 - 1.0) < 1e-6


@pytest.mark.parametrize(("free", "match"), [
    ("slider.mass", "free parameter 'slider.mass': must be a key of this rotary_delta"),
    ("drive.transmission", "free parameter 'drive.transmission'"),
    ("geometry.motor_angles_deg", "free parameter 'geometry.motor_angles_deg'"),
])
def test_cli_calibrate_refuses_keys_the_rotary_delta_lacks(tmp_path, capsys, free, match):
    """A key the rotary Delta lacks (or that holds no real number): exit 2, naming it."""
    config = tmp_path / "rotary.toml"
    config.write_text('[robot]\nkind = "rotary_delta"\n')
    status = main(["calibrate", "--config", str(config), "--target-hz", "100", "--free", free,
                   "--out", str(tmp_path / "c.toml")])
    err = capsys.readouterr().err
    assert status == 2 and match in err
    assert not (tmp_path / "c.toml").exists()


def test_urdf_robot_keys_it_lacks_are_config_errors(urdf_robot):
    """A URDF robot has only its [drive]/[control] keys (no transmission on revolutes)."""
    generic = load_robot_file(urdf_robot / "generic.toml")
    for key, match in (("rod.youngs_modulus", "must be a key of this urdf robot file"),
                       (TUBE_AT_FIXED_MASS, "needs a robot file with a [rod] table"),
                       ("drive.transmission", "no actuator on a prismatic joint")):
        with pytest.raises(ConfigError, match=match.replace("[", r"\[").replace("]", r"\]")):
            parameter_value(generic, key)
