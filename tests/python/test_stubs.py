"""The .pyi stubs must not drift from the compiled module."""

import ast
import inspect
from pathlib import Path

import swarmsmc
from swarmsmc import _core

STUB = Path(swarmsmc.__file__).with_name("_core.pyi")
TREE = ast.parse(STUB.read_text())


def _classes() -> dict[str, tuple[set[str], list[str]]]:
    out = {}
    for node in TREE.body:
        if isinstance(node, ast.ClassDef):
            members = {
                n.name
                for n in node.body
                if isinstance(n, ast.FunctionDef) and not n.name.startswith("__")
            }
            bases = [b.id for b in node.bases if isinstance(b, ast.Name)]
            out[node.name] = (members, bases)
    return out


def _functions() -> dict[str, ast.FunctionDef]:
    return {n.name: n for n in TREE.body if isinstance(n, ast.FunctionDef)}


def test_every_public_core_name_is_stubbed():
    """A name exported by _core without a stub is drift."""
    stubbed = set(_classes()) | set(_functions()) | set(_constants())
    public = {n for n in dir(_core) if not n.startswith("_")}
    assert not public - stubbed, f"in _core but not in _core.pyi: {sorted(public - stubbed)}"


def _constants() -> dict[str, str]:
    """The stub's module-level `NAME: type` lines."""
    return {
        n.target.id: ast.unparse(n.annotation)
        for n in TREE.body
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name)
    }


def test_stubbed_constants_exist_with_their_type():
    for name, kind in _constants().items():
        assert type(getattr(_core, name)).__name__ == kind, name


def test_class_members_match_both_ways():
    """Every stubbed class member exists, and every public member is stubbed."""
    classes = _classes()
    for name, (members, bases) in classes.items():
        if name.startswith("_"):
            continue
        obj = getattr(_core, name)
        inherited = set().union(*(classes[b][0] for b in bases if b in classes))
        declared = members | inherited
        real = {m for m in dir(obj) if not m.startswith("_")}
        assert declared <= real, f"{name}: stubbed but missing: {sorted(declared - real)}"
        extra = real - declared - set(dir(Exception))
        assert not extra, f"{name}: public but not stubbed: {sorted(extra)}"


def test_function_signatures_match():
    """Parameter names of the stubbed functions equal the compiled signatures."""
    for name, node in _functions().items():
        real = inspect.signature(getattr(_core, name))
        stub = [a.arg for a in node.args.args]
        assert list(real.parameters) == stub, f"{name}: {list(real.parameters)} vs stub {stub}"
