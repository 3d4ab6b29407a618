"""Linear prediction of the pressure ripple a sine-tracking loadframe puts on the lab.

A loadframe tracking ``r = X sin(2 pi f t)`` moves with the amplitude its closed position loop
passes, ``X_t = |T(j 2 pi f)| X`` (``T``: command -> position of the linear network).  Its 4-way
valve draws ``A |v|`` from supply whichever way it moves, so the supply flow carries harmonics at
``2k f`` of amplitude ``4 A omega X_t / (pi (4k^2 - 1))`` (:meth:`linhydro.commands.Sine.flow_harmonics`).
Each harmonic reaches node n as ``|Z_n,lf(j 2 pi 2k f)|`` times its amplitude, Z being the
network's transfer from the loadframe's flow demand to the node's pressure.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any

from linhydro.commands import Sine
from linhydro.network import Network

__all__ = ["ripple_prediction"]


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
