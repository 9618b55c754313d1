"""The house keeps its layers: the import-linter contracts of pyproject.toml hold (the
evolution loop without the store among them), the layers contract is the floors of
docs/architecture.md and its imports table the code's, and no module imports itself through
others (no import cycle, lazy imports included, but for the imports the contract
declares in ``ignore_imports``: the package root's re-export of ``snakebot.measure``
on first use)."""

from __future__ import annotations

import re
import subprocess
import sys
import tomllib
from pathlib import Path

import grimp

REPO = Path(__file__).resolve().parents[1]


def test_layers_contract_is_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    done = subprocess.run(
        [str(lint), "--config", str(REPO / "pyproject.toml"), "--no-cache"],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout[-2000:]


def _declared_exceptions() -> set[tuple[str, str]]:
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    contracts = config["tool"]["importlinter"]["contracts"]
    edges = [e for c in contracts for e in c.get("ignore_imports", [])]
    return {tuple(part.strip() for part in e.split("->")) for e in edges}  # type: ignore[misc]


def test_no_import_cycles():
    graph = grimp.build_graph("snakebot", "snakegp")
    for importer, imported in _declared_exceptions():
        graph.remove_import(importer=importer, imported=imported)
    state: dict[str, int] = {}  # 1: on the path, 2: done
    path: list[str] = []

    def visit(module: str) -> list[str] | None:
        state[module] = 1
        path.append(module)
        for imported in sorted(graph.find_modules_directly_imported_by(module)):
            if not imported.startswith(("snakebot", "snakegp")):
                continue
            if state.get(imported) == 1:
                return path[path.index(imported) :] + [imported]
            if imported not in state and (cycle := visit(imported)):
                return cycle
        state[module] = 2
        path.pop()
        return None

    for module in sorted(graph.modules):
        if module not in state and (cycle := visit(module)):
            raise AssertionError("import cycle: " + " -> ".join(cycle))


def test_the_evolution_loop_runs_without_the_store():
    """A run can be made in memory: the contract forbids it, and no chain of imports,
    lazy ones included, leads from the loop to the store."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    forbidden = [
        (c["source_modules"], c["forbidden_modules"])
        for c in config["tool"]["importlinter"]["contracts"]
        if c["type"] == "forbidden"
    ]
    assert (["snakebot.evolution"], ["snakebot.store"]) in forbidden
    graph = grimp.build_graph("snakebot", "snakegp")
    for importer, imported in _declared_exceptions():  # the root's lazy re-exports
        graph.remove_import(importer=importer, imported=imported)
    assert not graph.chain_exists("snakebot.evolution", "snakebot.store", as_packages=True)
    assert graph.chain_exists("snakebot.experiments", "snakebot.store", as_packages=True)


def _package(module: str) -> str:
    """A module's package as docs/architecture.md names it: ``snakegp`` for the CLI,
    the part after ``snakebot.`` for the library."""
    parts = module.split(".")
    return parts[1] if parts[0] == "snakebot" else parts[0]


def _architecture_block(name: str) -> str:
    text = (REPO / "docs" / "architecture.md").read_text(encoding="utf-8")
    return text.split(f"<!-- {name}: begin -->")[1].split(f"<!-- {name}: end -->")[0]


def _drawn_floors() -> list[tuple[str, set[str]]]:
    """The floors of docs/architecture.md, top down: (floor, its packages)."""
    floors = []
    for line in _architecture_block("floors").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 3 and cells[1].startswith("`"):
            floors.append((cells[0], set(re.findall(r"`([a-z_]+)`", cells[1]))))
    return floors


def test_the_floors_of_the_architecture_page_are_the_layers_contract():
    """One thing, two texts: the contract lint-imports enforces is the drawing, floor for
    floor (a layer's `a | b` siblings are a floor's packages), and every package of the
    code is on a floor, so no arrow the drawing forbids is accepted."""
    config = tomllib.loads((REPO / "pyproject.toml").read_text(encoding="utf-8"))
    (contract,) = [c for c in config["tool"]["importlinter"]["contracts"] if c["type"] == "layers"]
    layers = [{_package(m.strip()) for m in layer.split("|")} for layer in contract["layers"]]
    floors = _drawn_floors()
    assert [packages for _, packages in floors] == layers
    assert [number for number, _ in floors] == [str(n) for n in range(len(floors) - 1, -1, -1)]
    graph = grimp.build_graph("snakebot", "snakegp")
    packages = {_package(m) for m in graph.modules if m not in ("snakebot", "snakebot._core")}
    assert set().union(*layers) == packages


def test_the_architecture_page_draws_the_imports_the_code_has():
    """The table of docs/architecture.md (package -> what it imports directly) is the
    code's import graph between packages, arrow for arrow."""
    table = _architecture_block("imports")
    drawn: dict[str, set[str]] = {}
    for line in table.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) == 2 and cells[0].startswith("`"):
            drawn[cells[0].strip("`")] = {
                c.strip().strip("`") for c in cells[1].split(",") if c.strip().startswith("`")
            }
    graph = grimp.build_graph("snakebot", "snakegp")
    code: dict[str, set[str]] = {}
    for module in graph.modules:
        if module in ("snakebot", "snakebot._core"):
            continue
        code.setdefault(_package(module), set())
        for imported in graph.find_modules_directly_imported_by(module):
            if imported.startswith(("snakebot.", "snakegp")) and imported != "snakebot._core":
                if _package(imported) != _package(module):
                    code[_package(module)].add(_package(imported))
    assert drawn == code
