"""_core.pyi matches the extension exactly, and the package ships py.typed."""

from __future__ import annotations

import ast
import inspect
from pathlib import Path

import skyroute
from skyroute import _core

PKG = Path(skyroute.__file__).resolve().parent


def _stub_names() -> tuple[set[str], dict[str, set[str]]]:
    tree = ast.parse((PKG / "_core.pyi").read_text())
    names: set[str] = set()
    members: dict[str, set[str]] = {}
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        if isinstance(node, ast.ClassDef):
            members[node.name] = {n.name for n in node.body if isinstance(n, ast.FunctionDef)}
    return names, members


def _runtime_names() -> set[str]:
    skip = {"__doc__", "__file__", "__loader__", "__name__", "__package__", "__spec__", "__all__"}
    return {n for n in dir(_core) if n not in skip and not n.startswith("__builtins")}


def test_every_stub_name_exists_and_back() -> None:
    names, _ = _stub_names()
    assert names == _runtime_names()


def test_class_members_match() -> None:
    _, members = _stub_names()
    for cls_name, stub_members in members.items():
        cls = getattr(_core, cls_name)
        runtime = {n for n in vars(cls) if not n.startswith("__")}
        # A constructor (`__init__` or `__new__` in the stub, `#[new]` in the binding) is
        # no member.
        assert {n for n in stub_members if not n.startswith("__")} == runtime, cls_name


def test_function_signatures_match() -> None:
    tree = ast.parse((PKG / "_core.pyi").read_text())
    for node in tree.body:
        if not isinstance(node, ast.FunctionDef):
            continue
        stub = [a.arg for a in node.args.args]
        sig = inspect.signature(getattr(_core, node.name))
        assert stub == list(sig.parameters), node.name


def test_py_typed_is_shipped() -> None:
    assert (PKG / "py.typed").is_file()
