r"""S-curve, input-shaped and planned moves compared on any robot (beyond the paper).

**The moves** come from the robot's own workspace (:func:`comparison_moves`): with
``h`` the smallest half-width of the robot kind's default box
(:func:`~pinflex.sweep.workspace_map.kind_box`) about its home pose, a short and a
long move along x through the home pose (``2 SHORT h`` and ``2 LONG h`` long), a
short move across the x side at ``EDGE h`` from the home pose, and a long move
between the y and x sides at ``EDGE h`` (the printer example's rim diagonal). A move
the robot cannot take everywhere (:mod:`pinflex.motion.reach`) is shrunk about its
centre to the largest reachable scale. A ``[robot] urdf`` robot has no default box:
:func:`not_applicable` says so, and the report leaves the section out.

**The move time** comes from the drive, never from one robot's numbers: for each
move, ``T_drive`` is the least time at which the straight S-curve keeps its measured
peak armature voltage, current and motor speed within :data:`DRIVE_FRACTION` of the
robot file's ``[drive]`` limits on the nonlinear simulation (a saturated drive
rings far beyond the linear model, shaped or not: a 113 mm move at the printer's
edge in 0.2 s clips its 24 V and rings 20x more than the model says). The shaper
designed for the move (:func:`~pinflex.motion.shaping.shape_move`, over the move
and the reachable working grid of ``pinflex shape``) adds the delay ``d``. The
shaped move's base is the least S-curve time ``T_base`` within
:data:`MOVE_FRACTION` of the limits, or ``d`` if that is longer (a base shorter
than its shaper makes the shaped move a train of near-steps, each exciting the
modes the shaper does not cover: on the rotary Delta, a 57 ms shaper on a 6 ms
base rings more than the plain S-curve); the comparison's move time is
``T = T_base + d``.

**What is compared**, every figure measured on the nonlinear coupled simulation
(compiled RK4, :func:`~pinflex.motion.shaping.verify_move`):

* residual vibration at equal move time: the plain S-curve of time ``T`` against the
  shaped move, the S-curve of ``T - d`` (= ``T_base``) convolved with the shaper,
  which also arrives at ``T``;
* move time at equal residual vibration: the shortest straight S-curve, no faster
  than ``T_drive``, whose residual is at most the shaped move's
  (:func:`~pinflex.motion.planning.shortest_scurve`), against ``T``;
* the planned move (:func:`~pinflex.motion.planning.plan_move` to
  :data:`PLAN_BOUND_M` within the drive's limits) against the shortest S-curve with
  its measured residual;
* the peak current and voltage of every one of these moves.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

import numpy as np

from pinflex.coupled.simulate import CHUNK_INTERVALS, reference_function, simulate
from pinflex.coupled.system import CoupledSystem
from pinflex.exceptions import ConfigError
from pinflex.flexible.robot import robot_of
from pinflex.motion.plan_defaults import DEFAULT_INTERVALS
from pinflex.motion.planning import (
    PLAN_MARGIN,
    TIME_RTOL,
    MotionLimits,
    plan_move,
    shortest_scurve,
)
from pinflex.motion.reach import first_unreachable, largest_scale
from pinflex.motion.shaping import (
    MoveCheck,
    ShapedTrajectory,
    drive_peaks,
    grid_duration,
    shape_move,
    verify_move,
)
from pinflex.motion.trajectories import PointToPoint
from pinflex.robot_file import RobotFile
from pinflex.sweep.workspace_map import kind_box, reachable_grid

MOVE_NAMES = ("short, centre", "long, centre", "short, edge", "long, edge")
"""The moves of the comparison, in order (``moves = n`` takes the first ``n``)."""

SHORT = 0.05
"""Half length of a short move, in half-widths ``h`` of the workspace box [-]."""

LONG = 0.25
"""Half length of the long centre move, in half-widths ``h`` [-]."""

EDGE = 0.5
"""Distance of the edge moves from the home pose, in half-widths ``h`` [-]."""

REACH_MARGIN = 0.9
"""A move that leaves the workspace is shrunk to this fraction of its largest reachable
scale (its ends off the boundary, where the modes change fastest) [-]."""

PATH_SAMPLES = 41
"""Points of a move checked against the robot's reach."""

