"""Parts catalogue: accumulator sizes and orifice diameters with their installed costs.

The built-in catalogue (``designer/data/catalogue.toml``) starts from the seed's prices; a user's
own TOML file of the same form replaces it.  Costs of a design are the catalogue prices of the
accumulators and orifices it has that the reference lab (its baseline) does not.
"""

from __future__ import annotations

import tomllib
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

from linhydro.errors import LabError
from linhydro.lab import Lab
from linhydro.units import to_si

__all__ = ["Part", "Catalogue", "load_catalogue", "design_cost"]


@dataclass(frozen=True)
class Part:
    """One catalogue entry: an accumulator (size = total volume [m^3]) or an orifice (diameter [m])."""

    kind: str
    size: float
    cost: float
    source: str


@dataclass(frozen=True)
class Catalogue:
    """Accumulators and orifices on offer."""

    accumulators: tuple[Part, ...]
    orifices: tuple[Part, ...]
    path: str

    def price(self, kind: str, size: float, rel_tol: float = 1e-3) -> float:
        """Cost of the part of ``kind`` whose size matches ``size`` (within ``rel_tol``)."""
        parts = self.accumulators if kind == "accumulator" else self.orifices
        for p in parts:
            if abs(p.size - size) <= rel_tol * p.size:
                return p.cost
        unit = "L" if kind == "accumulator" else "mm"
        val = size * 1e3
        raise LabError(f"catalogue {self.path}", f"has no {kind} of {val:.4g} {unit}; it offers "
                       + ", ".join(f"{p.size * 1e3:.4g} {unit}" for p in parts) + ".")


def _parts(doc: dict, key: str, size_key: str, unit: str, path: str) -> tuple[Part, ...]:
    rows = doc.get(key, [])
    if not isinstance(rows, list) or not rows:
        raise LabError(f"{path}: {key}", f"expected one or more [[{key}]] tables with {size_key} and cost.")
    out = []
    for i, r in enumerate(rows):
        field = f"{path}: {key}[{i}]"
        if not isinstance(r, dict):
            raise LabError(field, "expected a table.")
        size = to_si(r.get(size_key), unit, f"{field}.{size_key}")
        cost = r.get("cost")
        if isinstance(cost, bool) or not isinstance(cost, (int, float)) or cost < 0:
            raise LabError(f"{field}.cost", f"got {cost!r}; expected a non-negative number of dollars.")
        if size <= 0:
            raise LabError(f"{field}.{size_key}", "must be positive.")
        out.append(Part(key, size, float(cost), str(r.get("source", ""))))
    return tuple(sorted(out, key=lambda p: p.size))


def load_catalogue(path: str | Path | None = None) -> Catalogue:
    """The built-in catalogue, or the user's TOML file at ``path``."""
    if path is None:
        p = Path(str(resources.files("designer") / "data" / "catalogue.toml"))
    else:
        p = Path(path)
        if not p.is_file():
            raise LabError("--catalog", f"the catalogue file {str(p)!r} does not exist.")
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise LabError(str(p), f"is not valid TOML: {exc}.") from None
    return Catalogue(_parts(doc, "accumulator", "volume", "m^3", str(p)),
                     _parts(doc, "orifice", "diameter", "m", str(p)), str(p))


def _signature(lab: Lab) -> list[tuple[str, str, float]]:
    parts = [("accumulator", a.name, a.volume) for a in lab.accumulators if a.side == "pressure"]
    return parts + [("orifice", o.name, o.diameter) for o in lab.orifices]


def design_cost(design: Lab, baseline: Lab, catalogue: Catalogue) -> dict[str, object]:
    """Cost of the parts ``design`` installs: every accumulator and orifice that is not the
    baseline's own part (same name and size), at catalogue price.

    This is the seed's rule (Table 3.2): a close-coupled design that replaces the baseline's
    0.25 gal accumulators pays for its new ones in full.  Returns the total [$] and the parts.
    """
    kept = {(k, n, round(s, 12)) for k, n, s in _signature(baseline)}
    added = [(k, n, s) for k, n, s in _signature(design) if (k, n, round(s, 12)) not in kept]
    items = [{"kind": k, "name": n, "size": s, "cost": catalogue.price(k, s)} for k, n, s in added]
    return {"total": float(sum(i["cost"] for i in items)), "parts": items}


def sizes(parts: Iterable[Part]) -> list[float]:
    """The sizes on offer."""
    return [p.size for p in parts]
