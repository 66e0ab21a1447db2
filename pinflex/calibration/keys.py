r"""Free parameters of a calibration on a robot of any kind: their values and what they move.

**Keys.** A free parameter is a robot-file key holding a real number
(:func:`pinflex.robot_file.numeric_keys`: a Delta kind's table keys, a
``[robot] urdf`` robot's ``[drive]``/``[control]`` overrides) or the derived
:data:`TUBE_AT_FIXED_MASS` of a kind with a ``[rod]`` table. A URDF robot's key
that the file does not override has the value its actuators share in the
extension (all alike, else it cannot be one parameter).

**What a key moves** (:func:`key_effect`) is found on the robot model itself,
not from the key's name: the robot is rebuilt with the key changed by a
step (:data:`PROBE_STEPS` of its value) and the two rigid models with their
extensions are compared (joint placements and frames, link inertias, flexible-link
declarations, actuators' drive parameters, closures, springs). The key then has
an exact sensitivity (:mod:`pinflex.calibration.sensitivity`) when it moves
only

- :data:`DRIVE` -- one gearbox/rotor parameter (``gear_stiffness``,
  ``gear_ratio``, ``transmission``, ``rotor_inertia``) of some actuators, equal
  to the key's value: analytic partials of the gearbox/rotor entries;
- :data:`MASS` -- rigid link inertias, affinely (checked on a second robot at
  twice the step: its change must be twice the first's to
  :data:`AFFINE_TOLERANCE`), on joints neither of nor below a flexible link: the
  derivative spatial inertia ``dI/dp`` per joint, exact for an affine
  dependence (a mass, a thin disc's moments, a hub inertia);
- :data:`MODULUS` -- flexible links' Young's modulus, affinely: the elastic
  stiffness is proportional to E;
- :data:`SECTION` -- for :data:`TUBE_AT_FIXED_MASS`, flexible links' round
  section at fixed area (``dI/dD = A D / 4``), the link inertias on those
  links' joints (which the flexible mechanism removes with the beam's own);
- :data:`UNSEEN` -- nothing of the undamped mechanical subsystem (windings,
  supply, torque constant, friction, limits, damping ratios, gains, spring
  damping): a zero sensitivity, exactly.

Anything else (a geometry key moving joint placements, a solid rod's mass
changing a flexible link's section, a mass carried by a flexible link) gets
:data:`NONE`, with the reason, and the calibration differences the matrices.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np
import pinocchio as pin

from pinflex.exceptions import ConfigError
from pinflex.flexible.robot import Robot, robot_of
from pinflex.rigid.model import RobotModel
from pinflex.robot_file import RobotFile, UrdfRobotFile, numeric_keys

TUBE_AT_FIXED_MASS = "rod.outer_diameter"
"""The derived free parameter: outer diameter [m] of a tube rod of unchanged mass."""

MECHANICAL_DRIVE = ("gear_stiffness", "gear_ratio", "transmission", "rotor_inertia")
"""Drive parameters that enter the mechanical matrices (the gearbox spring and the rotor)."""

PROBE_STEPS = (0.1, 1e-3)
"""Relative changes of a key when probing what it moves, the first that gives valid robots
(an affine dependence is exact at any step; a large one keeps the round-off of the
derivative inertias near 1e-15; the small one serves keys tied to others, as a tube's mass
is to rho A L within 1 %)."""

AREA_ROUND_OFF = 1e-12
"""Relative change of a tube's area at fixed mass that is round-off (A = m / (rho L) against
pi (D^2 - d^2) / 4)."""

AFFINE_TOLERANCE = 1e-9
"""Relative mismatch allowed between the change at 2 h and twice the change at h."""

DRIVE, MASS, MODULUS, SECTION, UNSEEN, NONE = (
    "drive", "mass", "modulus", "section", "unseen", "none")
"""What a key moves (module docstring); NONE: no exact sensitivity."""

_SECTION_FIELDS = ("iy", "iz", "polar")
_UNSEEN_DECL_FIELDS = ("damping_ratio",)


@dataclass(frozen=True)
class KeyEffect:
    """What one key moves in the robot model (module docstring).

    Attributes:
        key: the key.
        kind: :data:`DRIVE`, :data:`MASS`, :data:`MODULUS`, :data:`SECTION`,
            :data:`UNSEEN` or :data:`NONE`.
        actuators: DRIVE: indices of the actuators whose parameter is the key's.
        inertias: MASS: joint id -> derivative spatial inertia dI/dp (6x6) [per unit].
        moduli: MODULUS: flexible link -> dE/dp [Pa per unit].
        links: SECTION: the flexible links whose section the key sets.
        reason: NONE: why the key has no exact sensitivity.
    """

    key: str
    kind: str
    actuators: tuple[int, ...] = ()
    inertias: dict[int, np.ndarray] = field(default_factory=dict)
    moduli: dict[str, float] = field(default_factory=dict)
    links: tuple[str, ...] = ()
    reason: str = ""

    @property
    def exact(self) -> bool:
        """Whether the key has an exact sensitivity."""
        return self.kind != NONE


# ------------------------------------------------------------------- values
def float_keys(params: RobotFile) -> list[str]:
    """The robot file's keys holding a real number (free-parameter candidates)."""
    return [k for k, t in numeric_keys(params).items() if t is float]