DRIVE_FRACTION = PLAN_MARGIN
"""Share of each drive limit (voltage, current, motor speed) that the fastest S-curve
may use on the simulation: the planner's own first-round margin [-]."""

MOVE_FRACTION = 0.5
"""Share of each drive limit that the shaped move's base S-curve uses: the comparison's
move time is the least S-curve time within it plus the shaper's delay [-]."""

SAMPLE_RATE_HZ = 5000.0
"""Output rate of the drive-limit simulations [Hz] (:func:`verify_move`'s, one compiled
integrator for both)."""

DRIVE_RTOL = 0.02
"""Relative width of the bisection bracket of the drive-limited time [-]."""

FIRST_TIME_S = 0.1
"""First S-curve time the drive-limited search tries [s] (then halves or doubles)."""

MAX_DOUBLINGS = 12
"""Halvings or doublings allowed to bracket the drive-limited time."""

SEARCH_FACTOR = 10.0
"""The S-curve searches at equal residual go up to this multiple of the move time ``T``
(at the plan's residual: of the longer of ``T`` and the plan's time) [-]."""

PLAN_BOUND_M = 2e-6
"""Residual vibration bound of the planned moves [m]."""

DEFAULT_GRID = (3, 3, 2)
"""Working grid (points along x, y, z, :func:`workspace_poses`) the shapers must cover."""

DEFAULT_SCAN = 10
"""S-curve times scanned before the bisection of an equal-residual search."""


@dataclass(frozen=True)
class ComparisonSize:
    """How much of the comparison runs.

    Attributes:
        moves: how many moves of :data:`MOVE_NAMES`, from the first.
        plans: whether each move is also planned (tens of seconds each).
        scan: S-curve times scanned by the equal-residual searches.
        rtol: relative width of their final bisection bracket [-].
        grid: the working grid (points along x, y, z, :func:`workspace_poses`) the
            shapers cover.
        intervals: jerk intervals of the planned moves.
    """

    moves: int = len(MOVE_NAMES)
    plans: bool = True
    scan: int = DEFAULT_SCAN
    rtol: float = TIME_RTOL
    grid: tuple[int, int, int] = DEFAULT_GRID
    intervals: int = DEFAULT_INTERVALS


FULL = ComparisonSize()
"""Every move, with plans."""

REDUCED = ComparisonSize(moves=1, plans=False, scan=4, rtol=0.05)
"""The first move without a plan, coarser searches (seconds: tests, quick looks)."""


@dataclass(frozen=True)
class MoveSpec:
    """A move of the comparison.

    Attributes:
        name: one of :data:`MOVE_NAMES`.
        start, target: end-effector poses [m].
        scale: the fraction of the nominal move kept to stay reachable [-].
    """

    name: str
    start: np.ndarray
    target: np.ndarray
    scale: float = 1.0

    @property
    def distance(self) -> float:
        """Length of the move [m]."""
        return float(np.linalg.norm(self.target - self.start))


