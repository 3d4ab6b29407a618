"""A hydraulic line (hardline or hose) between two nodes.

Two linear forms of the same physics (:mod:`linhydro.lines` holds the equations):

* lumped: the segmented R-L-C model of the seed's Eqs. 2.2.2-2.2.7, segment count from the
  analysis frequency (:func:`linhydro.lines.segments_for_error`);
* distributed: the exact four-pole (ABCD) matrix of the dissipative laminar line (Bessel series
  impedance) -- available as a frequency response only.

Hose (or thin-wall) compliance enters through the effective bulk modulus
``1/beta_e = 1/beta_oil + 1/beta_wall``.  ``unsteady_friction`` = w weighs the frequency-dependent
wall friction in every form: the lumped and nonlinear models carry Trikha's three states per
segment (:func:`linhydro.lines.unsteady_friction_drop`), the distributed one w times the exact
laminar line's frequency-dependent impedance.  The default w = 0 is steady friction in all three
(the seed's Eq. 2.2.5), so both models read one friction by default (issue 14: the distributed
line used to have the exact friction whatever the setting, 21-33 % less 20 Hz ripple than the
nonlinear run).  w = 1 is the laminar theory, physically closer (steady friction underestimates
the dissipation of a line's modes), at 1.4x the nonlinear model's cost on the seed baseline.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from linhydro import lines as pipeline
from linhydro.components.base import FLUID, LinearContext, NonlinearContext, NonlinearForm, columns, two_ports
from linhydro.errors import LabError
from linhydro.fluid import Fluid
from linhydro.linear import LinearPort
from linhydro.lines import darcy_drop, unsteady_friction_drop, unsteady_friction_rates
from linhydro.params import Param, parse_params
from linhydro.units import dual

__all__ = ["Line", "line_rates"]

#: the nonlinear parameter row (:func:`line_rates`): per segment
COLUMNS = ("segments", "inertance", "segment_length", "diameter", "relative_roughness", "unsteady_friction")
COL = columns("line", COLUMNS)


def line_rates(t, p, nodes, y, s, dy, qin, cap, aux, a, fluid, tab_t, tab_v):  # noqa: ARG001
    """The segmented line (seed Eqs. 2.2.4-2.2.6): per segment ``I dQ/dt = P_a - P_b - dp_f(Q) - dp_u``.

    ``nodes`` the chain from its first port through its joints to its second; states ``Q_1 .. Q_n``,
    then, with unsteady friction, three states per segment (Zielke's weighting function in
    Trikha's form, :func:`linhydro.lines.unsteady_friction_drop`).  The segments' oil is a
    compliance at the joints (:meth:`Line.nonlinear`'s volumes).
    """
    n = int(p[COL.segments])
    rho, nu = fluid[FLUID.density], fluid[FLUID.viscosity]
    w = p[COL.unsteady_friction]
    ln, d = p[COL.segment_length], p[COL.diameter]
    for k in range(n):
        na = nodes[k]
        nb = nodes[k + 1]
        q = y[s + k]
        dp_f = darcy_drop(q, ln, d, rho, nu, p[COL.relative_roughness])
        j0 = s + n + 3 * k
        if w > 0.0:
            dp_f += unsteady_friction_drop(y[j0] + y[j0 + 1] + y[j0 + 2], w, ln, d, rho, nu)
        dq = (y[na] - y[nb] - dp_f) / p[COL.inertance]
        dy[s + k] = dq
        if w > 0.0:
            r1, r2, r3 = unsteady_friction_rates(y[j0], y[j0 + 1], y[j0 + 2], dq, d, nu)
            dy[j0] = r1
            dy[j0 + 1] = r2
            dy[j0 + 2] = r3
        qin[na] -= q
        qin[nb] += q


@dataclass(frozen=True)
class Line:
    """A line of constant bore."""

    name: str
    ports: tuple[str, str]
    kind: str
    length: float
    inner_diameter: float
    roughness: float
    wall_bulk_modulus: float  # math.inf for a rigid wall
    unsteady_friction: float = 0.0

    PARAMS: ClassVar[tuple[Param, ...]] = (
        Param("length", "m", "length", "Line length"),
        Param("inner_diameter", "m", "length", "Inner (bore) diameter"),
        Param("roughness", "m", "length", "Absolute wall roughness (Haaland, seed Eq. 2.2.6)",
              default="0.0015 mm", inclusive=True),
        Param("unsteady_friction", "", "dimensionless", "Weight of the frequency-dependent (unsteady) wall "
              "friction: Zielke's laminar weighting function in Trikha's form, 1 = the laminar theory, "
              "0 = steady friction only (the seed's Eq. 2.2.5; the default, in both models)", default=0.0,
              inclusive=True, maximum=3.0),
    )
    WALL: ClassVar[Param] = Param("wall_bulk_modulus", "Pa", "pressure",
                                  "Effective bulk modulus of the wall (hose compliance)")
    #: every key of its table with a declared default (what ``analyze`` lists when left out)
    TABLE_PARAMS: ClassVar[tuple[Param, ...]] = (*PARAMS, Param("kind", "", "", "", default="hardline"))

    @classmethod
    def from_table(cls, name: str, table: Mapping[str, object], path: str) -> Line:
        """Build from a lab file's ``[[line]]`` table."""
        core = {k: v for k, v in table.items() if k != "wall_bulk_modulus"}
        vals = parse_params(cls.PARAMS, core, path, extra_keys=("name", "from", "to", "kind"))
        kind = table.get("kind", "hardline")
        if kind not in ("hardline", "hose"):
            raise LabError(f"{path}.kind", f"got {kind!r}; expected \"hardline\" or \"hose\".")
        raw_wall = table.get("wall_bulk_modulus", "rigid")
        if raw_wall == "rigid":
            if kind == "hose":
                raise LabError(f"{path}.wall_bulk_modulus",
                               "a hose is not rigid; give its effective wall bulk modulus "
                               "(e.g. \"1.0 GPa\" for a 2-wire braid hose) or say kind = \"hardline\".")
            wall = math.inf
        else:
            wall = cls.WALL.parse(raw_wall, path)
        return cls(name=name, ports=two_ports(table, path), kind=str(kind), wall_bulk_modulus=wall,
                   **vals)

    def pressure_drop(self, q: float, fluid: Fluid) -> float:
        """Steady friction drop [Pa] from its first port to its second at flow q [m^3/s] (Darcy,
        seed Eqs. 2.2.5-2.2.6): the law the operating point solves the line with."""
        return pipeline.darcy_drop(q, self.length, self.inner_diameter, fluid.density, fluid.kinematic_viscosity,
                                   self.roughness / self.inner_diameter)

    def oil_modulus(self, ctx: LinearContext) -> float:
        """The oil's effective bulk modulus [Pa] at the line's mean operating pressure (its
        entrained air's share depends on pressure: :meth:`linhydro.fluid.Fluid.bulk_modulus_at`)."""
        pa, pb = (ctx.pressure.get(p, ctx.tank_pressure) for p in self.ports)
        return ctx.fluid.bulk_modulus_at(0.5 * (pa + pb))

    def beta_e(self, beta_fluid: float) -> float:
        """Effective bulk modulus of oil in this line [Pa]."""
        return pipeline.effective_bulk_modulus(beta_fluid, self.wall_bulk_modulus)

    def wave_speed(self, beta_fluid: float, density: float) -> float:
        """Speed of pressure waves in the line, sqrt(beta_e/rho) [m/s]."""
        return math.sqrt(self.beta_e(beta_fluid) / density)

    def quarter_wave_frequency(self, beta_fluid: float, density: float) -> float:
        """First resonance of the line blocked at one end, c/(4L) [Hz]."""
        return self.wave_speed(beta_fluid, density) / (4.0 * self.length)

    def half_wave_frequency(self, beta_fluid: float, density: float) -> float:
        """First resonance of the line blocked (or open) at both ends, c/(2L) [Hz]."""
        return self.wave_speed(beta_fluid, density) / (2.0 * self.length)

    @staticmethod
    def derived_defaults(table: Mapping[str, object]) -> list[tuple[str, object, float | None, str]]:
        """Values taken when its table leaves them out that no ``Param`` default gives:
        (name, value as said, SI value or None, SI unit) -- a hardline's wall is rigid."""
        if "wall_bulk_modulus" not in table and table.get("kind", "hardline") == "hardline":
            return [("wall_bulk_modulus", "rigid", math.inf, "Pa")]
        return []

    def report_params(self) -> tuple[Param, ...]:
        """The parameters the report's table lists for it (a rigid wall has no modulus to give)."""
        return self.PARAMS + ((self.WALL,) if math.isfinite(self.wall_bulk_modulus) else ())

    def report_texts(self) -> list[tuple[str, str, str]]:
        """(parameter, description, text) rows of the report's table before its parameters."""
        return [("connects", "Nodes it joins, and its kind", f"{' → '.join(self.ports)}, {self.kind}")]

    def analysis_row(self, net: Any) -> dict[str, Any]:
        """Its row of ``analyze``'s components: R, L, C of the whole line, its mean flow and segments.

        ``net`` is the :class:`linhydro.network.Network` (its ``ctx``, ``segments``, ``lab``).
        """
        ctx, f = net.ctx, net.ctx.fluid
        return {"name": self.name, "type": "line", "kind": self.kind, "ports": list(self.ports),
                "resistance_laminar": pipeline.hagen_poiseuille_resistance(self.length, self.inner_diameter,
                                                                           f.dynamic_viscosity),
                "inertance": pipeline.inertance(self.length, self.inner_diameter, f.density),
                "capacitance": pipeline.line_capacitance(self.length, self.inner_diameter,
                                                         self.beta_e(self.oil_modulus(ctx))),
                "mean_flow": ctx.flow.get(self.name, 0.0),
                "segments": net.segments.get(self.name),
                "segments_seed_rule": pipeline.segments_for_frequency(
                    self.length, self.wave_speed(self.oil_modulus(ctx), f.density), net.lab.analysis.max_frequency)}

    @staticmethod
    def analysis_line(c: Mapping[str, Any]) -> str:
        """Its :meth:`analysis_row` as a line of ``analyze``'s text."""
        return (f"  line {c['name']:<14} R_lam {dual(c['resistance_laminar'], 'resistance', 3)}  "
                f"L {c['inertance']:.3g} Pa s^2/m^3  C {dual(c['capacitance'], 'capacitance', 3)}  "
                f"segments {c['segments']} (seed rule at f_max: {c['segments_seed_rule']})")

    def nonlinear(self, ctx: NonlinearContext) -> NonlinearForm:
        """Its ``ctx.segments[name]`` segments for :func:`line_rates`: joints ``name#1 ..``, flows, volumes."""
        fl = ctx.fluid
        n = int(ctx.segments[self.name])
        seg = self.length / n
        a_pipe = pipeline.area(self.inner_diameter)
        be = self.beta_e(fl.bulk_modulus)
        interior = tuple(f"{self.name}#{k}" for k in range(1, n))
        chain = (self.ports[0], *interior, self.ports[1])
        half = 0.5 * a_pipe * seg
        vols: dict[str, float] = {}
        for k in range(n):
            for node in chain[k:k + 2]:
                vols[node] = vols.get(node, 0.0) + half
        states = tuple(f"q{k}" for k in range(n))
        if self.unsteady_friction > 0:
            states += tuple(f"uf{k}_{i}" for k in range(n) for i in range(1, 4))
        row = (float(n), fl.density * seg / a_pipe, seg, self.inner_diameter,
               self.roughness / self.inner_diameter, self.unsteady_friction)
        uf = self.unsteady_friction > 0
        # a segment's flow (and friction states) read its two ends; its ends' pressures its flow alone
        blocks = tuple(((k, k + 1), (k, *((n + 3 * k, n + 3 * k + 1, n + 3 * k + 2) if uf else ())), (k,), False)
                       for k in range(n))
        scale = (ctx.flow_scale,) * n
        if uf:
            # a friction state y adds c_u*y to its segment's drop: its tolerance is the pressures'
            # (an error that moves no pressure by more than theirs), not the flows'; on the seed's
            # lines c_u*flow_scale is ~1e-4 of pressure_scale, so a flow's scale would resolve
            # these states 10^4 times finer than any pressure, for nothing but steps
            c_u = pipeline.unsteady_friction_drop(1.0, self.unsteady_friction, seg, self.inner_diameter,
                                                  fl.density, fl.kinematic_viscosity)
            scale += (ctx.pressure_scale / c_u,) * (3 * n)
        return NonlinearForm(chain, row, states, scale, (), interior,
                             tuple((nd, v, v / be) for nd, v in vols.items()), blocks)

    def nonlinear_initial(self, form: NonlinearForm, pressure: Mapping[str, float], flow: float
                          ) -> tuple[float, ...]:
        """Every segment at the line's steady flow ``flow`` (the friction drop is uniform along it)."""
        n = len(form.ports) - 1
        return (flow,) * n + (0.0,) * (3 * n if self.unsteady_friction > 0 else 0)

    def linear(self, ctx: LinearContext) -> LinearPort:
        """The lumped segmented model with ``ctx.line_segments[name]`` segments (default 1)."""
        f = ctx.fluid
        n = int(ctx.line_segments.get(self.name, 1))
        return pipeline.lumped_line(self.length, self.inner_diameter, f.density,
                                    f.kinematic_viscosity, self.beta_e(self.oil_modulus(ctx)), n,
                                    unsteady=self.unsteady_friction)

    def lumped_response(self, s: np.ndarray, ctx: LinearContext) -> np.ndarray:
        """2x2 admittance of :meth:`linear` at each s, shape (n, 2, 2), without its dense solve.

        The same segmented line as a cascade of pi sections (:func:`linhydro.lines.lumped_line_abcd`):
        O(log n) per frequency where :meth:`linear`'s state space costs a (2n-1)-state solve -- a 12 m
        line at 200 Hz has 239 segments.  The unsteady-friction states are in each segment's series
        impedance (:func:`linhydro.lines.lumped_line_abcd`).
        """
        f = ctx.fluid
        n = int(ctx.line_segments.get(self.name, 1))
        t = pipeline.lumped_line_abcd(s, self.length, self.inner_diameter, f.density, f.kinematic_viscosity,
                                      self.beta_e(self.oil_modulus(ctx)), n, unsteady=self.unsteady_friction)
        return pipeline.abcd_to_admittance(t)

    def distributed_response(self, s: np.ndarray, ctx: LinearContext) -> np.ndarray:
        """Exact 2x2 admittance of the distributed line at each s, shape (n, 2, 2).

        Its series impedance per length is the steady one (Hagen-Poiseuille friction, plug-flow
        inertance) plus ``unsteady_friction`` = w times the frequency-dependent rest of the exact
        laminar line's (:func:`linhydro.lines.series_impedance_dissipative`, Bessel functions):
        ``Z = Z_0 + w (Z_exact - Z_0)``.  w = 1 is the exact dissipative line; w = 0, the default,
        the line the nonlinear model integrates with steady friction, so both models read one
        setting (the nonlinear model's Trikha terms are w times the same frequency-dependent rest,
        within a few per cent: ``tests/test_unsteady_friction.py``).
        """
        f = ctx.fluid
        w = self.unsteady_friction
        z = pipeline.series_impedance_dissipative(s, self.inner_diameter, f.density,
                                                  f.kinematic_viscosity)
        if w != 1.0:
            z0 = pipeline.series_impedance_unsteady(s, self.inner_diameter, f.density, f.kinematic_viscosity, 0.0)
            z = z0 + w * (z - z0)
        y = pipeline.shunt_admittance(s, self.inner_diameter, self.beta_e(self.oil_modulus(ctx)))
        return pipeline.abcd_to_admittance(pipeline.abcd(s, self.length, z, y))
