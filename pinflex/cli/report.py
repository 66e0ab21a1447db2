"""``pinflex report``: the paper's section-4 analysis (Figures 14-24, table) as PNGs, summary."""

from __future__ import annotations

import argparse

from pinflex.cli.common import add_config, check_outputs, emit, parameters
from pinflex.cli.progress import add_progress_option, progress_bar


def register(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``report`` command."""
    p = subparsers.add_parser(
        "report",
        description=(
            "Run the analysis of section 4 of Wang et al. (Appl. Sci. 2025, 15, 5471) on a "
            "robot: closed-loop FRFs of the velocity and position loops without the mechanism "
            "(Figs. 14, 17), step responses with the mechanism and their PSDs (Figs. 15, 16, "
            "18, 19), the swept sine and the platform's z FRF with its two resonances (Figs. "
            "20, 21), the platform PSDs for the gain sets (Figs. 23, 24), the frequency table "
            "against the paper's 20-sim and ADAMS values, a calibration to each of the two "
            "pairs, and the paper's trends checked one by one. Writes PNG figures, "
            "summary.json, summary.md and the calibrated robot files into DIR; one progress "
            "line per stage on standard error. Any robot kind: on a robot that is not the "
            "paper's linear Delta, the same analysis at its home pose with the paper's pattern "
            "of gain sets around its own gains and the platform x, y and z resonances in the "
            "frequency table, without the paper's columns, calibrations or trend verdicts "
            "(summary.json's not_applicable says why; Figures 14 and 17 need a lumped load, "
            "which a [robot] urdf robot lacks). Beyond the paper: the controller tuning and "
            "a comparison of moves (short and long, centre and edge of the workspace): the "
            "S-curve, the S-curve with the pinflex shaper designed for it, and the planned "
            "move, their move time at equal residual vibration, residual at equal move time "
            "and peak current and voltage, measured on the nonlinear simulation "
            "(motion_comparison.png; not on a [robot] urdf robot, which has no default "
            "workspace box)."
        ),
    )
    add_config(p)
    p.add_argument("--out", required=True, metavar="DIR", help="output directory (created)")
    p.add_argument("--resolution", choices=("full", "reduced", "quick"), default="full",
                   help="frequency and time grids (reduced: coarser, for quick checks, one "
                        "move compared without a plan; quick: coarser still, up to 700 Hz, "
                        "no tuning and no move comparison, for tests)")
    p.add_argument("--json", action="store_true",
                   help="print the summary as one JSON object on standard output")
    add_progress_option(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex report``."""
    check_outputs(args, {"--out": args.out}, directories=("--out",))
    params = parameters(args)
    from pinflex.report.runner import STAGES, run_report

    bar = progress_bar(args, "stages", prefix="pinflex report")

    def progress(k: int, n: int, name: str, elapsed: float) -> None:
        if bar is not None:
            bar.update(k - 1, n, name, milestone=True)

    summary = run_report(params, args.out, args.resolution, progress,
                         config_name=args.config or "reference robot")
    if bar is not None:
        bar.update(len(STAGES), len(STAGES), "done")
    verdicts = (", ".join(f"{t['figure']}: {t['verdict']}" for t in summary["trends"])
                or "not judged (they are the paper's claims about its robot)")
    text = (f"wrote {len(summary['figures'])} figures, summary.json and summary.md to "
            f"{args.out} in {summary['wall_time_s']:.1f} s\ntrends: {verdicts}")
    emit(args, summary, text)
    return 0
