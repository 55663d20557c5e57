"""A small declarative schema for scenario dictionaries.

Each field knows its type, its default and its checks, and reports a problem as
``key.path[index].field: what is wrong, got VALUE``. The schema is data; the validator
walks it. Unknown keys are errors.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ._core import ScenarioError

REQUIRED = object()


class Invalid(Exception):
    """A problem at a key path; the loader adds the file name."""

    def __init__(self, path: str, msg: str):
        super().__init__(f"{path}: {msg}")
        self.path = path
        self.msg = msg


def _show(v: Any) -> str:
    text = repr(v)
    return text if len(text) <= 80 else text[:77] + "..."


def _is_num(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


#: The largest integer a key takes (a float represents every integer up to it).
MAX_INTEGER = 2**53


@dataclass
class Num:
    """A finite number with optional bounds."""

    default: Any = REQUIRED
    gt: float | None = None
    ge: float | None = None
    le: float | None = None
    integer: bool = False
    doc: str = ""
    lt: float | None = None

    def check(self, v: Any, path: str) -> Any:
        orig = v
        if self.integer:
            if isinstance(v, np.integer):  # (np.arange's seeds are integers too)
                v = int(v)
            if not isinstance(v, int) or isinstance(v, bool):
                if not (isinstance(v, float) and v.is_integer()):
                    raise Invalid(path, f"must be an integer, got {_show(v)}")
                v = int(v)
            if abs(v) > MAX_INTEGER:
                raise Invalid(path, f"is too large, got {_show(orig)}")
        elif not _is_num(v):
            raise Invalid(path, f"must be a number, got {_show(v)}")
        else:
            try:
                v = float(v)
            except OverflowError:
                raise Invalid(path, f"is too large, got {_show(orig)}") from None
        if not math.isfinite(v):
            raise Invalid(path, f"must be finite, got {_show(orig)}")
        if self.gt is not None and not v > self.gt:
            raise Invalid(path, f"must be > {self.gt:g}, got {_show(orig)}")
        if self.ge is not None and not v >= self.ge:
            raise Invalid(path, f"must be >= {self.ge:g}, got {_show(orig)}")
        if self.le is not None and not v <= self.le:
            raise Invalid(path, f"must be <= {self.le:g}, got {_show(orig)}")
        if self.lt is not None and not v < self.lt:
            raise Invalid(path, f"must be < {self.lt:g}, got {_show(orig)}")
        return v


@dataclass
class Str:
    """A string, optionally one of `choices`."""

    default: Any = REQUIRED
    choices: tuple[str, ...] | None = None
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, str):
            raise Invalid(path, f"must be a string, got {_show(v)}")
        try:
            v.encode("utf-8")
        except UnicodeEncodeError as e:
            # A lone surrogate (from bytes that were not UTF-8) cannot be written to any
            # file, title or page later: refused here, where the user can fix it.
            bad = v[e.start]
            raise Invalid(
                path, f"has a character UTF-8 cannot hold (lone surrogate U+{ord(bad):04X})"
            ) from None
        if self.choices is not None and v not in self.choices:
            opts = " | ".join(repr(c) for c in self.choices)
            raise Invalid(path, f"must be one of {opts}, got {_show(v)}")
        return v


@dataclass
class Bool:
    """true or false."""

    default: Any = REQUIRED
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, bool):
            raise Invalid(path, f"must be true or false, got {_show(v)}")
        return v


def _short(x: float) -> str:
    """1e6, not 1e+06."""
    return f"{x:g}".replace("e+0", "e").replace("e+", "e")


@dataclass
class Point:
    """[x, y], finite, each within ±`limit` (`why` says why, in the error). A point in
    space (`space`) is [x, y, z] in a 3-D world (`dim` = 3)."""

    default: Any = REQUIRED
    doc: str = ""
    # Coordinates beyond ±1e12 ft would overflow when squared (and no field is
    # 190 million miles across).
    limit: float = 1e12
    why: str = ""
    space: bool = False
    dim: int = 2

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, list | tuple) or len(v) != self.dim:
            raise Invalid(path, self._wrong_length(v))
        out = []
        for k, c in enumerate(v):
            x = Num().check(c, f"{path}[{k}]")
            if not abs(x) <= self.limit:
                raise Invalid(
                    f"{path}[{k}]",
                    f"must be within ±{_short(self.limit)}{self.why}, got {_show(c)}",
                )
            out.append(x)
        return out

    def _wrong_length(self, v: Any) -> str:
        if self.dim == 3 and self.space:
            return f"world.dimension = 3 wants [x, y, z], got {_show(v)}"
        if self.dim == 3:
            return f"must be 3 numbers, got {_show(v)}"
        if self.space and isinstance(v, list | tuple) and len(v) == 3:
            return f"must be a pair [x, y], got {_show(v)} (world.dimension = 3 wants [x, y, z])"
        return f"must be a pair [x, y], got {_show(v)}"


@dataclass
class Points:
    """[[x, y], ...] with at least `min_len` rows ([[x, y, z], ...] for `dim` = 3)."""

    default: Any = REQUIRED
    min_len: int = 1
    doc: str = ""
    max_len: int | None = None
    space: bool = False
    dim: int = 2

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, list | tuple):
            what = "[x, y, z] points" if self.dim == 3 else "[x, y] pairs"
            raise Invalid(path, f"must be a list of {what}, got {_show(v)}")
        if len(v) < self.min_len:
            raise Invalid(path, f"needs at least {self.min_len} points, got {len(v)}")
        if self.max_len is not None and len(v) > self.max_len:
            raise Invalid(path, f"has at most {self.max_len} points, got {len(v)}")
        row = Point(space=self.space, dim=self.dim)
        return [row.check(p, f"{path}[{i}]") for i, p in enumerate(v)]


#: The default of a key that is left out of the resolved dict when it is not given.
ABSENT = object()


@dataclass
class IntChoice:
    """One of some integers."""

    default: Any = REQUIRED
    choices: tuple[int, ...] = ()
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        # `==` against each choice takes an integral float (3.0) and never converts an
        # int to float, which overflows for one too large (10**400).
        if _is_num(v) and v in self.choices:
            return int(v)
        opts = " or ".join(str(c) for c in self.choices)
        raise Invalid(path, f"must be {opts}, got {_show(v)}")


@dataclass
class Only3D:
    """A key of 3-D worlds (`spec` there): in a 2-D world it is an error, and it is not
    in the resolved dict."""

    spec: Any
    default: Any = ABSENT

    @property
    def doc(self) -> str:
        return self.spec.doc

    def check(self, v: Any, path: str) -> Any:
        raise Invalid(path, "only with world.dimension = 3")


#: What a feature that 3-D worlds do not have yet says.
NOT_IN_3D = "not available with world.dimension = 3 (yet); see docs/3d.md"


@dataclass
class Refused3D:
    """An array of tables that 3-D worlds do not have yet: absent or empty only."""

    default: Any = field(default_factory=list)
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if isinstance(v, list | tuple) and not v:
            return []
        raise Invalid(path, NOT_IN_3D)


@dataclass
class Matrix:
    """A square matrix of finite numbers."""

    default: Any = REQUIRED
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, list | tuple) or not v:
            raise Invalid(path, f"must be a non-empty list of rows, got {_show(v)}")
        n = len(v)
        rows = []
        for i, row in enumerate(v):
            if not isinstance(row, list | tuple) or len(row) != n:
                raise Invalid(
                    f"{path}[{i}]",
                    f"must be a row of {n} numbers (square matrix), got {_show(row)}",
                )
            rows.append([Num().check(c, f"{path}[{i}][{j}]") for j, c in enumerate(row)])
        return rows


#: What a file writes for a key whose None has a meaning (TOML has no null).
DEFAULT_WORD = "default"


@dataclass
class Nullable:
    """A number, or ``"default"``: the key's default, None (an unlimited range, every
    step, the near-miss distance), which the API writes as None. In a table it reads as
    None; in an event (`keep`) it stays the word, as None there means "not given"."""

    number: Num
    keep: bool = False
    default: Any = None
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if isinstance(v, str):
            if v != DEFAULT_WORD:
                raise Invalid(path, f'must be a number or "{DEFAULT_WORD}", got {_show(v)}')
            return v if self.keep else None
        return self.number.check(v, path)


@dataclass
class OneOf:
    """A number, or one of some strings."""

    default: Any = REQUIRED
    choices: tuple[str, ...] = ()
    number: Num = field(default_factory=Num)
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if isinstance(v, str):
            return Str(choices=self.choices).check(v, path)
        if _is_num(v):
            return self.number.check(v, path)
        opts = " | ".join(repr(c) for c in self.choices)
        raise Invalid(path, f"must be {opts} or a number, got {_show(v)}")


@dataclass
class Table:
    """A TOML table with known keys."""

    fields: dict[str, Any]
    default: Any = None  # a missing table is filled with its fields' defaults
    optional: bool = False  # a missing optional table stays None
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, Mapping):
            raise Invalid(path, f"must be a table, got {_show(v)}")
        return validate_fields(self.fields, v, path)


@dataclass
class Tagged:
    """A table whose keys depend on its contents (`fields(item, path)`), e.g. on its
    `kind`."""

    fields: Callable[[Mapping, str], dict[str, Any]]
    default: Any = REQUIRED
    doc: str = ""

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, Mapping):
            raise Invalid(path, f"must be a table, got {_show(v)}")
        return validate_fields(self.fields(v, path), v, path)


@dataclass
class TableList:
    """An array of tables; `fields` may depend on a discriminating key."""

    fields: Callable[[Mapping, str], dict[str, Any]]
    doc: str = ""
    default: Any = field(default_factory=list)

    def check(self, v: Any, path: str) -> Any:
        if not isinstance(v, list | tuple):
            raise Invalid(path, f"must be an array of tables, got {_show(v)}")
        out = []
        for i, item in enumerate(v):
            p = f"{path}[{i}]"
            if not isinstance(item, Mapping):
                raise Invalid(p, f"must be a table, got {_show(item)}")
            out.append(validate_fields(self.fields(item, p), item, p))
        return out


def _suggest(key: str, known: list[str]) -> str:
    import difflib

    m = difflib.get_close_matches(key, known, n=1)
    return f" (did you mean {m[0]!r}?)" if m else ""


def validate_fields(fields: dict[str, Any], data: Mapping, path: str) -> dict[str, Any]:
    """Checks `data` against `fields`; fills defaults; rejects unknown keys."""
    out: dict[str, Any] = {}
    prefix = f"{path}." if path else ""
    for k in data:
        if k not in fields:
            known = sorted(fields)
            raise Invalid(
                f"{prefix}{k}",
                f"unknown key{_suggest(str(k), known)}; expected one of {', '.join(known)}",
            )
    for k, spec in fields.items():
        p = f"{prefix}{k}"
        if k in data and data[k] is not None:
            out[k] = spec.check(data[k], p)
        elif isinstance(spec, Table) and not spec.optional:
            out[k] = validate_fields(spec.fields, {}, p)
        elif spec.default is REQUIRED:
            raise Invalid(p, "is required")
        elif spec.default is ABSENT:
            continue
        else:
            d = spec.default
            out[k] = list(d) if isinstance(d, list) else d
    return out


def raise_in(file: str, e: Invalid) -> ScenarioError:
    """The user-facing error: ``FILE: key.path: problem``."""
    return ScenarioError(f"{file}: {e}")
