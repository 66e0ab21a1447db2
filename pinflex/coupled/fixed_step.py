r"""Fixed-step explicit integration of the coupled robot, compiled to C (the real-time path).

The coupled robot is not stiff: every eigenvalue of its linearization is a
lightly damped oscillation below ~1 kHz (the rods' second bending modes) or a
slow servo pole, and the closure drift decays at the Baumgarte rate. An
explicit method with a step resolving the fastest mode is therefore both
stable and accurate, and much cheaper per step than an implicit one (no
Jacobian, no factorisation).

**Method.** The classical 4th-order Runge-Kutta scheme on the explicit ODE
:attr:`CoupledSystem.rhs <pinflex.coupled.system.CoupledSystem.rhs>` (accelerations
from the symbolic Schur-complement solve of :mod:`pinflex.coupled.kkt`), with
``substeps`` equal steps per output interval. On a mode ``lambda = i omega``
RK4's amplification has the relative frequency error
``arg R(i omega h) / (omega h) - 1``, ``-9.4e-4`` at ``omega h = 0.6``, and an
amplitude loss of 3.1e-4 per step there: a numerical damping ratio
``-ln|R| / (omega h)`` ~ ``(omega h)^5 / 144``, 5e-4 on the fastest mode (the
rods' own is 5e-3) and 5e-5 on the 595 Hz platform mode of the reference robot.
:func:`substeps_for` therefore picks the smallest number of substeps with
``|lambda| h <= MAX_OMEGA_H`` = 0.6 for every eigenvalue the output resolves
(``|lambda|`` up to the Nyquist rate ``pi * sample_rate_hz`` of the output, and at
least the Baumgarte rate): each of those modes keeps its frequency to 0.1 %. Modes
faster than the output can show (the flexible arms' second shapes, ~3.6 kHz, under
the 2.5 kHz Nyquist frequency of 5 kHz samples) only need the step to be stable:
``rho h <= MAX_UNRESOLVED_OMEGA_H`` = 1.0 (``rho`` the spectral radius), where RK4
is stable (the limit on the imaginary axis is ``2 sqrt 2``), their frequency at most
0.56 % low and their numerical damping ratio at most 0.61 % (:func:`rk4_amplification`
gives both for any mode). For the Delta kinds with rigid arms every mode is resolved
and the rule is the 0.6 of every mode. The linearization is the one at the initial
state; the step of the start pose is kept for the whole run: the fastest modes are
local rod modes (for the reference robot 874.3 Hz at home, 875.3 Hz at (0, 60, 0) mm).

**Damping the unresolved modes** (``unresolved="damp"``, an option: the default
``"keep"`` above conserves every mode). The output cannot show a mode above its
Nyquist rate, so its frequency need not be kept, only the step be stable: with
``rho h <= MAX_DAMPED_OMEGA_H`` = 2.5 (RK4's limit is ``2 sqrt 2`` = 2.83, a 13 %
margin for the spectral radius to grow with pose) each such mode loses up to half its
amplitude per step (``|R(i y)|^2 = 1 - y^6/72 + y^8/576``, least, 0.5, at ``y = sqrt 6``;
0.508 at 2.5), a numerical damping ratio of up to 0.284 -- deliberately, as the HHT-alpha and GSTIFF
integrators of multibody codes damp what their step does not resolve. The modes the
output resolves keep ``omega h <= 0.6``. The spectral radius is checked again at poses
the motion reaches (:func:`check_step_along`). For the flexible-arm rotary Delta at a
2 kHz output (first 20 modes, up to ~690 Hz, resolved) this is 5 steps of 100 us per
sample instead of 12; at 5 kHz its 2.47 kHz mode is resolved and sets the step either way.

**Inputs** are the same cubic Hermite polynomials per output interval as the
IDAS path: each interval's four coefficient columns are an input of the step,
so no lookup is needed.

**Compilation.** One interval (all its substeps) is an MX Function calling the
SX right-hand side; ``mapaccum`` chains :data:`~pinflex.coupled.simulate.CHUNK_INTERVALS`
of them, and the chunk is generated as C, compiled by ``gcc`` (-O1 for this machine's
instruction set, :func:`compile_flags`; ~15 s once)
and cached by content hash in the compile cache (:mod:`pinflex.coupled.compile_cache`:
loaded only when the folder and the file are this user's own and the digest matches).
Without a C compiler (or with ``compiled=False``) the CasADi virtual machine
evaluates the same Function, ~10x slower.
"""

