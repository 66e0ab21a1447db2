"""pinflex: dynamics of rigid-flexible coupled parallel robots.

Pinocchio for the rigid closed-loop mechanism, assumed-mode Euler-Bernoulli
coordinates for the flexible links, CasADi for the servo drives, controllers
and the coupled equations.

The public names: the robot (:class:`Delta`, :class:`DeltaParameters`, the
loaders), the generic mechanism (:class:`RobotModel`,
:class:`FlexibleMechanism`, :class:`MechanicalModes`, :class:`ModalResult`),
the coupled system (:class:`CoupledSystem`, :class:`OperatingPoint`,
:func:`coupled_linear_model`, :func:`coupled_modes`, :class:`CoupledModes`,
:func:`simulate`), linear models (:class:`LinearModel`, :func:`linearize`)
and the exceptions. They are loaded on first use (PEP 562), so ``import pinflex``
does not import Pinocchio, CasADi or SciPy until one of them is needed.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from pinflex._version import __version__

_EXPORTS: dict[str, str] = {
    "AssemblyError": "pinflex.exceptions",
    "ConfigError": "pinflex.exceptions",
    "PinflexError": "pinflex.exceptions",
    "SimulationError": "pinflex.exceptions",
    "SingularConfigurationError": "pinflex.exceptions",
    "UnreachablePoseError": "pinflex.exceptions",
    "DeltaParameters": "pinflex.params",
    "load_parameters": "pinflex.params",
    "parameters_from_dict": "pinflex.params",
    "Delta": "pinflex.delta.robot",
    "RobotModel": "pinflex.rigid.model",
    "FlexibleMechanism": "pinflex.flexible.mechanism",
    "MechanicalModes": "pinflex.flexible.modal",
    "ModalResult": "pinflex.flexible.modal",
    "LinearModel": "pinflex.linear.model",
    "linearize": "pinflex.linear.model",
    "CoupledSystem": "pinflex.coupled.system",
    "OperatingPoint": "pinflex.coupled.system",
    "CoupledModes": "pinflex.coupled.linearization",
    "coupled_linear_model": "pinflex.coupled.linearization",
    "coupled_modes": "pinflex.coupled.linearization",
    "simulate": "pinflex.coupled.simulate",
    "RotaryDelta": "pinflex.rotary.robot",
    "RotaryDeltaParameters": "pinflex.params_rotary",
    "load_robot_file": "pinflex.robot_file",
    "build_robot": "pinflex.robots",
    "load_robot": "pinflex.robots",
    "MotionLimits": "pinflex.motion.planning",
    "PlannedMove": "pinflex.motion.planning",
    "plan_move": "pinflex.motion.planning",
}
"""Public name -> the module that defines it (tests/test_api.py imports every one)."""

__all__ = sorted([*_EXPORTS, "__version__"])


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pinflex' has no attribute '{name}'")
    value = getattr(importlib.import_module(module), name)
    globals()[name] = value  # later look-ups skip __getattr__
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *_EXPORTS})


if TYPE_CHECKING:  # the same names, eagerly, for type checkers and IDEs
    from pinflex.coupled.linearization import CoupledModes, coupled_linear_model, coupled_modes
    from pinflex.coupled.simulate import simulate
    from pinflex.coupled.system import CoupledSystem, OperatingPoint
    from pinflex.delta.robot import Delta
    from pinflex.exceptions import (
        AssemblyError,
        ConfigError,
        PinflexError,
        SimulationError,
        SingularConfigurationError,
        UnreachablePoseError,
    )
    from pinflex.flexible.mechanism import FlexibleMechanism
    from pinflex.flexible.modal import MechanicalModes, ModalResult
    from pinflex.linear.model import LinearModel, linearize
    from pinflex.motion.planning import MotionLimits, PlannedMove, plan_move
    from pinflex.params import DeltaParameters, load_parameters, parameters_from_dict
    from pinflex.params_rotary import RotaryDeltaParameters
    from pinflex.rigid.model import RobotModel
    from pinflex.robot_file import load_robot_file
    from pinflex.robots import build_robot, load_robot
    from pinflex.rotary.robot import RotaryDelta
