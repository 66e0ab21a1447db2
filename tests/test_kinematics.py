"""Closed-form kinematics of the linear Delta: round trips, derivatives, workspace errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from tolerances import FD_REL, KINEMATICS_M

from pinflex.delta.kinematics import DeltaKinematics
from pinflex.exceptions import ConfigError, SingularConfigurationError, UnreachablePoseError
from pinflex.params import DeltaParameters, parameters_from_dict

KIN = DeltaKinematics(DeltaParameters())
coord = st.floats(min_value=-0.05, max_value=0.05)
MARGIN = 0.02  # smallest vertical rod extent sampled [m]: keeps away from singular poses
height = st.floats(min_value=-0.2, max_value=0.2)
OTHER = DeltaKinematics(
    parameters_from_dict(
        {"geometry": {"base_radius": 0.3, "platform_radius": 0.05, "rod_length": 0.4,
                      "rod_spacing": 0.06, "rail_angles_deg": [10.0, 140.0, 250.0]}}
    )
)


def _reachable(kin, pose):
    try:
        kin.rod_heights(pose)
    except UnreachablePoseError:
        return False
    return True


@settings(max_examples=300, deadline=None)
@given(coord, coord, height)
def test_fk_of_ik_is_identity(x, y, z):
    """FK of IK returns the pose to KINEMATICS_M over random poses, for two robots."""
    for kin in (KIN, OTHER):
        pose = np.array([x, y, z])
        assume(np.min(kin.rod_heights(pose)) > MARGIN if _reachable(kin, pose) else False)
        assert np.max(np.abs(kin.forward(kin.inverse(pose)) - pose)) < KINEMATICS_M


@settings(max_examples=300, deadline=None)
@given(coord, coord, height)
def test_ik_of_fk_is_identity(x, y, z):
    """IK of FK returns the sliders to KINEMATICS_M over random poses."""
    assume(_reachable(KIN, [x, y, z]) and np.min(KIN.rod_heights([x, y, z])) > MARGIN)
    sliders = KIN.inverse([x, y, z])
    assert np.max(np.abs(KIN.inverse(KIN.forward(sliders)) - sliders)) < KINEMATICS_M


def test_home_pose():
    """The home sliders are 0.1406 m to 1e-15 and the rods lean 48.69 deg as in the spec."""
    assert KIN.inverse([0, 0, 0]) == pytest.approx([0.140602275941750] * 3, abs=1e-15)
    chords = KIN.chords(np.zeros(3))
    assert np.linalg.norm(chords, axis=1) == pytest.approx([1.0] * 3, abs=1e-15)
    angle = np.degrees(np.arccos(-chords[:, 2]))
    assert angle == pytest.approx([48.69] * 3, abs=5e-3)  # the spec's 48.69 deg from vertical


def test_jacobian_and_rates_against_central_differences():
    """Jacobian and slider rates equal central differences along a random path."""
    rng = np.random.default_rng(1)
    pose = np.array([0.02, -0.03, 0.01])
    h = 1e-6
    jac = KIN.jacobian(pose)
    fd = np.column_stack(
        [(KIN.inverse(pose + h * e) - KIN.inverse(pose - h * e)) / (2 * h) for e in np.eye(3)]
    )
    assert np.max(np.abs(jac - fd)) < FD_REL * np.max(np.abs(jac))
    vel, acc = rng.standard_normal(3), rng.standard_normal(3)
    path = lambda t: pose + t * vel + 0.5 * t**2 * acc  # noqa: E731
    s, sd, sdd = KIN.inverse_rates(pose, vel, acc)
    h = 1e-5
    sd_fd = (KIN.inverse(path(h)) - KIN.inverse(path(-h))) / (2 * h)
    sdd_fd = (KIN.inverse(path(h)) - 2 * KIN.inverse(path(0)) + KIN.inverse(path(-h))) / h**2
    assert s == pytest.approx(KIN.inverse(pose), abs=1e-15)
    assert np.max(np.abs(sd - sd_fd)) < FD_REL * np.max(np.abs(sd))
    assert np.max(np.abs(sdd - sdd_fd)) < FD_REL * np.max(np.abs(sdd))


def test_unreachable_pose_names_the_chain():
    """An unreachable or non-finite pose is refused, naming the chain."""
    with pytest.raises(UnreachablePoseError, match="rods of chain 1 cannot reach") as info:
        KIN.inverse([0.0, -0.3, 0.0])  # far from rail 1 (at +y)
    assert info.value.chain == 1
    with pytest.raises(UnreachablePoseError, match="rods of chain 2 cannot reach"):
        KIN.inverse(0.1 * np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0]))
    with pytest.raises(UnreachablePoseError, match="three finite numbers"):
        KIN.inverse([0.0, np.nan, 0.0])


def test_unreachable_sliders():
    """Slider heights no platform fits, non-finite or of wrong shape, are refused."""
    with pytest.raises(UnreachablePoseError, match="cannot meet"):
        KIN.forward([0.0, 0.0, 1.0])
    with pytest.raises(UnreachablePoseError, match="three finite heights"):
        KIN.forward([0.0, 0.0, np.nan])
    with pytest.raises(ConfigError, match=r"sliders has shape \(2,\): expected 3 numbers"):
        KIN.forward([0.0, 0.0])


def test_singular_sliders():
    # rods of chain 1 exactly horizontal: platform at the sliders' height on the far side
    """Horizontal rods of chain 1 are reported as singular or unreachable."""
    pose = np.array([0.0, -0.213 + 0.16, 0.0])
    p = DeltaParameters()
    offsets = (p.geometry.platform_radius - p.geometry.base_radius) * p.radial_units
    horiz = pose[:2] + offsets[:, :2]
    sliders = np.sqrt(np.maximum(0.213**2 - np.sum(horiz**2, axis=1), 0.0))
    assert sliders[0] == pytest.approx(0.0, abs=1e-9)
    with pytest.raises((SingularConfigurationError, UnreachablePoseError)):
        KIN.forward(sliders)
