"""The planned moves' defaults and solver names, which the command line's help shows.

This module imports nothing, so that ``pinflex plan --help`` loads no numerical
library; :mod:`pinflex.motion.planning` takes them from here.
"""

from __future__ import annotations

DEFAULT_INTERVALS = 40
"""Jerk intervals of a planned move."""

DEFAULT_SPREAD = 0.05
"""Relative spread of the oscillatory eigenvalues the residual bound must hold over [-]."""

SOLVERS: tuple[str, ...] = ("highs", "ipopt")
"""CasADi solvers of the fixed-time linear program: HiGHS (simplex, the default) or
IPOPT (interior point, through CasADi's ``nlpsol`` conic plugin; the same optimum,
about 15x slower on these problems)."""
