"""Platform trajectories: closed forms, derivatives, continuity, pick-and-place geometry, errors."""

from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy.optimize import brentq

from pinflex.delta.kinematics import DeltaKinematics
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.motion.trajectories import (
    SCURVE_ACCEL_FRACTION,
    SCURVE_JERK_FRACTION,
    PickAndPlace,
    PointToPoint,
    Step,
    by_name,
    check_workspace,
)
from pinflex.params import DeltaParameters, parameters_from_dict

PARAMS = DeltaParameters()
KIN = DeltaKinematics(PARAMS)
START = np.array([0.01, -0.02, 0.0])
TARGET = np.array([-0.03, 0.02, -0.04])

EXACT = 1e-13
"""Closed forms evaluated two ways [m, m/s, m/s^2]: a few ulp of values of order 1-100."""

FD_STEP_S = 1e-6
"""Time step h of the central differences [s]."""

FD_ROUND_REL = 1e-9
"""Rounding in a central difference, relative to the peak rate: eps |x| / h is below
1e-10 of the peak for these motions (|x| ~ 0.1 m or 1 m/s, h = 1e-6 s).

The truncation part of the tolerance is exact, not tuned: if the jerk is bounded by J
(it jumps at joints, so no Taylor series), the central difference of x errs from dx/dt
by at most J h^2 / 6 for the position and J h / 2 for the velocity."""

FD_REL = 1e-6
"""Central differences of slider positions against slider velocities [relative to the
peak], a smooth map of a smooth motion: h^2 |d^3 s/dt^3| / 6 < 1e-8 of the peak."""

CONTINUITY_EPS_S = 1e-9
"""Half-width of the window around a joint in which the acceleration may change [s]."""

PICK_AND_PLACE = PickAndPlace(PARAMS)
BLENDED = PickAndPlace(PARAMS, blend=0.6, cycles=2, law="scurve", cycle_time=0.4)
TRAJECTORIES = {
    "quintic": PointToPoint(START, TARGET, 0.2),
    "scurve": PointToPoint(START, TARGET, 0.2, law="scurve"),
    "pick_and_place": PICK_AND_PLACE,
    "blended": BLENDED,
}


def _peaks(traj, n=20001):
    """Largest speed [m/s] and acceleration magnitude [m/s^2] on a dense grid."""
    _, v, a = traj.sample(np.linspace(0.0, traj.duration, n))
    return np.linalg.norm(v, axis=1).max(), np.linalg.norm(a, axis=1).max()


@functools.cache
def _jerk_bound(name):
    """An upper bound of the jerk magnitude [m/s^3] of ``TRAJECTORIES[name]``.

    The largest slope of the acceleration on a 100001-point grid, plus 5 % for what the
    grid misses.
    """
    traj = TRAJECTORIES[name]
    t = np.linspace(0.0, traj.duration, 100001)
    acc = traj.sample(t)[2]
    return 1.05 * np.max(np.linalg.norm(np.diff(acc, axis=0), axis=1) / np.diff(t))


# --------------------------------------------------------------- point to point
def test_quintic_closed_form_and_boundary_conditions():
    """The quintic law equals its closed-form polynomial and both laws start and end at rest."""
    move = TRAJECTORIES["quintic"]
    t = np.linspace(0.0, 0.2, 41)
    tau = t / 0.2
    d = TARGET - START
    p, v, a = move.sample(t)
    assert np.abs(p - (START + np.outer(10 * tau**3 - 15 * tau**4 + 6 * tau**5, d))).max() < EXACT
    assert np.abs(v - np.outer((30 * tau**2 - 60 * tau**3 + 30 * tau**4) / 0.2, d)).max() < EXACT
    assert np.abs(a - np.outer((60 * tau - 180 * tau**2 + 120 * tau**3) / 0.04, d)).max() < 1e-12
    for law in ("quintic", "scurve"):
        p, v, a = TRAJECTORIES[law].sample([0.0, 0.2])
        assert np.abs(p - [START, TARGET]).max() < EXACT
        assert np.abs(v).max() < EXACT and np.abs(a).max() < 1e-12
    dist = np.linalg.norm(d)
    assert move.peak_velocity == pytest.approx(1.875 * dist / 0.2, rel=1e-15)
    assert _peaks(move)[0] == pytest.approx(move.peak_velocity, rel=1e-8)
    assert _peaks(move)[1] == pytest.approx(10 / math.sqrt(3) * dist / 0.04, rel=1e-6)


