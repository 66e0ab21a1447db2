"""Shared fixtures: the reference robot, built once per session, and the CLI runner.

The helper modules beside the tests (``tolerances``, ``fe_delta``, ``servo_hand``,
``sweep_helpers``) are imported by name: pytest puts this folder on ``sys.path``
because it holds this ``conftest.py`` (rootdir-relative, no ``__init__.py``).
"""

from __future__ import annotations

import os

# One BLAS thread per process, set before NumPy loads its BLAS: the suite runs on
# two cores, where OpenBLAS's own threads fight the tests' worker processes (one
# 402x402 eigen-solve measured 10 s threaded against 0.15 s on one thread, loaded).
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from collections.abc import Callable  # noqa: E402 (after the BLAS thread setting above)

import pytest  # noqa: E402 (after the BLAS thread setting above)

from pinflex.cli.main import main  # noqa: E402
from pinflex.delta.robot import Delta  # noqa: E402
from pinflex.params import DeltaParameters  # noqa: E402

CliRunner = Callable[..., tuple[int, str, str]]
"""``cli(*argv) -> (exit status, stdout, stderr)``; arguments are converted with ``str``."""


@pytest.fixture(scope="session")
def reference_params() -> DeltaParameters:
    """The reference linear Delta's parameters (an empty robot file)."""
    return DeltaParameters()


@pytest.fixture(scope="session")
def delta(reference_params: DeltaParameters) -> Delta:
    """The reference linear Delta, shared by the tests (its models are built on first use).

    A :class:`Delta` owns Pinocchio ``Data`` and is not thread-safe: tests that run
    threads build their own.
    """
    return Delta(reference_params)


@pytest.fixture
def cli(capsys: pytest.CaptureFixture[str]) -> CliRunner:
    """Run ``pinflex`` in-process; returns (status, stdout, stderr) of that run."""

    def run(*argv: object) -> tuple[int, str, str]:
        capsys.readouterr()  # drop what earlier steps of the test printed
        status = main([str(a) for a in argv])
        out, err = capsys.readouterr()
        return status, out, err

    return run
