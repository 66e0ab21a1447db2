"""Every example script runs headless and prints something."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.py"))

ARGS = {"motion_comparison": ["--reduced"]}
"""Command-line arguments of a script whose whole run takes minutes: its reduced run here
(its numbers are tested through the library, tests/test_report_motion.py)."""


@pytest.mark.parametrize("script", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(script, tmp_path):
    """Each example script runs to completion and prints something."""
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run(
        [sys.executable, str(script), *ARGS.get(script.stem, [])], capture_output=True,
        text=True, cwd=tmp_path, env=env, timeout=300, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.strip()
