"""Linear prediction of the pressure ripple a sine-tracking loadframe puts on the lab.

A loadframe tracking ``r = X sin(2 pi f t)`` moves with the amplitude its closed position loop
passes, ``X_t = |T(j 2 pi f)| X`` (``T``: command -> position of the linear network).  Its 4-way
valve draws ``A |v|`` from supply whichever way it moves, so the supply flow carries harmonics at
``2k f`` of amplitude ``4 A omega X_t / (pi (4k^2 - 1))`` (:meth:`linhydro.commands.Sine.flow_harmonics`).
Each harmonic reaches node n as ``|Z_n,lf(j 2 pi 2k f)|`` times its amplitude, Z being the
network's transfer from the loadframe's flow demand to the node's pressure.

A pump with a declared flow ripple (``[hpu] flow_ripple``, :mod:`linhydro.components.pump_ripple`)
injects ``a q_0`` at its frequency into its node, q_0 its delivery at the operating point; it
reaches node n as ``|Z_n,pump(j 2 pi f)| a q_0`` (:func:`pump_ripple_prediction`).
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from linhydro.commands import Sine
from linhydro.network import Network

__all__ = ["ripple_prediction", "pump_ripple_prediction", "pump_delivery"]


def pump_delivery(net: Network) -> float:
    """The pump's delivery at the operating point [m^3/s]: what its ripple multiplies.

    The PID pump's flow out through its branches plus its case leakage (the kernel's ``q``); a
    fixed pump's geometric delivery ``Q_d``.
    """
    pump = net.lab.pump
    if getattr(pump, "displacement_flow", 0.0):
        return float(pump.displacement_flow)
    node = pump.ports[0]
    out = 0.0
    for b in net.lab.tree_branches:
        q = net.op.flow.get(b.name, 0.0)
        out += q if b.ports[0] == node else -q if b.ports[1] == node else 0.0
    return out + pump.leak_conductance * net.op.pressure[node]


def pump_ripple_prediction(net: Network) -> list[dict[str, Any]]:
    """Predicted pressure amplitude [Pa] at every node from the pump's declared flow ripple."""
    pump = net.lab.pump
    if not pump.flow_ripple:
        return []
    f = pump.ripple_frequency
    q = pump.flow_ripple * pump_delivery(net)
    z = net.response([f], [f"{pump.ports[0]}.flow"], [f"{n}.pressure" for n in net.nodes])[:, 0, 0]
    out = {"source": pump.name, "frequency_hz": f, "flow_amplitude": q,
           "pressure_amplitude": {n: float(abs(zz) * q) for n, zz in zip(net.nodes, z, strict=True)}}
    if f > net.lab.analysis.max_frequency:
        out["note"] = (f"the lines are modelled up to analysis.max_frequency = {net.lab.analysis.max_frequency:g} Hz, "
                       f"below the ripple's {f:g} Hz: raise it for this prediction (the nonlinear checker "
                       "segments its lines for the ripple)")
    return [out]


def ripple_prediction(net: Network, harmonics: int = 3) -> list[dict[str, Any]]:
    """Predicted ripple amplitude [Pa] at every node, per sine loadframe and harmonic."""
    out = []
    for lf in net.lab.loadframes:
        if not isinstance(lf.command, Sine):
            continue
        f = lf.command.frequency
        ratio = abs(net.response([f], [f"{lf.name}.command"], [f"{lf.name}.position"])[0, 0, 0])
        tracked = replace(lf.command, amplitude=lf.command.amplitude * ratio)
        for fh, qh in tracked.flow_harmonics(lf.piston_area, harmonics):
            z = net.response([fh], [f"{lf.name}.demand"], [f"{n}.pressure" for n in net.nodes])[:, 0, 0]
            out.append({"source": lf.name, "tracking_ratio": ratio, "frequency_hz": fh, "flow_amplitude": qh,
                        "pressure_amplitude": {n: float(abs(zz) * qh) for n, zz in zip(net.nodes, z, strict=True)}})
    return out
