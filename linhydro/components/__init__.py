"""Component models, one physical kind per module (Hopsan's layout).

Each component declares its parameters once (``PARAMS``), names its ports (lab nodes), and offers
its linear form (:meth:`linear`, a :class:`linhydro.linear.LinearPort` at an operating point).  The
nonlinear simulator (``nonlinear``) reads the same objects and the same physics functions.
"""

from linhydro.components.accumulator import Accumulator
from linhydro.components.base import TANK, LinearContext
from linhydro.components.check_valve import CheckValve
from linhydro.components.fixed_pump import FixedPump
from linhydro.components.line import Line
from linhydro.components.loadframe import Loadframe
from linhydro.components.manifold import Manifold
from linhydro.components.orifice import Orifice
from linhydro.components.pump import Pump
from linhydro.components.relief import ReliefValve
from linhydro.components.volume import Volume

__all__ = ["Accumulator", "CheckValve", "FixedPump", "LinearContext", "Line", "Loadframe", "Manifold", "Orifice",
           "Pump", "ReliefValve", "TANK", "Volume"]
