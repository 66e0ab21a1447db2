"""``pinflex map``: natural frequencies over the workspace, resumable, with a figure."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from pinflex.cli.common import add_config, emit, fmt, parameters
from pinflex.cli.sweep_options import add_sweep_options, check_sweep_outputs, run_resumable
from pinflex.sweep.defaults import DEFAULT_MARGIN


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``map`` command."""
    p = sub.add_parser(
        "map",
        description="Natural frequencies [Hz] (mechanical, or the closed-loop coupled modes "
        "with --coupled) at every point of an NX x NY x NZ grid over the workspace, "
        "unreachable points recorded as such. Written to a Parquet file incrementally: "
        "rerunning the same command resumes where an interrupted run stopped. Draws "
        "slices of f1 with the lowest point marked (PNG).",
    )
    add_config(p)
    p.add_argument("--grid", nargs=3, type=int, required=True, metavar=("NX", "NY", "NZ"),
                   help="grid points along x, y, z")
    p.add_argument("--bounds", nargs=6, type=float, default=None,
                   metavar=("XMIN", "XMAX", "YMIN", "YMAX", "ZMIN", "ZMAX"),
                   help="grid box [m]; default: the robot kind's box (linear Delta: where the "
                   "rods stand at least --margin high, z from -0.05 to 0.05; rotary Delta: the "
                   "home pose +- half the arm length); a [robot] urdf robot needs --bounds")
    p.add_argument("--margin", type=float, default=DEFAULT_MARGIN,
                   help="smallest rod height [m] inside the default box "
                   f"(default {DEFAULT_MARGIN})")
    figure = p.add_mutually_exclusive_group()
    figure.add_argument("--figure", metavar="PNG", default=None,
                        help="figure file (default: FILE with the suffix .png)")
    figure.add_argument("--no-figure", action="store_true", help="draw no figure")
    add_sweep_options(p, "points")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run ``pinflex map``."""
    import numpy as np
    import pyarrow.compute as pc

    from pinflex.sweep.workspace_map import make_grid, save_map_figure, workspace_map

    check_sweep_outputs(args)
    out = Path(args.out)
    figure = None if args.no_figure else Path(args.figure or out.with_suffix(".png"))
    figure_option = "--figure" if args.figure else "--figure (default: --out with .png)"
    check_sweep_outputs(args, {figure_option: figure})
    params = parameters(args)
    bounds = None if args.bounds is None else np.reshape(args.bounds, (3, 2))
    grid = make_grid(params, tuple(args.grid), bounds, args.margin)
    result = run_resumable(
        args, "map", "points",
        lambda evaluator, options: workspace_map(params, grid, evaluator, options),
    )
    if result is None:
        return 130
    table = result.result.table
    reachable = int(pc.sum(table["reachable"]).as_py() or 0)
    failed = int(pc.sum(pc.starts_with(table["status"], "failed")).as_py() or 0)
    if reachable - failed > 0:
        pose, f_min, label = result.minimum()
        if figure is not None:
            save_map_figure(result, figure)
    else:
        pose, f_min, label, figure = None, None, None, None
        sys.stderr.write("pinflex map: no grid point has modes (none reachable): no figure\n")
    sweep = result.result
    summary = {
        "out": str(out),
        "figure": None if figure is None else str(figure),
        "grid": list(grid.shape),
        "bounds": grid.bounds.tolist(),
        "coupled": bool(args.coupled),
        "points": table.num_rows,
        "reachable": reachable,
        "failed": failed,
        "computed": sweep.computed,
        "resumed": sweep.resumed,
        "elapsed_s": sweep.elapsed_s,
        "points_per_s": sweep.rate_per_s,
        "min_f1_hz": f_min,
        "min_pose": pose,
        "min_label": label,
    }
    nx, ny, nz = grid.shape
    text = "\n".join([
        f"map      {nx} x {ny} x {nz} = {table.num_rows} points ({reachable} reachable, "
        f"{failed} failed) -> {out}",
        f"run      {sweep.computed} computed, {sweep.resumed} resumed, {sweep.elapsed_s:.2f} s "
        f"({sweep.rate_per_s:.0f} points/s)",
        f"lowest   f1 = {f_min:.6g} Hz at {fmt(pose)} m ({label})" if pose is not None
        else "lowest   none: no grid point has modes",
        *([f"figure   {figure}"] if figure is not None else []),
    ])
    emit(args, summary, text)
    return 0