@dataclass(frozen=True)
class Measured:
    """One move measured on the nonlinear simulation.

    Attributes:
        duration_s: move time (to arrival) [s].
        residual_m: residual vibration after arrival [m] (NaN: no such S-curve).
        peak_current_a: largest motor current [A].
        peak_voltage_v: largest armature voltage [V].
        peak_motor_speed_rad_s: largest motor speed [rad/s].
    """

    duration_s: float
    residual_m: float
    peak_current_a: float
    peak_voltage_v: float
    peak_motor_speed_rad_s: float

    @classmethod
    def of(cls, duration: float, check: MoveCheck) -> Measured:
        """From a :class:`~pinflex.motion.shaping.MoveCheck` of a move of ``duration`` [s]."""
        return cls(duration, check.residual_vibration, check.peak_current, check.peak_voltage,
                   check.peak_motor_speed)

    @classmethod
    def of_search(cls, found: dict[str, float]) -> Measured:
        """From a :func:`~pinflex.motion.planning.shortest_scurve` result."""
        return cls(found["duration_s"], found["residual_m"], found["peak_current_a"],
                   found["peak_voltage_v"], found["peak_motor_speed_rad_s"])


@dataclass(frozen=True)
class Planned:
    """The planned move and the S-curve with its residual.

    Attributes:
        move: the plan measured on the simulation.
        met: whether the plan met every limit on the simulation.
        scurve: the shortest S-curve (no faster than the drive allows) with the plan's
            residual (``duration_s`` NaN: none up to ``searched_up_to_s``).
        searched_up_to_s: the longest S-curve tried [s].
    """

    move: Measured
    met: bool
    scurve: Measured
    searched_up_to_s: float

    @property
    def time_saving(self) -> float:
        """``1 - T_planned / T_S-curve`` at the plan's residual [-] (NaN: no S-curve found)."""
        return 1.0 - self.move.duration_s / self.scurve.duration_s


@dataclass(frozen=True)
class MoveComparison:
    """The comparison of one move.

    Attributes:
        move: the move.
        drive_time_s: ``T_drive``, the fastest S-curve within :data:`DRIVE_FRACTION` of
            the drive's limits (where the equal-residual searches start) [s].
        base_time_s: the shaped move's base: the fastest S-curve within
            :data:`MOVE_FRACTION` of them, or the shaper's delay if that is longer [s].
        shaper: kind of the shaper designed for the move.
        shaper_frequencies_hz: its design frequencies [Hz].
        delay_s: the delay it adds [s].
        scurve: the plain S-curve of the move time ``T = T_drive + delay``.
        shaped: the S-curve of ``T - delay`` convolved with the shaper (arrives at ``T``).
        scurve_at_shaped_residual: the shortest S-curve with the shaped move's residual
            (``duration_s`` NaN: none up to ``searched_up_to_s``).
        searched_up_to_s: the longest S-curve tried [s].
        planned: the planned move (None: plans not run).
    """

    move: MoveSpec
    drive_time_s: float
    base_time_s: float
    shaper: str
    shaper_frequencies_hz: tuple[float, ...]
    delay_s: float
    scurve: Measured
    shaped: Measured
    scurve_at_shaped_residual: Measured
    searched_up_to_s: float
    planned: Planned | None

    @property
    def residual_ratio(self) -> float:
        """S-curve over shaped residual at equal move time [-]."""
        return self.scurve.residual_m / self.shaped.residual_m

    @property
    def shaped_time_saving(self) -> float:
        """``1 - T / T_S-curve`` at the shaped move's residual [-] (NaN: no S-curve found)."""
        return 1.0 - self.shaped.duration_s / self.scurve_at_shaped_residual.duration_s