def check_key(params: RobotFile, key: str) -> None:
    """Raise ConfigError unless ``key`` can be a free parameter of ``params``."""
    if key == TUBE_AT_FIXED_MASS:
        if not hasattr(params, "rod_outer_diameter"):
            raise ConfigError(
                f"free parameter '{key}' (tube at fixed mass) needs a robot file with a [rod] "
                f"table; a {params.kind} robot has none", key=key)
        return
    keys = float_keys(params)
    if key not in keys:
        raise ConfigError(
            f"free parameter '{key}': must be a key of this {params.kind} robot file with a "
            f"float value or '{TUBE_AT_FIXED_MASS}' (tube at fixed mass); the keys are "
            f"{', '.join(keys)}", key=key)


def parameter_value(params: RobotFile, key: str,
                    robot: Robot | RobotModel | None = None) -> float:
    """Current value of a free parameter (the rod's outer diameter for TUBE_AT_FIXED_MASS).

    Args:
        params: the robot file.
        key: the free parameter.
        robot: its robot (or rigid model), when built (a URDF robot's key that the file
            does not override is read from its actuators).

    Raises:
        ConfigError: an unknown key, or a URDF robot whose actuators differ in it.
    """
    check_key(params, key)
    if key == TUBE_AT_FIXED_MASS:
        return float(params.rod_outer_diameter)  # type: ignore[union-attr]
    section, _, name = key.partition(".")
    table = params.to_dict()[section]
    if name in table:
        return float(table[name])
    assert isinstance(params, UrdfRobotFile)  # a Delta kind's table holds every key
    if robot is None:
        model = RobotModel.from_file(params.urdf, params.package_dirs)
    else:
        model = robot if isinstance(robot, RobotModel) else robot.robot
    acts = [a for a in model.actuated if name != "transmission" or a.kind == "prismatic"]
    values = {a.actuator.name: a.parameter(name) for a in acts}
    if not values:
        raise ConfigError(f"free parameter '{key}': the robot has no actuator on a prismatic "
                          "joint (a revolute drive has no transmission)", key=key)
    if len(set(values.values())) > 1:
        raise ConfigError(
            f"free parameter '{key}': the actuators differ in it "
            f"({', '.join(f'{n} = {v!r}' for n, v in values.items())}); one parameter sets "
            f"all alike: give {key} in the robot file's [{section}] first", key=key)
    return float(next(iter(values.values())))


def with_parameters(params: RobotFile, values: Mapping[str, float]) -> Any:
    """A copy of ``params`` with free parameters set (see :data:`TUBE_AT_FIXED_MASS`)."""
    plain = {k: float(v) for k, v in values.items() if k != TUBE_AT_FIXED_MASS}
    for key in values:
        check_key(params, key)
    out: Any = params.with_values(**plain) if plain else params
    if TUBE_AT_FIXED_MASS in values:
        outer = float(values[TUBE_AT_FIXED_MASS])
        area = out.rod.mass / (out.rod.density * out.geometry.rod_length)
        inner_sq = outer**2 - 4.0 * area / math.pi
        if not inner_sq >= -1e-12 * outer**2:
            solid = math.sqrt(4.0 * area / math.pi)
            raise ConfigError(
                f"{TUBE_AT_FIXED_MASS} = {outer!r}: a tube of mass {out.rod.mass!r} kg needs an "
                f"outer diameter >= the solid rod's {solid:.6g} m", key=TUBE_AT_FIXED_MASS)
        out = out.with_values(**{"rod.section": "tube", "rod.outer_diameter": outer,
                                 "rod.inner_diameter": math.sqrt(max(inner_sq, 0.0)),
                                 "rod.mass": out.rod.mass})
    return out