def test_scurve_phases_peaks_and_jerk_bound():
    """S-curve peaks and phase-boundary positions equal their closed forms to 1e-14 relative."""
    move = TRAJECTORIES["scurve"]
    dist, duration = np.linalg.norm(TARGET - START), 0.2
    ta = SCURVE_ACCEL_FRACTION * duration
    tj = SCURVE_JERK_FRACTION * ta
    vmax = dist / (duration - ta)
    amax = vmax / (ta - tj)
    assert move.peak_velocity == pytest.approx(vmax, rel=1e-14)
    assert move.peak_acceleration == pytest.approx(amax, rel=1e-14)
    assert move.peak_jerk == pytest.approx(amax / tj, rel=1e-14)
    unit = (TARGET - START) / dist
    p, v, a = move.sample([tj, ta - tj, ta, duration / 2])
    along = (p - START) @ unit
    assert along == pytest.approx(
        [amax * tj**2 / 6, amax * (ta - tj) * (ta - 2 * tj) / 2 + amax * tj**2 / 6,
         vmax * ta / 2, dist / 2], rel=1e-12,
    )
    assert v @ unit == pytest.approx([amax * tj / 2, vmax - amax * tj / 2, vmax, vmax], rel=1e-12)
    assert a @ unit == pytest.approx([amax, amax, 0.0, 0.0], abs=1e-9 * amax)
    peak_v, peak_a = _peaks(move)
    assert peak_v == pytest.approx(vmax, rel=1e-12)
    assert peak_a == pytest.approx(amax, rel=1e-12)
    t = np.linspace(0.0, duration, 40001)
    jerk = np.diff(move.sample(t)[2] @ unit) / np.diff(t)
    assert np.abs(jerk).max() <= move.peak_jerk * (1 + 1e-9)


# ---------------------------------------------------------- derivatives, continuity
@pytest.mark.parametrize("name", TRAJECTORIES)
def test_velocity_and_acceleration_are_time_derivatives(name):
    """Velocity and acceleration match central differences to the jerk-bounded truncation error."""
    traj = TRAJECTORIES[name]
    h = FD_STEP_S
    t = np.linspace(h, traj.duration - h, 997)
    p, v, a = traj.sample(t)
    pp, vp, _ = traj.sample(t + h)
    pm, vm, _ = traj.sample(t - h)
    peak_v, peak_a = _peaks(traj)
    jerk = _jerk_bound(name)
    err_v = np.linalg.norm((pp - pm) / (2 * h) - v, axis=1).max()
    err_a = np.linalg.norm((vp - vm) / (2 * h) - a, axis=1).max()
    assert err_v <= jerk * h**2 / 6 + FD_ROUND_REL * peak_v
    assert err_a <= jerk * h / 2 + FD_ROUND_REL * peak_a
    assert err_a < 1e-3 * peak_a  # the bound is tight enough to mean something


@pytest.mark.parametrize("name", TRAJECTORIES)
def test_acceleration_is_continuous_across_joints(name):
    """Acceleration jumps across the phase joints stay below the jerk bound times 2 eps."""
    traj = TRAJECTORIES[name]
    joints = traj.breakpoints
    if name == "scurve":  # the seven constant-jerk phases of the move
        ta = SCURVE_ACCEL_FRACTION * traj.duration
        tj = SCURVE_JERK_FRACTION * ta
        joints = np.array([0, tj, ta - tj, ta, traj.duration - ta, traj.duration - ta + tj,
                           traj.duration - tj, traj.duration])
    # A true jump J_a would fail: the grid (step <= 8e-6 s) puts the slope bound at
    # >= J_a / 8e-6 s, and 2 eps times that is only 2.5e-4 J_a.
    eps = CONTINUITY_EPS_S
    jump = np.linalg.norm(traj.sample(joints + eps)[2] - traj.sample(joints - eps)[2], axis=1)
    peak_a = _peaks(traj)[1]
    assert np.all(jump <= 2 * eps * _jerk_bound(name) + FD_ROUND_REL * peak_a)
    # a position step, by contrast, is not even continuous
    step = Step(START, TARGET, at=0.1)
    assert np.linalg.norm(step.sample(0.1 + eps)[0] - step.sample(0.1 - eps)[0]) > 0.05


