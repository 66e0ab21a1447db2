"""Monte Carlo tolerance runs and parameter (gain) sweeps."""

from __future__ import annotations

import concurrent.futures as cf

import numpy as np
import pytest

from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError
from pinflex.params import DeltaParameters
from pinflex.sweep.engine import RunOptions
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.montecarlo import draw_parameters, monte_carlo, parse_distributions
from pinflex.sweep.parameter_sweep import parameter_sweep

PARAMS = DeltaParameters()
SPEC = {"rod.mass": ("normal", 0.032, 0.001), "drive.transmission": ("uniform", 0.028, 0.032)}
POSE = (0.01, -0.02, 0.0)


@pytest.fixture(scope="module")
def threads():
    """A two-thread executor shared by the module's sweeps."""
    with cf.ThreadPoolExecutor(2) as ex:
        yield ex


def test_draws_are_reproducible_with_the_seed():
    """The same seed draws the same parameters, another seed others; draw d is independent of n."""
    a = draw_parameters(PARAMS, SPEC, 5, seed=7)
    assert a == draw_parameters(PARAMS, SPEC, 5, seed=7)
    assert a != draw_parameters(PARAMS, SPEC, 5, seed=8)
    assert draw_parameters(PARAMS, SPEC, 3, seed=7) == a[:3]  # draw d does not depend on n
    assert all(set(d) == set(SPEC) for d in a)


def test_draws_follow_their_distributions():
    """4000 draws have the normal and uniform means and spreads to 5 standard errors."""
    n = 4000
    draws = draw_parameters(PARAMS, SPEC, n, seed=1)
    mass = np.array([d["rod.mass"] for d in draws])
    ell = np.array([d["drive.transmission"] for d in draws])
    # 5 standard errors: a wrong mean, spread or kind fails, a right one passes but 1 in 1e6
    assert abs(mass.mean() - 0.032) < 5 * 0.001 / np.sqrt(n)
    assert abs(mass.std() - 0.001) < 5 * 0.001 / np.sqrt(2 * n)
    assert ell.min() >= 0.028 and ell.max() < 0.032
    assert abs(ell.mean() - 0.030) < 5 * 0.004 / np.sqrt(12 * n)
    # standard error of the sample std of a uniform of width w: w / sqrt(60 n)
    assert abs(ell.std() - 0.004 / np.sqrt(12)) < 5 * 0.004 / np.sqrt(60 * n)


def test_monte_carlo_rows_are_the_drawn_robots_modes(threads):
    """Each Monte Carlo row holds its draw and that robot's own modes to 1e-13."""
    res = monte_carlo(PARAMS, SPEC, 3, seed=3, pose=POSE, evaluator=ModesEvaluator(4),
                      options=RunOptions(executor=threads))
    t = res.table
    draws = draw_parameters(PARAMS, SPEC, 3, seed=3)
    assert t["draw"].to_pylist() == [0, 1, 2]
    assert t["rod.mass"].to_pylist() == [d["rod.mass"] for d in draws]
    assert t["drive.transmission"].to_pylist() == [d["drive.transmission"] for d in draws]
    f1 = t["f1"].to_numpy()
    for d, values in enumerate(draws):
        ref = Delta(PARAMS.with_values(**values)).modes(np.array(POSE), 4)
        np.testing.assert_allclose([t[f"f{k}"][d].as_py() for k in range(1, 5)],
                                   ref.frequencies_hz, rtol=1e-13)
    assert len(set(f1.tolist())) == 3  # the draws do change the frequencies
    again = monte_carlo(PARAMS, SPEC, 3, seed=3, pose=POSE, evaluator=ModesEvaluator(4),
                      options=RunOptions(executor=threads))
    assert again.table.equals(t)


def test_a_draw_that_is_no_robot_is_named():
    """A draw giving an invalid robot is refused, naming the draw, the seed and the key."""
    with pytest.raises(ConfigError, match=r"draw \d+ \(seed 0\).*rod.mass = -.*must be positive"):
        monte_carlo(PARAMS, {"rod.mass": ("normal", 0.0, 0.01)}, 20, seed=0)


