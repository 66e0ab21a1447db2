"""The robot file: parameters of a linear Delta, their validation and derived quantities.

A robot file is TOML with the sections ``geometry``, ``slider``, ``platform``,
``rod``, ``drive`` and ``control`` (see ``README.md`` and ``docs/spec/contract.md``). Every key
defaults to the reference robot, so an empty file is the reference robot. An
unknown key, a wrong type or a value that cannot be physical raises
:class:`~pinflex.exceptions.ConfigError` naming the key, the value and the rule.

All quantities are SI. Derived quantities (rod section, slider-side gearbox
stiffness, ...) live in :class:`DeltaParameters` properties and nowhere else.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, field, fields
from functools import cached_property
from pathlib import Path
from typing import Any, ClassVar, TypeVar

import numpy as np

from pinflex._checks import fail, non_negative, positive
from pinflex._tables import ROBOT_KINDS, entry, ranges_of
from pinflex.exceptions import ConfigError
from pinflex.fileio import read_text_file

GRAVITY = 9.81
"""Magnitude of gravity [m/s^2]; the world's gravity vector is (0, 0, -GRAVITY)."""

TUBE_MASS_TOLERANCE = 0.01
"""Relative disagreement allowed between a tube's given mass and rho*A*L."""

SINGULAR_HEIGHT = 1e-9
"""Smallest vertical rod extent [m] of a linear Delta's chain: below it the chain is
singular (rods horizontal), so the pose is outside the workspace."""


@dataclass(frozen=True)
class Geometry:
    """Geometry of the linear Delta [m, deg]."""

    base_radius: float = entry(0.233, "m", "R: radius of the circle of the rail axes",
                               (1e-3, 10.0, "m"))
    platform_radius: float = entry(0.073, "m", "r: radius of the circle of the platform's rod "
                                   "joints", (1e-3, 10.0, "m"))
    rod_length: float = entry(0.213, "m", "L: length of every rod between its joint centres",
                              (1e-3, 20.0, "m"))
    rod_spacing: float = entry(0.050, "m", "d: distance between the two rods of a parallelogram",
                               (1e-4, 10.0, "m"))
    rail_angles_deg: tuple[float, float, float] = entry(
        (90.0, 210.0, 330.0), "deg", "angle of each rail about z, from x")


@dataclass(frozen=True)
class Slider:
    """A slider on its rail [kg]."""

    mass: float = entry(0.397, "kg", "mass of one slider", (1e-4, 1e3, "kg"))


@dataclass(frozen=True)
class Platform:
    """The moving platform [kg, kg m^2]; zero inertia means a thin disc of radius r."""

    mass: float = entry(0.195, "kg", "mass of the platform", (1e-4, 1e3, "kg"))
    inertia: tuple[float, float, float] = entry(
        (0.0, 0.0, 0.0), "kg m^2", "principal moments [Ixx, Iyy, Izz] about its centre; all "
        "zero = thin disc of radius r", (1e-9, 1e3, "kg m^2"))


@dataclass(frozen=True)
class Rod:
    """One rod of a parallelogram (all six are equal)."""

    mass: float = entry(0.032, "kg", "mass of one rod", (1e-5, 1e3, "kg"))
    youngs_modulus: float = entry(2.0e11, "Pa", "Young's modulus E of the rod material",
                                  (1e5, 1e18, "Pa"))
    density: float = entry(7850.0, "kg/m^3", "density rho of the rod material",
                           (10.0, 1e5, "kg/m^3"))
    section: str = entry("solid_circle", "-", '"solid_circle" (diameter from mass, density, '
                         'length) or "tube"')
    outer_diameter: float = entry(0.0, "m", "outer diameter of a tube (tube only)",
                                  (1e-5, 1.0, "m"))
    inner_diameter: float = entry(0.0, "m", "inner diameter of a tube (tube only; mass follows "
                                  "from rho A L)", (0.0, 1.0, "m"))
    axial: str = entry("rigid", "-", '"rigid" or "elastic" (axial stretch of the rods)')
    modes_per_plane: int = entry(2, "-", "assumed bending modes per plane per rod; 0 = rigid "
                                 "rods", (0, 10, "modes"))
    damping_ratio: float = entry(0.005, "-", "modal damping ratio of the rod bending modes")