@dataclass(frozen=True)
class MotionComparison:
    """The comparison on one robot.

    Attributes:
        loop: the servo configuration.
        limits: the drive's limits and the plans' residual bound.
        half_width_m: ``h``, the smallest half-width of the workspace box [m].
        workspace_poses: the reachable grid poses the shapers cover (n, 3) [m].
        moves: one comparison per move.
    """

    loop: str
    limits: MotionLimits
    half_width_m: float
    workspace_poses: np.ndarray
    moves: tuple[MoveComparison, ...]

    def to_dict(self) -> dict:
        """Every number, as plain data (the report's ``motion`` entry)."""
        moves = []
        for m in self.moves:
            planned = None
            if m.planned is not None:
                planned = {**asdict(m.planned.move), "met": m.planned.met,
                           "scurve_at_planned_residual": asdict(m.planned.scurve),
                           "searched_up_to_s": m.planned.searched_up_to_s,
                           "time_saving": m.planned.time_saving}
            moves.append({
                "name": m.move.name, "start_m": m.move.start.tolist(),
                "target_m": m.move.target.tolist(), "distance_m": m.move.distance,
                "reach_scale": m.move.scale, "drive_time_s": m.drive_time_s,
                "base_time_s": m.base_time_s,
                "shaper": m.shaper, "shaper_frequencies_hz": list(m.shaper_frequencies_hz),
                "delay_s": m.delay_s, "scurve": asdict(m.scurve), "shaped": asdict(m.shaped),
                "residual_ratio": m.residual_ratio,
                "scurve_at_shaped_residual": asdict(m.scurve_at_shaped_residual),
                "shaped_time_saving": m.shaped_time_saving,
                "searched_up_to_s": m.searched_up_to_s, "planned": planned})
        lim = self.limits
        return {"loop": self.loop, "drive_fraction": DRIVE_FRACTION,
                "move_fraction": MOVE_FRACTION,
                "limits": {"voltage_v": lim.voltage_v, "current_a": lim.current_a,
                           "motor_speed_rad_s": lim.motor_speed_rad_s,
                           "plan_residual_m": lim.residual_m},
                "half_width_m": self.half_width_m,
                "workspace_poses": len(self.workspace_poses), "moves": moves}


def not_applicable(params: RobotFile) -> str | None:
    """Why the comparison cannot run on this robot (None: it can).

    It needs the kind's default workspace box (a ``[robot] urdf`` robot has none) and
    the ``[drive]`` limits.
    """
    try:
        kind_box(params)
    except ConfigError:
        return ("a [robot] urdf robot has no default workspace box to take the moves "
                "from")
    drive = getattr(params, "drive", None)
    if drive is None or not all(hasattr(drive, k) for k in ("supply_voltage", "max_current",
                                                            "max_motor_speed")):
        return "the robot file has no [drive] limits to bound the moves"
    return None


def _half_width(box: np.ndarray, home: np.ndarray) -> float:
    h = min(box[0, 1] - home[0], home[0] - box[0, 0], box[1, 1] - home[1], home[1] - box[1, 0])
    if not h > 0.0:
        raise ConfigError(f"the workspace box {box.tolist()} m does not hold the home pose "
                          f"{home.tolist()} m inside it in x and y", key="bounds")
    return float(h)


def comparison_moves(params: RobotFile, count: int = len(MOVE_NAMES)) -> tuple[list[MoveSpec],
                                                                                float]:
    """The first ``count`` moves of :data:`MOVE_NAMES` on this robot, and ``h`` [m].

    Raises:
        ConfigError: a robot without a default workspace box, or ``count`` out of range.
    """
    if not (isinstance(count, int) and 1 <= count <= len(MOVE_NAMES)):
        raise ConfigError(f"moves = {count!r}: must be a whole number in [1, "
                          f"{len(MOVE_NAMES)}]", key="moves")
    robot = robot_of(params)
    home = np.asarray(robot.home_pose, dtype=float)
    h = _half_width(kind_box(params), home)
    ex, ey = np.eye(3)[0], np.eye(3)[1]
    nominal = {
        "short, centre": (home - SHORT * h * ex, home + SHORT * h * ex),
        "long, centre": (home - LONG * h * ex, home + LONG * h * ex),
        "short, edge": (home + EDGE * h * ex - SHORT * h * ey,
                        home + EDGE * h * ex + SHORT * h * ey),
        "long, edge": (home - EDGE * h * ey, home + EDGE * h * ex),
    }
    out = []
    s = np.linspace(0.0, 1.0, PATH_SAMPLES)[:, None]
    for name in MOVE_NAMES[:count]:
        a, b = nominal[name]
        centre = 0.5 * (a + b)

        def points(k: float, a: np.ndarray = a, b: np.ndarray = b,
                   centre: np.ndarray = centre) -> np.ndarray:
            return centre + k * ((a + s * (b - a)) - centre)

        if first_unreachable(robot, centre[None]) is not None:
            raise ConfigError(f"the {name} move's centre {centre.tolist()} m is outside the "
                              "robot's workspace: its kind's box does not fit its reach",
                              key="moves")
        scale = 1.0
        if first_unreachable(robot, points(1.0)) is not None:
            scale = REACH_MARGIN * largest_scale(robot, points, "moves", float(count))
        out.append(MoveSpec(name, centre + scale * (a - centre), centre + scale * (b - centre),
                            scale))
    return out, h


