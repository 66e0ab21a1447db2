"""The conditioning of the planner's fixed-time linear programs (``pinflex.motion.planning``).

The residual rows use the modal amplitudes about the final rest in their offset-free
form, which holds when the move ends at rest; it is checked against the exact
discretization of the modal states. The rotary Delta's 305 mm move across its
standard cycle, whose outward linear programs HiGHS could not solve in the former
form (its 10 s time limit, or points missing the rows by up to 0.66), solves on the
first strategy both ways.
"""

from __future__ import annotations

import numpy as np
import pytest

from pinflex.coupled.system import CoupledSystem
from pinflex.motion import planning
from pinflex.motion.cycle import cycle_corners
from pinflex.motion.planning import LIMIT_KEYS, PLAN_MARGIN, MotionLimits, MovePlanner
from pinflex.robot_file import robot_file_from_dict

BOUND_M = 2e-6
ACROSS_S = 0.2
"""A time of the move across that the former form did not solve outward (main: 10 s
time limit, then points off the rows) and solved back."""


def test_offset_free_amplitudes_equal_the_modes_about_the_final_rest():
    """``-alpha_2 int e^{lam (T - t)} j dt`` equals ``xi(T) + f0/lam`` at an end at rest.

    The reference is the step-by-step exact transition of ``[xi, s, s', s'']``
    (``_mode_maps``), for an oscillatory, a slow servo-like, a real and a fast real mode.
    """
    rng = np.random.default_rng(3)
    lam = np.array([-20.0 + 700.0j, -91.0 + 55.0j, -300.0 + 0.0j, -1e4 + 0.0j])
    forcing = rng.normal(size=(lam.size, 2)) + 1j * rng.normal(size=(lam.size, 2))
    n, h = 16, 0.005
    knots = planning._mode_maps(lam, forcing, h, n, midpoints=False)[0]
    end = knots[n, 0, 1:, :].real  # sigma, sigma', sigma'' at T per jerk
    rest = np.linalg.lstsq(end, np.array([1.0, 0.0, 0.0]), rcond=None)[0]
    free = rng.normal(size=n)
    jerks = rest + 50.0 * (free - np.linalg.lstsq(end, end @ free, rcond=None)[0])
    np.testing.assert_allclose(end @ jerks, [1.0, 0.0, 0.0], atol=1e-9)
    exact = knots[n, :, 0, :] @ jerks + forcing[:, 0] / lam
    offset_free = planning._final_amplitudes(lam, forcing, h, n) @ jerks
    np.testing.assert_allclose(offset_free, exact, rtol=1e-8)


@pytest.fixture(scope="module")
def rotary():
    """The rotary Delta (position loop, the CLI's default) and its standard cycle's corners."""
    cs = CoupledSystem(robot_file_from_dict({"robot": {"kind": "rotary_delta"}}), "position")
    return cs, cycle_corners(cs)


@pytest.fixture(scope="module")
def across(rotary):
    """P1 -> P2 and P2 -> P1 solved at 0.2 s: (planner, ok, jerks, worst) per way."""
    cs, corners = rotary
    limits = MotionLimits.from_robot(cs, BOUND_M)
    planned = {key: limits.value(key) * (PLAN_MARGIN if key != "rod_bending_m" else 1.0)
               for key in LIMIT_KEYS}
    out = {}
    for name, (a, b) in {"outward": (1, 2), "back": (2, 1)}.items():
        planner = MovePlanner(cs, corners[a], corners[b], limits)
        out[name] = (planner, *planner._solve(ACROSS_S, planned, BOUND_M))
    return out


@pytest.mark.parametrize("way", ["outward", "back"])
def test_rotary_move_across_solves_on_the_first_strategy(across, way):
    """At the first round's limits (:data:`PLAN_MARGIN` of the drive's): one solve, feasible.

    The residual its jerks leave is recomputed from the whole amplitudes.
    """
    planner, ok, jerks, worst = across[way]
    assert ok and planner.solves == 1
    assert 0.0 < worst < 0.2
    assert planner._residual_share(planner._residual_terms(ACROSS_S, BOUND_M),
                                   jerks * ACROSS_S**3) == pytest.approx(worst, rel=1e-9)


def test_rotary_move_across_is_its_mirror_image(across):
    """The move back leaves the share of the bound of the move out, to 1 %.

    The cycle's plane is ``y = 0`` and its corners P1, P2 mirror images under ``x ->
    -x``, which maps the motors at 90, 210 and 330 degrees onto each other: the two
    fixed-time problems are the same up to that relabelling (the former form's
    outward one was not solved, its mirror was).
    """
    assert across["outward"][3] == pytest.approx(across["back"][3], rel=1e-2)
