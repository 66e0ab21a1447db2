"""Workspace maps: default box, grid, rows equal to the modal analysis, symmetry, figure."""

from __future__ import annotations

import concurrent.futures as cf
import math

import numpy as np
import pytest

from pinflex.delta.kinematics import DeltaKinematics
from pinflex.delta.robot import Delta
from pinflex.exceptions import ConfigError, UnreachablePoseError
from pinflex.params import DeltaParameters
from pinflex.sweep.engine import RunOptions, Task, run_sweep
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.workspace_map import (
    DEFAULT_MARGIN,
    make_grid,
    save_map_figure,
    workspace_box,
    workspace_map,
)

SYMMETRY_REL = 1e-9
"""Frequencies at p and at p rotated by 120 deg [relative]: the same eigenproblem with the
chains permuted; the rotated pose carries ~1e-17 m rounding and the equilibrium stops at
1e-10 N, far below this."""

VERTICAL_REL = 1e-9
"""Frequencies along z [relative]: a vertical translation of the whole mechanism changes
nothing but rounding in the positions."""

PARAMS = DeltaParameters()


@pytest.fixture(scope="module")
def threads():
    """A two-thread executor shared by the module's maps."""
    with cf.ThreadPoolExecutor(2) as ex:
        yield ex


KINEMATICS = DeltaKinematics(PARAMS)


def rod_heights(pose) -> np.ndarray:
    """Rod heights at a pose [m], zeros where the pose is unreachable."""
    try:
        return KINEMATICS.rod_heights(pose)
    except UnreachablePoseError:
        return np.zeros(3)


def test_default_box_is_the_tight_box_of_the_margin_workspace():
    """The default box bounds 20000 random margin-reachable points and is tight to 4e-3 m."""
    box = workspace_box(PARAMS)
    rng = np.random.default_rng(0)
    pts = rng.uniform(-0.25, 0.25, size=(20000, 2))
    inside = np.array([(x, y) for x, y in pts
                       if rod_heights([x, y, 0.0]).min() >= DEFAULT_MARGIN])
    assert np.all(inside >= box[:2, 0]) and np.all(inside <= box[:2, 1])
    # tight: the samples reach the box edges to within their spacing (~0.25 / sqrt(20000) * 2)
    np.testing.assert_allclose(inside.min(axis=0), box[:2, 0], atol=4e-3)
    np.testing.assert_allclose(inside.max(axis=0), box[:2, 1], atol=4e-3)
    # at the box's right edge the best y keeps the rods exactly `margin` high, not more
    ys = np.linspace(box[1, 0], box[1, 1], 20001)
    best = max(rod_heights([box[0, 1], y, 0.0]).min() for y in ys)
    assert best == pytest.approx(DEFAULT_MARGIN, abs=1e-5)
    assert box[0, 1] == pytest.approx(-box[0, 0], abs=1e-15)  # rails 90/210/330: mirror in x
    assert np.allclose(box[2], (-0.05, 0.05))


def test_grid_ids_and_coordinates():
    """Grid indices run in C order and a single z point sits in the middle."""
    grid = make_grid(PARAMS, (3, 2, 1), [[-0.01, 0.01], [0.0, 0.02], [0.3, 0.5]])
    index, pos = grid.points()
    assert grid.size == 6 and index.shape == (6, 3)
    assert [tuple(i) for i in index[:3]] == [(0, 0, 0), (0, 1, 0), (1, 0, 0)]
    np.testing.assert_allclose(pos[3], [0.0, 0.02, 0.4])  # single z point: the middle


def test_map_rows_equal_the_modal_analysis_and_keep_unreachable_points(threads):
    """Map rows equal the Delta's own modal analysis and keep unreachable points as NaN rows."""
    grid = make_grid(PARAMS, (4, 3, 2))  # the box corners are outside the workspace
    res = workspace_map(PARAMS, grid, ModesEvaluator(5), RunOptions(executor=threads))
    t = res.result.table
    assert t.num_rows == 24 and t["id"].to_pylist() == list(range(24))
    index, pos = grid.points()
    np.testing.assert_array_equal(np.column_stack([t[c].to_numpy() for c in "xyz"]), pos)
    np.testing.assert_array_equal(np.column_stack([t[c].to_numpy() for c in "ijk"]), index)
    reach = np.array(t["reachable"].to_pylist())
    expected = [rod_heights(p).min() > 0 for p in pos]
    assert reach.tolist() == expected and 0 < reach.sum() < 24
    unreachable = ~reach
    assert set(t["status"].to_numpy(zero_copy_only=False)[unreachable]) == {"unreachable"}
    assert np.all(np.isnan(res.frequencies(1).ravel()[unreachable]))
    delta = Delta(PARAMS)
    for n in np.flatnonzero(reach)[:4]:
        pose = np.array([t[c][int(n)].as_py() for c in "xyz"])
        ref = delta.modes(pose, 5)
        got = [t[f"f{k}"][int(n)].as_py() for k in range(1, 6)]
        np.testing.assert_allclose(got, ref.frequencies_hz, rtol=1e-13, atol=0)
        zeta = [t[f"zeta{k}"][int(n)].as_py() for k in range(1, 6)]
        np.testing.assert_allclose(zeta, ref.damping_ratios, rtol=1e-12, atol=0)
    f1 = res.frequencies(1)
    assert f1.shape == (4, 3, 2)
    pose, f_min, _ = res.minimum()
    assert f_min == np.nanmin(f1)
    assert res.result.table.schema.field("f1").metadata == {b"unit": b"Hz"}


