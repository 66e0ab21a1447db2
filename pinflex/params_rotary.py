"""The robot file of a rotary (Clavel) Delta: ``[robot] kind = "rotary_delta"``.

Tables ``geometry``, ``hub``, ``arm``, ``elbow``, ``rod``, ``platform``, ``drive``
and ``control`` (see the contract, ``spec/contract.md``); every key defaults to
the robot of ``spec/rotary-delta.md``, so a file holding only
``[robot] kind = "rotary_delta"`` is that robot. The linear Delta's keys that
have no meaning here (``[slider]``, ``drive.transmission``,
``geometry.rail_angles_deg``) are errors that name the kind they belong to.

All quantities SI. A revolute drive has no transmission: the gearbox spring
``tau_g = k_g (n theta_m - theta)`` acts on the arm angle directly.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from pinflex._checks import fail, non_negative, positive
from pinflex._tables import METADATA, Key, entry, ranges_of, variant
from pinflex.params import (
    LIMIT_KEYS,
    Control,
    DeltaCommon,
    DeltaParameters,
    Drive,
    DriveCore,
    Platform,
    Rod,
    check_chains,
    check_ranges,
    check_rod_slenderness,
    check_types,
    kind_from_dict,
    validate_shared_tables,
)


@dataclass(frozen=True)
class RotaryGeometry:
    """Geometry of the rotary Delta [m, deg]."""

    base_radius: float = entry(0.150, "m", "R: distance from the centre to each motor axis",
                               (1e-3, 10.0, "m"))
    platform_radius: float = entry(0.050, "m", "r: radius of the circle of the platform's rod "
                                   "joints", (1e-3, 10.0, "m"))
    arm_length: float = entry(0.250, "m", "L_a: length of an upper arm, motor axis to elbow "
                              "centre", (1e-3, 10.0, "m"))
    rod_length: float = entry(0.550, "m", "L_b: length of every rod between its joint centres",
                              (1e-3, 20.0, "m"))
    rod_spacing: float = entry(0.060, "m", "d: distance between the two rods of a parallelogram, "
                               "at the elbow and at the platform", (1e-4, 10.0, "m"))
    motor_angles_deg: tuple[float, float, float] = entry(
        (90.0, 210.0, 330.0), "deg", "azimuth of each motor about z, from x")


@dataclass(frozen=True)
class Hub:
    """The motor hub, turning with the arm [kg m^2]."""

    inertia: float = entry(2.0e-4, "kg m^2", "inertia of the hub about the motor axis",
                           (0.0, 1e3, "kg m^2"))


@dataclass(frozen=True)
class Arm:
    """The upper arm: a tube along the arm, its mass rho A L."""

    youngs_modulus: float = entry(7.0e10, "Pa", "Young's modulus of the arm material",
                                  (1e5, 1e18, "Pa"))
    density: float = entry(2700.0, "kg/m^3", "density of the arm material (mass rho A L_a)",
                           (10.0, 1e5, "kg/m^3"))
    outer_diameter: float = entry(0.030, "m", "outer diameter of the arm tube", (1e-5, 1.0, "m"))
    inner_diameter: float = entry(0.026, "m", "inner diameter of the arm tube", (0.0, 1.0, "m"))
    flexible: bool = entry(False, "-", "true: the arm bends (clamped at the hub, both planes)")
    modes_per_plane: int = entry(2, "-", "assumed bending modes per plane of a flexible arm",
                                 (0, 10, "modes"))
    damping_ratio: float = entry(0.005, "-", "modal damping ratio of the arm bending modes")


@dataclass(frozen=True)
class Elbow:
    """The elbow yoke: a point mass at the elbow centre [kg]."""

    mass: float = entry(0.060, "kg", "mass of the yoke, a point at the elbow centre",
                        (0.0, 1e3, "kg"))


def _tube_mass(density: float, outer: float, inner: float, length: float) -> float:
    return density * math.pi * (outer**2 - inner**2) / 4.0 * length


RotaryRod = variant(
    Rod, "RotaryRod", __name__,
    "One rod of a parallelogram (the linear Delta's keys, carbon-fibre tube defaults).",
    {"mass": _tube_mass(1600.0, 0.012, 0.010, 0.550), "youngs_modulus": 1.1e11,
     "density": 1600.0, "section": "tube", "outer_diameter": 0.012, "inner_diameter": 0.010})

RotaryPlatform = variant(
    Platform, "RotaryPlatform", __name__,
    "The moving platform [kg, kg m^2]; zero inertia means a thin disc of radius r.",
    {"mass": 0.250})

_ArmDrive: type[DriveCore] = dataclasses.make_dataclass(
    "_ArmDrive", [(f.name, f.type, entry(f.default, *f.metadata[METADATA]))
                  for f in dataclasses.fields(Drive) if f.name in LIMIT_KEYS],
    bases=(DriveCore,), frozen=True, namespace={"__doc__": "A drive core with its limits."})
_ArmDrive.__module__ = __name__

RotaryDrive = variant(
    _ArmDrive, "RotaryDrive", __name__,
    "Servo drive of one arm: motor and gearbox, no transmission; its current and speed limits.",
    {"winding_inductance": 2.6e-3, "winding_resistance": 0.9, "supply_voltage": 300.0,
     "rotor_inertia": 1.3e-4, "torque_constant": 0.46, "friction": 1.0e-3, "gear_ratio": 0.04,
     "gear_stiffness": 3.0e4,
     # ASSUMED (the spec gives no limits): the peak current of a servo of this torque
     # constant (about 3x its rated current, 9.2 N m peak at the motor) and 5000 rpm,
     # below the no-load speed U/K_t = 652 rad/s of the 300 V supply.
     "max_current": 20.0, "max_motor_speed": 523.6})

RotaryControl = variant(
    Control, "RotaryControl", __name__,
    "Cascade gains of each arm: kpp in (motor rad/s) per radian of arm-angle error.",
    {"kpp": 4000.0, "kpv": 1.0, "tiv": 0.01},
    {"kpp": Key("(rad/s)/rad", "position gain: motor speed demand per radian of arm-angle "
                "error", (0.0, 1e10, "(rad/s)/rad"))})


ROTARY_SECTIONS: dict[str, type] = {
    "geometry": RotaryGeometry,
    "hub": Hub,
    "arm": Arm,
    "elbow": Elbow,
    "rod": RotaryRod,
    "platform": RotaryPlatform,
    "drive": RotaryDrive,
    "control": RotaryControl,
}
"""The tables of a rotary Delta's robot file."""


