"""The move comparison (``pinflex.report.motion``): S-curve, input-shaped and planned moves.

On the printer-like Delta (velocity loop) at a reduced size: the short edge move with
a plan (the shaper's cut at equal time, the plan's bound and its time saving), checked
against simulations made here;
the moves of every kind against its reach, the figure, the JSON form, and the robots
the comparison cannot run on.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from cli_helpers import PRINTER, rotary_and_urdf

from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.fileio import json_text, jsonable
from pinflex.motion.planning import MotionLimits
from pinflex.motion.reach import first_unreachable
from pinflex.motion.shaping import verify_move
from pinflex.motion.trajectories import PointToPoint
from pinflex.plotting import save_figure
from pinflex.report import figures, motion
from pinflex.robot_file import load_robot_file, robot_file_from_dict
from pinflex.robots import build_robot
from pinflex.sweep.workspace_map import kind_box

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"

SCAN = 6
"""S-curve times scanned by the searches here (the report's reduced size)."""

INTERVALS = 20
"""Jerk intervals of the plan here (half the default: the plan's figures are measured, so
a coarser plan is only slower, never less checked)."""

EDGE = motion.MOVE_NAMES.index("short, edge")
"""The move compared here."""

GRID = (2, 2, 2)
"""Workspace grid the shapers cover here."""

CUT = 10.0
"""The issue's acceptance figure: the shaper cuts the residual >= 10x at equal move time."""

SAVING = 0.25
"""The issue's acceptance figure: the plan is >= 25 % faster than the S-curve with its
residual."""

PEAK_SLACK = 0.02
"""The drive search measures its peaks over the move and as long again; the full
simulation of :func:`verify_move` runs longer (settling and window), where a later peak
may add this much [relative] (observed: none)."""


@pytest.fixture(scope="module")
def printer():
    """The printer's robot file, coupled system (velocity loop), limits and grid poses."""
    params = load_robot_file(PRINTER)
    cs = CoupledSystem(params, "velocity")
    limits = MotionLimits.from_robot(cs, motion.PLAN_BOUND_M)
    return params, cs, limits, motion.workspace_poses(params, GRID)


@pytest.fixture(scope="module")
def specs(printer):
    """Every move of the comparison on the printer."""
    return motion.comparison_moves(printer[0])[0]


@pytest.fixture(scope="module")
def edge(printer, specs):
    """The short edge move compared, with a plan (the plan: tens of seconds)."""
    _, cs, limits, poses = printer
    return motion.compare_move(cs, specs[EDGE], limits, poses, plan=True, scan=SCAN,
                               intervals=INTERVALS)


def _ratio(check, limits) -> float:
    return max(check.peak_voltage / limits.voltage_v, check.peak_current / limits.current_a,
               check.peak_motor_speed / limits.motor_speed_rad_s)


@pytest.mark.parametrize("kind", ["printer", "reference", "rotary"])
def test_moves_come_from_the_robots_workspace_and_are_reachable(kind):
    """Short < long, centre moves through the home pose, every sampled pose reachable."""
    params = {"printer": lambda: load_robot_file(PRINTER), "reference": lambda: None,
              "rotary": lambda: robot_file_from_dict({"robot": {"kind": "rotary_delta"}})}[kind]()
    params = load_robot_file(None) if params is None else params
    robot = build_robot(params)
    home = np.asarray(robot.home_pose, dtype=float)
    moves, h = motion.comparison_moves(params)
    assert [m.name for m in moves] == list(motion.MOVE_NAMES)
    box = kind_box(params)
    assert 0.0 < h <= 0.5 * float(np.min(box[:2, 1] - box[:2, 0])) + 1e-12
    by = {m.name: m for m in moves}
    assert by["short, centre"].distance < by["long, centre"].distance
    assert by["short, edge"].distance < by["long, edge"].distance
    for name in ("short, centre", "long, centre"):
        centre = 0.5 * (by[name].start + by[name].target)
        assert np.allclose(centre, home, atol=1e-12), name
    for m in moves:
        assert 0.0 < m.scale <= 1.0
        path = m.start + np.linspace(0.0, 1.0, 101)[:, None] * (m.target - m.start)
        assert first_unreachable(robot, path) is None, m.name


def test_equal_time_pairs_arrive_together(edge):
    """The shaped move's base is shortened by the delay: both arrive at T, to rounding."""
    c = edge
    assert c.shaped.duration_s == pytest.approx(c.scurve.duration_s, abs=1e-12)
    assert c.shaped.duration_s == pytest.approx(c.base_time_s + c.delay_s, abs=1e-12)
    assert c.delay_s > 0.0 and c.drive_time_s < c.base_time_s


def test_shaper_cuts_the_residual_tenfold_at_equal_time_on_the_printer(edge, printer,
                                                                        specs):
    """>= 10x at equal time, both residuals simulated again here from the move alone."""
    _, cs, _, _ = printer
    c = edge
    assert c.residual_ratio >= CUT
    spec = specs[EDGE]
    plain = verify_move(cs, PointToPoint(spec.start, spec.target, c.scurve.duration_s,
                                         "scurve"))[0]
    assert plain.residual_vibration == pytest.approx(c.scurve.residual_m, rel=1e-9)
    # the S-curve found at the shaped residual has it, and is longer than T
    found = c.scurve_at_shaped_residual
    assert found.residual_m <= c.shaped.residual_m and found.duration_s > c.shaped.duration_s


def test_move_times_come_from_the_drive(edge, printer, specs):
    """T_base keeps the drive within MOVE_FRACTION; 2 % faster exceeds it (full simulation)."""
    _, cs, limits, _ = printer
    spec, c = specs[EDGE], edge

    def ratio(t: float) -> float:
        return _ratio(verify_move(cs, PointToPoint(spec.start, spec.target, t, "scurve"))[0],
                      limits)

    assert c.base_time_s > c.delay_s  # the drive sets the base (not the delay's floor)
    assert ratio(c.base_time_s) <= motion.MOVE_FRACTION * (1.0 + PEAK_SLACK)
    assert ratio(c.base_time_s * (1.0 - 2.0 * motion.DRIVE_RTOL)) > motion.MOVE_FRACTION
    # every compared move stays inside the drive's voltage (a saturated drive rings)
    for m in (c.scurve, c.shaped):
        assert m.peak_voltage_v < limits.voltage_v * motion.DRIVE_FRACTION


def test_plan_meets_its_bound_and_beats_the_scurve_by_a_quarter(edge, printer, specs):
    """The plan meets its bound on the simulation; S-curves up to T_plan / 0.75 miss it."""
    _, cs, limits, _ = printer
    p = edge.planned
    assert p is not None and p.met
    assert p.move.residual_m <= limits.residual_m
    assert p.move.peak_voltage_v <= limits.voltage_v and p.move.peak_current_a <= limits.current_a
    assert p.time_saving >= SAVING
    # independently of the search's bracket: S-curves at times up to T_plan / (1 - SAVING)
    # all ring more than the plan
    spec = specs[EDGE]
    for t in np.geomspace(edge.drive_time_s, p.move.duration_s / (1.0 - SAVING), 5):
        check = verify_move(cs, PointToPoint(spec.start, spec.target, float(t), "scurve"))[0]
        assert check.residual_vibration > p.move.residual_m, t


def test_figure_is_a_png_with_content(edge, printer, tmp_path):
    """Both axes drawn, the planned bars too; a PNG with content."""
    import matplotlib.image

    _, _, limits, poses = printer
    result = motion.MotionComparison("velocity", limits, 0.1, poses,
                                     (edge, dataclasses.replace(edge, planned=None)))
    fig = figures.move_comparison(result.to_dict())
    ax_t, ax_r = fig.axes
    assert len(ax_t.patches) == 4 + 2 and len(ax_r.patches) == 2 * 2
    assert ax_r.get_yscale() == "log"
    lo, hi = ax_r.get_ylim()
    residuals = [1e6 * m.residual_m for m in (edge.scurve, edge.shaped)]
    assert hi / lo >= 100.0 and all(lo <= r <= hi for r in residuals)
    path = save_figure(fig, tmp_path / "motion.png", dpi=figures.DPI)
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE and len(data) > 5000
    assert matplotlib.image.imread(path)[..., :3].std() > 0.05


def test_summary_entry_round_trips_through_json(edge, printer):
    """Strict JSON, every number back as it was; the table has a row per move."""
    _, _, limits, poses = printer
    entry = motion.MotionComparison("velocity", limits, 0.1, poses,
                                    (edge, dataclasses.replace(edge, planned=None))).to_dict()
    back = json.loads(json_text(jsonable(entry)))
    assert back == jsonable(entry)
    assert back["moves"][0]["planned"]["time_saving"] == pytest.approx(
        edge.planned.time_saving, rel=1e-15)
    assert back["moves"][1]["planned"] is None
    header, rows = motion.table(back)
    assert len(rows) == 2 and all(len(r) == len(header) for r in rows)
    assert rows[1][-1] == "-"


def test_urdf_robot_gets_a_reason_and_bad_counts_are_refused(tmp_path):
    """A [robot] urdf robot has no box: a not-applicable reason, and the API refuses it."""
    rotary, generic = rotary_and_urdf(tmp_path)
    params = load_robot_file(generic)
    reason = motion.not_applicable(params)
    assert reason is not None and "urdf" in reason
    with pytest.raises(ConfigError, match="workspace box"):
        motion.compare_moves(params)
    assert motion.not_applicable(load_robot_file(rotary)) is None
    for bad in (0, 5, 1.5):
        with pytest.raises(ConfigError, match="moves"):
            motion.comparison_moves(load_robot_file(rotary), bad)
