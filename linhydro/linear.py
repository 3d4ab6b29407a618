"""The linear form every component offers: a small state-space in admittance form.

Convention (used by every component and by :mod:`linhydro.network`):

* inputs  ``u = [p_1 .. p_k, w_1 .. w_m]`` -- small-signal pressures at the component's k ports
  [Pa], then its exogenous inputs (e.g. a loadframe's position command [m]);
* outputs ``y = [q_1 .. q_k, z_1 .. z_r]`` -- small-signal flows *from the node into the
  component* at each port [m^3/s], then its exogenous outputs (position, error, flow ...);
* ``port_capacitance[i]`` -- a pure capacitance C_i [m^3/Pa] from port i to the reference
  (its flow C_i dp_i/dt is improper in state-space form, so it is kept apart and stamped on the
  node by the network).

The frequency response is ``M(s) = C (sI - A)^-1 B + D`` plus ``s C_i`` on the port diagonal.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

__all__ = ["LinearPort", "pid_state_space"]


@dataclass(frozen=True)
class LinearPort:
    """A component's small-signal model in admittance form (see module docstring).

    Attributes
    ----------
    A, B, C, D : ndarray
        State-space matrices; B and D have ``nports + len(inputs)`` columns, C and D have
        ``nports + len(outputs)`` rows.
    nports : int
        Number of hydraulic ports.
    port_capacitance : ndarray
        Capacitance to reference at each port [m^3/Pa].
    inputs, outputs : tuple of str
        Names of the exogenous inputs and outputs (without the component name).
    states : tuple of str
        Names of the states, for reading poles.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    nports: int
    port_capacitance: np.ndarray
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    states: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        n = self.A.shape[0]
        ni = self.nports + len(self.inputs)
        no = self.nports + len(self.outputs)
        if self.A.shape != (n, n) or self.B.shape != (n, ni) or self.C.shape != (no, n) or self.D.shape != (no, ni):
            raise ValueError(
                f"inconsistent LinearPort shapes A{self.A.shape} B{self.B.shape} C{self.C.shape} D{self.D.shape}"
                f" for {self.nports} ports, {len(self.inputs)} inputs, {len(self.outputs)} outputs"
            )
        if self.port_capacitance.shape != (self.nports,):
            raise ValueError("port_capacitance must have one entry per port")

    def response(self, s: np.ndarray) -> np.ndarray:
        """Frequency response M(s), shape ``(len(s), nports+nout, nports+nin)``, every s in one batched solve."""
        s = np.atleast_1d(np.asarray(s, dtype=complex))
        n = self.A.shape[0]
        if n and s.size:
            X = np.linalg.solve(s[:, None, None] * np.eye(n) - self.A, np.broadcast_to(self.B, (s.size, *self.B.shape)))
            out = self.C @ X + self.D
        else:
            out = np.repeat(self.D[None].astype(complex), s.size, axis=0)
        idx = np.arange(self.nports)
        out[:, idx, idx] += s[:, None] * self.port_capacitance
        return out


def pid_state_space(kp: float, ki: float, kd: float, tau_d: float) -> tuple[np.ndarray, ...]:
    """PID with a filtered derivative, ``u = (kp + ki/s + kd s/(tau_d s + 1)) e``.

    Returns ``(A, B, C, D)`` of a SISO realisation with states ``[integral, derivative filter]``;
    the derivative state is dropped when ``kd == 0``.  Used by the pump's pressure loop and the
    loadframes' position loops, in the linear and the nonlinear model alike.

    Parameters
    ----------
    kp, ki, kd : float
        Gains (units of the loop).
    tau_d : float
        Derivative filter time constant [s]; must be > 0 when ``kd != 0``.
    """
    if kd != 0.0:
        if tau_d <= 0:
            raise ValueError("require tau_d > 0 when kd != 0")
        # D part: kd s/(tau s + 1) = kd/tau - (kd/tau^2)/(s + 1/tau)
        A = np.array([[0.0, 0.0], [0.0, -1.0 / tau_d]])
        B = np.array([[1.0], [1.0]])
        C = np.array([[ki, -kd / tau_d**2]])
        D = np.array([[kp + kd / tau_d]])
    else:
        A = np.zeros((1, 1))
        B = np.ones((1, 1))
        C = np.array([[ki]])
        D = np.array([[kp]])
    return A, B, C, D


def stack_names(prefix: str, names: Sequence[str]) -> list[str]:
    """``prefix.name`` for each name."""
    return [f"{prefix}.{n}" for n in names]