@dataclass(frozen=True)
class RotaryDeltaParameters(DeltaCommon):
    """All parameters of one rotary Delta, validated (``RotaryDeltaParameters()``: the spec's)."""

    geometry: RotaryGeometry = field(default_factory=RotaryGeometry)
    hub: Hub = field(default_factory=Hub)
    arm: Arm = field(default_factory=Arm)
    elbow: Elbow = field(default_factory=Elbow)
    rod: Rod = field(default_factory=RotaryRod)
    platform: Platform = field(default_factory=RotaryPlatform)
    drive: DriveCore = field(default_factory=RotaryDrive)
    control: Control = field(default_factory=RotaryControl)

    kind: ClassVar[str] = "rotary_delta"
    SECTIONS: ClassVar[dict[str, type]] = ROTARY_SECTIONS
    AZIMUTHS: ClassVar[str] = "motor_angles_deg"

    def __post_init__(self) -> None:
        _validate(self)

    # -------------------------------------------------------------------- arm
    @property
    def arm_area(self) -> float:
        """Cross-section area of the arm tube [m^2]."""
        a = self.arm
        return math.pi * (a.outer_diameter**2 - a.inner_diameter**2) / 4.0

    @property
    def arm_mass(self) -> float:
        """Mass of one upper arm rho A L_a [kg]."""
        return self.arm.density * self.arm_area * self.geometry.arm_length

    @property
    def arm_second_moment(self) -> float:
        """Second moment of area of the arm tube about a diameter [m^4]."""
        a = self.arm
        return math.pi * (a.outer_diameter**4 - a.inner_diameter**4) / 64.0

    @property
    def arm_bending_stiffness(self) -> float:
        """EI of the arm [N m^2]."""
        return self.arm.youngs_modulus * self.arm_second_moment

    @property
    def arm_inertia_about_axis(self) -> float:
        """Hub, arm and yoke about the motor axis J_h + m L_a^2/3 + m_e L_a^2 [kg m^2]."""
        la = self.geometry.arm_length
        return self.hub.inertia + self.arm_mass * la**2 / 3.0 + self.elbow.mass * la**2

    # ------------------------------------------------------------------ drive
    @property
    def lumped_load_inertia(self) -> float:
        """The rigid load of one motor without the mechanism, seen at the motor [kg m^2].

        ``n^2 J_load`` with ``J_load = J_h + m_arm L_a^2/3 + (m_e + m_rod + m_platform/3) L_a^2``
        (hub, arm, yoke, half of each of its two rods, a third of the platform).
        """
        la = self.geometry.arm_length
        load = self.arm_inertia_about_axis + (self.rod.mass + self.platform.mass / 3.0) * la**2
        return self.drive.gear_ratio**2 * load

    @property
    def lumped_arm_load(self) -> float:
        """J_load about the motor axis [kg m^2] (see :attr:`lumped_load_inertia`)."""
        return self.lumped_load_inertia / self.drive.gear_ratio**2

    @cached_property
    def home_pose(self) -> np.ndarray:
        """The home pose (0, 0, -L_b) [m]: the platform below the base by one rod length."""
        return np.array([0.0, 0.0, -self.geometry.rod_length])

    @property
    def pick_and_place_centre(self) -> np.ndarray:
        """Centre of the standard 25/305/25 mm pick-and-place cycle [m]: the home pose.

        The cycle's pick height is the home pose's; the spec's robot reaches the
        full cycle there with more than 0.1 m to spare along x and y.
        """
        return self.home_pose.copy()


