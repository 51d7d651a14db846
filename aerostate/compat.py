"""One release of backward compatibility for renamed names and changed result shapes.

What enters: an old spelling a user's code still uses (a keyword, a ``["key"]`` lookup on a
result that used to be a dict, tuple unpacking of a result that used to be a tuple, an
integer status). What leaves: the same value as before, with a ``DeprecationWarning`` that
names the new spelling. Everything here is removed one release after it was added.
"""

from __future__ import annotations

import functools
import numbers
import warnings
from dataclasses import fields
from typing import Any, Callable, Iterator, TypeVar

__all__ = ["LegacyMapping", "LegacyTuple", "Status", "renamed_parameter", "warn_deprecated"]

F = TypeVar("F", bound=Callable[..., Any])


def warn_deprecated(old: str, new: str, stacklevel: int = 3) -> None:
    """Emit the one ``DeprecationWarning`` of the package: ``old`` is deprecated, use ``new``."""
    warnings.warn(f"{old} is deprecated and will be removed in the next release; use {new}",
                  DeprecationWarning, stacklevel=stacklevel)


def renamed_parameter(old: str, new: str, name: str | None = None) -> Callable[[F], F]:
    """Decorator: the keyword ``old`` of a function is now ``new``; ``old=`` still works, with a warning.

    ``name``: how users call the function (e.g. ``"aerostate.simulate"``), default its own name.
    Passing both spellings is a ``TypeError``, like any argument given twice.
    """
    def decorate(func: F) -> F:
        called = name or func.__name__

        @functools.wraps(func)
        def wrapper(*args: Any, **kwargs: Any) -> Any:
            if old in kwargs:
                if new in kwargs:
                    raise TypeError(f"{called}() got {new!r} and its old spelling {old!r}; pass {new!r} only")
                warn_deprecated(f"{called}({old}=...)", f"{called}({new}=...)")
                kwargs[new] = kwargs.pop(old)
            return func(*args, **kwargs)

        return wrapper  # type: ignore[return-value]

    return decorate


class LegacyMapping:
    """Mixin for a frozen dataclass that replaced a string-keyed dict: ``obj["field"]`` still works, warned."""

    def __getitem__(self, key: str) -> Any:
        if not isinstance(key, str) or key not in self.keys():
            raise KeyError(key)
        warn_deprecated(f"{type(self).__name__}[{key!r}]", f"the attribute .{key}")
        return getattr(self, key)

    def keys(self) -> tuple[str, ...]:
        """The field names (the keys of the dict this replaced)."""
        return tuple(f.name for f in fields(self))

    def __contains__(self, key: object) -> bool:
        return key in self.keys()


class LegacyTuple:
    """Mixin for a frozen dataclass that replaced a returned tuple: unpacking still works, warned.

    Subclasses set ``_legacy_fields``: the attribute names in the order of the old tuple.
    """

    _legacy_fields: tuple[str, ...] = ()

    def __iter__(self) -> Iterator[Any]:
        names = ", ".join(self._legacy_fields)
        warn_deprecated(f"unpacking {type(self).__name__} as a tuple ({names})", "its attributes")
        return iter(tuple(getattr(self, k) for k in self._legacy_fields))


class Status(str):
    """A status word (snake_case ``str``) that still compares equal to the integer code it replaced.

    ``Status("ok", 0) == "ok"`` and, for one release, ``== 0`` with a ``DeprecationWarning``.
    """

    code: int

    def __new__(cls, word: str, code: int) -> "Status":
        obj = super().__new__(cls, word)
        obj.code = int(code)
        return obj

    def __getnewargs__(self) -> tuple[str, int]:
        return str(self), self.code

    def __eq__(self, other: object) -> bool:
        if isinstance(other, numbers.Integral) and not isinstance(other, bool):   # numpy integers too
            warn_deprecated(f"comparing the status {str(self)!r} with the integer {other}",
                            f"the status word (e.g. status == {str(self)!r}) or .success")
            return self.code == other
        return str.__eq__(self, other)

    def __ne__(self, other: object) -> bool:
        return not self.__eq__(other)

    __hash__ = str.__hash__

    def __repr__(self) -> str:
        return str.__repr__(self)
