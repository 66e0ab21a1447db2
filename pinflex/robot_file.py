"""A robot file of any kind: the linear Delta, the rotary Delta, or a URDF with the extension.

``[robot]`` chooses:

- ``kind = "linear_delta"`` (the default, also when ``[robot]`` is absent):
  :class:`~pinflex.params.DeltaParameters`;
- ``kind = "rotary_delta"``: :class:`~pinflex.params_rotary.RotaryDeltaParameters`;
- ``urdf = "file.urdf"``: :class:`UrdfRobotFile`, any URDF that carries the
  pinflex extension (:mod:`pinflex.rigid.extension`). The path is relative to the
  robot file's directory (or absolute). ``package_dirs = ["dir", ...]`` (relative
  likewise) resolve ``package://`` mesh paths for the viewer. The file may hold
  ``[drive]`` and ``[control]`` tables; their keys override the drive and control
  attributes of *every* actuator of the extension (``drive.transmission`` only
  for actuators on prismatic joints). No other table is allowed.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any, ClassVar

from pinflex._checks import non_negative, positive
from pinflex.exceptions import ConfigError
from pinflex.params import (
    PLAUSIBLE_RANGES,
    Control,
    DeltaParameters,
    Drive,
    _coerce,
    parameters_from_dict,
    read_robot_toml,
    robot_table,
)
from pinflex.params_rotary import (
    ROTARY_RANGES,
    ROTARY_SECTIONS,
    RotaryDeltaParameters,
    rotary_parameters_from_dict,
)

DRIVE_KEYS = tuple(f.name for f in fields(Drive))
"""Drive attributes a ``[robot] urdf`` file may override (all actuators alike)."""

CONTROL_KEYS = tuple(f.name for f in fields(Control))
"""Control attributes a ``[robot] urdf`` file may override (all actuators alike)."""


@dataclass(frozen=True)
class UrdfRobotFile:
    """A robot file that names a URDF with the pinflex extension.

    Attributes:
        urdf: absolute path of the URDF.
        drive: overrides of the actuators' drive attributes (SI).
        control: overrides of the actuators' control gains.
        package_dirs: directories that resolve ``package://`` paths (absolute).
    """

    urdf: Path
    drive: dict[str, float] = field(default_factory=dict)
    control: dict[str, float] = field(default_factory=dict)
    package_dirs: tuple[Path, ...] = ()

    kind = "urdf"
    """The robot kind."""

    SECTIONS: ClassVar[dict[str, tuple[str, ...]]] = {
        "drive": DRIVE_KEYS, "control": CONTROL_KEYS}
    """The tables such a file may hold, with the keys each takes."""

    def to_dict(self) -> dict[str, Any]:
        """The file as a nested dict of plain values (its ``[robot]`` table and overrides)."""
        robot: dict[str, Any] = {"urdf": self.urdf.as_posix()}
        if self.package_dirs:
            robot["package_dirs"] = [p.as_posix() for p in self.package_dirs]
        return {"robot": robot, "drive": dict(self.drive), "control": dict(self.control)}

    def with_values(self, **dotted: Any) -> UrdfRobotFile:
        """A copy with some overrides set, by dotted key (``drive.gear_stiffness``, ...).

        Raises:
            ConfigError: a key such a file does not take, or a non-physical value.
        """
        data = self.to_dict()
        for key, value in dotted.items():
            section, _, name = key.partition(".")
            if section not in self.SECTIONS:
                raise ConfigError(
                    f"unknown key '{key}'; a [robot] urdf robot's keys are its [drive] and "
                    "[control] overrides: " + ", ".join(numeric_keys(self)), key=key)
            data[section][name] = value
        return urdf_robot_from_dict(data, self.urdf.parent)

    def to_toml(self) -> str:
        """The robot file as TOML text (absolute paths)."""
        lines = ["[robot]", f'urdf = "{self.urdf.as_posix()}"']
        if self.package_dirs:
            dirs = ", ".join(f'"{p.as_posix()}"' for p in self.package_dirs)
            lines.append(f"package_dirs = [{dirs}]")
        for name, table in (("drive", self.drive), ("control", self.control)):
            if table:
                lines += ["", f"[{name}]"] + [f"{k} = {float(v)!r}" for k, v in table.items()]
        return "\n".join(lines) + "\n"


RobotFile = DeltaParameters | RotaryDeltaParameters | UrdfRobotFile
"""What a robot file describes."""


def _overrides(data: Mapping[str, Any], name: str, keys: tuple[str, ...]) -> dict[str, float]:
    table = data.get(name, {})
    if not isinstance(table, Mapping):
        raise ConfigError(f"[{name}] must be a table, got {table!r}", key=name)
    out = {}
    for key, value in table.items():
        if key not in keys:
            raise ConfigError(
                f"unknown key '{name}.{key}'; a [robot] urdf file's [{name}] takes "
                f"{', '.join(keys)}", key=f"{name}.{key}",
            )  # fmt: skip
        out[key] = _coerce(f"{name}.{key}", value, 0.0)
    return out


def _resolve(base: Path, text: Any, key: str) -> Path:
    if not isinstance(text, str) or not text:
        raise ConfigError(f"{key} = {text!r}: expected a path (a string)", key=key)
    path = Path(text)
    return (path if path.is_absolute() else base / path).resolve()


def urdf_robot_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".") -> UrdfRobotFile:
    """The :class:`UrdfRobotFile` of a parsed robot file with ``[robot] urdf``.

    Args:
        data: the parsed robot file.
        base_dir: directory that relative paths start from (the robot file's).

    Raises:
        ConfigError: a table other than robot/drive/control, an unknown or
            non-physical override, or a URDF path that does not exist.
    """
    robot = robot_table(data)
    base = Path(base_dir)
    for name in data:
        if name not in ("robot", "drive", "control"):
            raise ConfigError(
                f"unknown section [{name}]; a [robot] urdf file takes [robot], [drive] and "
                "[control] only (the URDF describes the rest)", key=name,
            )  # fmt: skip
    urdf = _resolve(base, robot.get("urdf"), "robot.urdf")
    if urdf.suffix.lower() != ".urdf":
        raise ConfigError(f"robot.urdf = {str(urdf)!r}: must name a .urdf file", key="robot.urdf")
    if not urdf.is_file():
        raise ConfigError(f"robot.urdf = {str(urdf)!r}: no such file", key="robot.urdf")
    dirs = robot.get("package_dirs", [])
    if not isinstance(dirs, list):
        raise ConfigError(
            f"robot.package_dirs = {dirs!r}: expected a list of directories",
            key="robot.package_dirs",
        )
    package_dirs = tuple(_resolve(base, d, "robot.package_dirs") for d in dirs)
    for d in package_dirs:
        if not d.is_dir():
            raise ConfigError(
                f"robot.package_dirs: {str(d)!r} is not a directory", key="robot.package_dirs"
            )
    drive = _overrides(data, "drive", DRIVE_KEYS)
    control = _overrides(data, "control", CONTROL_KEYS)
    for key, value in drive.items():
        (non_negative if key == "friction" else positive)(f"drive.{key}", value)
    for key, value in control.items():
        (positive if key == "tiv" else non_negative)(f"control.{key}", value)
    return UrdfRobotFile(urdf, drive, control, package_dirs)


def robot_file_from_dict(data: Mapping[str, Any], base_dir: str | Path = ".") -> RobotFile:
    """The robot a parsed robot file describes, of whichever kind ``[robot]`` says.

    Raises:
        ConfigError: anything wrong with the file (naming the key).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"a robot file is a table of sections, got {type(data).__name__}")
    robot = robot_table(data)
    if "urdf" in robot:
        return urdf_robot_from_dict(data, base_dir)
    kind = robot.get("kind", "linear_delta")
    reader = rotary_parameters_from_dict if kind == "rotary_delta" else parameters_from_dict
    try:
        return reader(data)
    except ConfigError as exc:
        hint = _other_kind_hint(exc.key, kind) if str(exc).startswith("unknown ") else ""
        if not hint:
            raise
        raise ConfigError(f"{exc}{hint}", key=exc.key) from None