def workspace_poses(params: RobotFile, shape: tuple[int, int, int] = DEFAULT_GRID
                    ) -> np.ndarray:
    """The reachable points (n, 3) [m] of the robot's working grid of ``shape``.

    The grid of ``pinflex shape`` (:func:`~pinflex.sweep.workspace_map.reachable_grid`
    over its default :func:`~pinflex.sweep.workspace_map.working_box`).
    """
    return reachable_grid(params, shape)


class _DriveSearch:
    """S-curve times of one move against the drive's limits, each simulation kept."""

    def __init__(self, cs: CoupledSystem, move: MoveSpec, limits: MotionLimits) -> None:
        self.cs, self.move, self.limits = cs, move, limits
        self.ratios: dict[float, float] = {}

    def ratio(self, t: float) -> float:
        """The largest drive peak over its limit of the S-curve of ``t`` [s].

        Simulated (nonlinear, RK4) over the move and as long again after it (the
        servo's catching up after arrival; at least one compiled chunk of
        :data:`~pinflex.coupled.simulate.CHUNK_INTERVALS` samples, so that every
        simulation reuses one compiled integrator), not through the residual window.
        """
        if t not in self.ratios:
            op = self.cs.operating_point(self.move.start)
            move = PointToPoint(self.move.start, self.move.target, t, "scurve")
            span = max(2.0 * t, CHUNK_INTERVALS / SAMPLE_RATE_HZ)  # one compiled chunk size
            res = simulate(self.cs, grid_duration(span, SAMPLE_RATE_HZ), op,
                           reference_function(self.cs, op, move), sample_rate_hz=SAMPLE_RATE_HZ,
                           jit=True, method="rk4")
            current, voltage, speed, _ = drive_peaks(self.cs, res.y)
            lim = self.limits
            self.ratios[t] = max(voltage / lim.voltage_v, current / lim.current_a,
                                 speed / lim.motor_speed_rad_s)
        return self.ratios[t]

    def least_time(self, fraction: float, rtol: float) -> float:
        """The least time [s] whose ratio is at most ``fraction``, to ``rtol``."""
        t = FIRST_TIME_S
        for _ in range(MAX_DOUBLINGS + 1):
            ok = [u for u, r in self.ratios.items() if r <= fraction]
            if ok:
                hi = min(ok)
                below = [u for u, r in self.ratios.items() if r > fraction and u < hi]
                if below:
                    lo = max(below)
                    break
                t = 0.5 * hi
            elif self.ratios:
                t = 2.0 * max(self.ratios)
            self.ratio(t)
        else:
            raise ConfigError(
                f"the {self.move.name} move ({self.move.distance:.3g} m) keeps the drive "
                f"{'below' if ok else 'above'} {fraction:g} of its limits at every time "
                f"tried (down to {min(self.ratios):.3g} s, up to {max(self.ratios):.3g} s): "
                "the [drive] limits do not bound this move", key="drive")
        while hi - lo > rtol * hi:
            mid = math.sqrt(lo * hi)
            if self.ratio(mid) <= fraction:
                hi = mid
            else:
                lo = mid
        return hi


