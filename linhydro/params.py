"""Parameter declarations: every component parameter is declared once, with unit and meaning.

A component class lists its :class:`Param` objects in ``PARAMS``; :func:`parse_params` reads a lab
file's table against that declaration (units converted to SI, bounds checked, unknown keys
refused), and the documentation and the reports read the same declaration (Hopsan's
``addInputVariable`` pattern).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from linhydro.errors import LabError
from linhydro.units import to_si

__all__ = ["Param", "REQUIRED", "parse_params", "check_keys"]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


REQUIRED = _Required()


@dataclass(frozen=True)
class Param:
    """One declared parameter.

    Parameters
    ----------
    name : str
        Key in the lab file and attribute name on the component.
    unit : str
        SI unit of the value inside linhydro (``""`` for dimensionless).
    kind : str
        Display kind for :func:`linhydro.units.dual` (``"pressure"``, ``"flow"`` ...).
    description : str
        Meaning, with its source (seed equation or table) where there is one.
    default : object
        A user-facing value (``"0 m^3/s"``, ``0.6``) or :data:`REQUIRED`.
    minimum : float or None
        Lower bound in SI; ``None`` for none.
    inclusive : bool
        Whether ``minimum`` itself is allowed.
    maximum : float or None
        Upper bound in SI (inclusive); ``None`` for none.
    """

    name: str
    unit: str
    kind: str
    description: str
    default: object = REQUIRED
    minimum: float | None = 0.0
    inclusive: bool = False
    maximum: float | None = None

    def parse(self, raw: object, path: str) -> float:
        """Convert and bound-check one raw value from a lab file."""
        field = f"{path}.{self.name}"
        value = to_si(raw, self.unit, field)
        if self.minimum is not None:
            low_ok = value >= self.minimum if self.inclusive else value > self.minimum
            if not low_ok:
                rel = ">=" if self.inclusive else ">"
                raise LabError(
                    field,
                    f"{raw!r} is not allowed; {self.description.split(';')[0].lower()} must be "
                    f"{rel} {self.minimum:g} {self.unit}".rstrip() + ".",
                )
        if self.maximum is not None and value > self.maximum:
            raise LabError(field, f"{raw!r} is above the allowed maximum {self.maximum:g} {self.unit}.")
        return value


def check_keys(table: Mapping[str, object], allowed: Sequence[str], path: str) -> None:
    """Refuse keys that no declaration knows (catches typos such as ``lenght``)."""
    for key in table:
        if key not in allowed:
            raise LabError(
                f"{path}.{key}",
                f"unknown key {key!r}; expected one of: {', '.join(sorted(allowed))}.",
            )


def parse_params(
    params: Sequence[Param], table: Mapping[str, object], path: str, extra_keys: Sequence[str] = ()
) -> dict[str, float]:
    """Read ``table`` against the declarations ``params``.

    Parameters
    ----------
    params : sequence of Param
        The component's declarations.
    table : mapping
        The component's table from the lab file.
    path : str
        Dotted path of the table, for error messages.
    extra_keys : sequence of str
        Other keys the caller handles itself (node names, kind ...).

    Returns
    -------
    dict
        Parameter name to SI float.
    """
    check_keys(table, [p.name for p in params] + list(extra_keys), path)
    out: dict[str, float] = {}
    for p in params:
        if p.name in table:
            out[p.name] = p.parse(table[p.name], path)
        elif p.default is REQUIRED:
            raise LabError(f"{path}.{p.name}", f"missing; {p.description} ({p.unit or 'no unit'}) is required.")
        else:
            out[p.name] = p.parse(p.default, path)
    return out
