"""Exception classes of aerostate.

Every exception subclasses a builtin so that callers that only know Python's
standard exceptions can still catch them (as python-control does with
``ControlDimension(ValueError)``).
"""

from __future__ import annotations

__all__ = [
    "AerostateError",
    "Interrupted",
    "InvalidParameterError",
    "WingFileError",
    "ConvergenceError",
    "SolverError",
]


class AerostateError(Exception):
    """Base class of all aerostate exceptions."""


class InvalidParameterError(AerostateError, ValueError):
    """A physical or numerical input is outside its allowed range.

    The message names the field, the value received and what is allowed.
    """

    def __init__(self, field: str, value: object, allowed: str, where: str = "") -> None:
        self.field = field
        self.value = value
        self.allowed = allowed
        self.where = where
        prefix = f"{where}: " if where else ""
        super().__init__(f"{prefix}{field} = {_show(value)} is not allowed; {allowed}")

    def __reduce__(self):
        # picklable with its fields, so that an error raised in a worker process reaches the parent intact
        try:
            import pickle

            pickle.dumps(self.value)
            value = self.value
        except Exception:  # noqa: BLE001 - any unpicklable value travels as its text
            value = _show(self.value)
        return (type(self), (self.field, value, self.allowed, self.where))


def _show(value: object) -> str:
    """A short text of a value for a message (long arrays and strings are cut)."""
    text = repr(value)
    return text if len(text) <= 120 else text[:100] + " ... " + text[-12:]


class Interrupted(KeyboardInterrupt):
    """A long computation was interrupted (Ctrl-C); what finished was saved.

    Attributes
    ----------
    saved, total : int
        Finished units of work kept (e.g. study groups) and how many there were.
    what : str
        What the units are ("groups", "cases", "airspeeds").
    folder : str, optional
        Where they were saved, when the user did not name the folder (a kept temporary one).
    """

    def __init__(self, saved: int, total: int, what: str = "groups", folder: str | None = None) -> None:
        self.saved, self.total, self.what, self.folder = saved, total, what, folder
        where = f" in {folder}; rerun with --out {folder} to resume" if folder else "; rerun to resume"
        super().__init__(f"interrupted: {saved} of {total} {what} saved{where}")

    def __reduce__(self):
        return (type(self), (self.saved, self.total, self.what, self.folder))


class WingFileError(AerostateError, ValueError):
    """A wing description file (TOML) is malformed or has unknown keys."""


class ConvergenceError(AerostateError, RuntimeError):
    """An iterative method did not converge where convergence was required."""


class SolverError(AerostateError, RuntimeError):
    """A numerical solver failed (as opposed to reporting infeasibility)."""
