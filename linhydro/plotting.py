"""Bode plots of named network paths, with filter cutoffs marked."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from linhydro.network import Network  # noqa: E402

__all__ = ["bode_figure"]


def bode_figure(net: Network, src: str, dst: str, out: Path, cutoffs: list[tuple[str, float]],
                f_min: float, f_max: float, compare_lumped: bool = True) -> None:
    """Draw |H| (dB) and phase (deg) from ``src`` to ``dst`` and save to ``out`` (png or svg).

    Parameters
    ----------
    net : Network
        Network (its line model is drawn solid; the lumped model dashed if asked).
    src, dst : str
        Signal names (``lf1.command``, ``lf2.pressure`` ...).
    out : Path
        Output file; the suffix chooses the format.
    cutoffs : list of (label, Hz)
        Vertical markers.
    f_min, f_max : float
        Frequency range [Hz].
    compare_lumped : bool
        Overlay the lumped-line model.
    """
    f = np.logspace(math.log10(f_min), math.log10(f_max), 800)
    h = net.response(f, [src], [dst])[0, 0]
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    ax1.semilogx(f, 20 * np.log10(np.abs(h)), label=f"{net.model} lines")
    ax2.semilogx(f, np.degrees(np.unwrap(np.angle(h))))
    if compare_lumped and net.model == "distributed":
        lumped = Network(net.lab, "lumped", net.seed_capacitance, net.segments)
        hl = lumped.response(f, [src], [dst])[0, 0]
        ax1.semilogx(f, 20 * np.log10(np.abs(hl)), "--", label="lumped lines")
        ax2.semilogx(f, np.degrees(np.unwrap(np.angle(hl))), "--")
    for label, fc in cutoffs:
        for ax in (ax1, ax2):
            ax.axvline(fc, color="k", lw=0.8, ls=":")
        ax1.annotate(f"{label}\n{fc:.3g} Hz", (fc, ax1.get_ylim()[1]), fontsize=7, va="top")
    ax1.set_ylabel("magnitude [dB, SI]")
    ax2.set_ylabel("phase [deg]")
    ax2.set_xlabel("frequency [Hz]")
    ax1.set_title(f"{net.lab.name}: {src} -> {dst}")
    ax1.grid(True, which="both", alpha=0.3)
    ax2.grid(True, which="both", alpha=0.3)
    ax1.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