@pytest.mark.parametrize(
    ("spec", "message"),
    [
        ({}, "at least one distribution"),
        ({"rod.weight": ("normal", 1, 1)}, "unknown key 'rod.weight'"),
        ({"rod.section": ("normal", 1, 1)}, "only keys holding real numbers"),
        ({"rod.modes_per_plane": ("uniform", 1, 3)}, "only keys holding real numbers"),
        ({"rod.mass": ("gauss", 1, 1)}, "unknown kind 'gauss'"),
        ({"rod.mass": ("normal", 1)}, r"must be \(kind, a, b\)"),
        ({"rod.mass": "normal"}, r"must be \(kind, a, b\)"),
        ({"rod.mass": ("normal", 0.03, 0.0)}, "std = 0.0 must be positive"),
        ({"rod.mass": ("uniform", 0.03, 0.02)}, "low = 0.03 must be below high = 0.02"),
        ({"rod.mass": ("uniform", 0.03, float("inf"))}, "high = inf must be a finite"),
    ],
)
def test_bad_distributions_are_refused(spec, message):
    """Bad distribution specifications are refused with their messages."""
    with pytest.raises(ConfigError, match=message):
        parse_distributions(PARAMS, spec)


def test_bad_draw_counts_and_seeds_are_refused():
    """A zero draw count and a negative seed are refused."""
    with pytest.raises(ConfigError, match="draws = 0"):
        draw_parameters(PARAMS, SPEC, 0, 1)
    with pytest.raises(ConfigError, match="seed = -1"):
        draw_parameters(PARAMS, SPEC, 2, -1)


def test_mechanical_parameter_sweep_is_the_cartesian_product(threads):
    """A parameter sweep runs the Cartesian product; rows equal each robot's modes to 1e-13."""
    values = {"rod.modes_per_plane": [1, 2], "slider.mass": [0.3, 0.4, 0.5]}
    res = parameter_sweep(PARAMS, values, POSE, ModesEvaluator(3), RunOptions(executor=threads))
    t = res.table
    assert t["rod.modes_per_plane"].to_pylist() == [1, 1, 1, 2, 2, 2]
    assert t["slider.mass"].to_pylist() == [0.3, 0.4, 0.5] * 2
    for n in (1, 5):
        row = {k: t[k][n].as_py() for k in values}
        ref = Delta(PARAMS.with_values(**row)).modes(np.array(POSE), 3)
        np.testing.assert_allclose([t[f"f{k}"][n].as_py() for k in range(1, 4)],
                                   ref.frequencies_hz, rtol=1e-13)


def test_gain_sweep_needs_and_uses_the_coupled_model(threads):
    """Controller gains sweep only with the coupled model, whose modes each row then holds."""
    with pytest.raises(ConfigError, match="'control.kpv' is a controller gain"):
        parameter_sweep(PARAMS, {"control.kpv": [1.0, 2.0]}, POSE)
    from pinflex.coupled.linearization import coupled_modes
    from pinflex.coupled.system import CoupledSystem

    res = parameter_sweep(PARAMS, {"control.kpv": [1.0, 3.0]}, POSE,
                          ModesEvaluator(3, coupled=True), RunOptions(executor=threads))
    t = res.table
    f1 = t["f1"].to_numpy()
    assert f1[0] != pytest.approx(f1[1], rel=1e-3)  # the velocity gain moves the lowest mode
    ref = coupled_modes(CoupledSystem(PARAMS.with_values(**{"control.kpv": 3.0})),
                        np.array(POSE), 3)
    np.testing.assert_allclose([t[f"f{k}"][1].as_py() for k in range(1, 4)],
                               ref.frequencies_hz, rtol=1e-12)


@pytest.mark.parametrize(
    ("values", "message"),
    [
        ({}, "at least one key"),
        ({"rod.mass": []}, "need a list of at least one number"),
        ({"rod.mass": [0.03, float("nan")]}, "must be a finite number"),
        ({"rod.modes_per_plane": [1.5]}, "must be a whole number"),
        ({"rod.mass": [-0.01]}, r"sweep point 0 .* rod.mass = -0.01: must be positive"),
        ({"geometry.rail_angles_deg": [1.0]}, "only keys holding numbers"),
    ],
)
def test_bad_sweeps_are_refused(values, message):
    """Bad parameter-sweep values are refused with their messages."""
    with pytest.raises(ConfigError, match=message):
        parameter_sweep(PARAMS, values)