def drive_limited_time(cs: CoupledSystem, move: MoveSpec, limits: MotionLimits,
                       fractions: Sequence[float] = (DRIVE_FRACTION,),
                       rtol: float = DRIVE_RTOL) -> list[float]:
    """Per fraction, the least S-curve time [s] whose measured drive peaks stay within it.

    The peaks (armature voltage, current and motor speed over their limits, the
    largest, measured on the nonlinear simulation) fall as the move slows; each time is
    bracketed by halving or doubling from :data:`FIRST_TIME_S` (the simulations of
    earlier fractions reused), then bisected geometrically to ``rtol``.

    Raises:
        ConfigError: even a slow move (or the robot holding its pose) uses more, or
            the fastest move bracketed uses less (the drive does not limit it).
    """
    search = _DriveSearch(cs, move, limits)
    return [search.least_time(f, rtol) for f in fractions]


def compare_move(cs: CoupledSystem, move: MoveSpec, limits: MotionLimits,
                 workspace: np.ndarray, plan: bool = True, scan: int = DEFAULT_SCAN,
                 intervals: int = DEFAULT_INTERVALS, rtol: float = TIME_RTOL
                 ) -> MoveComparison:
    """The S-curve, the shaped and (``plan``) the planned move of ``move`` compared.

    Args:
        cs: the coupled system.
        move: the move.
        limits: the drive's limits and the plan's residual bound.
        workspace: further poses (n, 3) [m] the shaper must cover.
        plan: whether to plan the move (tens of seconds each).
        scan: S-curve times scanned by the equal-residual searches.
        intervals: jerk intervals of the planned move.
        rtol: relative width of the searches' final bisection bracket [-].
    """
    t_drive, t_base = drive_limited_time(cs, move, limits, (DRIVE_FRACTION, MOVE_FRACTION))
    # the modes along the move and their directions do not depend on its time (an
    # S-curve's poses at equal fractions of its time are the same)
    fastest = PointToPoint(move.start, move.target, t_base, "scurve")
    design = shape_move(cs, fastest, workspace_poses=workspace).design
    delay = design.added_delay
    t_base = max(t_base, delay)
    total = t_base + delay
    plain = PointToPoint(move.start, move.target, total, "scurve")
    shaped = ShapedTrajectory(PointToPoint(move.start, move.target, total - delay, "scurve"),
                              design.shaper)
    plain_m = Measured.of(plain.duration, verify_move(cs, plain)[0])
    shaped_m = Measured.of(shaped.duration, verify_move(cs, shaped)[0])
    def search(residual: float, t_max: float) -> Measured:
        return Measured.of_search(shortest_scurve(cs, move.start, move.target, residual,
                                                  t_min=t_drive, t_max=t_max, scan=scan,
                                                  rtol=rtol))

    planned = None
    if plan:
        p = plan_move(cs, move.start.tolist(), move.target.tolist(), limits,
                      intervals=intervals)
        t_plan = SEARCH_FACTOR * max(total, p.duration)
        planned = Planned(Measured.of(p.duration, p.check), p.met,
                          search(p.check.residual_vibration, t_plan), t_plan)
    t_max = SEARCH_FACTOR * total
    return MoveComparison(move, t_drive, t_base, design.kind,
                          tuple(design.shaper.frequencies_hz), delay, plain_m, shaped_m,
                          search(shaped_m.residual_m, t_max), t_max, planned)