from __future__ import annotations

import functools
import hashlib
import logging
import math
import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import casadi as ca
import numpy as np

from pinflex._checks import one_of
from pinflex._rk4 import rk4_step
from pinflex.coupled import compile_cache
from pinflex.coupled.linearization import coupled_linear_model
from pinflex.exceptions import ConfigError, SimulationError

log = logging.getLogger(__name__)

MAX_OMEGA_H = 0.6
"""Largest ``|lambda| h`` of a resolved mode: RK4 frequency error <= 9.5e-4 on each."""

MAX_UNRESOLVED_OMEGA_H = 1.0
"""Largest ``rho h`` (spectral radius times step): stable, and every mode faster than the
output resolves keeps its frequency to 0.56 % with a numerical damping ratio <= 0.61 %."""

RK4_STABILITY_LIMIT = 2.0 * math.sqrt(2.0)
"""RK4 is stable on the imaginary axis up to ``omega h = 2 sqrt 2``."""

MAX_DAMPED_OMEGA_H = 2.5
"""Largest ``rho h`` with ``unresolved="damp"``: stable with a 13 % margin to
:data:`RK4_STABILITY_LIMIT`; there ``|R|`` = 0.508, a numerical damping ratio of 0.271."""

UNRESOLVED = {"keep": MAX_UNRESOLVED_OMEGA_H, "damp": MAX_DAMPED_OMEGA_H}
"""The ways of treating modes faster than the output resolves, and the largest ``rho h``
of each: ``"keep"`` their frequency to 0.56 % (the default), ``"damp"`` only their stability."""

ALONG_POSES = 4
"""Poses along the motion (evenly spaced samples after the start, the last included) at
which ``unresolved="damp"`` checks the step's stability again."""

MAX_SUBSTEPS = 200
"""Most RK4 steps per output interval: each is unrolled into the integrator's graph (the
reference robot needs 2 at 5 kHz; more means minutes of building and running)."""

C_FLAGS = ("-O1", "-fPIC", "-shared")
"""Portable compiler flags of the compiled chunk (-O1: -O3 runs 1.5 % fewer instructions
on the rotary Delta's chunk and takes about twice as long to build)."""

NATIVE_FLAGS = ("-march=native", "-ffp-contract=off")
"""Added when the compiler can describe its native target: this machine's instruction set
(23 % fewer instructions on the rotary Delta's chunk, callgrind), without fused
multiply-adds, so that every operation rounds as in CasADi's virtual machine (the same
results to the bit). The target's description is part of the cache key."""


def rk4_amplification(omega_h: complex) -> complex:
    """RK4's amplification ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24`` of one step, ``z = lambda h``.

    On a mode ``lambda = i omega`` one step multiplies it by ``R(i omega h)``: its frequency
    becomes ``arg R / h`` and its numerical damping ratio is ``-ln|R| / (omega h)``.
    """
    z = complex(omega_h)
    return 1.0 + z * (1.0 + z * (0.5 + z * (1.0 / 6.0 + z / 24.0)))


@dataclass(frozen=True)
class StepRates:
    """The rates [1/s] the RK4 step is chosen from (:func:`step_rates`)."""

    spectral_radius: float  # the largest |eigenvalue| (at least the Baumgarte rate)
    resolved: float  # the largest |eigenvalue| of the modes the output resolves


