"""Hand derivation of the lumped servo loops as polynomial ratios (independent test oracle).

From the equations of one chain (Laplace variable s, rigid gearbox, lumped load):

    (L s + R) I = U - K W                  armature
    (J s + b) W = K I + T                  rotor, J = J_m + (n l)^2 m_load, T load torque
    S = n l W / s                          slider
    C(s) = kpv (tiv s + 1) / (tiv s)       PI velocity controller, C = Cn / Cd

eliminating I gives  W = (K U + (L s + R) T) / Delta,  Delta = (L s + R)(J s + b) + K^2,
and closing the loops by hand:

    open:      W = (K U + (Ls+R) T) / Delta
    velocity:  U = C (Wr - W)       ->  W = (Cn K Wr + Cd (Ls+R) T) / (Cd Delta + Cn K)
    position:  Wr = kpp (Sr - S)    ->  W = (s Cn K kpp Sr + s Cd (Ls+R) T)
                                          / (s (Cd Delta + Cn K) + kpp n l K Cn)

Nothing here uses pinflex's model code; only the parameter values.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.polynomial import Polynomial as Poly

from pinflex.params import DeltaParameters

S = Poly([0.0, 1.0])
"""The Laplace variable s as a polynomial."""


@dataclass(frozen=True)
class HandLoop:
    """Speed W = (n_cmd * command + n_torque * T) / den of one chain, plus the constants."""

    n_cmd: Poly
    n_torque: Poly
    den: Poly
    params: DeltaParameters
    loop: str

    @property
    def nl(self) -> float:
        """Gear ratio times transmission, n l [m/rad]."""
        return self.params.drive.gear_ratio * self.params.drive.transmission

    def response(self, freqs_hz: np.ndarray, source: str, output: str) -> np.ndarray:
        """H(j 2 pi f) from ``source`` ("command" or "load_torque") to an output kind."""
        d, c = self.params.drive, self.params.control
        s = 2j * np.pi * np.asarray(freqs_hz, dtype=float)
        cmd, torque = (1.0, 0.0) if source == "command" else (0.0, 1.0)
        w = (self.n_cmd(s) * cmd + self.n_torque(s) * torque) / self.den(s)
        slider = self.nl * w / s
        if self.loop == "open":
            u = cmd + 0.0 * s
        else:
            pi = c.kpv * (c.tiv * s + 1.0) / (c.tiv * s)
            wr = cmd if self.loop == "velocity" else c.kpp * (cmd - slider)
            u = pi * (wr - w)
        current = (u - d.torque_constant * w) / (d.winding_inductance * s + d.winding_resistance)
        return {"motor_speed": w, "slider": slider, "armature_voltage": u,
                "motor_current": current}[output]

    def poles(self) -> np.ndarray:
        """Roots of the characteristic polynomial of one chain (without the rotor-angle 0)."""
        return self.den.roots()


def hand_loop(params: DeltaParameters, loop: str) -> HandLoop:
    """The hand-derived speed transfer functions of one chain for ``loop``."""
    d, c = params.drive, params.control
    j = d.rotor_inertia + (d.gear_ratio * d.transmission) ** 2 * (
        params.slider.mass + params.platform.mass / 3.0 + params.rod.mass
    )
    k = d.torque_constant
    elec = Poly([d.winding_resistance, d.winding_inductance])
    delta = elec * Poly([d.friction, j]) + k**2
    if loop == "open":
        return HandLoop(Poly([k]), elec, delta, params, loop)
    cn = c.kpv * Poly([1.0, c.tiv])
    cd = Poly([0.0, c.tiv])
    vel_den = cd * delta + cn * k
    if loop == "velocity":
        return HandLoop(cn * k, cd * elec, vel_den, params, loop)
    nl = d.gear_ratio * d.transmission
    return HandLoop(S * cn * (k * c.kpp), S * cd * elec, S * vel_den + cn * (c.kpp * nl * k),
                    params, loop)


def strip_s(num: Poly, den: Poly) -> tuple[Poly, Poly]:
    """Cancel common factors s (zero constant coefficients) of a ratio."""
    a, b = np.array(num.coef, float), np.array(den.coef, float)
    while a.size > 1 and b.size > 1 and a[0] == 0.0 and b[0] == 0.0:
        a, b = a[1:], b[1:]
    return Poly(a), Poly(b)


PAPER_VELOCITY_SETS = ((2.0, 0.02), (4.0, 0.04), (6.0, 0.06))
"""The paper's (k_pv, T_iv) sets."""

PAPER_KPP_SET = (6000.0, 8000.0, 10000.0)
"""The paper's k_pp set."""


def paper_parameters(kpv: float, tiv: float, kpp: float) -> DeltaParameters:
    """The reference robot with the given gains."""
    return DeltaParameters().with_values(
        **{"control.kpv": kpv, "control.tiv": tiv, "control.kpp": kpp}
    )
