"""The one exception type users see: a sentence naming the field, the value and what is expected."""

from __future__ import annotations

__all__ = ["LabError"]


class LabError(ValueError):
    """Bad input in a lab description, a command line or a data file.

    The message is a complete sentence for the user; the CLI prints it and exits non-zero.

    Parameters
    ----------
    field : str
        Dotted path of the offending field, e.g. ``"line.hardline1.length"``.
    message : str
        What is wrong and what is expected.
    """

    def __init__(self, field: str, message: str) -> None:
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}" if field else message)

    def __reduce__(self) -> tuple:
        # rebuilt from (field, message), so that it crosses a process pool's pickling intact (the
        # default rebuilds from the one formatted argument, which this constructor refuses)
        return (self.__class__, (self.field, self.message))
