"""linhydro: hydraulic crosstalk analysis and filter design for multi-loadframe labs.

The public API a notebook user calls directly (the CLI is a thin layer over it)::

    from linhydro import load_lab, Network
    lab = load_lab("seed_baseline")          # a built-in example or a TOML path
    net = Network(lab)                        # linear network at the operating point
    z = net.impedance("lf2", [20.0])          # input impedance at LF2 at 20 Hz [Pa s/m^3]

The names are imported when first used (PEP 562): ``import linhydro`` alone, and so
``linhydro --help``, loads neither the network (python-control, scipy.signal) nor the lab loader.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from linhydro.lazy import lazy_exports

if TYPE_CHECKING:
    from linhydro.errors import LabError
    from linhydro.lab import Lab, list_examples, load_lab
    from linhydro.network import Network

__all__ = ["Lab", "LabError", "Network", "list_examples", "load_lab"]
__version__ = "0.1.0"

#: the module each public name lives in
_HOME = {"Lab": "linhydro.lab", "LabError": "linhydro.errors", "Network": "linhydro.network",
         "list_examples": "linhydro.lab", "load_lab": "linhydro.lab"}


__getattr__, __dir__ = lazy_exports(__name__, _HOME, globals(), __all__)
