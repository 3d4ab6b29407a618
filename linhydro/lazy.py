"""Public names a package imports when first used (PEP 562), so that importing it stays cheap."""

from __future__ import annotations

from collections.abc import Callable, Mapping, MutableMapping, Sequence
from importlib import import_module
from typing import Any

__all__ = ["lazy_exports"]


def lazy_exports(package: str, home: Mapping[str, str], namespace: MutableMapping[str, Any],
                 public: Sequence[str]) -> tuple[Callable[[str], Any], Callable[[], list[str]]]:
    """A package's module-level ``__getattr__`` and ``__dir__`` for names imported on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__`` (for the error message).
    home : mapping of str to str
        Each public name -> the module it lives in.
    namespace : mutable mapping
        The package's ``globals()``: a name, once imported, is stored there, so later look-ups
        do not come back.
    public : sequence of str
        The package's ``__all__``.
    """

    def getattr_(name: str) -> Any:
        if name in home:
            value = getattr(import_module(home[name]), name)
            namespace[name] = value
            return value
        raise AttributeError(f"module {package!r} has no attribute {name!r}")

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(public))

    return getattr_, dir_