@pytest.mark.parametrize("name", TRAJECTORIES)
def test_rests_before_the_start_and_after_the_end(name):
    """Before t = 0 and after the end the pose is held with zero velocity and acceleration."""
    traj = TRAJECTORIES[name]
    before = traj.sample([-1.0, -1e-9, 0.0])
    after = traj.sample([traj.duration, traj.duration + 1e-9, traj.duration + 5.0])
    for samples in (before, after):
        p, v, a = samples
        assert np.abs(p - p[0]).max() < EXACT
        assert np.abs(v).max() < 1e-12 and np.abs(a).max() < 1e-9


def test_shapes_and_sliders_through_the_closed_form_ik():
    """Sample shapes; slider motion equals the closed-form inverse rates and central differences."""
    traj = TRAJECTORIES["scurve"]
    assert [x.shape for x in traj.sample(0.05)] == [(3,)] * 3
    assert [x.shape for x in traj.sample([0.05, 0.1])] == [(2, 3)] * 3
    assert [x.shape for x in traj.sample(np.array(0.05))] == [(3,)] * 3
    t = np.linspace(0.0, 0.2, 21)
    s, sd, sdd = traj.sliders(t, KIN)
    assert s.shape == sd.shape == sdd.shape == (21, 3)
    for k, (p, v, a) in enumerate(zip(*traj.sample(t), strict=True)):
        ref = KIN.inverse_rates(p, v, a)
        assert np.abs(np.array([s[k], sd[k], sdd[k]]) - np.array(ref)).max() == 0.0
    assert [x.shape for x in traj.sliders(0.1, KIN)] == [(3,)] * 3
    h = FD_STEP_S
    sp, sm = traj.sliders(t[1:-1] + h, KIN)[0], traj.sliders(t[1:-1] - h, KIN)[0]
    assert np.abs((sp - sm) / (2 * h) - sd[1:-1]).max() < FD_REL * np.abs(sd).max()


def test_step_is_a_position_step():
    """A Step jumps from start to target at its time, with no velocity or acceleration."""
    step = Step(START, TARGET, at=0.05)
    p, v, a = step.sample([-1.0, 0.0, 0.0499, 0.05, 1.0])
    assert np.array_equal(p, [START, START, START, TARGET, TARGET])
    assert not v.any() and not a.any()
    assert step.duration == 0.05
    at_zero = Step(START, TARGET)
    assert np.array_equal(at_zero.sample([-1e-3, 0.0])[0], [START, TARGET])


# ------------------------------------------------------------------ pick and place
def _lowest_rods(pose):
    """Smallest vertical rod extent [m] at ``pose``, -1 where the rods cannot reach."""
    try:
        return KIN.rod_heights(pose).min()
    except UnreachablePoseError:
        return -1.0


def _edge_of_workspace(direction, margin=0.02):
    """Distance from the centre along ``direction`` where the lowest rods are ``margin`` high."""
    return brentq(lambda c: _lowest_rods(c * np.asarray(direction)) - margin, 0.0, 0.09,
                  xtol=1e-15)


