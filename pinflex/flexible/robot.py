"""A parallel robot as the analyses see it: the :class:`Robot` protocol and a generic one.

Everything above the mechanical layer (the coupled system, its linearization,
simulation, the command line) asks a robot only for what :class:`Robot` lists:
its :class:`~pinflex.rigid.model.RobotModel` (closures, actuators with their
drives and what their position loops measure), the flexible mechanism and its
modal analysis, the end-effector link, and an equilibrium at an end-effector
position. :class:`ParallelRobot` implements it for any URDF with the pinflex
extension, assembling configurations by the general Newton assembly from the
extension's reference configuration; a robot kind (the linear Delta, the rotary
Delta) subclasses it and replaces :meth:`ParallelRobot.configuration` by its
closed forms, checked against that assembly.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from typing import Any, Protocol, runtime_checkable

import numpy as np
import pinocchio as pin

from pinflex._checks import finite_vector, whole_number
from pinflex._display import vector
from pinflex.exceptions import AssemblyError, ConfigError, UnreachablePoseError
from pinflex.flexible.continuation import along
from pinflex.flexible.mechanism import FlexibleMechanism
from pinflex.flexible.modal import Equilibrium, MechanicalModes, ModalResult
from pinflex.rigid.assembly import AssemblyResult, JointTarget, LinkPositionTarget, assemble
from pinflex.rigid.dynamics import ConstrainedDynamics, InverseDynamicsResult
from pinflex.rigid.geometry import as_point
from pinflex.rigid.model import RobotModel
from pinflex.rigid.statics import HoldingSignals, holding_signals, static_equilibrium


@runtime_checkable
class Robot(Protocol):
    """What the coupled system and the analyses need from a robot.

    Attributes:
        robot: the rigid model with its closures and actuators.
        flexible: the mechanism with its flexible links.
        mechanical_modes: equilibrium and modal analysis, tracking the end effector.
        end_effector: the link whose origin a pose places.
        actuator_signal: name stem of the actuator-position signals (``slider``, ``arm``, ...).
        lumped_load_inertia: the rigid load of one motor without the mechanism, seen at
            the motor [kg m^2] (None when the robot has no such lumped model).
    """

    robot: RobotModel
    end_effector: str
    actuator_signal: str

    @property
    def flexible(self) -> FlexibleMechanism: ...  # noqa: D102

    @property
    def mechanical_modes(self) -> MechanicalModes: ...  # noqa: D102

    @property
    def lumped_load_inertia(self) -> float | None: ...  # noqa: D102

    @property
    def platform_v(self) -> np.ndarray | None: ...  # noqa: D102

    @property
    def home_pose(self) -> np.ndarray: ...  # noqa: D102

    def equilibrium(self, pose: np.ndarray) -> Equilibrium: ...  # noqa: D102

    def modes(self, pose: np.ndarray, count: int | None = None) -> ModalResult: ...  # noqa: D102

    def configuration(self, pose: np.ndarray) -> np.ndarray: ...  # noqa: D102

    def actuator_motion(  # noqa: D102
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]: ...


@dataclass(frozen=True)
class RobotStatics:
    """Static equilibrium of a robot at an end-effector pose."""

    pose: np.ndarray  # [m]
    actuators: np.ndarray  # [m or rad], actuator order
    actuator_forces: np.ndarray  # [N or N m], exerted by the drives on their joints
    drives: tuple[HoldingSignals, ...]
    constraint_forces: np.ndarray  # [N], (n_closures, 3), on each closure's second link
    residual: float  # [N]

    @property
    def motor_currents(self) -> np.ndarray:
        """Holding currents [A]."""
        return np.array([d.current for d in self.drives])

    @property
    def motor_voltages(self) -> np.ndarray:
        """Holding armature voltages [V]."""
        return np.array([d.voltage for d in self.drives])

    @property
    def gear_torques(self) -> np.ndarray:
        """Gearbox output torques [N m]."""
        return np.array([d.gear_torque for d in self.drives])


class ParallelRobot:
    """Any closed-loop robot of a URDF with the pinflex extension.

    Args:
        robot: the loaded model.
        end_effector: the link a pose places (default: the extension's ``end_effector``).

    Raises:
        ConfigError: no end effector, or no actuator.
    """

    actuator_signal = "actuator"
    """Name stem of the actuator-position outputs."""

    params: Any = None
    """The robot-file object the robot was built from (None: built from a model)."""

    def __init__(self, robot: RobotModel, end_effector: str | None = None) -> None:
        self.robot = robot
        link = end_effector if end_effector is not None else robot.end_effector
        if link is None:
            raise ConfigError(
                f"URDF {robot.source} has no <pinflex:end_effector link=.../> in its extension: "
                "pose-based analyses need the link whose origin a pose places",
                key="end_effector",
            )
        if not robot.model.existBodyName(link):
            raise ConfigError(f"end effector '{link}' is not a link of the URDF", key=link)
        if not robot.actuated:
            raise ConfigError(
                f"URDF {robot.source} declares no <pinflex:actuator>", key="actuator"
            )
        self.end_effector = link
        self._ee_v = _translation_joints(robot, link)

    # ----------------------------------------------------------- the layers
    @cached_property
    def dynamics(self) -> ConstrainedDynamics:
        """Constrained rigid dynamics of the mechanism."""
        return ConstrainedDynamics(self.robot)

    @cached_property
    def flexible(self) -> FlexibleMechanism:
        """The mechanism with its flexible links (assumed modes)."""
        return FlexibleMechanism(self.robot)

    @cached_property
    def mechanical_modes(self) -> MechanicalModes:
        """Equilibrium and modal analysis of the mechanical subsystem (links, gearboxes, rotors)."""
        return MechanicalModes(self.flexible, self.end_effector)

    @property
    def lumped_load_inertia(self) -> float | None:
        """No lumped (no-mechanics) load for a generic robot."""
        return None

    @property
    def home_pose(self) -> np.ndarray:
        """The end effector's position [m] in the extension's reference configuration."""
        return self.pose_of(self.robot.q_reference)

    @property
    def actuated_v(self) -> np.ndarray:
        """Velocity indices of the actuated joints."""
        return self.robot.actuated_v

    @property
    def platform_v(self) -> np.ndarray | None:
        """Velocity indices of the end effector's world x, y, z (prismatic) and rotation joints.

        When it hangs from the world on them, as the Deltas' platforms do; else None.
        """
        return self._ee_v

    # ----------------------------------------------------------- kinematics
    def configuration(self, pose: np.ndarray) -> np.ndarray:
        """Tree configuration q with the end effector's origin at ``pose`` [m].

        The general Newton assembly from the reference configuration (a kind with
        closed forms overrides this).

        Raises:
            UnreachablePoseError: the assembly does not converge (the pose is outside the
                workspace, or too far from the reference configuration to reach).
        """
        try:
            return self.assemble_pose(pose).q
        except AssemblyError as exc:
            raise UnreachablePoseError(
                f"pose {vector(pose)} m cannot be assembled from the reference "
                f"configuration: it is outside the workspace or too far from it ({exc})"
            ) from exc

    def configuration_from_actuators(self, values: np.ndarray) -> np.ndarray:
        """Tree configuration q for actuator positions [m or rad] (Newton assembly)."""
        return self.assemble_actuators(values).q

    def pose_of(self, q: np.ndarray) -> np.ndarray:
        """End-effector origin [m] in a configuration."""
        model = self.robot.model
        data = model.createData()
        pin.framesForwardKinematics(model, data, np.asarray(q, dtype=float))
        return data.oMf[model.getFrameId(self.end_effector, pin.FrameType.BODY)].translation.copy()

    def actuators_of(self, q: np.ndarray) -> np.ndarray:
        """Actuator positions [m or rad] in a configuration."""
        return np.asarray(q)[self.robot.actuated_q].copy()

    def assemble_pose(
        self, pose: np.ndarray, q_guess: np.ndarray | None = None, max_iterations: int = 60
    ) -> AssemblyResult:
        """General Newton assembly for an end-effector position (no closed form used)."""
        p = np.asarray(pose, dtype=float).ravel()
        if p.shape != (3,):
            raise ConfigError(f"pose = {pose!r}: need 3 coordinates (x, y, z) [m]", key="pose")
        target = LinkPositionTarget(self.end_effector, (float(p[0]), float(p[1]), float(p[2])))
        return assemble(self.robot, [target], q_guess, max_iterations)

    def assemble_actuators(
        self, values: np.ndarray, q_guess: np.ndarray | None = None
    ) -> AssemblyResult:
        """General Newton assembly for actuator positions (no closed form used)."""
        values = np.ravel(np.asarray(values, dtype=float))
        if values.shape != (len(self.robot.actuated),):
            raise ConfigError(
                f"{len(values)} actuator positions given; the robot has "
                f"{len(self.robot.actuated)} actuators", key="actuators",
            )  # fmt: skip
        targets = [JointTarget(a.actuator.joint, float(s))
                   for a, s in zip(self.robot.actuated, values, strict=True)]
        return assemble(self.robot, targets, q_guess)

    def state(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Tree q, v, a for an end-effector motion [m, m/s, m/s^2] (orientation held).

        Needs the end effector on translation joints from the world
        (:attr:`platform_v`): their rates are the independent ones, the others
        follow from the closures.

        Raises:
            ConfigError: the end effector does not hang so.
        """
        ind = self._translation_v()
        q = self.configuration(pose)
        return (q, *self._rates(q, ind, velocity, acceleration))

    def _translation_v(self) -> np.ndarray:
        """Velocity indices of the end effector's x, y, z joints (see :meth:`state`)."""
        if self.platform_v is None:
            raise ConfigError(
                f"end effector '{self.end_effector}' does not hang from the world on prismatic "
                "x, y, z joints: its motion does not give the joint rates", key="end_effector",
            )  # fmt: skip
        return self.platform_v[:3]

    def _rates(
        self, q: np.ndarray, ind: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Tree v, a at ``q`` for an end-effector velocity and acceleration [m/s, m/s^2].

        At rest (both zero) the acceleration is zero without its completion: the
        velocity's completion has refused a singular ``q`` on the same Jacobian, and
        the closures' drift vanishes with ``v`` (the result is exactly the same).
        """
        velocity = finite_vector("velocity", velocity, 3, "m/s")
        acceleration = finite_vector("acceleration", acceleration, 3, "m/s^2")
        # orientation is held by the parallelograms: its rates follow from the closures
        v = self.dynamics.complete_velocity(q, ind, velocity)
        if not (velocity.any() or acceleration.any()):
            return v, np.zeros_like(v)
        return v, self.dynamics.complete_acceleration(q, v, ind, acceleration)

    def actuator_motion(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Actuator positions, rates and accelerations along an end-effector motion.

        Each argument (n, 3) [m, m/s, m/s^2], each result (n, n_actuators) [m or rad and
        their rates]; generic: :meth:`state` per sample, the configurations by
        continuation along the samples (:func:`pinflex.flexible.continuation.along`;
        a kind overrides with closed forms).
        """
        pose, vel, acc = (np.asarray(a, dtype=float).reshape(-1, 3)
                          for a in (pose, velocity, acceleration))
        ind = self._translation_v()
        iq, iv = self.robot.actuated_q, self.robot.actuated_v
        out = [np.empty((pose.shape[0], iq.size)) for _ in range(3)]
        if type(self).configuration is ParallelRobot.configuration:
            samples = along(pose, self.configuration, self._warm_configuration, self.robot.model)
        else:  # a kind's own configurations
            samples = ((k, self.configuration(p)) for k, p in enumerate(pose))
        for k, q in samples:
            v, a = self._rates(q, ind, vel[k], acc[k])
            out[0][k], out[1][k], out[2][k] = q[iq], v[iv], a[iv]
        return out[0], out[1], out[2]

    def _warm_configuration(
        self, pose: np.ndarray, q_guess: np.ndarray, max_iterations: int
    ) -> np.ndarray:
        """The Newton assembly at ``pose`` [m] from ``q_guess`` (raises AssemblyError)."""
        return self.assemble_pose(pose, q_guess, max_iterations).q

    def inverse_dynamics(
        self, pose: np.ndarray, velocity: np.ndarray, acceleration: np.ndarray
    ) -> InverseDynamicsResult:
        """Actuator forces [N or N m] (and closure forces) that move the end effector as given."""
        q, v, a = self.state(pose, velocity, acceleration)
        return self.dynamics.inverse(q, v, a)

    # --------------------------------------------------------------- statics
    def equilibrium(self, pose: np.ndarray) -> Equilibrium:
        """Static equilibrium under gravity at an end-effector pose, elastic sag included."""
        pose = as_point(pose, "pose")
        return self.mechanical_modes.equilibrium(self.configuration(pose), pose)

    def modes(self, pose: np.ndarray, count: int | None = None) -> ModalResult:
        """Natural frequencies and shapes of the mechanical subsystem at a pose.

        Args:
            pose: end-effector position [m].
            count: keep the ``count`` lowest modes (default: all); a whole number >= 1.

        Raises:
            ConfigError: a pose of the wrong type or shape, or a bad ``count``.
            UnreachablePoseError: the pose is outside the workspace.
        """
        if count is not None:
            count = whole_number("count", count, 1)
        return self.mechanical_modes.modes(self.equilibrium(pose), count)

    def robot_statics(self, pose: np.ndarray, elastic: bool | None = None) -> RobotStatics:
        """Static equilibrium at a pose with the drives' holding signals.

        Args:
            pose: end-effector position [m].
            elastic: include the flexible links' sag (default: when there are modes).
        """
        pose = as_point(pose, "pose")
        q = self.configuration(pose)
        if elastic is None:
            elastic = self.flexible.nf > 0
        if elastic:
            eq = self.equilibrium(pose)
            q, forces, lam, residual = eq.q, eq.actuator_forces, eq.constraint_forces, eq.residual
        else:
            rigid = static_equilibrium(self.robot, q)
            forces, lam, residual = rigid.actuator_forces, rigid.constraint_forces, rigid.residual
        values = self.actuators_of(q)
        drives = tuple(
            holding_signals(a.drive, f, s)
            for a, f, s in zip(self.robot.actuated, forces, values, strict=True)
        )
        return RobotStatics(pose, values, forces, drives, lam.reshape(-1, 3), residual)


def _translation_joints(robot: RobotModel, link: str) -> np.ndarray | None:
    """The Deltas' platform joints: world -> prismatic x, y, z -> three revolutes -> link."""
    model = robot.model
    fid = model.getFrameId(link, pin.FrameType.BODY)
    chain = []
    jid = int(model.frames[fid].parentJoint)
    while jid > 0:
        chain.append(jid)
        jid = int(model.parents[jid])
    chain.reverse()
    if len(chain) != 6:
        return None
    kinds = [model.joints[j].shortname() for j in chain]
    if kinds[:3] != ["JointModelPX", "JointModelPY", "JointModelPZ"] or not all(
        k in ("JointModelRX", "JointModelRY", "JointModelRZ") for k in kinds[3:]
    ):
        return None
    return np.array([model.joints[j].idx_v for j in chain], dtype=int)


_BUILDERS: dict[str, Callable[[Any], Robot]] = {}
"""Robot kind -> builder of its robot from its robot-file object (see :func:`register_kind`)."""

KINDS_MODULE = "pinflex.robots"
"""The module that registers the shipped kinds (a plug-in registry: the generic layers
never import it by name in code; ``robot_of`` loads it on first need, in any process,
e.g. a sweep worker. ``tests/test_robot_file.py`` checks that it registers every kind)."""


def register_kind(kind: str, builder: Callable[[Any], Robot]) -> None:
    """Make ``robot_of`` build robots of ``kind`` (``params.kind``) with ``builder(params)``.

    The shipped kinds are registered by :data:`KINDS_MODULE`, which ``robot_of``
    loads on first need, so that the generic layers build a robot from a robot file without
    importing any kind.
    """
    _BUILDERS[kind] = builder


def robot_of(spec: Any) -> Robot:
    """The robot of ``spec``: a robot itself, a robot-file object (any kind), or None.

    ``None`` is the reference robot (the linear Delta of the paper).

    Raises:
        ConfigError: ``spec`` is neither a robot nor the object of a registered kind.
    """
    if isinstance(spec, ParallelRobot):
        return spec
    kind = "linear_delta" if spec is None else getattr(spec, "kind", None)
    if isinstance(kind, str) and kind not in _BUILDERS:
        importlib.import_module(KINDS_MODULE)  # registers the shipped kinds
    builder = _BUILDERS.get(kind) if isinstance(kind, str) else None
    if builder is None:
        raise ConfigError(
            f"cannot build a robot of {type(spec).__name__} (kind {kind!r}); the registered "
            f"kinds are {', '.join(sorted(_BUILDERS)) or 'none (import pinflex.robots)'}",
            key="robot",
        )  # fmt: skip
    return builder(spec)


__all__ = ["ParallelRobot", "Robot", "RobotStatics", "register_kind", "robot_of"]
