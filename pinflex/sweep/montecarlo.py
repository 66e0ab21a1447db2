"""Monte Carlo tolerance runs: natural frequencies of robots drawn from stated distributions.

A distribution per robot-file key, stated as a tuple:

- ``("normal", mean, std)``: Gaussian, ``std > 0``;
- ``("uniform", low, high)``: uniform on ``[low, high)``, ``low < high``.

Draw ``d`` uses its own generator, ``numpy.random.default_rng(SeedSequence(seed,
spawn_key=(d,)))``, drawing the keys in the order given: the same seed gives the
same draws, and draw ``d`` does not depend on how many draws are made. Every
draw must be a valid robot (a Gaussian mass may come out negative: then the
distribution is too wide, and the error names the draw and the key).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from pinflex._checks import whole_number
from pinflex.exceptions import ConfigError
from pinflex.robot_file import RobotFile
from pinflex.sweep.defaults import KINDS
from pinflex.sweep.engine import RunOptions, SweepResult, Task, check_task_count, run_sweep
from pinflex.sweep.modes import ModesEvaluator
from pinflex.sweep.parameter_sweep import check_key, robot_variant


@dataclass(frozen=True)
class Distribution:
    """The distribution of one robot-file key (see the module docstring)."""

    key: str
    kind: str
    a: float  # mean or low
    b: float  # std or high

    def sample(self, rng: np.random.Generator) -> float:
        """One value drawn with ``rng``."""
        if self.kind == "normal":
            return float(rng.normal(self.a, self.b))
        return float(rng.uniform(self.a, self.b))


def parse_distributions(params: RobotFile,
                        spec: Mapping[str, Sequence]) -> list[Distribution]:
    """Check a distribution spec against the robot file's keys.

    Raises:
        ConfigError: unknown or non-real key, unknown kind, wrong count or
            non-finite numbers, ``std <= 0`` or ``low >= high``.
    """
    if not spec:
        raise ConfigError("a Monte Carlo run needs at least one distribution")
    out = []
    for key, stated in spec.items():
        check_key(params, key, allow_int=False)
        if isinstance(stated, str) or not isinstance(stated, Sequence) or len(stated) != 3:
            raise ConfigError(f"distribution of '{key}' = {stated!r}: must be (kind, a, b), "
                              f"e.g. ('normal', mean, std) or ('uniform', low, high)", key=key)
        kind, a, b = stated
        if kind not in KINDS:
            raise ConfigError(f"distribution of '{key}': unknown kind {kind!r}; the kinds are "
                              f"{', '.join(KINDS)}", key=key)
        names = KINDS[kind]
        for name, v in zip(names, (a, b), strict=True):
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"distribution of '{key}': {name} = {v!r} must be a finite "
                                  "number", key=key)
        if kind == "normal" and not b > 0.0:
            raise ConfigError(f"distribution of '{key}': std = {b!r} must be positive", key=key)
        if kind == "uniform" and not a < b:
            raise ConfigError(f"distribution of '{key}': low = {a!r} must be below high = {b!r}",
                              key=key)
        out.append(Distribution(key, kind, float(a), float(b)))
    return out


def draw_parameters(params: RobotFile, spec: Mapping[str, Sequence], draws: int,
                    seed: int) -> list[dict[str, float]]:
    """The drawn values, one dict (key to value) per draw; reproducible with ``seed``.

    Raises:
        ConfigError: a bad spec (:func:`parse_distributions`), draw count or seed.
    """
    dists = parse_distributions(params, spec)
    whole_number("draws", draws, minimum=1)
    check_task_count(draws, "robots", f"draws = {draws}")
    whole_number("seed", seed, minimum=0)
    values = []
    for d in range(draws):
        rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(d,)))
        values.append({dist.key: dist.sample(rng) for dist in dists})
    return values


def monte_carlo(
    params: RobotFile,
    spec: Mapping[str, Sequence],
    draws: int,
    seed: int,
    pose: Sequence[float] = (0.0, 0.0, 0.0),
    evaluator: ModesEvaluator | None = None,
    options: RunOptions | None = None,
) -> SweepResult:
    """Natural frequencies at ``pose`` [m] of ``draws`` robots drawn from ``spec``.

    Rows: ``draw`` (0 ... draws - 1), the drawn value of every key (columns named
    by the keys), then the modes' columns of :class:`~pinflex.sweep.modes.ModesEvaluator`.

    Args:
        params: the nominal robot (keys not in ``spec`` keep its values).
        spec: key to ``(kind, a, b)`` (see the module docstring).
        draws: number of robots.
        seed: seed of the draws.
        pose: platform position [m].
        evaluator: what each draw computes (default: six mechanical modes).
        options: how the sweep runs (:class:`~pinflex.sweep.engine.RunOptions`).

    Raises:
        ConfigError: a bad spec, or a draw that is not a valid robot.
    """
    evaluator = evaluator if evaluator is not None else ModesEvaluator()
    point = tuple(float(c) for c in pose)
    tasks = []
    for d, values in enumerate(draw_parameters(params, spec, draws, seed)):
        robot = robot_variant(params, values, f"draw {d} (seed {seed}) {values}")
        tasks.append(Task(d, robot, point, (("draw", d), *values.items())))  # type: ignore[arg-type]
    metadata = {
        "pinflex.kind": "montecarlo",
        "pinflex.spec": json.dumps({k: list(v) for k, v in spec.items()}),
        "pinflex.seed": str(seed),
        "pinflex.pose": json.dumps(list(point)),
        "pinflex.robot": params.to_toml(),
    }
    return run_sweep(tasks, evaluator, options, metadata)


__all__ = ["KINDS", "Distribution", "draw_parameters", "monte_carlo", "parse_distributions"]
