r"""Servo loops around the coupled plant with the cascade gains as exact parameters.

The cascade of every chain ``i`` (``docs/spec/reference-delta.md``, "Control"):
``e_i = k_pp (s_ref,i - s_i) - omega_i``, ``z_i' = e_i``,
``u_i = k_pv e_i + (k_pv / T_iv) z_i``. Closing it around the open-loop coupled
model (inputs ``motor_voltage_i``, :func:`~pinflex.coupled.linearization.coupled_linear_model`
with ``loop="open"``) gives state-space matrices that are sums of monomials of the
gains, ``A(g) = sum_j c_j(g) A_j`` with ``c_j`` one of ``1, k_pp, k_pv, k_pv k_pp,
k_pv / T_iv``; so with ``g = (log k_pp, log k_pv, log T_iv)``,
``dA/dg_l = sum_j a_jl c_j A_j`` (``a_j`` the monomial's exponents) is exact.

Three configurations (:data:`CONFIGURATIONS`), all with the mechanism:

- ``"closed"``: every chain in the full cascade; inputs ``position_ref_i`` [m or rad,
  the actuator's unit] and ``platform_force_x|y|z`` [N], outputs ``platform_x|y|z``,
  ``<stem>_i`` (``slider_i`` [m], ``arm_i`` [rad], ...) and ``motor_speed_i`` [rad/s].

Each position loop feeds back what its actuator measures (:func:`measured_rows`):
the joint coordinate, or the motor encoder ``n l theta_m`` (as
:meth:`pinflex.coupled.system.CoupledSystem.measured_position` does).
- ``"velocity_cut"`` (chain ``k``): the velocity-loop transfer function, the loop of
  chain ``k`` broken at its controller output (the armature voltage) with every
  position loop open (the velocity-loop configuration, other chains' velocity loops
  closed): input ``voltage_k`` [V], output ``-u_k`` [V], ``L = PI(s) omega_k / u_k``.
- ``"position_cut"`` (chain ``k``): the position-loop transfer function, broken at
  the speed command of chain ``k`` (the position controller's output), its velocity
  loop and the other chains' cascades closed: input ``speed_ref_k`` [rad/s], output
  ``k_pp s_k`` [rad/s] (``s_k`` the measured position), ``L = k_pp s_k / omega_ref,k``.

The loop transfer functions use the negative-feedback convention (closed loop ``1 + L``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from pinflex.exceptions import ConfigError
from pinflex.linear.model import LinearModel, ParametricLinearModel
from pinflex.tuning.limits import GAIN_NAMES

CONFIGURATIONS = ("closed", "velocity_cut", "position_cut")
"""Loop configurations of :class:`GainLoop`."""

_ONE, _KPP, _KPV, _KPVKPP, _KI = (0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0), (0, 1, -1)
"""Exponents over (k_pp, k_pv, T_iv) of the monomials 1, k_pp, k_pv, k_pv k_pp, k_pv/T_iv."""


class GainLoop:
    """One loop configuration around an open-loop coupled model, with the gains free.

    Args:
        plant: the open-loop coupled linear model (inputs ``motor_voltage_i``).
        configuration: one of :data:`CONFIGURATIONS`.
        chain: the broken chain (1-based) for the ``*_cut`` configurations.
        stem: name stem of the actuator-position outputs (``slider``, ``arm``,
            ``actuator``: the robot's ``actuator_signal``).
        measured: (n_chains, n_states) rows of what each position loop measures [m or
            rad] (:func:`measured_rows`); default the actuator positions ``<stem>_i``.
    """

    def __init__(self, plant: LinearModel, configuration: str = "closed", chain: int = 1,
                 stem: str = "slider", measured: np.ndarray | None = None) -> None:
        if configuration not in CONFIGURATIONS:
            raise ConfigError(f"configuration = {configuration!r}: must be one of "
                             f"{', '.join(CONFIGURATIONS)}", key="configuration")
        na = sum(1 for n in plant.input_names if n.startswith("motor_voltage_"))
        if not 1 <= chain <= na:
            raise ConfigError(f"chain = {chain!r}: must lie in 1..{na}", key="chain")
        self.configuration, self.chain, self.n_chains = configuration, chain, na
        nx = plant.n_states
        bv = np.column_stack([plant.B[:, plant.input_index(f"motor_voltage_{i}")]
                              for i in range(1, na + 1)])
        cs = (np.vstack([plant.C[plant.output_index(f"{stem}_{i}")] for i in range(1, na + 1)])
              if measured is None else np.asarray(measured, dtype=float))
        if cs.shape != (na, nx):
            raise ConfigError(f"measured: expected ({na}, {nx}) rows, got {cs.shape}",
                              key="measured")
        cw = np.vstack([plant.C[plant.output_index(f"motor_speed_{i}")]
                        for i in range(1, na + 1)])
        n = nx + na
        if configuration == "closed":
            inputs = [f"position_ref_{i}" for i in range(1, na + 1)] + [
                f"platform_force_{a}" for a in "xyz"]
            outputs = ["platform_x", "platform_y", "platform_z"] + [
                f"{s}_{i}" for s in (stem, "motor_speed") for i in range(1, na + 1)]
        elif configuration == "velocity_cut":
            inputs, outputs = [f"voltage_{chain}"], [f"velocity_controller_{chain}"]
        else:
            inputs, outputs = [f"speed_ref_{chain}"], [f"position_controller_{chain}"]
        m, p = len(inputs), len(outputs)
        terms: dict[tuple[int, int, int], list[np.ndarray]] = {}

        def term(key: tuple[int, int, int]) -> list[np.ndarray]:
            if key not in terms:
                terms[key] = [np.zeros((n, n)), np.zeros((n, m)), np.zeros((p, n)),
                              np.zeros((p, m))]
            return terms[key]

        a0, b0, c0, _ = term(_ONE)
        a0[:nx, :nx] = plant.A
        if configuration == "closed":
            for name in inputs[na:]:
                b0[:nx, inputs.index(name)] = plant.B[:, plant.input_index(name)]
            for k, name in enumerate(outputs):
                c0[k, :nx] = plant.C[plant.output_index(name)]
        for i in range(na):
            zi = nx + i
            cut = configuration != "closed" and i == chain - 1
            if configuration == "velocity_cut":
                # every position loop open; chain k's voltage is the loop input
                if cut:
                    a0[zi, :nx] += cw[i]  # z~ = integral of omega (the PI state, sign flipped)
                    b0[:nx, 0] += bv[:, i]
                    term(_KPV)[2][0, :nx] += cw[i]
                    term(_KI)[2][0, zi] += 1.0
                else:
                    a0[zi, :nx] -= cw[i]
                    term(_KPV)[0][:nx, :nx] -= np.outer(bv[:, i], cw[i])
                    term(_KI)[0][:nx, zi] += bv[:, i]
                continue
            # velocity PI of chain i, fed by the speed command and the motor speed
            a0[zi, :nx] -= cw[i]
            term(_KPV)[0][:nx, :nx] -= np.outer(bv[:, i], cw[i])
            term(_KI)[0][:nx, zi] += bv[:, i]
            if cut:  # position_cut: the speed command is the loop input
                b0[zi, 0] += 1.0
                term(_KPV)[1][:nx, 0] += bv[:, i]
                term(_KPP)[2][0, :nx] += cs[i]
                continue
            term(_KPP)[0][zi, :nx] -= cs[i]
            term(_KPVKPP)[0][:nx, :nx] -= np.outer(bv[:, i], cs[i])
            if configuration == "closed":
                term(_KPP)[1][zi, i] += 1.0
                term(_KPVKPP)[1][:nx, i] += bv[:, i]
        self._keys = np.array(list(terms), dtype=float)  # (nterms, 3)
        self._mats = [np.stack([terms[k][j] for k in terms]) for j in range(4)]
        self.state_names = (*plant.state_names, *(f"controller_{i}" for i in range(1, na + 1)))
        self.input_names, self.output_names = tuple(inputs), tuple(outputs)

    def state_space(self, log_gains: np.ndarray) -> ParametricLinearModel:
        """The model and its exact derivatives at ``log_gains = log(k_pp, k_pv, T_iv)``."""
        g = np.asarray(log_gains, dtype=float)
        coef = np.exp(self._keys @ g)  # (nterms,)
        dcoef = self._keys.T * coef  # (3, nterms)
        vals = [np.tensordot(coef, m, axes=1) for m in self._mats]
        ders = [np.tensordot(dcoef, m, axes=1) for m in self._mats]
        return ParametricLinearModel(
            vals[0], vals[1], vals[2], vals[3], self.state_names, self.input_names,
            self.output_names,
            dA=ders[0], dB=ders[1], dC=ders[2], dD=ders[3],
        )

    def linear_model(self, log_gains: np.ndarray) -> LinearModel:
        """The configuration as a named :class:`~pinflex.linear.model.LinearModel`."""
        return self.state_space(log_gains)


def measured_rows(plant: LinearModel, measures: Sequence[str], stem: str,
                  encoder_scales: Sequence[float]) -> np.ndarray:
    """What each chain's position loop measures, as rows over the plant's states [m or rad].

    Args:
        plant: the open-loop coupled linear model.
        measures: per chain ``"joint"`` (the actuator position ``<stem>_i``) or
            ``"motor_encoder"`` (``n l theta_m``, the rotor angle ``rotor_angle_i`` scaled).
        stem: name stem of the actuator-position outputs.
        encoder_scales: per chain ``n l`` [m/rad] or ``n`` [-] (revolute), the encoder's
            actuator position per rotor radian.
    """
    rows = []
    for i, (measure, scale) in enumerate(zip(measures, encoder_scales, strict=True), start=1):
        if measure == "joint":
            rows.append(plant.C[plant.output_index(f"{stem}_{i}")])
        else:
            row = np.zeros(plant.n_states)
            row[plant.state_names.index(f"rotor_angle_{i}")] = float(scale)
            rows.append(row)
    return np.vstack(rows)


__all__ = ["CONFIGURATIONS", "GAIN_NAMES", "GainLoop", "measured_rows"]