def test_map_is_symmetric_under_the_120_degree_rotation(threads):
    """Rotating every point by 120 degrees about z leaves reachability and frequencies unchanged."""
    grid = make_grid(PARAMS, (3, 3, 1), [[-0.04, 0.04], [-0.03, 0.05], [0.0, 0.0]])
    base = workspace_map(PARAMS, grid, ModesEvaluator(6), RunOptions(executor=threads)).result.table
    c, s = math.cos(2 * math.pi / 3), math.sin(2 * math.pi / 3)
    robot = PARAMS.to_toml()
    rotated = []
    for n in range(base.num_rows):
        x, y, z = (base[k][n].as_py() for k in "xyz")
        rotated.append(Task(n, robot, (c * x - s * y, s * x + c * y, z)))
    rot = run_sweep(rotated, ModesEvaluator(6), RunOptions(executor=threads)).table
    assert rot["reachable"].to_pylist() == base["reachable"].to_pylist()
    assert base["reachable"].to_pylist().count(False) == 2  # (+-0.04, 0.05): chain 3 or 2
    for k in range(1, 7):
        np.testing.assert_allclose(rot[f"f{k}"].to_numpy(), base[f"f{k}"].to_numpy(),
                                   rtol=SYMMETRY_REL)
    # not trivially so: the frequencies do vary over the grid
    f1 = base["f1"].to_numpy()
    assert np.nanmax(f1) - np.nanmin(f1) > 1e3 * SYMMETRY_REL * np.nanmax(f1)


def test_frequencies_do_not_depend_on_the_platform_height(threads):
    """Frequencies are the same at every platform height of the rails to VERTICAL_REL."""
    grid = make_grid(PARAMS, (2, 1, 3), [[-0.03, 0.02], [0.01, 0.01], [-0.1, 0.1]])
    f = workspace_map(PARAMS, grid, ModesEvaluator(4), RunOptions(executor=threads)).frequencies(4)
    np.testing.assert_allclose(f, np.repeat(f[:, :, :1], 3, axis=2), rtol=VERTICAL_REL)


def test_coupled_map_equals_the_coupled_modes(threads):
    """A coupled map's rows equal coupled_modes to 1e-12 (frequency) and 1e-10 (damping)."""
    from pinflex.coupled.linearization import coupled_modes
    from pinflex.coupled.system import CoupledSystem

    grid = make_grid(PARAMS, (2, 1, 1), [[-0.02, 0.03], [0.01, 0.01], [0.0, 0.0]])
    t = workspace_map(PARAMS, grid, ModesEvaluator(4, coupled=True, loop="velocity"),
                      RunOptions(executor=threads)).result.table
    cs = CoupledSystem(PARAMS, "velocity")
    for n, x in enumerate((-0.02, 0.03)):
        ref = coupled_modes(cs, np.array([x, 0.01, 0.0]), 4)
        np.testing.assert_allclose([t[f"f{k}"][n].as_py() for k in range(1, 5)],
                                   ref.frequencies_hz, rtol=1e-12)
        np.testing.assert_allclose([t[f"zeta{k}"][n].as_py() for k in range(1, 5)],
                                   ref.damping_ratios, rtol=1e-10)
        assert t["label1"][n].as_py() == ref.labels[0]


def test_figure_is_a_png(tmp_path, threads):
    """The map figure is written as a PNG; a missing folder is refused."""
    grid = make_grid(PARAMS, (5, 5, 4))
    res = workspace_map(PARAMS, grid, ModesEvaluator(1), RunOptions(executor=threads))
    path = save_map_figure(res, tmp_path / "map.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ConfigError, match="does not exist"):
        save_map_figure(res, tmp_path / "none" / "map.png")


def test_a_map_with_no_reachable_point_has_no_minimum(threads):
    """A map without any reachable point has no minimum to report."""
    grid = make_grid(PARAMS, (2, 1, 1), [[0.5, 0.6], [0.0, 0.0], [0.0, 0.0]])
    res = workspace_map(PARAMS, grid, ModesEvaluator(1), RunOptions(executor=threads))
    assert res.result.table["status"].to_pylist() == ["unreachable"] * 2
    with pytest.raises(ConfigError, match="no grid point of the map is reachable"):
        res.minimum()


@pytest.mark.parametrize(
    ("shape", "bounds", "message"),
    [
        ((0, 2, 2), None, r"grid = \[0, 2, 2\]: must be three whole numbers >= 1"),
        ((2, 2), None, "must be three whole numbers"),
        ((2, 2, 2.5), None, "must be three whole numbers"),
        ((2, 2, 2), [[0.1, -0.1], [0, 1], [0, 1]], r"bounds for x = \(0.1, -0.1\)"),
        ((2, 2, 2), [[0, 1], [0, 1]], "must be three finite"),
        ((2, 2, 2), [[0, 1], [0, np.nan], [0, 1]], "must be three finite"),
    ],
)
def test_bad_grids_are_refused(shape, bounds, message):
    """Bad grid shapes or bounds are refused with their messages."""
    with pytest.raises(ConfigError, match=message):
        make_grid(PARAMS, shape, bounds)


def test_bad_margin_is_refused():
    """A margin no pose satisfies, or a negative one, is refused."""
    with pytest.raises(ConfigError, match="no platform position keeps"):
        workspace_box(PARAMS, margin=0.2)
    with pytest.raises(ConfigError, match="margin = -0.01"):
        workspace_box(PARAMS, margin=-0.01)
