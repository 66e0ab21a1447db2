"""S-curve, input-shaped and planned moves compared: time, residual vibration, current.

A thin caller of `pinflex.report.motion` (the same comparison as the section
"moves" of `pinflex report`), on the printer-like Delta by default. For a short
and a long move at the centre and at the edge of the robot's workspace (taken
from its kind's workspace box and its reach), each with the pinflex shaper
designed for it (the modes its direction excites along it and over a
workspace grid, `pinflex.motion.shaping`):

* **move time**: `T_base` is the least S-curve time whose peak armature voltage,
  current and motor speed stay within half of the robot file's `[drive]`
  limits on the nonlinear simulation (or the shaper's delay, if that is
  longer); the comparison's move time is `T = T_base + delay`, the shaper's
  delay added. Every move stays inside the
  drive's voltage: a saturated drive rings far beyond the linear model, shaped
  or not (a 113 mm move at the printer's edge in 0.2 s clips its 24 V and rings
  20x more than the model predicts);
* **residual vibration at equal move time**: the S-curve of duration `T` against
  the shaped S-curve whose base is shortened by the shaper's delay
  (`T - delay = T_base`), so that both arrive at `T`;
* **move time at equal residual vibration**: the shortest S-curve whose
  residual is no larger than the shaped move's, against `T` (searched from the
  fastest S-curve within 90 % of the drive's limits up to 10 `T`; "> X" when
  none up to X ms has it);
* **peak current and voltage** of each;
* the **planned move** (`pinflex.motion.planning`, residual bound 2 um, the
  drive's limits) against the shortest S-curve with its measured residual, and
  the plan's peak current and voltage.

Every figure is measured on the nonlinear coupled simulation (compiled RK4).

Run: `python examples/motion_comparison.py [ROBOT.toml | rotary] [--loop LOOP]
[--reduced]`. The default robot is `examples/printer_delta.toml` with its velocity
loop (its header says why); another robot runs the position loop unless `--loop`
says otherwise. The whole set with plans takes minutes (every planned move is
tens of seconds; the first run also compiles the simulation, then it is cached);
`--reduced` compares the first move without a plan, with coarser searches
(seconds; `pinflex report --resolution reduced` runs the same).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from pinflex.report.motion import FULL, REDUCED, compare_moves, text_table
from pinflex.robot_file import load_robot_file, robot_file_from_dict

PRINTER = Path(__file__).resolve().parent / "printer_delta.toml"

def main() -> None:
    """Print the comparison table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("robot", nargs="?", default=None,
                   help="robot file, or 'rotary' (default: the printer-like Delta)")
    p.add_argument("--loop", choices=("velocity", "position"), default=None,
                   help="servo configuration (default: velocity on the printer, else position)")
    p.add_argument("--reduced", action="store_true", help="the first move only, no plan")
    args = p.parse_args()
    if args.robot == "rotary":
        params = robot_file_from_dict({"robot": {"kind": "rotary_delta"}})
    else:
        params = load_robot_file(PRINTER if args.robot is None else args.robot)
    loop = args.loop or ("velocity" if args.robot is None else "position")
    result = compare_moves(params, loop, REDUCED if args.reduced else FULL).to_dict()
    limits = result["limits"]
    print(f"{args.robot or PRINTER.name}, {loop} loop; drive limits {limits['voltage_v']:g} V, "
          f"{limits['current_a']:g} A, {limits['motor_speed_rad_s']:g} rad/s; times [ms], "
          "residuals [um] (nonlinear simulation)")
    print(text_table(result))


if __name__ == "__main__":
    main()
