"""Start-up (issue 16): ``import pinflex``, ``pinflex --help`` and the first heavy name.

Targets: ``import pinflex`` <= 0.5 s and ``pinflex --help`` <= 0.7 s, each a fresh
interpreter (the interpreter's own start-up included, measured alone as ``python``).
With ``PINFLEX_BASELINE=<folder of another checkout>`` the same cases are timed on
that tree too, in the same run (before/after). Issue 16, medians of 7 on the shared
2-core machine: at load ~1, before (commit f0065c9) ``import pinflex`` 1.5 s and
``--help`` 1.7 s, after 0.13 s and 0.15 s (the interpreter alone 0.08 s); in one
before/after run at load ~7, before 14.6 s and 14.1 s, after 0.35 s and 0.54 s
(the interpreter alone 0.35 s).

``pinflex CMD --help`` (issue 16, the parser/implementation split), medians of 7 in
one before/after run at load ~5-6: before 0.56 s (modes) to 2.7 s (shape), after
0.15-0.21 s (``pinflex --help`` alone 0.14 s). Modules loaded, which load does not
change: ``modes --help`` 573 before, 126 after; ``tune --help`` 916 and 138;
``pinflex --help`` 122 both.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from benchmarks.common import median_time, report

REPEATS = 7
"""Fresh interpreters per measurement (median reported)."""

TARGETS_S = {"import pinflex": 0.5, "pinflex --help": 0.7}
"""Start-up budgets [s]."""

CASES = {
    "python (interpreter alone)": ["-c", "pass"],
    "import pinflex": ["-c", "import pinflex"],
    "pinflex --help": ["-m", "pinflex.cli.main", "--help"],
    "pinflex --version": ["-m", "pinflex.cli.main", "--version"],
    **{f"pinflex {name} --help": ["-m", "pinflex.cli.main", name, "--help"]
       for name in ("modes", "simulate", "frf", "map", "tune", "shape")},
    "pinflex.Delta (first use: Pinocchio, CasADi)": ["-c", "import pinflex; pinflex.Delta"],
}


def _env(root: Path) -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = str(root)
    return env


BASELINE_CASES = ("python (interpreter alone)", "import pinflex", "pinflex --help",
                  *(name for name in CASES if name.endswith(" --help") and name != "pinflex --help"))
"""The cases that an older tree can run too (``--version`` came with issue 16)."""


def _time_tree(root: Path, label: str, names: tuple[str, ...] = tuple(CASES)) -> list[str]:
    """The cases run with ``root`` first on the path (and as the working folder)."""
    env = _env(root)
    lines = []
    for name in names:
        args = CASES[name]
        stats = median_time(lambda args=args: subprocess.run(
            [sys.executable, *args], env=env, cwd=root, check=True, stdout=subprocess.DEVNULL),
            repeats=REPEATS, warmup=1)
        target = TARGETS_S.get(name)
        verdict = "" if target is None else (
            f"  target <= {target:g} s: {'met' if stats['median_s'] <= target else 'MISSED'}")
        lines.append(report(f"{label}{name}", stats, unit=1.0, label="s") + verdict)
    return lines


def main() -> list[str]:
    """Run the benchmark; returns the report lines."""
    lines = _time_tree(Path(__file__).resolve().parents[1], "")
    baseline = os.environ.get("PINFLEX_BASELINE")
    if baseline:
        lines += _time_tree(Path(baseline).resolve(), "baseline: ", BASELINE_CASES)
    return lines