# ------------------------------------------------------------------ effects
def key_effect(params: RobotFile, key: str, robot: Robot | None = None) -> KeyEffect:
    """What ``key`` moves in the robot of ``params`` (module docstring).

    Args:
        params: the robot file.
        key: a free parameter (:func:`check_key`).
        robot: the robot of ``params``, when built.
    """
    robot = robot_of(params) if robot is None else robot
    x0 = parameter_value(params, key, robot)
    for step in (s * sign for s in PROBE_STEPS for sign in (1.0, -1.0)):
        h = step * (abs(x0) if x0 != 0.0 else 1.0)
        try:
            probes = [robot_of(with_parameters(params, {key: x0 + k * h})).robot
                      for k in (1.0, 2.0)]
        except ConfigError:
            continue
        first, second = (_Changes.between(robot.robot, p) for p in probes)
        return first.effect(key, x0, h, second, robot)
    return KeyEffect(key, NONE, reason="no valid robot near its value to probe")


@dataclass
class _Changes:
    """What differs between two rigid models with their extensions."""

    structure: list[str] = field(default_factory=list)
    drive: dict[tuple[int, str], tuple[float, float]] = field(default_factory=dict)
    inertias: dict[int, np.ndarray] = field(default_factory=dict)  # jid -> change (6x6)
    decls: dict[str, dict[str, tuple[Any, Any]]] = field(default_factory=dict)
    unseen: bool = False

    @classmethod
    def between(cls, a: RobotModel, b: RobotModel) -> _Changes:
        out = cls()
        ma, mb = a.model, b.model
        if ([ma.names[j] for j in range(ma.njoints)] != [mb.names[j] for j in range(mb.njoints)]
                or [f.name for f in ma.frames] != [f.name for f in mb.frames]):
            out.structure.append("the kinematic tree")
            return out
        for j in range(1, ma.njoints):
            if not np.array_equal(ma.jointPlacements[j].homogeneous,
                                  mb.jointPlacements[j].homogeneous):
                out.structure.append(f"joint '{ma.names[j]}''s placement")
            change = mb.inertias[j].matrix() - ma.inertias[j].matrix()
            if np.any(change):
                out.inertias[j] = change
        for fa, fb in zip(ma.frames, mb.frames, strict=True):
            if not np.array_equal(fa.placement.homogeneous, fb.placement.homogeneous):
                out.structure.append(f"frame '{fa.name}''s placement")
        ea, eb = a.extension, b.extension
        for name in ("loop_closures", "reference_configuration", "end_effector"):
            if getattr(ea, name) != getattr(eb, name):
                out.structure.append(f"the extension's {name}")
        for sa, sb in zip(ea.springs, eb.springs, strict=True):
            if (sa.stiffness, sa.rest_length) != (sb.stiffness, sb.rest_length):
                out.structure.append(f"spring '{sa.name}'")
            out.unseen |= sa.damping != sb.damping
        for da, db in zip(ea.flexible_links, eb.flexible_links, strict=True):
            diff = {f.name: (getattr(da, f.name), getattr(db, f.name)) for f in fields(da)
                    if getattr(da, f.name) != getattr(db, f.name)}
            if diff:
                out.decls[da.link] = diff
        for i, (xa, xb) in enumerate(zip(a.actuated, b.actuated, strict=True)):
            for name in set(xa.drive) | set(xb.drive):
                va, vb = xa.drive.get(name), xb.drive.get(name)
                if va != vb:
                    if name in MECHANICAL_DRIVE:
                        out.drive[(i, name)] = (float(va or 0.0), float(vb or 0.0))
                    else:
                        out.unseen = True
        return out

    def _area_kept(self) -> bool:
        """The flexible links' areas unchanged but for round-off (a tube at fixed mass)."""
        return all(abs(b - a) <= AREA_ROUND_OFF * abs(a)
                   for d in self.decls.values() for a, b in [d.get("area", (0.0, 0.0))])

    def effect(self, key: str, x0: float, h: float, twice: _Changes, robot: Robot) -> KeyEffect:
        """The :class:`KeyEffect` of these changes (a step ``h``; ``twice`` at 2 h)."""
        def none(reason: str) -> KeyEffect:
            return KeyEffect(key, NONE, reason=reason)

        if self.structure:
            return none("it moves " + ", ".join(dict.fromkeys(self.structure)))
        decl_fields = {f for d in self.decls.values() for f in d}
        mech_decl = decl_fields - set(_UNSEEN_DECL_FIELDS)
        if not (self.drive or self.inertias or mech_decl):
            return KeyEffect(key, UNSEEN)
        flexible = _flexible_subtrees(robot)
        if self.drive:
            if self.inertias or mech_decl:
                return none("it moves drive parameters and the links together")
            names = {n for _, n in self.drive}
            values = {v for v, _ in self.drive.values()}
            if names != {key.partition(".")[2]} or values != {x0}:
                return none("it is not one gearbox/rotor parameter of the actuators")
            return KeyEffect(key, DRIVE, actuators=tuple(sorted(i for i, _ in self.drive)))
        if key == TUBE_AT_FIXED_MASS:
            if (decl_fields - {*_SECTION_FIELDS, "area"} or not self._area_kept()
                    or set(self.inertias) - flexible["own"]):
                return none("it moves more than the rods' sections")
            return KeyEffect(key, SECTION, links=tuple(self.decls))
        if mech_decl:
            if mech_decl != {"youngs_modulus"} or self.inertias:
                return none("it changes flexible links' " + ", ".join(sorted(mech_decl)))
            moduli = {}
            for link, diff in self.decls.items():
                e0, e1 = diff["youngs_modulus"]
                e2 = twice.decls.get(link, {}).get("youngs_modulus", (e0, e0))[1]
                if not _affine(e1 - e0, e2 - e0):
                    return none(f"flexible link '{link}''s Young's modulus is not affine in it")
                moduli[link] = (e1 - e0) / h
            return KeyEffect(key, MODULUS, moduli=moduli)
        carried = set(self.inertias) & flexible["carried"]
        if carried:
            joints = ", ".join(robot.robot.model.names[j] for j in sorted(carried))
            return none(f"it changes inertias on or carried by a flexible link (joints {joints})")
        inertias = {}
        for jid, change in self.inertias.items():
            if not _affine(change, twice.inertias.get(jid, np.zeros((6, 6)))):
                return none(f"joint '{robot.robot.model.names[jid]}''s inertia is not affine "
                            "in it")
            inertias[jid] = change / h
        return KeyEffect(key, MASS, inertias=inertias)


