"""Options and execution shared by the sweep commands (``map``, ``sweep``, ``montecarlo``)."""

from __future__ import annotations

import argparse
import contextlib
import sys
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from pinflex.cli.common import add_json, check_outputs
from pinflex.cli.progress import add_progress_option, progress_bar
from pinflex.exceptions import ConfigError
from pinflex.servo.names import LOOPS
from pinflex.sweep.defaults import SCHEDULER_TIMEOUT_S

if TYPE_CHECKING:
    from pinflex.sweep.engine import RunOptions
    from pinflex.sweep.modes import ModesEvaluator


def add_sweep_options(p: argparse.ArgumentParser, items: str) -> None:
    """Add the options every sweep command shares.

    --out, --modes, --coupled, --loop, --workers | --scheduler, --chunk-size,
    --no-progress and --json; ``items`` names what is swept ("points", "robots").
    """
    p.add_argument("--out", required=True, metavar="FILE", help="output Parquet file")
    p.add_argument("--modes", type=int, default=6, metavar="K",
                   help="frequencies kept per item, lowest first (default 6)")
    p.add_argument("--coupled", action="store_true",
                   help="closed-loop coupled modes (mechanics, drives, controllers)")
    p.add_argument("--loop", choices=LOOPS, default="position",
                   help="servo configuration of the coupled model (default position)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, default=None, metavar="N",
                       help="local worker processes (default: one per core)")
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="run on the Dask scheduler at ADDRESS, tcp://HOST:PORT or "
                       "tls://HOST:PORT (needs pinflex[dask]; the scheduler must be trusted: "
                       "Dask exchanges pickles)")
    p.add_argument("--scheduler-timeout", type=float, default=SCHEDULER_TIMEOUT_S,
                   metavar="S", help="seconds allowed to reach the scheduler (default "
                   f"{SCHEDULER_TIMEOUT_S:g})")
    p.add_argument("--chunk-size", type=int, default=None, metavar="N",
                   help=f"{items} per submitted chunk (default: automatic)")
    add_progress_option(p)
    add_json(p)


def check_sweep_outputs(args: argparse.Namespace,
                        others: dict[str, Path | None] | None = None) -> None:
    """Check ``--out``, its parts folder and ``others`` (e.g. a figure) before computing."""
    from pinflex.sweep.store import parts_dir

    check_outputs(args, {"--out": args.out, **(others or {})})
    check_outputs(args, {"--out": args.out, "--out (its parts folder)": parts_dir(args.out),
                         **(others or {})}, directories=("--out (its parts folder)",))


def run_resumable(args: argparse.Namespace, command: str, items: str,
                  run: Callable[[ModesEvaluator, RunOptions], Any]) -> Any | None:
    """Call ``run(evaluator, options)`` with the evaluator and run options of ``args``.

    Returns its result, or ``None`` after Ctrl-C (the items done are kept for a rerun).
    """
    if args.workers is not None and args.workers < 1:
        raise ConfigError(f"--workers {args.workers}: must be at least 1", key="--workers")
    from pinflex.sweep.engine import RunOptions, dask_executor
    from pinflex.sweep.modes import ModesEvaluator  # the numerical stack, when a sweep runs
    from pinflex.sweep.store import parts_dir

    evaluator = ModesEvaluator(args.modes, args.coupled, args.loop)
    bar = progress_bar(args, items)
    with contextlib.ExitStack() as stack:
        executor = (stack.enter_context(dask_executor(args.scheduler, args.scheduler_timeout))
                    if args.scheduler else None)
        try:
            return run(evaluator, RunOptions(Path(args.out), executor, args.workers,
                                             args.chunk_size, bar))
        except KeyboardInterrupt:
            if bar is not None:
                bar.close()
            sys.stderr.write(f"pinflex {command}: interrupted; the {items} done are kept in "
                             f"{parts_dir(args.out)}: rerun the same command to resume\n")
            return None
