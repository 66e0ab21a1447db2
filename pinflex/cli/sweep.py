"""``pinflex sweep`` and ``pinflex montecarlo``: frequencies over parameter values or draws."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import TYPE_CHECKING

from pinflex.cli.common import add_config, add_pose, emit, home_pose, parameters
from pinflex.cli.sweep_options import add_sweep_options, check_sweep_outputs, run_resumable
from pinflex.exceptions import ConfigError
from pinflex.sweep.defaults import KINDS

if TYPE_CHECKING:
    from pinflex.sweep.engine import SweepResult


def _number(text: str) -> float | int:
    """A command-line number: an int when written as one, else a float."""
    try:
        return int(text)
    except ValueError:
        try:
            return float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None


def _common(p: argparse.ArgumentParser) -> None:
    add_config(p)
    add_pose(p, required=False, home=True)
    add_sweep_options(p, "robots")


def register(sub: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` and ``montecarlo`` commands."""
    p = sub.add_parser(
        "sweep",
        description="Natural frequencies [Hz] at one pose for every combination of the "
        "values given with --set (Cartesian product). Controller gains (control.*) need "
        "--coupled. Written to Parquet incrementally and resumed on rerun.",
    )
    p.add_argument("--set", nargs="+", action="append", required=True,
                   metavar=("KEY", "VALUE"), help="a robot-file key and its values, e.g. "
                   "--set control.kpv 1 2 4 (repeat for more keys)")
    _common(p)
    p.set_defaults(func=run_sweep_command)
    p = sub.add_parser(
        "montecarlo",
        description="Natural frequencies [Hz] at one pose of --draws robots whose keys are "
        "drawn from the distributions given with --dist (seeded: the same --seed gives the "
        "same robots). Written to Parquet incrementally and resumed on rerun.",
    )
    p.add_argument("--dist", nargs=4, action="append", required=True,
                   metavar=("KEY", "KIND", "A", "B"),
                   help=f"a key's distribution, KIND among {', '.join(KINDS)}: normal MEAN STD "
                   "or uniform LOW HIGH (repeat for more keys)")
    p.add_argument("--draws", type=int, required=True, metavar="N", help="number of robots")
    p.add_argument("--seed", type=int, default=0, help="seed of the draws (default 0)")
    _common(p)
    p.set_defaults(func=run_montecarlo_command)


def _values(sets: list[list[str]]) -> dict[str, list[float | int]]:
    out: dict[str, list[float | int]] = {}
    for key, *values in sets:
        if not values:
            raise ConfigError(f"--set {key}: give at least one value", key="--set")
        if key in out:
            raise ConfigError(f"--set {key} is given twice", key="--set")
        try:
            out[key] = [_number(v) for v in values]
        except argparse.ArgumentTypeError as exc:
            raise ConfigError(f"--set {key}: {exc}", key="--set") from None
    return out


def _spec(dists: list[list[str]]) -> dict[str, tuple[str, float, float]]:
    out: dict[str, tuple[str, float, float]] = {}
    for key, kind, a, b in dists:
        if key in out:
            raise ConfigError(f"--dist {key} is given twice", key="--dist")
        try:
            out[key] = (kind, float(a), float(b))
        except ValueError:
            raise ConfigError(f"--dist {key} {kind} {a} {b}: A and B must be numbers",
                              key="--dist") from None
    return out


def _execute(args: argparse.Namespace, name: str,
             run: Callable[..., SweepResult]) -> SweepResult | None:
    return run_resumable(
        args, name, "robots",
        lambda evaluator, options: run(pose=args.pose if args.pose is not None
                                       else home_pose(parameters(args)),
                                       evaluator=evaluator, options=options),
    )


def _summary(args: argparse.Namespace, res: SweepResult) -> int:
    import numpy as np

    f1 = res.table["f1"].to_numpy()
    ok = f1[~np.isnan(f1)]
    stats = ({"min": float(ok.min()), "mean": float(ok.mean()), "std": float(ok.std()),
              "max": float(ok.max())} if ok.size else None)
    result = {"out": str(args.out), "rows": res.table.num_rows, "computed": res.computed,
              "resumed": res.resumed, "elapsed_s": res.elapsed_s, "f1_hz": stats}
    spread = (f"f1 min {stats['min']:.6g}, mean {stats['mean']:.6g}, std {stats['std']:.3g}, "
              f"max {stats['max']:.6g} Hz" if stats else "f1: no robot has modes at this pose")
    emit(args, result, "\n".join([
        f"{res.table.num_rows} robots -> {args.out} ({res.computed} computed, "
        f"{res.resumed} resumed, {res.elapsed_s:.2f} s)", spread]))
    return 0


def run_sweep_command(args: argparse.Namespace) -> int:
    """Run ``pinflex sweep``."""
    from pinflex.sweep.parameter_sweep import parameter_sweep

    check_sweep_outputs(args)
    params, values = parameters(args), _values(args.set)
    res = _execute(args, "sweep", lambda **kw: parameter_sweep(params, values, **kw))
    return 130 if res is None else _summary(args, res)


def run_montecarlo_command(args: argparse.Namespace) -> int:
    """Run ``pinflex montecarlo``."""
    from pinflex.sweep.montecarlo import monte_carlo

    check_sweep_outputs(args)
    params, spec = parameters(args), _spec(args.dist)
    res = _execute(args, "montecarlo",
                   lambda **kw: monte_carlo(params, spec, args.draws, args.seed, **kw))
    return 130 if res is None else _summary(args, res)


__all__ = ["register", "run_montecarlo_command", "run_sweep_command"]