def test_pick_and_place_scale_and_geometry():
    """The pick-and-place rectangle (305:25) fills the workspace width; corners are met at rest."""
    pnp = PICK_AND_PLACE
    half = min(_edge_of_workspace([1, 0, 0]), _edge_of_workspace([-1, 0, 0]))
    assert pnp.scale == pytest.approx(2 * half / 0.305, rel=1e-12)
    assert pnp.scale == pytest.approx(0.379186, abs=1e-6)  # the reference robot's scale
    assert pnp.width / pnp.height == pytest.approx(305 / 25, rel=1e-14)
    assert (pnp.width, pnp.height) == pytest.approx((0.305 * pnp.scale, 0.025 * pnp.scale))
    # the corners are visited at rest, in the order P0 P1 P2 P3 P2 P1 P0
    p, v, a = pnp.sample(pnp.breakpoints)
    order = [0, 1, 2, 3, 2, 1, 0]
    assert np.abs(p - pnp.corners[order]).max() < EXACT
    assert np.abs(v).max() < EXACT and np.abs(a).max() < 1e-9
    p0, p1, p2, p3 = pnp.corners
    assert p1 - p0 == pytest.approx([0, 0, pnp.height], abs=EXACT)
    assert p2 - p1 == pytest.approx([pnp.width, 0, 0], abs=EXACT)
    assert p3 - p2 == pytest.approx([0, 0, -pnp.height], abs=EXACT)
    assert (p0 + p3) / 2 == pytest.approx([0, 0, 0], abs=EXACT)
    # between the corners it moves along the polyline: vertical or horizontal legs only
    t = np.linspace(0.0, pnp.duration, 5001)
    p = pnp.sample(t)[0]
    on_vertical = np.isclose(np.abs(p[:, 0]), pnp.width / 2, atol=EXACT)
    on_top = np.isclose(p[:, 2], pnp.height, atol=EXACT)
    assert np.all(on_vertical | on_top) and np.abs(p[:, 1]).max() < EXACT
    # all six moves have the same peak acceleration; the cycle is the cycle time
    bounds = pnp.breakpoints
    assert bounds[-1] == pnp.duration == pnp.cycle_time == 0.5
    peaks = [np.abs(pnp.sample(np.linspace(lo, hi, 2001))[2]).max()
             for lo, hi in zip(bounds[:-1], bounds[1:], strict=True)]
    assert peaks == pytest.approx([peaks[0]] * 6, rel=1e-6)


def test_blended_pick_and_place_rounds_corners_and_repeats():
    """The blended cycle repeats inside its rectangle, cuts P1 and P2, stops at the place point."""
    pnp = BLENDED
    assert pnp.duration == pytest.approx(0.8) and pnp.cycles == 2
    t = np.linspace(0.0, pnp.cycle_time, 4001)
    p = pnp.sample(t)[0]
    assert np.abs(pnp.sample(t + pnp.cycle_time)[0] - p).max() < EXACT  # periodic
    assert np.abs(p[-1] - p[0]).max() < EXACT  # back at the pick point
    lo, hi = pnp.corners[0], pnp.corners[2]
    assert np.all(p >= lo - EXACT) and np.all(p <= hi + EXACT)  # inside the rectangle
    assert np.ptp(p[:, 0]) == pytest.approx(pnp.width, rel=1e-12)
    assert np.ptp(p[:, 2]) == pytest.approx(pnp.height, rel=1e-12)
    # the place point is reached at rest; the corners P1, P2 are cut
    place = np.argmin(np.linalg.norm(p - pnp.corners[3], axis=1))
    _, v, a = pnp.sample(t[place])
    assert np.linalg.norm(p[place] - pnp.corners[3]) < EXACT and np.abs(v).max() < 1e-12
    assert np.min(np.linalg.norm(p - pnp.corners[1], axis=1)) > 1e-4


@pytest.mark.parametrize("name", ["pick_and_place", "blended"])
def test_pick_and_place_is_reachable_everywhere(name):
    """Along the whole cycle the rods stay at least the 0.02 m margin high."""
    pnp = TRAJECTORIES[name]
    t = np.linspace(-0.1, pnp.duration + 0.1, 4001)
    heights = np.array([KIN.rod_heights(p) for p in pnp.sample(t)[0]])
    assert heights.min() >= 0.02 - 1e-12
    assert pnp.min_rod_height == pytest.approx(0.02, abs=1e-12)  # the margin is used fully
    assert np.all(np.isfinite(pnp.sliders(t[::100], KIN)[2]))


def test_pick_and_place_fits_other_robots_and_directions():
    """The rectangle is never enlarged, follows direction and z0, grows as the margin shrinks."""
    big = parameters_from_dict({"geometry": {"base_radius": 0.3, "rod_length": 0.5}})
    assert PickAndPlace(big).scale == 1.0  # never enlarged
    along_y = PickAndPlace(PARAMS, direction_deg=90.0, z0=-0.05)
    half_y = min(_edge_of_workspace([0, 1, 0]), _edge_of_workspace([0, -1, 0]))
    assert along_y.scale == pytest.approx(2 * half_y / 0.305, rel=1e-9)
    assert along_y.corners[0] == pytest.approx([0.0, -half_y, -0.05], abs=1e-12)
    assert PickAndPlace(PARAMS, margin=0.01).scale > PICK_AND_PLACE.scale


