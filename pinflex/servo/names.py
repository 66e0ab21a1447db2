"""The servo layer's names and defaults that the command line's help shows.

This module imports nothing, so that ``pinflex CMD --help`` can offer them
without loading CasADi or NumPy; :mod:`pinflex.servo.loops` and
:mod:`pinflex.servo.codegen` take them from here.
"""

from __future__ import annotations

LOOPS = ("open", "velocity", "position")
"""The servo configurations."""

DEFAULT_NAME = "pinflex_servo"
"""Base name of the generated C files and prefix of the C functions."""
