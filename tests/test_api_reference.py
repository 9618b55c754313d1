"""The API reference (`make docs`): pdoc builds it from the docstrings without a warning,
and every public function, method and class of the library has a docstring to build it
from. The docstrings are reStructuredText (``code``, :func:`roles`), as pdoc reads them
with ``--docformat restructuredtext``."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "snakebot"
#: What `make docs` runs (the Makefile), writing into the directory given after it.
API_DOCS = [sys.executable, str(ROOT / "scripts" / "api_docs.py")]

#: Modules the checker leaves out (none: every public function has its docstring).
UNCHECKED: set[str] = set()


def undocumented(source: str, name: str) -> list[str]:
    """``name:line: Qualified.name`` of every public (no leading underscore) function,
    method and class of a module's ``source`` without a docstring: module level and in
    public classes, not nested in functions; overloads and property setters are exempt."""
    out: list[str] = []

    def walk(body: list[ast.stmt], prefix: str) -> None:
        for node in body:
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                continue
            if node.name.startswith("_") or any(
                (isinstance(d, ast.Name) and d.id == "overload")
                or (isinstance(d, ast.Attribute) and d.attr in ("overload", "setter", "deleter"))
                for d in node.decorator_list
            ):
                continue
            if ast.get_docstring(node) is None:
                out.append(f"{name}:{node.lineno}: {prefix}{node.name}")
            if isinstance(node, ast.ClassDef):
                walk(node.body, f"{prefix}{node.name}.")

    walk(ast.parse(source).body, "")
    return out


def library_modules() -> list[Path]:
    """The library's public modules (a private ``_module.py`` is not in the reference)."""
    return [
        p
        for p in sorted(PACKAGE.rglob("*.py"))
        if not any(
            part.startswith("_") and part != "__init__.py" for part in p.relative_to(ROOT).parts
        )
        and p.relative_to(ROOT).as_posix() not in UNCHECKED
    ]


def test_every_public_function_has_a_docstring() -> None:
    missing = [
        line
        for path in library_modules()
        for line in undocumented(
            path.read_text(encoding="utf-8"), path.relative_to(ROOT).as_posix()
        )
    ]
    assert not missing, "public names without a docstring:\n" + "\n".join(missing)


def test_the_checker_finds_a_missing_docstring() -> None:
    # The checker itself: it sees methods, and skips private names and nested functions.
    source = (
        "def documented():\n    'Yes.'\n"
        "def bare(): pass\n"
        "def _private(): pass\n"
        "class Thing:\n    'A thing.'\n    def method(self): pass\n    def _hidden(self): pass\n"
        "def outer():\n    'Outer.'\n    def inner(): pass\n"
    )
    found = [line.split(": ", 1)[1] for line in undocumented(source, "probe.py")]
    assert found == ["bare", "Thing.method"]


@pytest.fixture(scope="module")
def reference(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, str]:
    """The API reference built as `make docs` builds it, and what pdoc printed."""
    pytest.importorskip("pdoc", reason="pdoc comes with the test extra: scripts/setup.sh")
    out = tmp_path_factory.mktemp("docs")
    proc = subprocess.run(
        [*API_DOCS, str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr[-3000:]
    return out, proc.stdout + proc.stderr


def test_the_reference_builds_without_warnings(reference: tuple[Path, str]) -> None:
    out, printed = reference
    # the output directory is printed too, and a TMPDIR or user name may hold "warn"
    text = printed.replace(str(out), "OUT").lower()
    assert "warn" not in text, printed[-3000:]


@pytest.mark.parametrize(
    ("page", "names"),
    [
        ("snakebot.html", ["measure", "evolve", "simulate_trial"]),
        ("snakebot/gp/genotype.html", ["Genotype", "from_xml", "to_sexp_text"]),
        ("snakebot/store/directory.html", ["ExperimentDir", "DirectoryLock"]),
        ("snakebot/evolution/loop.html", ["RunSpec", "Observer", "run_evolution"]),
        ("snakebot/execution.html", ["Executor", "ProcessExecutor", "DaskExecutor"]),
        ("snakebot/grammar/learned.html", ["LearnedGrammar"]),
        ("snakebot/results.html", ["load"]),
    ],
)
def test_the_main_modules_have_pages(
    reference: tuple[Path, str], page: str, names: list[str]
) -> None:
    out, _ = reference
    path = out / page
    assert path.is_file(), sorted(p.relative_to(out).as_posix() for p in out.rglob("*.html"))
    text = path.read_text(encoding="utf-8")
    for name in names:
        assert name in text, f"{page} does not mention {name}"