def _other_kind_hint(key: str | None, kind: str) -> str:
    """`` (<key> belongs to [robot] kind = "...")`` when another kind takes ``key``."""
    if not key:
        return ""
    section, _, name = key.partition(".")
    for other, tables in (("linear_delta", DeltaParameters.SECTIONS),
                          ("rotary_delta", ROTARY_SECTIONS)):
        if other != kind and section in tables and (
                not name or name in {f.name for f in fields(tables[section])}):
            return f' ({key} belongs to [robot] kind = "{other}")'
    return ""


def numeric_keys(spec: RobotFile) -> dict[str, type]:
    """The keys of a robot file that hold one number, with their type (float or int).

    A Delta kind's: every key of its tables whose value is a number (not a flag, a
    word or a list). A ``[robot] urdf`` file's: every ``[drive]`` and ``[control]``
    override it may set, whether it sets it or not (all floats).
    """
    if isinstance(spec, UrdfRobotFile):
        return {f"{section}.{name}": float
                for section, names in spec.SECTIONS.items() for name in names}
    return {f"{section}.{name}": type(value)
            for section, table in spec.to_dict().items() for name, value in table.items()
            if isinstance(value, (float, int)) and not isinstance(value, bool)}


def plausible_range(spec: RobotFile, key: str) -> tuple[float, float, str] | None:
    """The plausible range ``(low, high, unit)`` of a numeric key of ``spec``'s kind, if any.

    (A ``[robot] urdf`` file's overrides take the linear Delta's ranges of their keys.)
    """
    ranges = ROTARY_RANGES if isinstance(spec, RotaryDeltaParameters) else PLAUSIBLE_RANGES
    return ranges.get(key)


def load_robot_file(path: str | Path | None = None) -> RobotFile:
    """Read and validate a robot file of any kind; ``None`` gives the reference linear Delta.

    Raises:
        ConfigError: the file is missing, not TOML, or invalid.
    """
    if path is None:
        return DeltaParameters()
    data = read_robot_toml(path)
    return robot_file_from_dict(data, Path(path).parent)


__all__ = ["RobotFile", "UrdfRobotFile", "load_robot_file", "numeric_keys", "plausible_range",
           "robot_file_from_dict",
           "urdf_robot_from_dict"]
