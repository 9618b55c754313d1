"""The hand-written _core.pyi names exactly what the compiled module exposes."""

from __future__ import annotations

import ast
from pathlib import Path

import snakebot
from snakebot import _core

STUB = Path(snakebot.__file__).with_name("_core.pyi")


def stub_tree() -> ast.Module:
    return ast.parse(STUB.read_text())


def public(names):
    return {n for n in names if not n.startswith("_")}


def test_stub_module_level_names_match():
    tree = stub_tree()
    stubbed = {node.name for node in tree.body if isinstance(node, ast.FunctionDef | ast.ClassDef)}
    assert stubbed == public(dir(_core)) - {"annotations"}


def test_stub_class_members_match():
    for node in stub_tree().body:
        if not isinstance(node, ast.ClassDef) or node.name in (
            "Solver",
            "RollingModel",
            "FrictionDirections",
            "DamageMode",
        ):
            continue
        stubbed = set()
        for item in node.body:
            if isinstance(item, ast.FunctionDef):
                stubbed.add(item.name)
            elif isinstance(item, ast.AnnAssign) and isinstance(item.target, ast.Name):
                stubbed.add(item.target.id)
        actual = public(dir(getattr(_core, node.name)))
        assert public(stubbed) == actual, node.name


def test_enum_values_match():
    assert set(_core.Solver.__members__) == {"STEP", "QUICKSTEP"}
    assert set(_core.RollingModel.__members__) == {"ROWS", "TORQUE", "NONE"}
    assert set(_core.DamageMode.__members__) == {"LIMP", "HELD", "LOCKED"}


def test_bound_functions_have_docstrings():
    for name in [
        "simulate",
        "simulate_batch",
        "ode_version",
        "ode_double_precision",
        "ode_error_self_test",
    ]:
        assert getattr(_core, name).__doc__
