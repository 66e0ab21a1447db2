"""Parameter and gain sweeps: natural frequencies over a grid of robot-file values.

:func:`parameter_sweep` evaluates the robot at one pose for every combination
(Cartesian product, in the order given) of the values of a few robot-file keys,
e.g. ``{"control.kpv": [1, 2, 4], "control.tiv": [0.01, 0.02]}``. The control
gains act only through the servo loops, so sweeping them needs the coupled
model (``coupled=True``); mechanical keys work either way. Each row holds the
swept values (columns named by the keys) and the modes' columns of
:class:`~pinflex.sweep.modes.ModesEvaluator`.
"""

from __future__ import annotations

import itertools
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from pinflex.exceptions import ConfigError
from pinflex.rigid.model import RobotModel
from pinflex.robot_file import RobotFile, UrdfRobotFile, numeric_keys
from pinflex.sweep.engine import RunOptions, SweepResult, Task, check_task_count, run_sweep
from pinflex.sweep.modes import ModesEvaluator

GAIN_SECTION = "control"
"""Robot-file section whose keys change only the coupled (closed-loop) modes."""


def check_key(params: RobotFile, key: str, allow_int: bool = True) -> type:
    """The type (float or int) of a scalar numeric robot-file key.

    A ``[robot] urdf`` robot's keys are its ``[drive]`` and ``[control]`` overrides
    (:func:`~pinflex.robot_file.numeric_keys`); ``drive.transmission`` only when it
    has an actuator on a prismatic joint (a revolute drive has none).

    Raises:
        ConfigError: a key the robot does not have, or not a scalar number (a string or
            a list).
    """
    keys = numeric_keys(params)
    kinds = (float, int) if allow_int else (float,)
    if keys.get(key) not in kinds:
        section, _, name = key.partition(".")
        data = params.to_dict()
        if section not in data or name not in data[section]:
            raise ConfigError(f"unknown key '{key}': the keys of this {params.kind} robot that "
                              f"can be varied are {', '.join(keys)}", key=key)
        what = "real numbers" if not allow_int else "numbers"
        raise ConfigError(f"key '{key}' = {data[section][name]!r}: only keys holding {what} "
                          "can be varied", key=key)
    if isinstance(params, UrdfRobotFile) and key == "drive.transmission":
        _check_transmission(params)
    return keys[key]


def _check_transmission(params: UrdfRobotFile) -> None:
    """Refuse ``drive.transmission`` on a URDF robot whose actuators are all revolute."""
    model = RobotModel.from_file(params.urdf, params.package_dirs)
    if all(a.kind != "prismatic" for a in model.actuated):
        raise ConfigError(
            f"key 'drive.transmission': the robot of {params.urdf} has no actuator on a "
            "prismatic joint (a revolute drive has no transmission)", key="drive.transmission")


def robot_variant(params: RobotFile, values: Mapping[str, Any], what: str) -> str:
    """The robot file (TOML) of ``params`` with ``values`` set; ``what`` names it in errors."""
    try:
        return params.with_values(**values).to_toml()
    except ConfigError as exc:
        raise ConfigError(f"{what} is not a valid robot: {exc}", key=exc.key) from exc


def parameter_sweep(
    params: RobotFile,
    values: Mapping[str, Sequence[float]],
    pose: Sequence[float] = (0.0, 0.0, 0.0),
    evaluator: ModesEvaluator | None = None,
    options: RunOptions | None = None,
) -> SweepResult:
    """Natural frequencies at ``pose`` [m] for every combination of ``values``.

    Args:
        params: the nominal robot.
        values: robot-file key to the values it takes (at least one each).
        pose: platform position [m].
        evaluator: what each combination computes (default: six mechanical modes).
        options: how the sweep runs (:class:`~pinflex.sweep.engine.RunOptions`).

    Raises:
        ConfigError: unknown or non-numeric key, empty or non-finite values, a
            combination that is not a valid robot, or gains swept without ``coupled``.
    """
    evaluator = evaluator if evaluator is not None else ModesEvaluator()
    if not values:
        raise ConfigError("a parameter sweep needs at least one key with values")
    kinds = {}
    for key, vals in values.items():
        kinds[key] = check_key(params, key)
        if key.partition(".")[0] == GAIN_SECTION and not evaluator.coupled:
            raise ConfigError(f"'{key}' is a controller gain: it does not change the mechanical "
                              "modes; sweep it with the coupled model (coupled=True, --coupled)",
                              key=key)
        if isinstance(vals, (str, bytes)) or len(vals) == 0:
            raise ConfigError(f"values of '{key}' = {vals!r}: need a list of at least one number",
                              key=key)
        for v in vals:
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"value {v!r} of '{key}': must be a finite number", key=key)
            if kinds[key] is int and v != int(v):
                raise ConfigError(f"value {v!r} of '{key}': must be a whole number", key=key)
    check_task_count(math.prod(len(v) for v in values.values()), "robots (the product of "
                     "the value counts)", f"values {dict((k, len(v)) for k, v in values.items())}")
    point = tuple(float(c) for c in pose)
    keys = list(values)
    tasks = []
    for n, combo in enumerate(itertools.product(*(values[k] for k in keys))):
        setting = {k: kinds[k](v) for k, v in zip(keys, combo, strict=True)}
        robot = robot_variant(params, setting, f"sweep point {n} {setting}")
        tasks.append(Task(n, robot, point, tuple(setting.items())))  # type: ignore[arg-type]
    metadata = {
        "pinflex.kind": "parameter_sweep",
        "pinflex.values": json.dumps({k: list(v) for k, v in values.items()}),
        "pinflex.pose": json.dumps(list(point)),
        "pinflex.robot": params.to_toml(),
    }
    return run_sweep(tasks, evaluator, options, metadata)


__all__ = ["GAIN_SECTION", "check_key", "parameter_sweep", "robot_variant"]