def step_rates(cs, op, linear=None, nyquist: float = math.inf) -> StepRates:
    """The spectral radius and the fastest resolved rate of the linearization at ``op``.

    Args:
        cs: the coupled system.
        op: the operating point.
        linear: its linearization, if already built.
        nyquist: the fastest rate the output resolves, ``pi * sample_rate`` [1/s]
            (infinite: every mode is resolved).

    Both are at least the Baumgarte rate ``cs.baumgarte_rate`` (the closure drift decays
    at it and is resolved).
    """
    lm = coupled_linear_model(cs, op=op) if linear is None else linear
    rates = np.abs(np.linalg.eigvals(lm.A)) if lm.A.size else np.zeros(0)
    floor = float(cs.baumgarte_rate)
    resolved = rates[rates <= nyquist]
    return StepRates(max(float(np.max(rates, initial=0.0)), floor),
                     max(float(np.max(resolved, initial=0.0)), floor))


def spectral_radius(cs, op, linear=None) -> float:
    """Largest |eigenvalue| [1/s] of the linearization at ``op`` (at least the Baumgarte rate).

    ``linear``: that linearization, if already built.
    """
    return step_rates(cs, op, linear).spectral_radius


def substeps_for(rho: float, dt: float, max_step: float | None = None,
                 resolved: float | None = None, unresolved: str = "keep") -> int:
    """RK4 substeps per output interval ``dt`` [s]: the step rule of the module docstring.

    ``resolved h <= MAX_OMEGA_H`` and ``rho h <= UNRESOLVED[unresolved]``
    (:data:`MAX_UNRESOLVED_OMEGA_H` or :data:`MAX_DAMPED_OMEGA_H`).

    Args:
        rho: spectral radius of the linearization [1/s].
        dt: output interval [s].
        max_step: an upper bound on the step [s] set by the user (None: none).
        resolved: the largest |eigenvalue| of the modes that must keep their frequency
            to 0.1 % [1/s] (None: ``rho``, every mode).
        unresolved: ``"keep"`` or ``"damp"`` (:data:`UNRESOLVED`).

    Raises:
        ConfigError: ``max_step`` is not positive, or too large for RK4 to be stable, or
            the step needs more than :data:`MAX_SUBSTEPS` steps per output interval, or
            ``unresolved`` is not one of :data:`UNRESOLVED`.
    """
    bound = UNRESOLVED[one_of("unresolved", unresolved, tuple(UNRESOLVED))]
    resolved = rho if resolved is None else resolved
    for name, rate in (("spectral radius", rho), ("resolved rate", resolved)):
        if not (math.isfinite(rate) and rate >= 0.0):
            raise ConfigError(f"the linearization's {name} is {rate!r} 1/s: RK4 cannot "
                              "choose a stable step; use method bdf", key="method")
    bounds = [dt]
    if resolved > 0:
        bounds.append(MAX_OMEGA_H / resolved)
    if rho > 0:
        bounds.append(bound / rho)
    h_max = min(bounds)
    if max_step is not None:
        if not (math.isfinite(max_step) and max_step > 0.0):
            raise ConfigError(f"max_step = {max_step!r}: must be a positive number [s]",
                              key="max_step")
        if max_step * rho > RK4_STABILITY_LIMIT:
            raise ConfigError(
                f"max_step = {max_step!r} s: RK4 is unstable above {RK4_STABILITY_LIMIT / rho:.3g}"
                f" s for this robot (fastest mode {rho / (2 * math.pi):.1f} Hz); the default "
                f"{h_max:.3g} s keeps every resolved mode's frequency to 0.1 %", key="max_step")
        h_max = max_step
    substeps = max(1, math.ceil(dt / h_max - 1e-9))
    if substeps > MAX_SUBSTEPS:
        why = ("max_step" if max_step is not None
               else f"the fastest modes of the linearization ({resolved / (2 * math.pi):.4g} Hz "
                    f"resolved, {rho / (2 * math.pi):.4g} Hz in all)")
        raise ConfigError(
            f"RK4 would need {substeps} steps of {h_max:.3g} s (set by {why}) per output "
            f"interval of {dt:.3g} s, more than the {MAX_SUBSTEPS} it unrolls: raise the "
            f"sample rate to at least {substeps / MAX_SUBSTEPS / dt:.4g} Hz, raise max_step, "
            "or use method bdf", key="max_step" if max_step is not None else "method")
    return substeps


