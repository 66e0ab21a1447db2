"""The sweeps' defaults and names that the command line's help shows.

This module imports nothing, so that ``pinflex map --help``, ``pinflex sweep --help``
and ``pinflex montecarlo --help`` load no numerical library;
:mod:`pinflex.sweep.workspace_map`, :mod:`pinflex.sweep.engine` and
:mod:`pinflex.sweep.montecarlo` take them from here.
"""

from __future__ import annotations

DEFAULT_MARGIN = 0.02
"""Smallest vertical rod extent [m] inside the default box (keeps off the singular edge)."""

VOLUME_FRACTION = 0.5
"""The linear Delta's working grid (:func:`pinflex.sweep.workspace_map.working_box`): this
fraction of its reachable box's x and y extent, about its centre (a printer prints well
inside its kinematic reach, whose box corners are the rods' singular edge)."""

SCHEDULER_TIMEOUT_S = 10.0
"""Default time [s] allowed to reach a Dask scheduler and hear from it."""

KINDS = {"normal": ("mean", "std"), "uniform": ("low", "high")}
"""Distribution kinds of a Monte Carlo run and the names of their two numbers."""
