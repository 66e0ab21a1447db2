"""The rotary Delta's mechanical modes against the independent FE model (``fe_rotary_delta.py``).

The FE model shares no code with pinflex (3D Euler-Bernoulli frame elements per
rod, ball-joint ends, exact axial constraint or true EA, geometric stiffness
from its own statics, gear springs and rotors). The first twenty natural
frequencies agree within 0.3 % each at the spec's three poses, axial rods rigid
and elastic, with pinflex's default two assumed modes per plane (measured:
rigid <= 9e-5, elastic <= 1.4e-3, the largest at the second rod bending band
near 630 Hz, where two modes per plane truncate). Frequencies in Hz.
"""

from __future__ import annotations

import numpy as np
import pytest
from fe_rotary_delta import FERotaryDelta, RotaryDeltaSpec

from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.rotary.robot import RotaryDelta

N_ELEMENTS = 12
"""FE elements per rod (the oracle's default)."""

N_COMPARED = 20
"""How many of the lowest elastic frequencies are compared."""

MODES_VS_FE_REL = 3e-3
"""Largest relative difference accepted per frequency."""

POSES = ((0.0, 0.0, -0.55), (0.10, -0.05, -0.60), (-0.12, 0.08, -0.48))


@pytest.fixture(scope="module", params=("rigid", "elastic"))
def models(request):
    """The rotary Delta and its independent finite-element model, axial rods rigid or elastic."""
    axial = request.param
    robot = RotaryDelta(RotaryDeltaParameters().with_values(**{"rod.axial": axial}))
    return robot, FERotaryDelta(RotaryDeltaSpec(rod_axial=axial), n_elements=N_ELEMENTS)


@pytest.mark.parametrize("pose", POSES)
def test_first_twenty_modes_match_the_fe_model(models, pose) -> None:
    """The first twenty modes equal the finite-element model's to MODES_VS_FE_REL."""
    robot, fe = models
    expected = fe.frequencies(np.array(pose), count=N_COMPARED)[:N_COMPARED]
    modes = robot.modes(np.array(pose))
    actual = modes.frequencies_hz[:N_COMPARED]
    assert actual.size == N_COMPARED == expected.size
    assert np.max(np.abs(actual / expected - 1.0)) <= MODES_VS_FE_REL
    # three rigid-body modes (the free rotors), left out as by the FE model
    assert modes.rigid_body_modes == 3