def check_step_along(cs, poses, step: float) -> float:
    """The largest ``rho h`` at the equilibria of ``poses``; an unstable step is an error.

    The step is chosen at the start pose and the spectral radius ``rho`` moves with the
    pose; this linearizes at each of ``poses`` (platform positions [m]) and checks that
    ``rho * step`` stays under :data:`RK4_STABILITY_LIMIT`.

    Args:
        cs: the coupled system.
        poses: (n, 3) platform positions [m] the motion reached.
        step: the RK4 step [s].

    Raises:
        SimulationError: RK4 is unstable at one of ``poses`` with ``step``.
    """
    worst = 0.0
    for pose in np.atleast_2d(np.asarray(poses, dtype=float)):
        rho = spectral_radius(cs, cs.operating_point(pose))
        worst = max(worst, rho * step)
        if rho * step > RK4_STABILITY_LIMIT:
            raise SimulationError(
                f"the RK4 step {step:.4g} s is unstable at the pose {np.round(pose, 6).tolist()} m "
                f"the motion reached (fastest mode {rho / (2 * math.pi):.1f} Hz, rho h = "
                f"{rho * step:.3f} > {RK4_STABILITY_LIMIT:.3f}): use unresolved = 'keep' or "
                "a smaller max_step")
    return worst


def rk4_interval(rhs: ca.Function, n_states: int, n_inputs: int, dt: float,
                 substeps: int) -> ca.Function:
    """``(x, c) -> x(dt)``: ``substeps`` RK4 steps across one interval, inputs cubic in time.

    ``c`` holds the interval's coefficients column-major as (n_inputs, 4):
    ``u(tau) = c0 + tau c1 + tau^2 c2 + tau^3 c3``.
    """
    x0 = ca.MX.sym("x", n_states)
    c = ca.MX.sym("c", 4 * n_inputs)
    coef = ca.reshape(c, n_inputs, 4)

    def u(tau: float) -> ca.MX:
        return coef[:, 0] + tau * (coef[:, 1] + tau * (coef[:, 2] + tau * coef[:, 3]))

    h = dt / substeps
    x = x0
    for k in range(substeps):
        t = k * h

        def slope(tau: float, xs: ca.MX, t: float = t) -> ca.MX:
            return rhs.call([xs, u(t + tau)])[0]

        x = rk4_step(slope, x, h)
    return ca.Function("rk4_interval", [x0, c], [x], ["x", "c"], ["xf"])


