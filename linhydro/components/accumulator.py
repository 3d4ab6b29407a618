"""Gas-charged (bladder) accumulator.

Nonlinear (seed Eqs. 2.2.8, 2.2.9, 3.2.1): polytropic gas ``P V_gas^n = P_pre V_T^n`` with the
bladder fully extended (no oil, ``V_gas = V_T``) at or below the precharge; oil volume
``V_F = V_T - V_gas``, ``dV_F/dt = Q_in``; a minimum gas volume keeps P finite.

Linear (small-signal) capacitance at a steady pressure P > P_pre::

    C = -dV_gas/dP + V_F/beta = V_gas / (n P) + (V_T - V_gas)/beta,   V_gas = V_T (P_pre / P)^(1/n)

Below the precharge the accumulator holds no oil and only the oil in its port is compliant:
``C = V_port / beta``.  The seed (Eq. 3.2.4) instead used ``C = V_T / beta`` -- the accumulator's
volume treated as oil -- which understates a gas-charged accumulator's compliance by a factor
``beta (P_pre/P)^(1/n) / (n P)`` (about 19 for the seed's 1000/3000 psi, n = 1.4, beta = 1.2 GPa).
It is kept as the named alternative :func:`capacitance_seed` so the seed's Table 3.3 can be
reproduced.

Gas heat transfer (option ``thermal_time_constant`` tau > 0; 0 or absent: the polytropic law above)
----------------------------------------------------------------------------------------------------
The thermal time-constant model (Pourmovahed & Otis 1990, "An experimental thermal time-constant
correlation for hydraulic accumulators", ASME J. Dyn. Sys. Meas. Control 112:116-121; Rotthaeuser
1993): the gas is an *ideal* gas ``p V = m R T`` with constant ``c_v`` (real-gas nitrogen is out of
scope), and exchanges heat with the wall, held at the temperature ``T_w`` at which the precharge
``P_pre`` fills ``V_T``, by Newton's law with the time constant ``tau = m c_v / (h A_w)``::

    m c_v dT/dt = -p dV/dt + (m c_v / tau) (T_w - T)

tau -> 0 is the isothermal law (n = 1), tau -> infinity the adiabatic one (n = gamma, 1.4 for
nitrogen: :data:`GAMMA_N2`); the polytropic exponent is then not used -- the gas's exponent is an
outcome of how fast it is worked.  The state is the gas's entropy ``sigma = S / (m c_v) =
ln(p V^gamma / (P_pre V_T^gamma))`` (0 at precharge at T_w), because the kernel forms a node's
``dp/dt`` only after every component has given its flow: the temperature's own rate
``dT/dt = (gamma - 1) T (Q/V) + (T_w - T)/tau`` needs the oil flow ``Q``, hence ``dp/dt``, while
the entropy's does not.  From ``T dS = delta Q`` (the energy balance divided by T)::

    dsigma/dt = (T_w / T - 1) / tau,     T / T_w = p V / (P_pre V_T),
    V = V_T (P_pre e^sigma / p)^(1/gamma)     (clipped to [V_min, V_T])

and, with ``Q = -dV/dt = V/(gamma p) dp/dt - (V/gamma) dsigma/dt``, the gas is an adiabatic
compliance ``V/(gamma p)`` at its node plus a flow source ``(V/gamma) dsigma/dt`` into it.  The gas
temperature ``T/T_w`` is recorded as the output ``gas_temperature_ratio``.

At rest the gas is at the wall's temperature, ``V = V_T P_pre / p`` whatever tau: with the same
precharge it holds more gas than the polytropic law does at rest (``V_T (P_pre/p)^(1/n)``), so a
precharge fitted with the polytropic law is an effective one; tau -> infinity is the adiabatic law
from that isothermal rest, i.e. the polytropic law with n = gamma and the precharge
``p_0 (P_pre/p_0)^gamma`` (``tests/test_gas_heat_transfer.py``).

Its linear port (at rest T = T_w, so V = V_T P_pre / p: the steady gas is isothermal): with
``theta = T^/T``, ``v = V^/V``, ``pi = p^/p`` the small-signal parts at s = j omega,
``theta = pi + v`` (ideal gas), ``s sigma^ = -theta/tau`` and ``sigma^ = pi + gamma v``; so
``v = -pi (1 + s tau) / (1 + s tau gamma)`` and the gas's capacitance

    C(s) = -V^/p^ = (V / p) (1 + s tau) / (1 + s gamma tau) = V / (n(s) p),
    n(s) = (1 + s gamma tau) / (1 + s tau)

-- the complex "effective exponent", 1 (isothermal) at omega tau << 1, gamma (adiabatic) at
omega tau >> 1; |C| lies between V/(gamma p) and V/p.  The admittance ``s C(s)`` splits as
``s V/(gamma p)`` (the port capacitance) plus ``s K / (1 + s gamma tau)``, ``K = (V/p)(1 - 1/gamma)``:
one state ``x``, ``gamma tau dx/dt = p - x``, its flow ``(K/(gamma tau)) (p - x)`` (:meth:`Accumulator.linear`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from linhydro.components.base import FLUID, LinearContext, NonlinearContext, NonlinearForm, columns
from linhydro.errors import LabError
from linhydro.fluid import entrained_air_excess
from linhydro.linear import LinearPort
from linhydro.params import Param, parse_params
from linhydro.units import dual

__all__ = [
    "Accumulator",
    "gas_volume",
    "capacitance_gas",
    "capacitance_seed",
    "initial_oil_volume",
    "gas_pressure",
    "gas_capacitance",
    "accumulator_rates",
    "GAMMA_N2",
    "thermal_gas",
    "thermal_capacitance",
]

#: ratio of specific heats c_p/c_v of nitrogen as an ideal diatomic gas (7/5): the adiabatic
#: exponent of the thermal time-constant model (module docstring)
GAMMA_N2 = 1.4

#: the nonlinear parameter row (:func:`accumulator_rates`)
COLUMNS = ("volume", "precharge", "polytropic_exponent", "min_gas_volume", "thermal_time_constant", "gamma")
COL = columns("accumulator", COLUMNS)


def gas_volume(p: float, v_total: float, p_pre: float, n: float) -> float:
    """Gas volume at pressure p: V_T (P_pre/p)^(1/n) above precharge, V_T below (Eq. 2.2.8)."""
    if p <= p_pre:
        return v_total
    return v_total * (p_pre / p) ** (1.0 / n)


def initial_oil_volume(p: float, v_total: float, p_pre: float, n: float) -> float:
    """Oil volume at pressure p, seed Eq. 3.2.1: V_T (p^(1/n) - P_pre^(1/n)) / p^(1/n)."""
    return v_total - gas_volume(p, v_total, p_pre, n)


def gas_pressure(v_oil: np.ndarray | float, v_total: float, p_pre: float, n: float,
                 v_gas_min: float) -> np.ndarray | float:
    """Gas (= oil) pressure for an oil volume: P_pre (V_T / max(V_T - V_F, V_min))^n.

    For ``v_oil <= 0`` the bladder rests on its seat and the gas is at precharge; the oil side
    pressure is then set by the rest of the circuit, not by the gas (the caller handles that).
    """
    v_gas = np.maximum(v_total - np.maximum(v_oil, 0.0), v_gas_min)
    return p_pre * (v_total / v_gas) ** n


def gas_capacitance(p: float, v_total: float, p_pre: float, n: float, v_gas_min: float,
                    kappa: float) -> float:
    """Capacitance [m^3/Pa] of the gas and the oil it holds, both models' law (Eqs. 2.2.8-2.2.9).

    ``-dV_gas/dP + V_F kappa = V_gas/(n P) + (V_T - V_gas) kappa`` above the precharge, with
    ``V_gas = V_T (P_pre/P)^(1/n)`` and ``kappa`` the oil's compressibility; 0 at or below it (the
    bladder rests on its seat, empty of oil).  Once the gas is compressed to its least volume
    ``v_gas_min`` (the bladder's dead volume) only the oil ``(V_T - V_min) kappa`` gives.
    """
    if p <= p_pre:
        return 0.0
    vg = v_total * (p_pre / p) ** (1.0 / n)
    if vg > v_gas_min:
        return vg / (n * p) + (v_total - vg) * kappa
    return (v_total - v_gas_min) * kappa


def thermal_gas(p: float, sigma: float, v_total: float, p_pre: float, gamma: float,
                v_gas_min: float) -> tuple[float, float, bool]:
    """The thermal model's gas at node pressure ``p`` [Pa] and entropy ``sigma`` (module docstring).

    Returns ``(V [m^3], T/T_w, free)``: ``V = V_T (P_pre e^sigma / p)^(1/gamma)``, the bladder
    ``free`` (the gas at the oil's pressure) where ``V_min < V < V_T``.  At or below the gas's
    own pressure at ``V_T``, ``P_pre e^sigma``, the bladder rests on its seat (``V = V_T``, no oil);
    compressed to its dead volume the gas holds ``V_min`` at ``P_pre e^sigma (V_T/V_min)^gamma``.
    ``T/T_w = p_gas V / (P_pre V_T)`` (ideal gas, the precharge filling ``V_T`` at ``T_w``).
    """
    p_seat = p_pre * math.exp(sigma)
    if p <= p_seat:
        return v_total, p_seat / p_pre, False
    v = v_total * (p_seat / p) ** (1.0 / gamma)
    if v <= v_gas_min:
        p_gas = p_seat * (v_total / v_gas_min) ** gamma
        return v_gas_min, p_gas * v_gas_min / (p_pre * v_total), False
    return v, p * v / (p_pre * v_total), True


def accumulator_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """The accumulator's gas law as a compliance at its node (:func:`gas_capacitance`), the oil
    it holds at the node's pressure (with its entrained air, :func:`linhydro.fluid.entrained_air_excess`).

    With a thermal time constant tau > 0 (module docstring): the entropy's rate
    ``dsigma/dt = (T_w/T - 1)/tau`` into ``dy[s]``, the adiabatic compliance ``V/(gamma p)`` and the
    oil ``(V_T - V) kappa`` at the node, the heat's flow ``(V/gamma) dsigma/dt`` into it, and
    ``T/T_w`` into ``aux[a]``.
    """
    n = nodes[0]
    pk = y[n]
    beta = fluid[FLUID.bulk_modulus]
    kappa = 1.0 / beta + entrained_air_excess(pk, beta, fluid[FLUID.entrained_air], fluid[FLUID.entrained_air_exponent])
    tau = p[COL.thermal_time_constant]
    if tau > 0.0:
        vt, g = p[COL.volume], p[COL.gamma]
        v, ratio, free = thermal_gas(pk, y[s], vt, p[COL.precharge], g, p[COL.min_gas_volume])
        rate = (1.0 / ratio - 1.0) / tau
        dy[s] = rate
        aux[a] = ratio
        cap[n] += (vt - v) * kappa
        if free:
            cap[n] += v / (g * pk)
            qin[n] += v / g * rate
        return
    cap[n] += gas_capacitance(pk, p[COL.volume], p[COL.precharge], p[COL.polytropic_exponent],
                              p[COL.min_gas_volume], kappa)


def thermal_capacitance(p: float, v_total: float, p_pre: float, gamma: float, tau: float, v_gas_min: float,
                        omega: float | np.ndarray) -> complex | np.ndarray:
    """The thermal model's gas capacitance [m^3/Pa] at rest at pressure ``p``, frequency ``omega`` [rad/s].

    ``C(j omega) = V / (n(j omega) p)``, ``n = (1 + j omega gamma tau) / (1 + j omega tau)``, with the
    steady (isothermal) gas volume ``V = V_T P_pre / p`` (module docstring); 0 at or below the
    precharge (the bladder on its seat) or with the gas at its dead volume ``v_gas_min``.
    """
    v = v_total * p_pre / p if p > p_pre else v_total
    if p <= p_pre or v <= v_gas_min:
        return 0.0 * np.asarray(omega, dtype=complex)
    jw = 1j * np.asarray(omega, dtype=float)
    return v / p * (1.0 + jw * tau) / (1.0 + jw * gamma * tau)


def capacitance_gas(p: float, v_total: float, p_pre: float, n: float,
                    v_port: float, beta: float) -> float:
    """Small-signal capacitance [m^3/Pa] of a gas-charged accumulator at pressure p.

    ``V_gas/(n p) + (V_F + V_port)/beta`` above precharge (the gas, and the oil it holds,
    ``V_F = V_T - V_gas``: :func:`gas_capacitance`); ``V_port/beta`` at or below it.
    """
    return gas_capacitance(p, v_total, p_pre, n, 0.0, 1.0 / beta) + v_port / beta


def capacitance_seed(v_total: float, beta: float) -> float:
    """The seed's hydraulic capacitance C = V/beta (Eq. 3.2.4): the volume treated as oil."""
    return v_total / beta


@dataclass(frozen=True)
class Accumulator:
    """A gas-charged accumulator at one node."""

    name: str
    ports: tuple[str]
    volume: float
    precharge: float
    polytropic_exponent: float
    min_gas_fraction: float
    port_volume: float
    side: str = "pressure"
    thermal_time_constant: float = 0.0

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("volume", "m^3", "volume", "Total (gas) volume V_T; seed Eq. 2.2.8"),
        Param("precharge", "Pa", "pressure", "Gas precharge pressure P_pre"),
        Param("polytropic_exponent", "", "dimensionless",
              "Polytropic exponent n (1 isothermal, 1.4 adiabatic nitrogen)", default=1.4,
              minimum=1.0, inclusive=True, maximum=1.7),
        Param("min_gas_fraction", "", "dimensionless",
              "Minimum gas volume as a fraction of V_T (bladder dead volume)", default=0.02,
              maximum=0.5),
        Param("port_volume", "m^3", "volume", "Oil volume in the accumulator's port and fitting",
              default="0 m^3", inclusive=True),
        Param("thermal_time_constant", "s", "time",
              "Gas heat transfer: thermal time constant tau = m c_v/(h A_w) of the gas (Pourmovahed & Otis "
              "1990); 0 = none, the polytropic law. With tau > 0 the gas is ideal nitrogen (gamma 1.4) "
              "exchanging heat with the wall, and polytropic_exponent is not used", default="0 s",
              inclusive=True),
    )

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> Accumulator:
        """Build from a lab file's ``[[accumulator]]`` table (keys ``node``, ``side``, PARAMS)."""
        vals = parse_params(cls.PARAMS, table, path, extra_keys=("name", "node", "side"))
        node = table.get("node")
        if not isinstance(node, str) or not node:
            raise LabError(f"{path}.node", f"got {node!r}; expected the name of the node it sits on.")
        side = table.get("side", "pressure")
        if side not in ("pressure", "return"):
            raise LabError(f"{path}.side", f"got {side!r}; expected \"pressure\" or \"return\".")
        return cls(name=name, ports=(node,), side=side, **vals)

    def _steady_gas(self, p: float) -> tuple[float, bool]:
        """(gas volume [m^3], bladder free) at rest at ``p``: the thermal model's steady gas is isothermal."""
        if p <= self.precharge:
            return self.volume, False
        v = self.volume * self.precharge / p
        v_min = self.min_gas_fraction * self.volume
        return (v, True) if v > v_min else (v_min, False)

    def capacitance(self, ctx: LinearContext) -> float:
        """Capacitance at the node's operating pressure (seed convention if ctx asks).

        With a thermal time constant: the port's capacitance, the adiabatic gas ``V/(gamma p)`` and the
        oil, the high-frequency end of :func:`thermal_capacitance` (:meth:`linear` adds the rest).
        """
        if ctx.seed_capacitance:
            return capacitance_seed(self.volume, ctx.fluid.bulk_modulus)
        p = ctx.pressure.get(self.ports[0], ctx.tank_pressure)
        beta = ctx.fluid.bulk_modulus_at(p)
        if self.thermal_time_constant > 0:
            v, free = self._steady_gas(p)
            return (v / (GAMMA_N2 * p) if free else 0.0) + (self.volume - v + self.port_volume) / beta
        return capacitance_gas(p, self.volume, self.precharge, self.polytropic_exponent,
                               self.port_volume, beta)

    #: every key of its table with a declared default (what ``analyze`` lists when left out)
    TABLE_PARAMS: ClassVar[tuple[Param, ...]] = (*PARAMS, Param("side", "", "", "", default="pressure"))

    def report_texts(self) -> list[tuple[str, str, str]]:
        """(parameter, description, text) rows of the report's table before its parameters."""
        return [("node", "Node it sits on, and which side", f"{self.ports[0]}, {self.side} side")]

    def analysis_row(self, net: Any) -> dict[str, Any] | None:
        """Its row of ``analyze``'s components (a return-side accumulator has none): its pressure
        and both capacitances, the gas law's and the seed's V/beta."""
        if self.side != "pressure":
            return None
        ctx = net.ctx
        return {"name": self.name, "type": "accumulator", "node": self.ports[0], "volume": self.volume,
                "precharge": self.precharge, "n": self.polytropic_exponent, "pressure": ctx.pressure[self.ports[0]],
                "capacitance": self.capacitance(ctx),
                "capacitance_seed": capacitance_seed(self.volume, ctx.fluid.bulk_modulus)}

    @staticmethod
    def analysis_line(c: Mapping[str, Any]) -> str:
        """Its :meth:`analysis_row` as a line of ``analyze``'s text."""
        return (f"  accumulator {c['name']:<7} {dual(c['volume'], 'volume', 3)} "
                f"pre {dual(c['precharge'], 'pressure', 4)} at {dual(c['pressure'], 'pressure', 4)}: "
                f"C {c['capacitance']:.3g} m^3/Pa (seed V/beta {c['capacitance_seed']:.3g})")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its row for :func:`accumulator_rates`; its port's oil a volume at its node; with a thermal
        time constant, the gas's entropy as its state and ``T/T_w`` as its output."""
        row = (self.volume, self.precharge, self.polytropic_exponent, self.min_gas_fraction * self.volume,
               self.thermal_time_constant, GAMMA_N2)
        v = self.port_volume
        thermal = self.thermal_time_constant > 0
        return NonlinearForm(self.ports, row, ("gas_entropy",) if thermal else (), (1.0,) if thermal else (),
                             ("gas_temperature_ratio",) if thermal else (),
                             volumes=((self.ports[0], v, v / ctx.fluid.bulk_modulus),))

    def nonlinear_initial(self, form: NonlinearForm, pressure: Mapping[str, float], flow: float
                          ) -> tuple[float, ...]:
        """At rest at its node's pressure: the gas at the wall's temperature, ``sigma = ln(p V^gamma /
        (P_pre V_T^gamma))`` with ``p V = P_pre V_T`` (0 on the seat)."""
        if not form.states:
            return ()
        p = pressure.get(self.ports[0], self.precharge)
        v, _ = self._steady_gas(p)
        if v >= self.volume:
            return (0.0,)
        p_gas = self.precharge * self.volume / v
        return (math.log(p_gas / self.precharge) + GAMMA_N2 * math.log(v / self.volume),)

    def linear(self, ctx: LinearContext) -> LinearPort:
        """A capacitance at its port; with a thermal time constant, plus the gas's heat exchange.

        ``s K / (1 + s gamma tau)``, ``K = (V/p)(1 - 1/gamma)``, as the state ``x`` of
        ``gamma tau dx/dt = p - x`` with the flow ``(K/(gamma tau))(p - x)`` into the gas (module
        docstring): with :meth:`capacitance` it is ``s C(s)`` of :func:`thermal_capacitance`.
        """
        cap = np.array([self.capacitance(ctx)])
        p = ctx.pressure.get(self.ports[0], ctx.tank_pressure)
        v, free = self._steady_gas(p)
        if ctx.seed_capacitance or self.thermal_time_constant <= 0 or not free:
            return LinearPort(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.zeros((1, 1)), 1, cap)
        a = 1.0 / (GAMMA_N2 * self.thermal_time_constant)
        k = v / p * (1.0 - 1.0 / GAMMA_N2)
        return LinearPort(np.array([[-a]]), np.array([[a]]), np.array([[-k * a]]), np.array([[k * a]]), 1, cap,
                          states=("gas_heat",))