@dataclass(frozen=True)
class DriveCore:
    """Servo drive of one actuator: motor and gearbox (the keys every Delta kind's drive has)."""

    winding_inductance: float = entry(1.58e-3, "H", "armature winding inductance",
                                      (1e-8, 10.0, "H"))
    winding_resistance: float = entry(0.32, "ohm", "armature winding resistance",
                                      (1e-5, 1e4, "ohm"))
    supply_voltage: float = entry(200.0, "V", "largest armature voltage the amplifier gives",
                                  (0.1, 1e5, "V"))
    rotor_inertia: float = entry(3.12e-4, "kg m^2", "motor rotor inertia",
                                 (1e-10, 10.0, "kg m^2"))
    torque_constant: float = entry(0.34, "N m/A", "motor torque constant (= back-EMF constant "
                                   "[V s/rad])", (1e-10, 1e3, "N m/A"))
    friction: float = entry(0.003, "N m s/rad", "viscous friction at the motor",
                            (0.0, 1e3, "N m s/rad"))
    gear_ratio: float = entry(0.025, "-", "gearbox output speed / motor speed",
                              (1e-5, 10.0, "(output/input)"))
    gear_stiffness: float = entry(6187.94, "N m/rad", "torsional stiffness at the gearbox output",
                                  (1e-2, 1e10, "N m/rad"))


LIMIT_KEYS = ("max_current", "max_motor_speed")
"""The ``[drive]`` keys that are limits, not dynamics (the planner and ``tune`` check them)."""


@dataclass(frozen=True)
class Drive(DriveCore):
    """Servo drive of one slider: motor, gearbox, transmission (all three equal)."""

    transmission: float = entry(0.030, "m/rad", "slider travel per radian of gearbox output",
                                (1e-6, 1.0, "m/rad"))
    max_current: float = entry(30.0, "A", "armature current limit (checked by tune --check-move)")
    max_motor_speed: float = entry(628.3, "rad/s", "motor speed limit (checked by tune "
                                   "--check-move)")


@dataclass(frozen=True)
class Control:
    """Cascade controller gains of each chain."""

    kpp: float = entry(10000.0, "(rad/s)/m", "position gain: motor speed demand per metre of "
                       "slider error", (0.0, 1e10, "(rad/s)/m"))
    kpv: float = entry(2.0, "V/(rad/s)", "velocity gain: volts per motor rad/s of speed error",
                       (0.0, 1e8, "V s/rad"))
    tiv: float = entry(0.02, "s", "integration time constant of the velocity PI",
                       (1e-8, 1e4, "s"))


_SECTIONS: dict[str, type] = {
    "geometry": Geometry,
    "slider": Slider,
    "platform": Platform,
    "rod": Rod,
    "drive": Drive,
    "control": Control,
}