def rotary_parameters_from_dict(data: Mapping[str, Any]) -> RotaryDeltaParameters:
    """Build validated rotary-Delta parameters from a parsed robot file.

    Raises:
        ConfigError: unknown section or key (naming the kind a key belongs to), wrong
            type, a non-physical value, or a file of another kind.
    """
    return kind_from_dict(RotaryDeltaParameters, data)


ROTARY_RANGES: dict[str, tuple[float, float, str]] = ranges_of(ROTARY_SECTIONS)
"""Plausible range ``(low, high, unit)`` of every numeric rotary-Delta key (the linear
Delta's for the shared tables; ``kpp`` per radian of arm-angle error)."""


def _validate(p: RotaryDeltaParameters) -> None:
    check_types(p)
    check_ranges(p, ROTARY_RANGES)
    check_rod_slenderness(p)
    g = p.geometry
    check_chains(p, "motors")
    if not g.rod_length > g.arm_length:
        fail("geometry.rod_length", g.rod_length,
              f"must be longer than geometry.arm_length = {g.arm_length!r} (else the platform "
              "cannot pass below the elbows)")
    non_negative("hub.inertia", p.hub.inertia)
    a = p.arm
    positive("arm.youngs_modulus", a.youngs_modulus)
    positive("arm.density", a.density)
    positive("arm.outer_diameter", a.outer_diameter)
    non_negative("arm.inner_diameter", a.inner_diameter)
    if not a.inner_diameter < a.outer_diameter:
        fail("arm.inner_diameter", a.inner_diameter,
              f"must be smaller than arm.outer_diameter = {a.outer_diameter!r}")
    if a.modes_per_plane < 0:
        fail("arm.modes_per_plane", a.modes_per_plane, "must be 0 or more")
    if not 0.0 <= a.damping_ratio < 1.0:
        fail("arm.damping_ratio", a.damping_ratio, "must lie in [0, 1)")
    if not isinstance(a.flexible, bool):
        fail("arm.flexible", a.flexible, "must be true or false")
    non_negative("elbow.mass", p.elbow.mass)
    validate_shared_tables(p)


__all__ = [
    "ROTARY_RANGES",
    "ROTARY_SECTIONS",
    "DeltaKind",
    "Arm",
    "Elbow",
    "Hub",
    "RotaryControl",
    "RotaryDeltaParameters",
    "RotaryDrive",
    "RotaryGeometry",
    "RotaryPlatform",
    "RotaryRod",
    "rotary_parameters_from_dict",
]


RotaryDeltaParameters.from_dict = staticmethod(rotary_parameters_from_dict)

DeltaKind = DeltaParameters | RotaryDeltaParameters
"""The parameters of either Delta kind (what their shared analyses take)."""