# ------------------------------------------------------------------------ factory
def test_by_name_builds_each_trajectory():
    """by_name builds each trajectory kind with its keyword arguments."""
    assert isinstance(by_name("step", PARAMS, start=START, target=TARGET, at=0.1), Step)
    move = by_name("point-to-point", PARAMS, start=START, target=TARGET, duration=0.3,
                   law="scurve")
    assert isinstance(move, PointToPoint) and move.duration == 0.3
    pnp = by_name("pick_and_place", PARAMS, cycle_time=0.6, cycles=3)
    assert pnp.duration == pytest.approx(1.8) and pnp.scale == PICK_AND_PLACE.scale


def test_error_messages():
    """Unknown names, missing or unexpected arguments and unreachable moves give their messages."""
    with pytest.raises(ConfigError, match="unknown trajectory 'circle'; valid: pick_and_place, "
                                          "point_to_point, step"):
        by_name("circle", PARAMS)
    with pytest.raises(ConfigError, match="missing a required argument: 'target'; it takes "
                                          "start, target, at"):
        by_name("step", PARAMS, start=START)
    with pytest.raises(ConfigError, match="unexpected keyword argument 'speed'"):
        by_name("pick_and_place", PARAMS, speed=2.0)
    with pytest.raises(
        UnreachablePoseError,
        match=r"PointToPoint leaves the workspace at t = 0\.0773 s: pose \(0\.058877, 0, 0\) m, "
        r"the rods of chain 2 cannot reach",
    ) as info:
        by_name("point_to_point", PARAMS, start=[0, 0, 0], target=[0.2, 0, 0], duration=0.2)
    assert info.value.chain == 2
    with pytest.raises(UnreachablePoseError, match=r"Step leaves the workspace before the start"
                                                   r" \(t < 0\).*chain 1 cannot reach"):
        Step([0.0, -0.3, 0.0], [0, 0, 0], params=PARAMS)
    with pytest.raises(UnreachablePoseError, match=r"at t = 0\.5 s.*chain 1 cannot reach"):
        Step([0, 0, 0], [0.0, -0.3, 0.0], at=0.5, params=PARAMS)
    with pytest.raises(UnreachablePoseError, match="chain 3 stand only 0.0110963 m high, below "
                                                   "the required 0.02 m") as info:
        PickAndPlace(PARAMS, scale=0.38 * 1.01)
    assert info.value.chain == 3
    with pytest.raises(ConfigError, match="margin = 0.15: even at the workspace centre the rods "
                                          "stand only 0.140602 m high"):
        PickAndPlace(PARAMS, margin=0.15)
    with pytest.raises(ConfigError, match="law = 'cubic': must be one of 'quintic', 'scurve'"):
        PointToPoint(START, TARGET, 0.2, law="cubic")
    with pytest.raises(ConfigError, match="duration = 0.0: must be positive"):
        PointToPoint(START, TARGET, 0.0)
    with pytest.raises(ConfigError, match=r"target = \[0, 1\]: expected three finite numbers"):
        PointToPoint(START, [0, 1], 0.2)
    with pytest.raises(ConfigError, match="at = -1.0: must not be negative"):
        Step(START, TARGET, at=-1.0)
    with pytest.raises(ConfigError, match="cycles = 0: must be a whole number >= 1"):
        PickAndPlace(PARAMS, cycles=0)
    with pytest.raises(ConfigError, match=r"blend = 1.0: must lie in \[0, 1\)"):
        PickAndPlace(PARAMS, blend=1.0)
    with pytest.raises(ConfigError, match="margin = 0.0: must be positive"):
        PickAndPlace(PARAMS, margin=0.0)
    with pytest.raises(ConfigError, match="cycle_time = -0.5: must be positive"):
        PickAndPlace(PARAMS, cycle_time=-0.5)
    with pytest.raises(ConfigError, match="t must be a finite time"):
        TRAJECTORIES["quintic"].sample(np.nan)
    with pytest.raises(ConfigError, match="samples = 1: must be at least 2"):
        check_workspace(PICK_AND_PLACE, PARAMS, samples=1)