def _affine(first: Any, second: Any) -> bool:
    """Whether the change at 2 h is twice the change at h."""
    first, second = np.asarray(first, float), np.asarray(second, float)
    scale = max(float(np.max(np.abs(second))), 1e-300)
    return float(np.max(np.abs(second - 2.0 * first))) <= AFFINE_TOLERANCE * scale


def _flexible_subtrees(robot: Robot) -> dict[str, set[int]]:
    """Joints of the flexible links (``own``) and every joint at or below them (``carried``)."""
    model = robot.robot.model
    own = {int(model.frames[model.getFrameId(d.link, pin.FrameType.BODY)].parentJoint)
           for d in robot.robot.extension.flexible_links}
    carried = set()
    for j in range(1, model.njoints):
        k = j
        while k > 0 and k not in own:
            k = int(model.parents[k])
        if k > 0:
            carried.add(j)
    return {"own": own, "carried": carried}


def spatial_inertia(matrix: np.ndarray) -> pin.Inertia:
    """The :class:`pinocchio.Inertia` of a 6x6 spatial inertia (mass may be zero or negative).

    Raises:
        ConfigError: zero mass with a first moment (not a spatial inertia's derivative
            Pinocchio can hold).
    """
    m = matrix[0, 0]
    mc = np.array([matrix[5, 1], matrix[3, 2], matrix[4, 0]])  # from the block m [c]x
    rot = matrix[3:, 3:]
    if m == 0.0:
        if np.any(mc):
            raise ConfigError("a derivative inertia with a first moment but no mass")
        return pin.Inertia(0.0, np.zeros(3), 0.5 * (rot + rot.T))
    c = mc / m
    about_com = rot - m * (np.dot(c, c) * np.eye(3) - np.outer(c, c))
    return pin.Inertia(m, c, 0.5 * (about_com + about_com.T))


__all__ = [
    "AFFINE_TOLERANCE",
    "DRIVE",
    "MASS",
    "MECHANICAL_DRIVE",
    "MODULUS",
    "NONE",
    "PROBE_STEPS",
    "AREA_ROUND_OFF",
    "SECTION",
    "TUBE_AT_FIXED_MASS",
    "UNSEEN",
    "KeyEffect",
    "check_key",
    "float_keys",
    "key_effect",
    "parameter_value",
    "spatial_inertia",
]