class DeltaCommon:
    """What the Delta kinds share: three chains at azimuths, two-rod parallelograms, a platform.

    A mixin of :class:`DeltaParameters` and
    :class:`~pinflex.params_rotary.RotaryDeltaParameters`: it needs ``geometry``
    (``platform_radius``, ``rod_length``), ``platform`` and ``rod``.
    """

    geometry: Any
    platform: Platform
    rod: Rod
    drive: DriveCore
    control: Control
    kind: ClassVar[str]
    """The robot kind (``[robot] kind``)."""
    SECTIONS: ClassVar[dict[str, type]]
    """The tables of the kind: section name -> dataclass."""
    AZIMUTHS: ClassVar[str]
    """The ``[geometry]`` key of the chains' azimuths [deg]."""
    from_dict: ClassVar[Callable[[Mapping[str, Any]], Any]]
    """Validated parameters of a parsed robot file of the kind."""

    # ---------------------------------------------------------------- geometry
    @property
    def azimuths_deg(self) -> tuple[float, float, float]:
        """Chain azimuths [deg]: the rails' or the motors' (``[geometry]``)."""
        return tuple(getattr(self.geometry, self.AZIMUTHS))

    @property
    def azimuths_rad(self) -> np.ndarray:
        """Chain azimuths phi_i [rad], shape (3,)."""
        return np.deg2rad(np.asarray(self.azimuths_deg, dtype=float))

    @cached_property
    def radial_units(self) -> np.ndarray:
        """Radial unit vectors u_i = (cos phi_i, sin phi_i, 0), shape (3, 3), one per row."""
        phi = self.azimuths_rad
        return np.stack([np.cos(phi), np.sin(phi), np.zeros(3)], axis=1)

    @cached_property
    def tangential_units(self) -> np.ndarray:
        """Tangential unit vectors t_i = u_i x e_z, shape (3, 3), one per row."""
        return np.cross(self.radial_units, np.array([0.0, 0.0, 1.0]))

    # --------------------------------------------------------------- platform
    @property
    def platform_inertia(self) -> np.ndarray:
        """Platform inertia about its centre [kg m^2], (3, 3); a thin disc if all zero."""
        ixx, iyy, izz = self.platform.inertia
        if ixx == iyy == izz == 0.0:
            m, r = self.platform.mass, self.geometry.platform_radius
            ixx = iyy = m * r**2 / 4.0
            izz = m * r**2 / 2.0
        return np.diag([ixx, iyy, izz])

    # -------------------------------------------------------------------- rod
    @property
    def rod_mass(self) -> float:
        """Mass of one rod [kg] (from the section for a tube whose mass was left out)."""
        return self.rod.mass

    @property
    def rod_area(self) -> float:
        """Cross-section area A [m^2]."""
        if self.rod.section == "tube":
            do, di = self.rod.outer_diameter, self.rod.inner_diameter
            return math.pi * (do**2 - di**2) / 4.0
        return self.rod.mass / (self.rod.density * self.geometry.rod_length)

    @property
    def rod_outer_diameter(self) -> float:
        """Outer diameter of the rod [m]."""
        if self.rod.section == "tube":
            return self.rod.outer_diameter
        return math.sqrt(4.0 * self.rod_area / math.pi)

    @property
    def rod_inner_diameter(self) -> float:
        """Inner diameter of the rod [m] (0 for a solid circle)."""
        return self.rod.inner_diameter if self.rod.section == "tube" else 0.0

    @property
    def rod_second_moment(self) -> float:
        """Second moment of area I about a diameter [m^4]."""
        do, di = self.rod_outer_diameter, self.rod_inner_diameter
        return math.pi * (do**4 - di**4) / 64.0

    @property
    def rod_bending_stiffness(self) -> float:
        """Bending stiffness EI [N m^2]."""
        return self.rod.youngs_modulus * self.rod_second_moment

    @property
    def rod_axial_stiffness(self) -> float:
        """Axial stiffness of one rod EA/L [N/m]."""
        return self.rod.youngs_modulus * self.rod_area / self.geometry.rod_length

    @property
    def rod_mass_per_length(self) -> float:
        """Rho A [kg/m]."""
        return self.rod.density * self.rod_area

    def rod_pinned_frequency_hz(self, n: int) -> float:
        """n-th bending frequency of one pinned-pinned rod alone [Hz]."""
        if n < 1:
            raise ConfigError(f"mode number must be >= 1, got {n}")
        lam = n * math.pi / self.geometry.rod_length
        return lam**2 * math.sqrt(self.rod_bending_stiffness / self.rod_mass_per_length) / (
            2.0 * math.pi
        )

    # ------------------------------------------------------------- conversion
    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The parameters as a nested dict of plain values (the robot file's layout)."""
        out: dict[str, dict[str, Any]] = {}
        for name in self.SECTIONS:
            section = asdict(getattr(self, name))
            out[name] = {k: list(v) if isinstance(v, tuple) else v for k, v in section.items()}
        return out

    def to_toml(self) -> str:
        """The parameters as a complete robot file (TOML text)."""
        lines: list[str] = [] if self.kind == "linear_delta" else [
            "[robot]", f'kind = "{self.kind}"', ""]
        for name, section in self.to_dict().items():
            lines.append(f"[{name}]")
            for key, value in section.items():
                lines.append(f"{key} = {_toml_value(value)}")
            lines.append("")
        return "\n".join(lines)

    def with_values(self, **dotted: Any) -> Any:
        """A copy with some values changed, by dotted key.

        Example: ``p.with_values(**{"rod.mass": 0.04})``.
        """
        data = self.to_dict()
        for key, value in dotted.items():
            section, _, name = key.partition(".")
            if section not in data or name not in data[section]:
                raise ConfigError(f"unknown key '{key}'", key=key)
            data[section][name] = value
        if self.kind != "linear_delta":
            data["robot"] = {"kind": self.kind}
        return type(self).from_dict(data)


@dataclass(frozen=True)
class DeltaParameters(DeltaCommon):
    """All parameters of one linear Delta, validated.

    Build it with :func:`load_parameters`, :func:`parameters_from_dict` or
    ``DeltaParameters()`` (the reference robot); derived quantities are
    properties.
    """

    geometry: Geometry = field(default_factory=Geometry)
    slider: Slider = field(default_factory=Slider)
    platform: Platform = field(default_factory=Platform)
    rod: Rod = field(default_factory=Rod)
    drive: Drive = field(default_factory=Drive)
    control: Control = field(default_factory=Control)

    def __post_init__(self) -> None:
        _validate(self)

    # ---------------------------------------------------------------- geometry
    kind: ClassVar[str] = "linear_delta"
    SECTIONS: ClassVar[dict[str, type]] = _SECTIONS
    AZIMUTHS: ClassVar[str] = "rail_angles_deg"

    @cached_property
    def rail_angles_rad(self) -> np.ndarray:
        """Rail azimuths phi_i [rad], shape (3,)."""
        return self.azimuths_rad

    @property
    def home_slider_height(self) -> float:
        """Slider height at the home pose p = 0: sqrt(L^2 - (R - r)^2) [m]."""
        g = self.geometry
        return math.sqrt(g.rod_length**2 - (g.base_radius - g.platform_radius) ** 2)

    # ------------------------------------------------------------------ drive
    @property
    def slider_gear_stiffness(self) -> float:
        """Gearbox spring seen at the slider k_g / l^2 [N/m]."""
        return self.drive.gear_stiffness / self.drive.transmission**2

    @property
    def motor_side_mass(self) -> float:
        """Rotor inertia seen at the slider J_m / (n l)^2 [kg]."""
        d = self.drive
        return d.rotor_inertia / (d.gear_ratio * d.transmission) ** 2

    @property
    def lumped_slider_load(self) -> float:
        """Rigid slider-side load per chain m_slider + m_platform/3 + m_rod [kg]."""
        return self.slider.mass + self.platform.mass / 3.0 + self.rod.mass

    @property
    def lumped_load_inertia(self) -> float:
        """The lumped load seen at the motor (n l)^2 m_load [kg m^2]."""
        d = self.drive
        return (d.gear_ratio * d.transmission) ** 2 * self.lumped_slider_load

def _toml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return f'"{value}"'
    if isinstance(value, list):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, float):
        return repr(value)
    return str(value)


