r"""Nonlinear simulation of the coupled robot with a stiff integrator and exact Jacobians.

The index-1 DAE of :class:`~pinflex.coupled.system.CoupledSystem` (differential
states, algebraic accelerations and closure forces) is integrated by SUNDIALS
IDAS (variable-order BDF) through CasADi, which differentiates the SX
equations exactly for its Newton iterations. The inputs are cubic Hermite
polynomials of time between output samples (references: value and rate at both
ends, so they are C^1; platform forces: constant per interval), all of a chunk
of :data:`CHUNK_INTERVALS` samples passed as parameters and selected by the time
inside the equations, so the solver is restarted only once per chunk.

References come from end-effector trajectories (``Trajectory.sample(t) ->
(pose, velocity, acceleration)`` [m, m/s, m/s^2]) mapped by the robot's inverse
kinematics (closed forms for the Delta kinds, the general assembly otherwise):
``s_ref = IK(pose)`` for the position loop, the motor speed ``sdot_ref/(n l)``
for the velocity loop.

Output file (:meth:`SimulationResult.npz_bytes`), NPZ with keys ``format`` =
``"pinflex-simulation-1"``, ``t`` (n,) [s], ``q`` (n, nq), ``eta`` (n, nf) [m],
``platform`` (n, 3) [m], ``actuators`` (n, n_chains) [m or rad] and the same
under the robot's name (``sliders`` [m] of the linear Delta, ``arms`` [rad] of the
rotary Delta), ``motor_speed`` [rad/s],
``motor_current`` [A], ``voltage`` [V], ``gear_torque`` [N m] (n, 3),
``rod_midspan_deflection`` (n, n_links, 2) [m], ``loop_residual`` (n,) [m],
``config_toml`` (0-d str), ``coordinate_names`` (names of q then eta),
``state_names`` and ``x`` (n, n_states), ``real_time_factor`` (0-d), ``method``
(0-d str: ``bdf`` or ``rk4``), ``rk4_step`` (0-d [s], NaN for ``bdf``) and
``rk4_unresolved`` (0-d str: ``keep`` or ``damp``, the treatment of the modes above the
output's Nyquist rate, :mod:`pinflex.coupled.fixed_step`; empty for ``bdf``).

Two integrators (``method``): IDAS on the index-1 DAE (error-controlled,
for stiff robot files), and the fixed-step explicit RK4 of
:mod:`pinflex.coupled.fixed_step` on the explicit ODE, its step set from the fastest
mode of the linearization so that every mode the output resolves keeps its frequency
to 0.1 % and faster ones to 0.56 % (or, ``unresolved="damp"``, only stable), their
error stated in that module (the real-time path once compiled).
"""

from __future__ import annotations

import hashlib
import importlib
import io
import logging
import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from pinflex._buffered import ColumnsFunction
from pinflex._checks import finite_vector, one_of
from pinflex._display import html_table, short_repr
from pinflex.coupled import compile_cache, fixed_step
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.coupled.system import CoupledSystem, OperatingPoint
from pinflex.exceptions import ConfigError, SimulationError, UnreachablePoseError
from pinflex.fileio import atomic_write_bytes
from pinflex.linear.stability import check_stable
from pinflex.results import SIMULATION_FORMAT

log = logging.getLogger(__name__)

FORMAT = SIMULATION_FORMAT
"""Value of the ``format`` key of a simulation file (:data:`pinflex.results.SIMULATION_FORMAT`)."""

DEFAULT_SAMPLE_RATE_HZ = 5000.0
"""Output samples per second (also the knots of the input polynomials)."""

JIT_FLAGS = "-O1"
"""Optimisation of the compiled equations (-O1: ~1 min of gcc, 30x faster than the VM)."""

MAX_SAMPLES = 200_000
"""Most output samples of one simulation (duration x sample rate): each holds the whole state
(about 100 numbers), so this bounds the result to a few hundred MB."""

SATURATION_FRACTION = 0.99
"""An armature voltage counts as saturated at this fraction of the supply voltage or above."""

