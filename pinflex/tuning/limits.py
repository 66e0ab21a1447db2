"""The tuning's stated limits and gain search box, with their defaults.

Light at import (no CasADi, SciPy or Pinocchio), so that ``pinflex tune --help`` can
show the defaults; :mod:`pinflex.tuning.optimize` (which explains how the defaults
were chosen) uses them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from pinflex._checks import at_least, in_range
from pinflex.exceptions import ConfigError

GAIN_NAMES = ("kpp", "kpv", "tiv")
"""The tuned gains: k_pp [(rad/s)/m, or /rad on revolute actuators], k_pv [V/(rad/s)],
T_iv [s]."""

NOISE_QUANTUM_M = 1e-6
"""Position-measurement noise of the default noise-gain limit [m or rad, the actuators'
unit] (a 1 um or 1 urad encoder count)."""

NOISE_VOLTAGE_FRACTION = 0.01
"""Voltage that one :data:`NOISE_QUANTUM_M` may cause, as a fraction of the supply [-]."""


@dataclass(frozen=True)
class TuningLimits:
    """The stated limits (how the defaults were chosen: see :mod:`pinflex.tuning.optimize`).

    Attributes:
        min_damping: smallest damping ratio of any closed-loop mode [-].
        max_peak_ratio: largest compliance peak over the clamped static compliance [-].
        min_gain_margin_db: gain margin of the velocity and position loops [dB].
        min_velocity_phase_margin_deg: phase margin of the velocity loops [deg].
        min_position_phase_margin_deg: phase margin of the position loops [deg].
        cascade_ratio: the velocity loop's gain crossover at least this times the
            position loop's, every chain [-] (the usual cascade order; 0 lifts it).
        max_sensitivity: largest sensitivity peak ``max 1/|1 + L|`` of every loop [-]
            (2 = 6 dB, the classical robustness bound).
        max_noise_gain: largest gain from position-measurement noise to the armature
            voltage at high frequency, ``k_pv k_pp`` [V/m or V/rad]; None: 1 % of the
            supply voltage per :data:`NOISE_QUANTUM_M` of noise.
        step_m: the stated position step [m or rad, the actuators' unit] that must not
            saturate the voltage: its first-instant kick ``k_pv k_pp step`` is at most
            the supply voltage.
    """

    min_damping: float = 1e-4
    max_peak_ratio: float = 3000.0
    min_gain_margin_db: float = 6.0
    min_velocity_phase_margin_deg: float = 30.0
    min_position_phase_margin_deg: float = 45.0
    cascade_ratio: float = 2.0
    max_sensitivity: float = 2.0
    max_noise_gain: float | None = None
    step_m: float = 1e-3

    def __post_init__(self) -> None:
        in_range("min_damping", self.min_damping, 0.0, 1.0, open_high=True)
        at_least("max_peak_ratio", self.max_peak_ratio, strict=True)
        at_least("min_gain_margin_db", self.min_gain_margin_db)
        for name in ("min_velocity_phase_margin_deg", "min_position_phase_margin_deg"):
            in_range(name, getattr(self, name), 0.0, 180.0, open_high=True, unit="deg")
        at_least("cascade_ratio", self.cascade_ratio)
        at_least("max_sensitivity", self.max_sensitivity, 1.0, strict=True)
        if self.max_noise_gain is not None:
            at_least("max_noise_gain", self.max_noise_gain, strict=True)
        at_least("step_m", self.step_m, strict=True)

    def limit(self, name: str, supply_voltage: float | None = None) -> float:
        """The limit of a constraint name (see :data:`pinflex.tuning.optimize.LIMIT_OPTIONS`).

        ``supply_voltage`` [V] (U_max) is needed by ``noise_gain`` (when
        :attr:`max_noise_gain` is None) and ``step_voltage``.
        """
        fixed = {"min_damping": self.min_damping, "max_peak_ratio": self.max_peak_ratio,
                 "velocity_gain_margin_db": self.min_gain_margin_db,
                 "position_gain_margin_db": self.min_gain_margin_db,
                 "velocity_phase_margin_deg": self.min_velocity_phase_margin_deg,
                 "position_phase_margin_deg": self.min_position_phase_margin_deg,
                 "cascade_ratio": self.cascade_ratio,
                 "velocity_sensitivity_peak": self.max_sensitivity,
                 "position_sensitivity_peak": self.max_sensitivity}
        if name in fixed:
            return fixed[name]
        if supply_voltage is None:
            raise ConfigError(f"the limit {name!r} needs the supply voltage", key=name)
        if name == "noise_gain":
            return (self.max_noise_gain if self.max_noise_gain is not None
                    else NOISE_VOLTAGE_FRACTION * supply_voltage / NOISE_QUANTUM_M)
        return supply_voltage  # step_voltage


@dataclass(frozen=True)
class GainBounds:
    """Search box of the gains: (lower, upper) of k_pp [(rad/s)/m], k_pv [V s/rad], T_iv [s].

    Equal bounds fix a gain.
    """

    kpp: tuple[float, float] = (1e3, 1e7)
    kpv: tuple[float, float] = (0.02, 50.0)
    tiv: tuple[float, float] = (1e-4, 1.0)

    def __post_init__(self) -> None:
        for name in GAIN_NAMES:
            lo, hi = (float(v) for v in getattr(self, name))
            if not (math.isfinite(lo) and math.isfinite(hi) and 0.0 < lo <= hi):
                raise ConfigError(f"bounds of {name} = ({lo!r}, {hi!r}): need finite "
                                  "0 < lower <= upper (equal fixes the gain)",
                                  key=f"--{name}-range")

    def log_bounds(self) -> list[tuple[float, float]]:
        """Bounds of (log k_pp, log k_pv, log T_iv)."""
        return [(math.log(lo), math.log(hi)) for lo, hi in (self.kpp, self.kpv, self.tiv)]