# ------------------------------------------------------------------ parsing
def _coerce(key: str, value: Any, default: Any) -> Any:
    """Check the type of one value against its default's type and convert it."""
    if isinstance(default, tuple):
        if not isinstance(value, (list, tuple)) or len(value) != len(default):
            raise ConfigError(
                f"{key} = {value!r}: expected a list of {len(default)} numbers", key=key
            )
        return tuple(_coerce(f"{key}[{i}]", v, default[i]) for i, v in enumerate(value))
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise ConfigError(f"{key} = {value!r}: expected true or false", key=key)
        return value
    if isinstance(default, int):
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(f"{key} = {value!r}: expected a whole number", key=key)
        return value
    if isinstance(default, float):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(f"{key} = {value!r}: expected a number", key=key)
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(f"{key} = {value!r}: expected a finite number", key=key)
        return value
    if isinstance(default, str):
        if not isinstance(value, str):
            raise ConfigError(f"{key} = {value!r}: expected a string", key=key)
        return value
    raise TypeError(f"unsupported default type for {key}")  # pragma: no cover




def parse_sections(
    data: Mapping[str, Any], sections: Mapping[str, type], rod_length: float
) -> dict[str, Any]:
    """Check and convert the tables of one robot kind into its section dataclasses.

    Args:
        data: the parsed robot file without its ``[robot]`` table.
        sections: section name -> dataclass (its field defaults give types and defaults).
        rod_length: the rod length [m] the file sets (for a tube rod's mass rho A L).

    Raises:
        ConfigError: unknown section or key, wrong type (:mod:`pinflex.robot_file`
            adds the kind an unknown key belongs to).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"a robot file is a table of sections, got {type(data).__name__}")
    for name in data:
        if name not in sections:
            raise ConfigError(
                f"unknown section [{name}]; the sections are {', '.join(sections)}", key=name,
            )  # fmt: skip
    out: dict[str, Any] = {}
    for name, cls in sections.items():
        given = data.get(name, {})
        if not isinstance(given, Mapping):
            raise ConfigError(f"[{name}] must be a table, got {given!r}", key=name)
        defaults = {f.name: f.default for f in fields(cls)}
        for key in given:
            if key not in defaults:
                raise ConfigError(
                    f"unknown key '{name}.{key}'; [{name}] takes {', '.join(defaults)}",
                    key=f"{name}.{key}",
                )  # fmt: skip
        values = {k: _coerce(f"{name}.{k}", v, defaults[k]) for k, v in given.items()}
        if name == "rod" and values.get("section", defaults["section"]) == "tube" and (
            "mass" not in values
        ):
            values["mass"] = _tube_mass(values, rod_length, defaults)
        out[name] = cls(**values)
    return out


def check_tube_mass(rod: Any, area: float, length: float, given: Mapping[str, Any]) -> None:
    """A tube rod's given mass must agree with rho A L within :data:`TUBE_MASS_TOLERANCE`."""
    if "mass" in given and rod.section == "tube":
        implied = rod.density * area * length
        if abs(rod.mass - implied) > TUBE_MASS_TOLERANCE * implied:
            raise ConfigError(
                f"rod.mass = {rod.mass!r} disagrees with the tube section "
                f"(rho A L = {implied:.6g} kg) by more than {TUBE_MASS_TOLERANCE:.0%}",
                key="rod.mass",
            )


