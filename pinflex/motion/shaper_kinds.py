"""The input shapers' kind names, which the command line's help shows.

This module imports nothing, so that ``pinflex shape --help`` loads no numerical
library; :mod:`pinflex.motion.shapers` takes them from here.
"""

from __future__ import annotations

KIND_NAMES: tuple[str, ...] = ("zv", "zvd", "mzv", "ei", "2hump_ei")
"""Single-mode shaper kinds, spelled as Klipper's ``shaper_type``."""

EI_KINDS: tuple[str, ...] = ("ei", "2hump_ei")
"""The kinds that take a vibration tolerance ``vtol``."""