MAX_PULSE_FORCE = 1e5
"""Largest force pulse component [N] (a hundred times a large robot's own weight)."""

CHUNK_INTERVALS = 100
"""Output intervals per integrator call (progress is reported between calls)."""


@dataclass(frozen=True)
class ForcePulse:
    """A rectangular world force on the platform [N] from ``start`` for ``duration`` [s]."""

    start: float
    duration: float
    force: tuple[float, float, float]

    def __post_init__(self) -> None:
        for name in ("start", "duration"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value >= 0.0) or (name == "duration" and value == 0):
                rule = ">= 0" if name == "start" else "> 0"
                raise ConfigError(f"force pulse {name} = {value!r}: must be a finite number "
                                  f"{rule} [s]", key=name)
        force = finite_vector("force pulse force", self.force, 3, "N")
        if np.max(np.abs(force)) > MAX_PULSE_FORCE:
            raise ConfigError(f"force pulse force = {force.tolist()}: every component must lie "
                              f"in [-{MAX_PULSE_FORCE:g}, {MAX_PULSE_FORCE:g}] N, the plausible "
                              "range", key="force")

    def at(self, t: float) -> np.ndarray:
        """The force at time t [N]."""
        inside = self.start <= t < self.start + self.duration
        return np.asarray(self.force, dtype=float) if inside else np.zeros(3)


