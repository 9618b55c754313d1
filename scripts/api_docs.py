"""Write the API reference of the library, snakebot, with pdoc (`make docs`).

    python scripts/api_docs.py [OUT]      (default: build/docs; OUT/snakebot.html is the root)

The docstrings are reStructuredText (``code``, :func:`roles`). Any warning pdoc gives
(a name in ``__all__`` that does not resolve, a module that fails to import, a
docstring it cannot read) is printed and makes the exit status 1:
tests/test_api_reference.py runs this script and checks the same.
"""

from __future__ import annotations

import importlib
import pkgutil
import re
import sys
import warnings
from pathlib import Path

import pdoc
import pdoc.doc
import pdoc.render

import snakebot

# snakebot.measure and snakebot.evolve are the package root's lazy re-exports (a PEP 562
# __getattr__, so that importing snakebot does not import the GP layer); pdoc reads the
# module's namespace, so they are resolved there first, here only.
for name in ("measure", "evolve"):
    vars(snakebot)[name] = getattr(snakebot, name)


def modules() -> list[str]:
    """snakebot and every public module under it. Listed here, not walked by pdoc:
    pdoc walks only the submodules a package's ``__all__`` names, and the packages'
    ``__all__`` name their front doors."""
    found = pkgutil.walk_packages(snakebot.__path__, "snakebot.")
    public = {m.name for m in found if not any(p.startswith("_") for p in m.name.split("."))}
    return ["snakebot", *sorted(public)]


def write(out: Path) -> None:
    """Every module's page, the index and the search index (what ``pdoc.pdoc`` writes,
    for exactly the modules of :func:`modules`)."""
    pages = {name: pdoc.doc.Module.from_name(name) for name in modules()}
    for name, module in pages.items():
        path = out / f"{name.replace('.', '/')}.html"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(pdoc.render.html_module(module, pages), encoding="utf-8")
    (out / "index.html").write_text(pdoc.render.html_index(pages), encoding="utf-8")
    (out / "search.js").write_text(pdoc.render.search_index(pages), encoding="utf-8")


def namedtuple_field(message: str) -> bool:
    """Whether a warning is pdoc failing to resolve a field annotation of a
    typing.NamedTuple's constructor: under ``from __future__ import annotations`` the
    generated ``__new__`` has no module globals to resolve it in (the class itself is
    documented with its fields). Every other unresolved annotation is a warning."""
    found = re.match(r"Error parsing type annotation .* for ([\w.]+)\.(\w+)\.__init__\.", message)
    if not found:
        return False
    cls = getattr(importlib.import_module(found[1]), found[2], None)
    return isinstance(cls, type) and issubclass(cls, tuple) and hasattr(cls, "_fields")


def main(argv: list[str]) -> int:
    out = Path(argv[0] if argv else "build/docs")
    pdoc.render.configure(
        docformat="restructuredtext", footer_text=f"snakegp {snakebot.__version__}"
    )
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        write(out)
    caught = [w for w in caught if not namedtuple_field(str(w.message))]
    for w in caught:
        print(f"api_docs: warning: {w.message}", file=sys.stderr)
    if caught:
        print(f"api_docs: {len(caught)} warning(s): the reference is not clean", file=sys.stderr)
        return 1
    print(f"api_docs: wrote {out / 'snakebot.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
