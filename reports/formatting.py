"""Numbers and figures for people: SI beside US units, readable unit strings, embedded PNGs."""

from __future__ import annotations

import base64
import io
import math
import struct

import matplotlib

matplotlib.use("Agg")
from matplotlib.figure import Figure as MplFigure  # noqa: E402

from linhydro.units import DISPLAY, from_si, si_unit_of  # noqa: E402

__all__ = ["si_us", "si_and_us", "pretty_unit", "num", "fmt", "png_data_uri", "figure_data_uri", "PSI", "GPM",
           "DASH"]

PSI = 6894.757293168361          # Pa per psi
GPM = 6.309019640e-5             # m^3/s per US gpm
DASH = "\u2014"                  # shown where a value does not apply

_SUPERSCRIPTS = {"^2": "\u00b2", "^3": "\u00b3", "^4": "\u2074"}


def pretty_unit(unit: str) -> str:
    """``"m^3/(s*Pa)"`` -> ``"m³/(s·Pa)"``."""
    out = unit
    for k, v in _SUPERSCRIPTS.items():
        out = out.replace(k, v)
    return out.replace("*", "\u00b7")


def num(value: float, digits: int = 4) -> str:
    """``value`` to ``digits`` significant digits, written out in full from 10^digits to 10^6.

    ``2706.4`` at 3 digits is ``"2706"``, not ``"2.71e+03"``: a lab reads pressures in whole psi.
    """
    if value != 0 and math.isfinite(value) and digits <= math.floor(math.log10(abs(value))) < 6:
        return f"{value:.0f}"
    return f"{value:.{digits}g}"


def fmt(value: float | None, digits: int = 4) -> str:
    """A number to ``digits`` significant digits (:func:`num`); a dash for None or non-finite."""
    if value is None or not math.isfinite(value):
        return DASH
    return num(value, digits)


def si_us(value: float, kind: str, unit: str = "", digits: int = 4) -> tuple[str, str]:
    """(SI text, US text) of an SI value, by the display units of :data:`linhydro.units.DISPLAY`.

    Parameters
    ----------
    value : float
        SI magnitude.
    kind : str
        A key of ``DISPLAY``; ``"dimensionless"`` shows ``value`` with ``unit`` and no US value.
    unit : str
        The SI unit of a ``"dimensionless"``-kind value that still has one (a gain in 1/m).
    digits : int
        Significant digits.

    Returns
    -------
    tuple of str
        The US text is a dash where the US display unit is the SI one (Hz, s) or there is none.
    """
    if not math.isfinite(value):
        return ("rigid" if value > 0 else DASH), DASH
    if kind == "dimensionless" or kind not in DISPLAY:
        return f"{num(value, digits)} {pretty_unit(unit)}".strip(), DASH
    a, b = DISPLAY[kind]
    si = f"{num(from_si(value, si_unit_of(kind), a), digits)} {pretty_unit(a)}"
    if b == a:
        return si, DASH
    return si, f"{num(from_si(value, si_unit_of(kind), b), digits)} {pretty_unit(b)}"


def si_and_us(value: float | None, kind: str, digits: int = 4) -> str:
    """``"20.68 MPa (3000 psi)"``; a dash for None (as :func:`linhydro.units.dual`, with pretty units)."""
    if value is None or not math.isfinite(value):
        return DASH
    si, us = si_us(value, kind, digits=digits)
    return si if us == DASH else f"{si} ({us})"


def _strip_png_text(png: bytes) -> bytes:
    """The PNG without its text chunks (tEXt, zTXt, iTXt: software name and its web address)."""
    sig, pos, out = png[:8], 8, [png[:8]]
    if sig != b"\x89PNG\r\n\x1a\n":
        raise ValueError("not a PNG")
    while pos < len(png):
        (length,) = struct.unpack(">I", png[pos:pos + 4])
        ctype = png[pos + 4:pos + 8]
        end = pos + 12 + length
        if ctype not in (b"tEXt", b"zTXt", b"iTXt"):
            out.append(png[pos:end])
        pos = end
    return b"".join(out)


def png_data_uri(png: bytes) -> str:
    """A ``data:image/png;base64,...`` URI of PNG bytes, text chunks removed."""
    return "data:image/png;base64," + base64.b64encode(_strip_png_text(png)).decode("ascii")


def figure_data_uri(fig: MplFigure, dpi: int = 110) -> str:
    """Render a Matplotlib figure to PNG and return it as a ``data:`` URI."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, metadata={"Software": None})
    return png_data_uri(buf.getvalue())