def robot_table(data: Mapping[str, Any]) -> dict[str, Any]:
    """The ``[robot]`` table of a parsed robot file, checked ({} if absent).

    Raises:
        ConfigError: not a table, an unknown key, an unknown kind, or both
            ``kind`` and ``urdf``.
    """
    table = data.get("robot", {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"[robot] must be a table, got {table!r}", key="robot")
    allowed = ("kind", "urdf", "package_dirs")
    for key in table:
        if key not in allowed:
            raise ConfigError(
                f"unknown key 'robot.{key}'; [robot] takes {', '.join(allowed)}", key=f"robot.{key}"
            )
    if "kind" in table and "urdf" in table:
        raise ConfigError(
            "[robot] sets both kind and urdf; a robot file is either a built-in kind or a URDF",
            key="robot.kind",
        )
    kind = table.get("kind", "linear_delta")
    if not isinstance(kind, str) or kind not in ROBOT_KINDS:
        raise ConfigError(
            f"robot.kind = {kind!r}: must be one of {', '.join(ROBOT_KINDS)} "
            '(or set robot.urdf = "file.urdf")', key="robot.kind",
        )  # fmt: skip
    if "package_dirs" in table and "urdf" not in table:
        raise ConfigError(
            "robot.package_dirs is for a [robot] urdf file only", key="robot.package_dirs"
        )
    return dict(table)


def parameters_from_dict(data: Mapping[str, Any]) -> DeltaParameters:
    """Build validated linear-Delta parameters from a nested mapping (a parsed robot file).

    A ``[robot]`` table may say ``kind = "linear_delta"``; any other kind is
    read by :func:`pinflex.robot_file.robot_file_from_dict`.

    Raises:
        ConfigError: unknown section or key, wrong type, non-physical value, or
            another robot kind.
    """
    return kind_from_dict(DeltaParameters, data)


K = TypeVar("K", bound=DeltaCommon)


def kind_from_dict(cls: type[K], data: Mapping[str, Any]) -> K:
    """Validated parameters of the Delta kind ``cls`` from a parsed robot file of that kind.

    Raises:
        ConfigError: unknown section or key, wrong type, non-physical value, or a file
            of another kind (``robot.kind``).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"a robot file is a table of sections, got {type(data).__name__}")
    robot = robot_table(data)
    kind = "a URDF robot" if "urdf" in robot else robot.get("kind", "linear_delta")
    if kind != cls.kind:
        raise ConfigError(
            f"this robot file describes {kind}, not a {cls.kind} robot; read it with "
            "pinflex.robot_file.load_robot_file", key="robot.kind",
        )  # fmt: skip
    data = {k: v for k, v in data.items() if k != "robot"}
    geometry = data.get("geometry", {})
    length = cls.SECTIONS["geometry"]().rod_length  # the kind's default
    if isinstance(geometry, Mapping):
        length = geometry.get("rod_length", length)
    params = cls(**parse_sections(data, cls.SECTIONS, length))
    check_tube_mass(params.rod, params.rod_area, params.geometry.rod_length, data.get("rod", {}))
    return params


def _tube_mass(rod: Mapping[str, Any], length: Any, defaults: Mapping[str, Any]) -> float:
    """Rho A L of a tube, from raw (not yet validated) values."""
    do = rod.get("outer_diameter", defaults["outer_diameter"])
    di = rod.get("inner_diameter", defaults["inner_diameter"])
    rho = rod.get("density", defaults["density"])
    try:
        mass = float(rho * math.pi * (do**2 - di**2) / 4.0 * float(length))
        valid = do > 0.0 and 0.0 <= di < do and math.isfinite(mass) and mass > 0.0
    except (TypeError, ValueError, OverflowError):
        valid = False
    # otherwise the validator raises the precise error; any positive placeholder will do
    return mass if valid else float(defaults["mass"])


def read_robot_toml(path: str | Path) -> dict[str, Any]:
    """The tables of a robot file, read as TOML (no validation of the keys).

    Raises:
        ConfigError: the path is not a str or Path, the file is missing or unreadable
            (:func:`~pinflex.fileio.read_text_file`), or it is not TOML.
    """
    if not isinstance(path, (str, Path)):
        raise ConfigError(f"path = {path!r}: a robot file is named by a str or a Path, got "
                          f"{type(path).__name__}", key="path")
    path = Path(path)
    text = read_text_file(path, "robot file")
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"robot file '{path}' is not valid TOML: {exc}") from exc


def load_parameters(path: str | Path | None = None) -> DeltaParameters:
    """Read and validate a robot file; ``None`` gives the reference robot.

    Raises:
        ConfigError: the file is missing, not TOML, or invalid.
    """
    if path is None:
        return DeltaParameters()
    return parameters_from_dict(read_robot_toml(path))


# ---------------------------------------------------------------- validation
PLAUSIBLE_RANGES: dict[str, tuple[float, float, str]] = ranges_of(_SECTIONS)
"""Physically plausible range ``(low, high, unit)`` of every numeric robot-file key.

Wide enough for a tabletop to a large industrial robot (and for the stiff-rod and
high-gain limits the tests and studies use), narrow enough that no value inside
overflows or underflows the equations. ``platform.inertia`` moments may also be 0
(all three: a thin disc); ``rod.modes_per_plane`` bounds the model's size.
"""

SINGULAR_MARGIN = 1e-3
"""Smallest relative excess of the rod length over R - r: closer, the home pose is at the
singular edge of the workspace (rods lying in the rail plane)."""

MIN_ROD_DIAMETER = 1e-5
"""Smallest rod diameter [m] (a solid rod's follows from rod.mass, rod.density, rod_length)."""

MAX_ROD_DIAMETER_RATIO = 0.5
"""Largest rod diameter as a fraction of the rod length: a slender (Euler-Bernoulli) rod."""


def check_types(p: DeltaCommon) -> None:
    """Every section of the right class and every value of its key's type (dataclass path)."""
    for name, cls in p.SECTIONS.items():
        section = getattr(p, name)
        if not isinstance(section, cls):
            raise ConfigError(f"{name} = {section!r}: expected a pinflex.params.{cls.__name__}",
                              key=name)
        for f in fields(cls):
            _coerce(f"{name}.{f.name}", getattr(section, f.name), f.default)


def _range(key: str, value: float,
           ranges: Mapping[str, tuple[float, float, str]] = PLAUSIBLE_RANGES) -> None:
    """Raise ConfigError unless ``value`` lies in the key's plausible range."""
    lo, hi, unit = ranges[key]
    if lo > 0.0 and not value > 0.0:
        fail(key, value, "must be positive")
    if not value >= 0.0:
        fail(key, value, "must be 0 (rigid rods) or more" if key == "rod.modes_per_plane"
              else "must not be negative")
    if not lo <= value <= hi:
        fail(key, value, f"must lie in [{lo:g}, {hi:g}] {unit}, the plausible range")


def check_ranges(p: DeltaCommon,
                 ranges: Mapping[str, tuple[float, float, str]] = PLAUSIBLE_RANGES) -> None:
    """Every numeric key of ``ranges`` inside its plausible range (``section.key`` names)."""
    for key in ranges:
        section, name = key.split(".")
        value = getattr(getattr(p, section), name)
        if key == "platform.inertia":
            for i, v in enumerate(value):
                if v != 0.0:
                    _inertia_range(i, v)
        elif key in ("rod.outer_diameter", "rod.inner_diameter") and p.rod.section != "tube":
            continue
        else:
            _range(key, value, ranges)


def _inertia_range(i: int, value: float) -> None:
    lo, hi, unit = PLAUSIBLE_RANGES["platform.inertia"]
    if not value >= 0.0:
        fail(f"platform.inertia[{i}]", value, "must not be negative")
    if not lo <= value <= hi:
        fail(f"platform.inertia[{i}]", value,
              f"must be 0 (all three: a thin disc) or lie in [{lo:g}, {hi:g}] {unit}, the "
              "plausible range")


def _validate(p: DeltaParameters) -> None:
    check_types(p)
    check_ranges(p)
    _check_signs(p)
    _check_proportions(p)


def _check_proportions(p: DeltaParameters) -> None:
    """The rod clear of the singular length and of a plausible slenderness."""
    g = p.geometry
    edge = (g.base_radius - g.platform_radius) * (1.0 + SINGULAR_MARGIN)
    if g.rod_length < edge:
        fail("geometry.rod_length", g.rod_length,
              f"must be at least {edge:.9g} m, {SINGULAR_MARGIN:.1%} longer than R - r "
              f"= {g.base_radius - g.platform_radius:.9g} m: closer, the home pose lies at "
              "the singular edge of the workspace")
    check_rod_slenderness(p)


def check_rod_slenderness(p: DeltaCommon) -> None:
    """The rod's diameter in [MIN_ROD_DIAMETER, MAX_ROD_DIAMETER_RATIO x rod_length]."""
    g = p.geometry
    diameter = p.rod_outer_diameter
    if not MIN_ROD_DIAMETER <= diameter <= MAX_ROD_DIAMETER_RATIO * g.rod_length:
        source = ("rod.outer_diameter" if p.rod.section == "tube"
                  else "rod.mass / (rod.density geometry.rod_length)")
        fail("rod.mass" if p.rod.section != "tube" else "rod.outer_diameter",
              p.rod.mass if p.rod.section != "tube" else p.rod.outer_diameter,
              f"gives a rod diameter of {diameter:.3g} m (from {source}); it must lie in "
              f"[{MIN_ROD_DIAMETER:g}, {MAX_ROD_DIAMETER_RATIO:g} x rod_length = "
              f"{MAX_ROD_DIAMETER_RATIO * g.rod_length:.3g}] m")


def _check_signs(p: DeltaParameters) -> None:
    g = p.geometry
    check_chains(p, "rails")
    if not g.rod_length > g.base_radius - g.platform_radius:
        fail(
            "geometry.rod_length",
            g.rod_length,
            f"must be longer than R - r = {g.base_radius - g.platform_radius:.6g} m",
        )
    positive("slider.mass", p.slider.mass)
    validate_shared_tables(p)


def check_chains(p: DeltaCommon, chains: str) -> None:
    """The rules of the three chains every Delta kind shares (``chains``: "rails", "motors").

    Every length of ``[geometry]`` positive, R > r, the rod spacing d narrower than the
    platform (d < 2 r), and the chains' azimuths distinct and around the platform.
    """
    g = p.geometry
    for f in fields(g):
        if f.type in (float, "float"):
            positive(f"geometry.{f.name}", getattr(g, f.name))
    if not g.base_radius > g.platform_radius:
        fail("geometry.base_radius", g.base_radius,
              f"must exceed geometry.platform_radius = {g.platform_radius!r}")
    if not g.rod_spacing < 2.0 * g.platform_radius:
        fail("geometry.rod_spacing", g.rod_spacing,
              f"must be narrower than the platform, 2 r = {2.0 * g.platform_radius:.6g} m")
    angles = np.mod(np.asarray(p.azimuths_deg), 360.0)
    gaps = np.diff(np.sort(np.append(angles, angles.min() + 360.0)))
    if gaps.min() < 1.0 or gaps.max() >= 180.0:
        fail(f"geometry.{p.AZIMUTHS}", list(p.azimuths_deg),
              f"the {chains} must be distinct (at least 1 deg apart) and surround the platform "
              "(every gap between neighbours below 180 deg)")


def validate_shared_tables(p: DeltaCommon) -> None:
    """The rules of the tables every Delta kind has: platform, rod, drive, control."""
    validate_platform(p.platform)
    validate_rod(p.rod)
    validate_drive(p.drive)
    validate_control(p.control)


def validate_platform(platform: Any) -> None:
    """The ``[platform]`` table's signs and inertia rule (shared by the Delta kinds)."""
    positive("platform.mass", platform.mass)
    inertia = platform.inertia
    for i, value in enumerate(inertia):
        non_negative(f"platform.inertia[{i}]", value)
    if any(v > 0.0 for v in inertia):
        a, b, c = inertia
        if min(inertia) <= 0.0 or a + b < c or b + c < a or a + c < b:
            fail(
                "platform.inertia",
                list(inertia),
                "principal moments must all be positive and satisfy the triangle "
                "inequality (or all be zero for a thin disc)",
            )


def validate_rod(rod: Any) -> None:
    """The ``[rod]`` table's rules (shared by the Delta kinds)."""
    positive("rod.mass", rod.mass)
    positive("rod.youngs_modulus", rod.youngs_modulus)
    positive("rod.density", rod.density)
    if rod.section not in ("solid_circle", "tube"):
        fail("rod.section", rod.section, 'must be "solid_circle" or "tube"')
    if rod.section == "tube":
        positive("rod.outer_diameter", rod.outer_diameter)
        non_negative("rod.inner_diameter", rod.inner_diameter)
        if not rod.inner_diameter < rod.outer_diameter:
            fail(
                "rod.inner_diameter",
                rod.inner_diameter,
                f"must be smaller than rod.outer_diameter = {rod.outer_diameter!r}",
            )
    else:
        for key in ("outer_diameter", "inner_diameter"):
            if getattr(rod, key) != 0.0:
                fail(
                    f"rod.{key}",
                    getattr(rod, key),
                    'is for section = "tube" only; a solid circle takes its diameter '
                    "from mass, density and length",
                )
    if rod.axial not in ("rigid", "elastic"):
        fail("rod.axial", rod.axial, 'must be "rigid" or "elastic"')
    if rod.modes_per_plane < 0:
        fail("rod.modes_per_plane", rod.modes_per_plane, "must be 0 (rigid rods) or more")
    if not 0.0 <= rod.damping_ratio < 1.0:
        fail("rod.damping_ratio", rod.damping_ratio, "must lie in [0, 1)")


DRIVE_POSITIVE = (
    "winding_inductance", "winding_resistance", "supply_voltage", "rotor_inertia",
    "torque_constant", "gear_ratio", "gear_stiffness", "transmission", "max_current",
    "max_motor_speed",
)
"""Drive parameters that must be positive (``friction`` may be zero)."""


def validate_drive(d: Any) -> None:
    """The ``[drive]`` table's signs (a table without ``transmission`` skips it)."""
    for key in DRIVE_POSITIVE:
        if hasattr(d, key):
            positive(f"drive.{key}", getattr(d, key))
    non_negative("drive.friction", d.friction)


def validate_control(gains: Any) -> None:
    """The ``[control]`` table's signs."""
    non_negative("control.kpp", gains.kpp)
    non_negative("control.kpv", gains.kpv)
    positive("control.tiv", gains.tiv)


__all__ = [
    "GRAVITY",
    "SINGULAR_HEIGHT",
    "Control",
    "DeltaParameters",
    "Drive",
    "Geometry",
    "Platform",
    "Rod",
    "Slider",
    "load_parameters",
    "parameters_from_dict",
]


DeltaParameters.from_dict = staticmethod(parameters_from_dict)
