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

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any, ClassVar

import numpy as np

from pinflex._checks import fail, non_negative, positive
from pinflex.exceptions import ConfigError
from pinflex.params import (
    PLAUSIBLE_RANGES,
    DeltaCommon,
    DeltaParameters,
    check_ranges,
    check_rod_slenderness,
    check_tube_mass,
    check_types,
    parse_sections,
    robot_table,
    validate_control,
    validate_drive,
    validate_platform,
    validate_rod,
)


@dataclass(frozen=True)
class RotaryGeometry:
    """Geometry of the rotary Delta [m, deg]."""

    base_radius: float = 0.150
    platform_radius: float = 0.050
    arm_length: float = 0.250
    rod_length: float = 0.550
    rod_spacing: float = 0.060
    motor_angles_deg: tuple[float, float, float] = (90.0, 210.0, 330.0)


@dataclass(frozen=True)
class Hub:
    """The motor hub, turning with the arm [kg m^2]."""

    inertia: float = 2.0e-4


@dataclass(frozen=True)
class Arm:
    """The upper arm: a tube along the arm, its mass rho A L_a."""

    youngs_modulus: float = 7.0e10
    density: float = 2700.0
    outer_diameter: float = 0.030
    inner_diameter: float = 0.026
    flexible: bool = False
    modes_per_plane: int = 2
    damping_ratio: float = 0.005


@dataclass(frozen=True)
class Elbow:
    """The elbow yoke: a point mass at the elbow centre [kg]."""

    mass: float = 0.060


def _tube_mass(density: float, outer: float, inner: float, length: float) -> float:
    return density * math.pi * (outer**2 - inner**2) / 4.0 * length


@dataclass(frozen=True)
class RotaryRod:
    """One rod of a parallelogram (the linear Delta's keys, carbon-fibre tube defaults)."""

    mass: float = _tube_mass(1600.0, 0.012, 0.010, 0.550)
    youngs_modulus: float = 1.1e11
    density: float = 1600.0
    section: str = "tube"
    outer_diameter: float = 0.012
    inner_diameter: float = 0.010
    axial: str = "rigid"
    modes_per_plane: int = 2
    damping_ratio: float = 0.005


@dataclass(frozen=True)
class RotaryPlatform:
    """The moving platform [kg, kg m^2]; zero inertia means a thin disc of radius r."""

    mass: float = 0.250
    inertia: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class RotaryDrive:
    """Servo drive of one arm: motor and gearbox, no transmission."""

    winding_inductance: float = 2.6e-3
    winding_resistance: float = 0.9
    supply_voltage: float = 300.0
    rotor_inertia: float = 1.3e-4
    torque_constant: float = 0.46
    friction: float = 1.0e-3
    gear_ratio: float = 0.04
    gear_stiffness: float = 3.0e4


@dataclass(frozen=True)
class RotaryControl:
    """Cascade gains of each arm: kpp in (motor rad/s) per radian of arm-angle error."""

    kpp: float = 4000.0
    kpv: float = 1.0
    tiv: float = 0.01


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
    rod: RotaryRod = field(default_factory=RotaryRod)  # type: ignore[assignment]
    platform: RotaryPlatform = field(default_factory=RotaryPlatform)  # type: ignore[assignment]
    drive: RotaryDrive = field(default_factory=RotaryDrive)
    control: RotaryControl = field(default_factory=RotaryControl)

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
    if not isinstance(data, Mapping):
        raise ConfigError(f"a robot file is a table of sections, got {type(data).__name__}")
    robot = robot_table(data)
    if robot.get("kind") != "rotary_delta":
        raise ConfigError(
            f"robot.kind = {robot.get('kind', 'linear_delta')!r}: this reader takes "
            '[robot] kind = "rotary_delta"', key="robot.kind",
        )  # fmt: skip
    data = {k: v for k, v in data.items() if k != "robot"}
    geometry = data.get("geometry", {})
    length = geometry.get("rod_length", RotaryGeometry.rod_length) if isinstance(
        geometry, Mapping) else RotaryGeometry.rod_length  # fmt: skip
    params = RotaryDeltaParameters(**parse_sections(data, ROTARY_SECTIONS, length))
    check_tube_mass(params.rod, params.rod_area, params.geometry.rod_length, data.get("rod", {}))
    return params


ROTARY_RANGES: dict[str, tuple[float, float, str]] = {
    **{k: v for k, v in PLAUSIBLE_RANGES.items()
       if k.split(".")[0] in ("platform", "rod", "drive", "control")
       and k != "drive.transmission"},
    "geometry.base_radius": (1e-3, 10.0, "m"),
    "geometry.platform_radius": (1e-3, 10.0, "m"),
    "geometry.arm_length": (1e-3, 10.0, "m"),
    "geometry.rod_length": (1e-3, 20.0, "m"),
    "geometry.rod_spacing": (1e-4, 10.0, "m"),
    "hub.inertia": (0.0, 1e3, "kg m^2"),
    "arm.youngs_modulus": (1e5, 1e18, "Pa"),
    "arm.density": (10.0, 1e5, "kg/m^3"),
    "arm.outer_diameter": (1e-5, 1.0, "m"),
    "arm.inner_diameter": (0.0, 1.0, "m"),
    "arm.modes_per_plane": (0, 10, "modes"),
    "elbow.mass": (0.0, 1e3, "kg"),
    "control.kpp": (0.0, 1e10, "(rad/s)/rad"),
}
"""Plausible range ``(low, high, unit)`` of every numeric rotary-Delta key (the linear
Delta's for the shared tables; ``kpp`` per radian of arm-angle error)."""


def _validate(p: RotaryDeltaParameters) -> None:
    check_types(p)
    check_ranges(p, ROTARY_RANGES)
    check_rod_slenderness(p)
    g = p.geometry
    for key in ("base_radius", "platform_radius", "arm_length", "rod_length", "rod_spacing"):
        positive(f"geometry.{key}", getattr(g, key))
    if not g.base_radius > g.platform_radius:
        fail("geometry.base_radius", g.base_radius,
              f"must exceed geometry.platform_radius = {g.platform_radius!r}")
    if not g.rod_length > g.arm_length:
        fail("geometry.rod_length", g.rod_length,
              f"must be longer than geometry.arm_length = {g.arm_length!r} (else the platform "
              "cannot pass below the elbows)")
    if not g.rod_spacing < 2.0 * g.platform_radius:
        fail("geometry.rod_spacing", g.rod_spacing,
              f"must be narrower than the platform, 2 r = {2.0 * g.platform_radius:.6g} m")
    angles = np.mod(np.asarray(g.motor_angles_deg), 360.0)
    gaps = np.diff(np.sort(np.append(angles, angles.min() + 360.0)))
    if gaps.min() < 1.0 or gaps.max() >= 180.0:
        fail("geometry.motor_angles_deg", list(g.motor_angles_deg),
              "the motors must be distinct (at least 1 deg apart) and surround the platform "
              "(every gap between neighbours below 180 deg)")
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
    validate_platform(p.platform)
    validate_rod(p.rod)
    validate_drive(p.drive)
    validate_control(p.control)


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
