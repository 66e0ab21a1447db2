"""The robot file's keys with their units and meaning, per kind; the commented robot file.

Every key's default, unit, meaning and plausible range is declared once, on its
table's field (:mod:`pinflex._tables`). :data:`KEYS` is the linear Delta's,
:data:`ROTARY_KEYS` the rotary Delta's; ``pinflex config`` prints
:func:`commented_toml` (any kind: a ``[robot] urdf`` file gets its
``[drive]``/``[control]`` override keys), and the documentation's robot-file
reference is generated from the same tables.
"""

from __future__ import annotations

from collections.abc import Mapping

from pinflex._tables import Key, keys_of
from pinflex.params import DeltaParameters, _toml_value
from pinflex.params_rotary import RotaryDeltaParameters
from pinflex.robot_file import RobotFile, UrdfRobotFile

SECTIONS: dict[str, str] = {
    "geometry": "Geometry of the linear Delta",
    "slider": "A slider on its rail (all three equal)",
    "platform": "The moving platform",
    "rod": "One rod of a parallelogram (all six equal)",
    "drive": "Servo drive of one slider: motor, gearbox, transmission (all three equal)",
    "control": "Cascade controller of each chain (position P, velocity PI)",
}
"""Every section of the linear Delta's robot file, in file order, with its one-line title."""

ROTARY_SECTIONS: dict[str, str] = {
    "geometry": "Geometry of the rotary Delta",
    "hub": "The motor hub, turning with the arm (all three equal)",
    "arm": "An upper arm: a tube, its mass rho A L_a (all three equal)",
    "elbow": "The elbow yoke, a point mass (all three equal)",
    "rod": "One rod of a parallelogram (all six equal)",
    "platform": "The moving platform",
    "drive": "Servo drive of one arm: motor and gearbox, no transmission (all three equal)",
    "control": "Cascade controller of each arm (position P, velocity PI)",
}
"""Every section of the rotary Delta's robot file, in file order, with its one-line title."""

URDF_SECTIONS: dict[str, str] = {
    "drive": "Overrides of every actuator's drive attributes (else the URDF extension's)",
    "control": "Overrides of every actuator's cascade gains (else the URDF extension's)",
}
"""The override tables of a ``[robot] urdf`` file, with their one-line titles."""

KEYS: dict[str, Key] = keys_of(DeltaParameters.SECTIONS)
"""Every key of the linear Delta's robot file (``section.name``) with its unit and meaning."""

ROTARY_KEYS: dict[str, Key] = keys_of(RotaryDeltaParameters.SECTIONS)
"""Every key of the rotary Delta's robot file with its unit and meaning."""

URDF_KEYS: dict[str, Key] = {
    **{k: v for k, v in KEYS.items() if k.partition(".")[0] in URDF_SECTIONS},
    "drive.transmission": KEYS["drive.transmission"]._replace(
        meaning="joint travel per radian of gearbox output (actuators on prismatic joints "
        "only)"),
    "control.kpp": KEYS["control.kpp"]._replace(
        unit="(rad/s)/m or (rad/s)/rad", meaning="position gain: motor speed demand per "
        "metre (prismatic) or radian (revolute) of actuator error"),
}
"""The override keys of a ``[robot] urdf`` file with their unit and meaning."""


def _rows(table: str, values: Mapping[str, object], keys: Mapping[str, Key],
          commented: frozenset[str] = frozenset()) -> list[str]:
    rows = [(f"{'# ' if name in commented else ''}{name} = {_toml_value(value)}",
             keys[f"{table}.{name}"]) for name, value in values.items()]
    width = max(len(text) for text, _ in rows)
    return [f"{text:<{width}}  # [{key.unit}] {key.meaning}" for text, key in rows]


def commented_toml(params: RobotFile | None = None,
                   extension: Mapping[str, float] | None = None) -> str:
    """A complete robot file with a comment giving every key's unit and meaning.

    Args:
        params: the values to write, of any kind (default: the reference linear Delta).
        extension: for a ``[robot] urdf`` file, the value of each override key that
            its actuators share in the URDF (``section.name``): written commented out
            where the file does not override it (a key the actuators do not share, or
            lack, is left out).
    """
    params = DeltaParameters() if params is None else params
    if isinstance(params, UrdfRobotFile):
        return _urdf_toml(params, extension or {})
    rotary = isinstance(params, RotaryDeltaParameters)
    titles, keys = (ROTARY_SECTIONS, ROTARY_KEYS) if rotary else (SECTIONS, KEYS)
    lines = ["# pinflex robot file: every key is optional and defaults to the value shown",
             "# (the " + ("rotary Delta of the spec" if rotary else "reference robot")
             + "); units in brackets.", ""]
    if rotary:
        lines += ["[robot]", 'kind = "rotary_delta"', ""]
    for section, values in params.to_dict().items():
        lines.append(f"[{section}]  # {titles[section]}")
        lines += _rows(section, values, keys)
        lines.append("")
    return "\n".join(lines)


def _urdf_toml(params: UrdfRobotFile, extension: Mapping[str, float]) -> str:
    data = params.to_dict()
    lines = ["# pinflex robot file of a URDF robot: the URDF (with the pinflex extension)",
             "# describes the robot; [drive] and [control] override every actuator's",
             "# attributes. Keys commented out show the URDF's value; units in brackets.",
             "", "[robot]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in data["robot"].items()]
    lines.append("")
    for section, title in URDF_SECTIONS.items():
        given = data[section]
        shared = {name for name in params.SECTIONS[section]
                  if f"{section}.{name}" in extension and name not in given}
        values = {name: given[name] if name in given else extension[f"{section}.{name}"]
                  for name in params.SECTIONS[section] if name in given or name in shared}
        lines.append(f"[{section}]  # {title}")
        if values:
            lines += _rows(section, values, URDF_KEYS, frozenset(shared))
        lines.append("")
    return "\n".join(lines)


__all__ = ["KEYS", "ROTARY_KEYS", "ROTARY_SECTIONS", "SECTIONS", "URDF_KEYS", "URDF_SECTIONS",
           "Key", "commented_toml"]