def compare_moves(params: RobotFile, loop: str = "position", size: ComparisonSize = FULL,
                  bound_m: float = PLAN_BOUND_M,
                  progress: Callable[[str], None] | None = None) -> MotionComparison:
    """The comparison of the first ``size.moves`` moves of :data:`MOVE_NAMES` on a robot.

    Args:
        params: the robot file (any kind with a default workspace box and ``[drive]``
            limits: :func:`not_applicable`).
        loop: the servo configuration.
        size: how much runs (:data:`FULL`, :data:`REDUCED`).
        bound_m: residual vibration bound of the plans [m].
        progress: called with each move's name before it runs.

    Raises:
        ConfigError: the robot has no default box or no drive limits, or bad arguments.
    """
    reason = not_applicable(params)
    if reason is not None:
        raise ConfigError(f"the move comparison needs a workspace box and drive limits: "
                          f"{reason}", key="robot")
    cs = CoupledSystem(params, loop)
    limits = MotionLimits.from_robot(cs, bound_m)
    specs, h = comparison_moves(params, size.moves)
    poses = workspace_poses(params, size.grid)
    out = []
    for spec in specs:
        if progress is not None:
            progress(spec.name)
        out.append(compare_move(cs, spec, limits, poses, size.plans, size.scan, size.intervals,
                                size.rtol))
    return MotionComparison(loop, limits, h, poses, tuple(out))


def table(entry: dict) -> tuple[list[str], list[list]]:
    """Header and rows of the comparison (:meth:`MotionComparison.to_dict` form).

    Times in ms, residuals in um, currents in A, voltages in V.
    """
    header = ["move", "length [mm]", "shaper", "delay [ms]", "T [ms]",
              "S-curve residual at T [um]", "shaped residual at T [um]",
              "S-curve T at shaped residual [ms]", "I S-curve / shaped [A]",
              "U S-curve / shaped [V]", "planned T [ms]", "planned residual [um]",
              "S-curve T at planned residual [ms]", "I / U planned [A, V]"]
    rows = []
    for m in entry["moves"]:
        p = m["planned"]
        found = m["scurve_at_shaped_residual"]["duration_s"]
        plan_cols: list = ["-", "-", "-", "-"]
        if p is not None:
            at = p["scurve_at_planned_residual"]["duration_s"]
            plan_cols = [_ms(p["duration_s"]) + ("" if p["met"] else " (exceeds a limit)"),
                         f"{1e6 * p['residual_m']:.3g}",
                         _ms(at) if math.isfinite(at) else f"> {_ms(p['searched_up_to_s'])}",
                         f"{p['peak_current_a']:.3g} / {p['peak_voltage_v']:.3g}"]
        rows.append([m["name"], f"{1e3 * m['distance_m']:.3g}", m["shaper"],
                     f"{1e3 * m['delay_s']:.3g}", _ms(m["shaped"]["duration_s"]),
                     f"{1e6 * m['scurve']['residual_m']:.3g}",
                     f"{1e6 * m['shaped']['residual_m']:.3g}",
                     _ms(found) if math.isfinite(found) else f"> {_ms(m['searched_up_to_s'])}",
                     f"{m['scurve']['peak_current_a']:.3g} / "
                     f"{m['shaped']['peak_current_a']:.3g}",
                     f"{m['scurve']['peak_voltage_v']:.3g} / "
                     f"{m['shaped']['peak_voltage_v']:.3g}", *plan_cols])
    return header, rows


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.4g}"


def text_table(entry: dict, names: Sequence[str] | None = None) -> str:
    """The comparison as an aligned plain-text table (one line per move)."""
    header, rows = table(entry)
    names = header if names is None else list(names)
    widths = [max(len(str(c)) for c in col) for col in zip(names, *rows, strict=True)]
    lines = ["  ".join(str(c).rjust(w) for c, w in zip(r, widths, strict=True))
             for r in (names, *rows)]
    return "\n".join(lines)


__all__ = ["DRIVE_FRACTION", "FULL", "MOVE_FRACTION", "MOVE_NAMES", "PLAN_BOUND_M", "REDUCED",
           "ComparisonSize", "Measured", "MotionComparison",
           "MoveComparison", "MoveSpec", "Planned", "compare_move", "compare_moves",
           "comparison_moves", "drive_limited_time", "not_applicable",
           "table", "text_table", "workspace_poses"]
