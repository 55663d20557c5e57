"""Override values in the type the schema gives them.

``--set controller.boundary_layer=1,5`` parses to the ints 1 and 5, while the scenario
uses (and the API is usually given) the floats 1.0 and 5.0. :func:`normalize` turns a
value for a dotted key into the type the schema validates it to (a number key's int
into a float, an integer key's integral float into an int, the coordinates of points
into floats), so that a sweep's table holds the same values whichever way they came in.
A key or value the schema does not know is returned unchanged: validation reports it.
"""

from __future__ import annotations

import re
from typing import Any

from ._schema import Matrix, Num, OneOf, Point, Points, Table, TableList

_PART = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)(?:\[(\d+)\])?")


def _item_fields(name: str) -> dict[str, Any]:
    """Every field an item of the array of tables `name` may have, whatever its kind."""
    from . import scenario

    if name == "obstacle":
        out: dict[str, Any] = dict(scenario._COMMON_OBSTACLE)
        for fields in scenario._OBSTACLE_KINDS.values():
            out.update(fields)
        return out
    spec = scenario.SCHEMA.get(name)
    return spec.fields({}, name) if isinstance(spec, TableList) else {}


def spec_of(key: str) -> Any:
    """The schema entry for a dotted override key, or None."""
    from .scenario import SCHEMA

    fields: dict[str, Any] = SCHEMA
    spec: Any = None
    for part in key.split("."):
        m = _PART.fullmatch(part)
        if m is None or m.group(1) not in fields:
            return None
        spec = fields[m.group(1)]
        if isinstance(spec, TableList) and m.group(2) is not None:
            fields, spec = _item_fields(m.group(1)), None
        elif isinstance(spec, Table):
            fields = spec.fields
        else:
            fields = {}
    return spec


def _num(spec: Num | None, v: Any) -> Any:
    if isinstance(v, bool) or not isinstance(v, int | float):
        return v
    if spec is not None and spec.integer:
        return int(v) if isinstance(v, float) and v.is_integer() else v
    return float(v) if isinstance(v, int) and abs(v) <= 2**53 else v


def normalize(key: str, value: Any) -> Any:
    """`value` as the schema types it for `key` (see the module docstring)."""
    spec = spec_of(key)
    if isinstance(spec, Num):
        return _num(spec, value)
    if isinstance(spec, OneOf):
        return _num(spec.number, value)
    if isinstance(spec, Point) and isinstance(value, list | tuple):
        return [_num(None, c) for c in value]
    if isinstance(spec, Points | Matrix) and isinstance(value, list | tuple):
        return [
            [_num(None, c) for c in row] if isinstance(row, list | tuple) else row for row in value
        ]
    return value


__all__ = ["normalize", "spec_of"]