@dataclass(frozen=True)
class SimulationResult:
    """Time histories of one simulation (rows are samples)."""

    system: CoupledSystem
    t: np.ndarray  # [s]
    x: np.ndarray  # (n, n_states)
    y: np.ndarray  # (n, n_outputs)
    loop_residual: np.ndarray  # [m]
    wall_time: float  # [s]
    method: str = "bdf"
    rk4_step: float | None = None  # [s], the fixed step of method "rk4"
    rk4_unresolved: str | None = None  # "keep" or "damp" (method "rk4")

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock time (> 1: faster than real time)."""
        span = float(self.t[-1] - self.t[0])
        return span / self.wall_time if self.wall_time > 0 else math.inf

    def voltage_saturation(
        self, fraction: float = SATURATION_FRACTION
    ) -> dict[str, float | int | None]:
        """Where the armature voltage rides its limit (the supply voltage).

        Returns:
            ``limit_v`` [V], ``max_abs_v`` [V], ``samples`` (samples with some chain's
            |V| >= ``fraction`` of the limit), ``share`` of all samples, ``first_t_s``
            (the first such sample's time [s], None if none).
        """
        names = list(self.system.output_names)
        start = names.index("armature_voltage_1")
        v = np.abs(self.y[:, start:start + self.system.n_chains])
        limits = np.array([d.voltage_limit for d in self.system.drives])  # per chain
        limit = float(limits.min())
        hit = np.any(v >= fraction * limits[None, :], axis=1)
        return {"limit_v": limit, "max_abs_v": float(v.max()), "samples": int(hit.sum()),
                "share": float(hit.mean()),
                "first_t_s": float(self.t[hit][0]) if hit.any() else None}

    def output(self, name: str) -> np.ndarray:
        """One output history by name (see :class:`~pinflex.coupled.system.CoupledSystem`)."""
        return self.y[:, self.system.output_index(name)]

    def to_pandas(self) -> Any:
        """Every output (and ``loop_residual`` [m]) as a pandas DataFrame indexed by ``t`` [s].

        Raises:
            ImportError: pandas is missing (``pip install 'pinflex[pandas]'``).
        """
        try:
            pd = importlib.import_module("pandas")
        except ImportError as exc:
            raise ImportError("to_pandas needs pandas: pip install 'pinflex[pandas]'") from exc
        frame = pd.DataFrame(self.y, columns=list(self.system.output_names),
                             index=pd.Index(self.t, name="t"))
        frame["loop_residual"] = self.loop_residual
        return frame

    def __repr__(self) -> str:
        return short_repr("SimulationResult", method=self.method, samples=self.t.size,
                          span=f"{float(self.t[-1] - self.t[0]):.6g} s",
                          real_time_factor=self.real_time_factor,
                          max_loop_residual=f"{float(np.max(self.loop_residual)):.3g} m")

    def _repr_html_(self) -> str:
        rows = [(name, float(np.min(col)), float(np.max(col)), float(col[-1]))
                for name, col in zip(self.system.output_names, self.y.T, strict=True)]
        return html_table(f"simulation ({self.method}): {self.t.size} samples over "
                          f"{float(self.t[-1] - self.t[0]):.6g} s, real-time factor "
                          f"{self.real_time_factor:.3g}", ["output", "min", "max", "final"], rows)

    def npz_bytes(self, config_toml: str = "") -> bytes:
        """The result in the documented NPZ format (module docstring)."""
        cs = self.system
        na = cs.n_chains
        y = self.y
        names = list(cs.output_names)
        signal = cs.robot.actuator_signal
        block = {key: y[:, names.index(f"{key}_1"): names.index(f"{key}_1") + na]
                 for key in (signal, "motor_speed", "motor_current", "armature_voltage",
                             "gear_torque")}
        start = names.index(f"{cs.midspan[0][0]}.midspan_y") if cs.midspan else y.shape[1]
        defl = y[:, start:start + 2 * len(cs.midspan)].reshape(len(self.t), len(cs.midspan), 2)
        buf = io.BytesIO()
        arrays: dict[str, Any] = dict(
            format=np.array(FORMAT),
            t=self.t,
            q=self.x[:, cs.idx_q],
            eta=self.x[:, cs.idx_eta],
            platform=y[:, :3],
            actuators=block[signal],
            motor_speed=block["motor_speed"],
            motor_current=block["motor_current"],
            voltage=block["armature_voltage"],
            gear_torque=block["gear_torque"],
            rod_midspan_deflection=defl,
            loop_residual=self.loop_residual,
            config_toml=np.array(config_toml),
            coordinate_names=np.array(cs.state_names[: cs.nx]),
            state_names=np.array(cs.state_names),
            x=self.x,
            real_time_factor=np.array(self.real_time_factor),
            method=np.array(self.method),
            rk4_step=np.array(np.nan if self.rk4_step is None else self.rk4_step),
            rk4_unresolved=np.array(self.rk4_unresolved or ""),
        )
        arrays[f"{signal}s"] = block[signal]
        np.savez_compressed(buf, **arrays)
        return buf.getvalue()

    def save(self, path: str, config_toml: str = "") -> None:
        """Write :meth:`npz_bytes` to ``path`` atomically."""
        atomic_write_bytes(path, self.npz_bytes(config_toml))


InputFunction = Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]
"""times (n,) [s] -> (command values, their time derivatives), each (n, chain commands)."""


def reference_function(cs: CoupledSystem, op: OperatingPoint, trajectory=None) -> InputFunction:
    """The chain commands of ``cs`` that follow a platform trajectory (or hold ``op``).

    The returned function maps times (n,) [s] to command values and rates, each
    (n, n_chains * n_commands). Position references are the robot's actuator positions
    along the end-effector path (:meth:`actuator_motion
    <pinflex.flexible.robot.ParallelRobot.actuator_motion>`: closed forms for the Delta
    kinds) and their time derivatives, offset by the held equilibrium's static sag so
    that the motion starts without a jump; speed references are their rates at the motor.
    """
    n_cmd = len(cs.commands)
    held = op.u[: cs.n_chains * n_cmd].copy()
    if trajectory is None or cs.loop == "open":
        return lambda t: _held(held, t)
    to_motor = np.array([1.0 / d.speed_to_slider for d in cs.drives])

    def sliders(t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        pose, vel, acc = (np.asarray(a, dtype=float).reshape(-1, 3)
                          for a in trajectory.sample(np.atleast_1d(t)))
        try:
            return cs.robot.actuator_motion(pose, vel, acc)
        except UnreachablePoseError as exc:
            raise SimulationError(f"the trajectory leaves the workspace: {exc}") from exc

    sag = np.zeros(cs.n_chains)
    if "position_ref" in cs.commands:
        k0 = cs.commands.index("position_ref")
        sag = held[k0::n_cmd] - sliders(np.zeros(1))[0][0]

    def command(t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        s, sd, sdd = sliders(t)
        out, rate = _held(held, t)
        for k, name in enumerate(cs.commands):
            if name == "position_ref":
                out[:, k::n_cmd], rate[:, k::n_cmd] = s + sag, sd
            elif name == "speed_ref":
                out[:, k::n_cmd], rate[:, k::n_cmd] = sd * to_motor, sdd * to_motor
        return out, rate

    return command


def _held(values: np.ndarray, t) -> tuple[np.ndarray, np.ndarray]:
    n = np.atleast_1d(t).size
    return np.tile(values, (n, 1)), np.zeros((n, values.size))


_INTEGRATORS: dict[tuple, tuple[CoupledSystem, ca.Function | ColumnsFunction]] = {}
"""The last integrator built, with its system (held, so that its id cannot be reused)."""


def _cached(key: tuple, cs: CoupledSystem) -> Any:
    entry = _INTEGRATORS.get(key)
    return entry[1] if entry is not None and entry[0] is cs else None


def _remember(key: tuple, cs: CoupledSystem, fun: Any) -> Any:
    _INTEGRATORS.clear()
    _INTEGRATORS[key] = (cs, fun)
    return fun

METHODS = ("bdf", "rk4")
"""Integration methods of :func:`simulate`."""


def _fixed_step_integrator(cs: CoupledSystem, dt: float, n: int, substeps: int,
                           jit: bool) -> ColumnsFunction:
    key = ("rk4", id(cs), dt, n, substeps, jit)
    fun = _cached(key, cs)
    if fun is None:
        cache = compile_cache.trusted_cache() if jit else compile_cache.cache_directory()
        fun = _remember(key, cs, ColumnsFunction(
            fixed_step.rk4_chunk(cs, dt, n, substeps, jit, cache)))
    return fun


def _integrator(cs: CoupledSystem, dt: float, n: int, rtol: float, atol: float,
                jit: bool) -> ca.Function:
    key = ("bdf", id(cs), dt, n, rtol, atol, jit)
    fun = _cached(key, cs)
    if fun is not None:
        return fun
    nu = cs.n_inputs
    t = ca.SX.sym("t")
    # the cubic of every interval: (nu * 4, n) coefficients; the interval is found from t,
    # so the solver integrates through the knots without restarting (inputs are C^1)
    c = ca.SX.sym("c", 4 * nu, n)
    k = ca.fmin(ca.fmax(ca.floor(t / dt), 0.0), n - 1)
    tau = t - k * dt
    picked = ca.SX.zeros(4 * nu)
    for j in range(n):
        picked += ca.if_else(k == j, c[:, j], ca.SX.zeros(4 * nu))
    coef = ca.reshape(picked, nu, 4)
    u = coef[:, 0] + tau * (coef[:, 1] + tau * (coef[:, 2] + tau * coef[:, 3]))
    dae = cs.dae_dict
    sub = ca.substitute([dae["ode"], dae["alg"]], [dae["p"]], [u])
    opts: dict = {"abstol": atol, "reltol": rtol, "max_num_steps": 1_000_000,
                  "suppress_algebraic": True, "calc_ic": False}
    grid = (dt * np.arange(1, n + 1)).tolist()
    problem = {"x": dae["x"], "z": dae["z"], "p": ca.vec(c), "t": t, "ode": sub[0],
               "alg": sub[1]}
    if jit:
        fun = _compiled_integrator(problem, grid, opts)
    else:
        fun = ca.integrator("coupled_sim", "idas", problem, 0.0, grid, opts)
    return _remember(key, cs, fun)


def _compiled_integrator(problem: dict, grid: list[float], opts: dict) -> ca.Function:
    """The integrator with its equations compiled to C, cached on disk (binary embedded)."""
    equations = ca.Function("dae", [problem[k] for k in ("x", "z", "p", "t")],
                            [problem["ode"], problem["alg"]])
    digest = hashlib.sha256()
    for part in (equations.serialize(), repr(grid), repr(sorted(opts.items())),
                 ca.__version__, JIT_FLAGS, "embedded, absolute build folder"):
        digest.update(str(part).encode())
    path = compile_cache.trusted_cache() / f"coupled_sim_{digest.hexdigest()[:24]}.casadi"
    # CasADi writes its C source and (when loading) the unpacked library to the working
    # directory and the compile directory: this process's private build folder, whose
    # path has only shell-safe characters (CasADi's "shell" compiler calls system())
    build = compile_cache.build_folder()
    cwd = os.getcwd()
    if compile_cache.verified(path):
        try:
            os.chdir(build)
            return ca.Function.load(str(path))
        except RuntimeError:
            log.warning("cached integrator %s unreadable; compiling again", path)
        finally:
            os.chdir(cwd)
    log.info("compiling the coupled equations to C (once; cached in %s)", path.parent)
    jit_opts = dict(opts, jit=True, compiler="shell", jit_serialize="embed",
                    jit_options={"flags": [JIT_FLAGS], "verbose": False,
                                 "directory": str(build) + os.sep})
    try:
        os.chdir(build)  # CasADi writes the generated C source to the working directory
        fun = ca.integrator("coupled_sim", "idas", problem, 0.0, grid, jit_opts)
        os.chdir(cwd)
        try:  # the embedded library is read from the build folder: save now
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
            fun.save(str(tmp))
            os.chmod(tmp, 0o600)  # this user's only: never writable by others
            os.replace(tmp, path)
            compile_cache.record(path)
        except (OSError, RuntimeError) as exc:
            log.warning("cannot cache the compiled integrator in %s: %s", path, exc)
    finally:
        os.chdir(cwd)  # CasADi removes its build files when the process ends
    return fun


def simulate(
    cs: CoupledSystem,
    duration: float,
    op: OperatingPoint | None = None,
    commands: InputFunction | None = None,
    pulses: Sequence[ForcePulse] = (),
    sample_rate_hz: float = DEFAULT_SAMPLE_RATE_HZ,
    rtol: float = 1e-7,
    atol: float = 1e-11,
    jit: bool = False,
    progress: Callable[[float, float], None] | None = None,
    method: str = "bdf",
    max_step: float | None = None,
    allow_unstable: bool = False,
    unresolved: str = "keep",
) -> SimulationResult:
    """Simulate ``cs`` for ``duration`` [s] from ``op`` (default: rest at the home pose).

    Args:
        cs: the coupled system.
        duration: simulated time [s].
        op: initial operating point (state and held inputs).
        commands: chain commands over time (:func:`reference_function`); default: held.
        pulses: force pulses on the platform.
        sample_rate_hz: output samples per second [Hz].
        rtol: IDAS relative tolerance.
        atol: IDAS absolute tolerance (SI units of each state).
        jit: compile the equations to C, once per robot, sample rate and method settings,
            cached on disk in :func:`pinflex.coupled.compile_cache.trusted_cache` (bdf:
            about a minute, then ~30x faster; rk4: about 5 s, then ~15x faster).
        progress: called as ``progress(t_done, duration)`` after each chunk.
        method: ``"bdf"`` (IDAS on the DAE, error-controlled by ``rtol``/``atol``) or
            ``"rk4"`` (fixed-step explicit, :mod:`pinflex.coupled.fixed_step`: every linear mode's
            frequency to 0.1 % up to the output's Nyquist frequency, compiled to C when
            ``jit``; ``rtol``/``atol`` unused).
        max_step: RK4 only: an upper bound on the step [s] (default: from the fastest mode).
        allow_unstable: simulate even when the linearization at ``op`` has a growing
            eigenvalue (the result then shows the divergence, or the voltage limit).
        unresolved: RK4 only: ``"keep"`` (default) keeps the modes faster than the output's
            Nyquist rate to 0.56 % in frequency; ``"damp"`` only keeps them stable (step up to
            ``rho h`` = 2.5, damping them heavily; the step's stability is checked again at
            :data:`~pinflex.coupled.fixed_step.ALONG_POSES` poses of the motion), see
            :mod:`pinflex.coupled.fixed_step`.

    Raises:
        ConfigError: a bad argument, too many samples or RK4 steps, or an unstable
            operating point (unless ``allow_unstable``).
        SimulationError: the integrator failed, or with ``unresolved="damp"`` the step is
            unstable at a pose the motion reached.
    """
    if not (math.isfinite(duration) and duration > 0.0):
        raise ConfigError(f"duration = {duration!r}: must be a positive number [s]",
                          key="duration")
    if not (math.isfinite(sample_rate_hz) and sample_rate_hz > 0.0):
        raise ConfigError(f"sample_rate_hz = {sample_rate_hz!r}: must be positive [Hz]",
                          key="sample_rate_hz")
    if method not in METHODS:
        raise ConfigError(f"method = {method!r}: must be one of {', '.join(METHODS)}",
                          key="method")
    for name, value in (("rtol", rtol), ("atol", atol)):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                math.isfinite(value) and 0.0 < value < 1.0):
            raise ConfigError(f"{name} = {value!r}: must be a number in (0, 1)", key=name)
    if max_step is not None and method != "rk4":
        raise ConfigError("max_step applies to method = 'rk4' only", key="max_step")
    one_of("unresolved", unresolved, tuple(fixed_step.UNRESOLVED))
    if unresolved != "keep" and method != "rk4":
        raise ConfigError(f"unresolved = {unresolved!r} applies to method = 'rk4' only",
                          key="unresolved")
    samples = duration * sample_rate_hz
    if samples < 1.0:
        raise ConfigError(f"duration = {duration!r} s: shorter than one output interval "
                          f"(1 / sample_rate_hz = {1.0 / sample_rate_hz:.6g} s)", key="duration")
    if samples > MAX_SAMPLES:
        raise ConfigError(
            f"duration {duration:g} s at sample_rate_hz {sample_rate_hz:g} gives {samples:.4g} "
            f"samples, more than the limit of {MAX_SAMPLES}: lower the sample rate or "
            "simulate a shorter time", key="sample_rate_hz")
    op = cs.operating_point(cs.robot.home_pose) if op is None else op
    commands = commands or reference_function(cs, op)
    n_total = max(1, int(round(duration * sample_rate_hz)))
    dt = duration / n_total
    n_chunk = min(CHUNK_INTERVALS, n_total)
    linear = coupled_linear_model(cs, op=op)
    check_stable(linear, f"the {cs.loop} loop at the start pose {np.round(op.pose, 6).tolist()} m",
                 allow_unstable, "allow_unstable (--allow-unstable)")
    rk4_step = None
    if method == "rk4":
        speeds = fixed_step.step_rates(cs, op, linear, nyquist=math.pi / dt)
        substeps = fixed_step.substeps_for(speeds.spectral_radius, dt, max_step, speeds.resolved,
                                           unresolved)
        rk4_step = dt / substeps
        integ: Any = _fixed_step_integrator(cs, dt, n_chunk, substeps, jit)
        log.info("RK4: %d steps of %.4g s per output interval", substeps, dt / substeps)
    else:
        integ = _integrator(cs, dt, n_chunk, rtol, atol, jit)
    n_cmd = cs.n_chains * len(cs.commands)
    n_u = cs.n_inputs
    n_chunks = -(-n_total // n_chunk)
    knots = dt * np.arange(n_chunks * n_chunk + 1)
    start = time.perf_counter()
    # inputs at every knot, and the Hermite cubic of every interval (rows: inputs)
    values, rates = (np.broadcast_to(np.asarray(a, dtype=float), (knots.size, n_cmd)).copy()
                     for a in commands(knots))
    u_knots = np.tile(op.u, (knots.size, 1))
    u_knots[:, :n_cmd] = values
    mid = knots[:-1] + 0.5 * dt
    force = np.zeros((mid.size, 3))
    for pulse in pulses:
        inside = (pulse.start <= mid) & (mid < pulse.start + pulse.duration)
        force += inside[:, None] * np.asarray(pulse.force, dtype=float)
    coef = np.zeros((mid.size, n_u, 4))
    coef[:, :, 0] = u_knots[:-1]
    coef[:, n_cmd:n_cmd + 3, 0] += force
    c0, c1, d0, d1 = values[:-1], values[1:], rates[:-1], rates[1:]
    coef[:, :n_cmd, 1] = d0
    coef[:, :n_cmd, 2] = (3 * (c1 - c0) - (2 * d0 + d1) * dt) / dt**2
    coef[:, :n_cmd, 3] = (2 * (c0 - c1) + (d0 + d1) * dt) / dt**3
    # samples see the force of the interval they end (the pulse at its own samples)
    u_samples = u_knots.copy()
    u_samples[1:, n_cmd:n_cmd + 3] += force
    u_samples[0, n_cmd:n_cmd + 3] += force[0]
    x = op.x.copy()
    xs = np.empty((n_total + 1, cs.n_states))
    xs[0] = x
    fixed = method == "rk4"  # the compiled chunk also returns the samples' outputs
    if fixed:
        y = np.empty((n_total + 1, len(cs.output_names)))
        resid = np.empty(n_total + 1)
        y[0] = np.array(cs.outputs(x, u_samples[0])).ravel()
        resid[0] = float(cs.loop_residual(x))
    done = 0
    while done < n_total:
        n = min(n_chunk, n_total - done)
        t0 = done * dt
        block = coef[done:done + n_chunk]  # (n_chunk, n_u, 4)
        params = block.transpose(0, 2, 1).reshape(n_chunk, 4 * n_u).T  # column k: interval k
        try:
            if fixed:  # columns: samples (the chunk's C-ordered buffers)
                xf_cols, yf, rf = integ(x, block.transpose(0, 2, 1),
                                        u_samples[done + 1:done + 1 + n_chunk])
                xf = xf_cols[:n].T
                y[done + 1:done + n + 1] = yf[:n]
                resid[done + 1:done + n + 1] = rf[:n, 0]
            else:
                xdd, lam = cs.accelerations(x, u_samples[done])
                res = integ(x0=x, z0=np.concatenate([xdd, lam]), p=params.ravel(order="F"))
                xf = np.array(res["xf"])[:, :n]
        except RuntimeError as exc:
            raise SimulationError(
                f"the integrator failed between t = {t0:.6g} s and {t0 + n * dt:.6g} s: {exc}"
            ) from exc
        if not np.all(np.isfinite(xf)):
            raise SimulationError(f"the simulation produced NaN after t = {t0:.6g} s")
        xs[done + 1:done + n + 1] = xf.T
        x = xf[:, -1].copy()
        done += n
        if progress is not None:
            progress(done * dt, duration)
    wall = time.perf_counter() - start
    t_arr = knots[: n_total + 1]
    u_arr = u_samples[: n_total + 1]
    if not fixed:
        y = np.array(cs.outputs.map(t_arr.size)(xs.T, u_arr.T)).T
        resid = np.array(cs.loop_residual.map(t_arr.size)(xs.T)).ravel()
    log.info("simulated %.4g s in %.4g s (real-time factor %.3g)", duration, wall,
             duration / wall if wall else math.inf)
    if rk4_step is not None and unresolved == "damp":
        along = np.linspace(0, n_total, fixed_step.ALONG_POSES + 1).round().astype(int)[1:]
        fixed_step.check_step_along(cs, y[along, :3], rk4_step)
    return SimulationResult(cs, t_arr, xs, y, resid, wall, method, rk4_step,
                            unresolved if fixed else None)


__all__ = [
    "DEFAULT_SAMPLE_RATE_HZ",
    "FORMAT",
    "METHODS",
    "ForcePulse",
    "SimulationResult",
    "reference_function",
    "simulate",
]
