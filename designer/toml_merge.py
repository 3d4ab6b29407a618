"""Write a changed lab document back into the user's own file text, keeping its comments and layout.

A design changes a few tables of a lab (an orifice added, a line's ``to`` moved to a tap, an
accumulator replaced); the rest of the file -- the user's comments, units, order and spacing --
should read as they wrote it.  :func:`merge_into` applies the new document onto the file parsed by
tomlkit (a style-preserving TOML library): keys whose value changed are replaced, keys gone are
removed, new ones appended; arrays of tables (``[[line]]``, ``[[accumulator]]`` ...) are matched by
their ``name`` (else ``signal``, else ``parameter``, else whole), so a kept table keeps its
comments; a new table takes the place of one the design removed (an accumulator replaced by a
larger one stays where the user had it), else is appended after the others.  The order of an
array of tables may therefore differ from the document's; a lab does not depend on it, except its
loadframes' order, which a design never changes.

One limit is tomlkit's: an array of tables interleaved with another in the file (an
``[[orifice]]`` between two ``[[accumulator]]`` tables, as ``seed_rc_filter`` has) is gathered in
one place when the file is parsed, its tables' comments with them.  Nothing is lost; it reads
differently.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

__all__ = ["merge_into"]

_KEYS = ("name", "signal", "parameter")


def _plain(x: Any) -> Any:
    unwrap = getattr(x, "unwrap", None)
    return unwrap() if unwrap is not None else x


def _identity(t: Mapping[str, Any]) -> Any:
    for k in _KEYS:
        if k in t:
            return (k, _plain(t[k]))
    return ("whole", repr(sorted(_plain(t).items())) if hasattr(t, "items") else repr(t))


def _merge_table(node: Any, new: Mapping[str, Any]) -> None:
    from tomlkit.items import AoT, InlineTable, Table

    for k in [k for k in node.keys() if k not in new]:
        del node[k]
    for k, v in new.items():
        if k not in node:
            node[k] = v
            continue
        cur = node[k]
        if isinstance(v, Mapping) and isinstance(cur, Table | InlineTable):
            if _plain(cur) != dict(v):
                _merge_table(cur, v)
        elif isinstance(cur, AoT) and isinstance(v, list) and all(isinstance(x, Mapping) for x in v):
            _merge_aot(cur, v)
        elif _plain(cur) != v:
            node[k] = v


def _merge_aot(aot: Any, new: list[Mapping[str, Any]]) -> None:
    """Edit an array of tables in place: each new table into the old one of its identity, else into an
    old one left over (it keeps that table's place and the comments around it), else appended; old
    tables left over after that are removed."""
    import tomlkit

    free = list(range(len(aot)))
    slot: list[int | None] = [None] * len(new)
    for i, v in enumerate(new):
        j = next((j for j in free if _identity(aot[j]) == _identity(v)), None)
        if j is not None:
            slot[i] = j
            free.remove(j)
    for i in range(len(new)):
        if slot[i] is None and free:
            slot[i] = free.pop(0)
    for i, j in enumerate(slot):
        if j is not None:
            _merge_table(aot[j], new[i])
    for j in sorted(free, reverse=True):
        del aot[j]
    for i, j in enumerate(slot):
        if j is None:
            t = tomlkit.table()
            for k, x in new[i].items():
                t[k] = x
            aot.append(t)


def merge_into(source_text: str, new_doc: Mapping[str, Any], header: str = "") -> str:
    """``source_text`` (a TOML file) changed to hold ``new_doc``, its comments and layout kept.

    Parameters
    ----------
    source_text : str
        The file the document was read from.
    new_doc : mapping
        The document it should hold now (plain dicts, lists and scalars).
    header : str
        A comment line to put first (``"# Written by ..."``), if the file does not start with it.

    Returns
    -------
    str
        The new file text; ``tomllib.loads`` of it equals ``new_doc``.
    """
    import tomlkit

    doc = tomlkit.parse(source_text)
    _merge_table(doc, new_doc)
    text = tomlkit.dumps(doc)
    if header and not text.startswith(header):
        text = header.rstrip("\n") + "\n" + text
    return text