def rk4_chunk(cs, dt: float, n: int, substeps: int, compiled: bool,
              cache: Path) -> ca.Function:
    """``(x0, C, U) -> (X, Y, R)``: ``n`` intervals and their samples, maybe compiled.

    ``C`` (4 n_inputs, n) holds each interval's input coefficients (:func:`rk4_interval`),
    ``U`` (n_inputs, n) the inputs at the sample ending it; ``X`` (n_states, n) is the
    state at each interval's end, ``Y`` (n_outputs, n) the outputs there
    (:attr:`CoupledSystem.outputs <pinflex.coupled.system.CoupledSystem.outputs>`) and
    ``R`` (1, n) the loop residual [m], so that the samples need no interpreted pass.
    """
    rhs = ca.Function("coupled_ode", [cs.ode_dict["x"], cs.ode_dict["p"]],
                      [cs.ode_dict["ode"]], {"cse": True})
    step = rk4_interval(rhs, cs.n_states, cs.n_inputs, dt, substeps)
    x, c, u = (ca.MX.sym(name, size) for name, size in
               (("x", cs.n_states), ("c", 4 * cs.n_inputs), ("u", cs.n_inputs)))
    xf = step(x, c)
    sample = ca.Function("rk4_sample", [x, c, u],
                         [xf, cs.outputs(xf, u), cs.loop_residual(xf)])
    x0 = ca.MX.sym("x0", cs.n_states)
    coefs, inputs = ca.MX.sym("c", 4 * cs.n_inputs, n), ca.MX.sym("u", cs.n_inputs, n)
    chunk = ca.Function("rk4_chunk", [x0, coefs, inputs],
                        sample.mapaccum("rk4_chunks", n)(x0, coefs, inputs),
                        ["x0", "c", "u"], ["x", "y", "loop_residual"])
    if not compiled:
        return chunk
    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        log.warning("no C compiler found: the fixed-step integrator runs in CasADi's VM")
        return chunk
    flags, target = compile_flags(compiler)
    digest = hashlib.sha256()
    for part in (chunk.serialize(), ca.__version__, " ".join(flags), target):
        digest.update(str(part).encode())
    path = cache / f"rk4_chunk_{digest.hexdigest()[:24]}.so"
    if not compile_cache.verified(path):  # missing, foreign or altered: never loaded
        _compile(chunk, compiler, path, flags)
    try:
        return ca.external("rk4_chunk", str(path))
    except RuntimeError as exc:  # a damaged cache entry (it passed the digest: our own)
        log.warning("cached integrator %s unreadable (%s); compiling again", path, exc)
        _compile(chunk, compiler, path, flags)
        return ca.external("rk4_chunk", str(path))


@functools.lru_cache(maxsize=4)
def compile_flags(compiler: str) -> tuple[tuple[str, ...], str]:
    """The flags for ``compiler`` and the description of the target they build for.

    With a compiler that describes its native target (``-march=native -Q --help=target``,
    gcc), :data:`C_FLAGS` plus :data:`NATIVE_FLAGS` and that description (it names
    the instruction-set extensions, so a cache shared by different machines keeps one
    library per instruction set); otherwise the portable :data:`C_FLAGS` and ``""``.
    """
    try:
        proc = subprocess.run([compiler, *NATIVE_FLAGS, "-Q", "--help=target"],
                              capture_output=True, text=True, check=False, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return C_FLAGS, ""
    if proc.returncode != 0 or "-march=" not in proc.stdout:
        return C_FLAGS, ""
    return (*C_FLAGS, *NATIVE_FLAGS), proc.stdout


def _compile(chunk: ca.Function, compiler: str, path: Path,
             flags: tuple[str, ...] = C_FLAGS) -> None:
    """Generate C for ``chunk`` and build ``path`` atomically (a temporary name, then rename)."""
    log.info("compiling the fixed-step integrator to C (once; cached in %s)", path.parent)
    with tempfile.TemporaryDirectory(dir=path.parent) as tmp:
        source = Path(tmp) / "pinflex_rk4.c"
        gen = ca.CodeGenerator(source.name, {"with_header": False})
        gen.add(chunk)
        gen.generate(tmp + os.sep)
        lib = Path(tmp) / path.name
        proc = subprocess.run([compiler, *flags, str(source), "-o", str(lib), "-lm"],
                              capture_output=True, text=True, check=False)  # no shell
        if proc.returncode != 0:
            raise SimulationError(f"compiling the integrator failed: {proc.stderr[-2000:]}")
        os.chmod(lib, 0o700)  # this user's only: never writable by others
        os.replace(lib, path)
        compile_cache.record(path)


__all__ = ["ALONG_POSES", "MAX_DAMPED_OMEGA_H", "MAX_OMEGA_H", "MAX_UNRESOLVED_OMEGA_H",
           "UNRESOLVED", "StepRates", "check_step_along", "rk4_amplification", "rk4_chunk",
           "rk4_interval", "spectral_radius", "step_rates", "substeps_for"]
