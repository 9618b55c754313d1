"""The genotype: two expression trees, and its files (.xml and .sexp)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from snakebot.errors import GenotypeError
from snakebot.gp.formats import (
    parse_sexpr,
    parse_xml_text,
    to_infix,
    tree_from_element,
    tree_to_xml,
)
from snakebot.gp.tree import Node, Step, check_derivable, to_sexpr
from snakebot.grammar.cfg import EXPRESSIONS, HORIZONTAL, VERTICAL, RuleSet, default_rules
from snakebot.reading import read_text

XML_VERSION = "1"


@dataclass(frozen=True, eq=False)
class Genotype:
    """Horizontal actuator expression (-> pitch table) and vertical one (-> yaw table)."""

    horizontal: Node
    vertical: Node

    def tree(self, expression: str) -> Node:
        """The tree of one expression, ``"horizontal"`` or ``"vertical"`` (``genotype[e]``)."""
        if expression == HORIZONTAL:
            return self.horizontal
        if expression == VERTICAL:
            return self.vertical
        raise ValueError(f"expression must be one of {EXPRESSIONS}, got {expression!r}")

    __getitem__ = tree

    def replace(self, expression: str, tree: Node) -> Genotype:
        """A genotype with ``tree`` as ``expression`` and the other tree as it is."""
        if expression == HORIZONTAL:
            return Genotype(tree, self.vertical)
        if expression == VERTICAL:
            return Genotype(self.horizontal, tree)
        raise ValueError(f"expression must be one of {EXPRESSIONS}, got {expression!r}")

    def copy(self) -> Genotype:
        """A deep copy sharing no node with this genotype."""
        return Genotype(self.horizontal.copy(), self.vertical.copy())

    def derivation(self, expression: str) -> list[str]:
        """Rule ids of the leftmost derivation of one expression."""
        return self.tree(expression).derivation()

    def steps(self, expression: str) -> list[Step]:
        """The leftmost derivation with rule 8's k: ``[("1", None), ("2.4", None), ("8", 5)]``."""
        return self.tree(expression).steps()

    def sizes(self) -> tuple[int, int]:
        """The symbol counts of the (horizontal, vertical) trees."""
        return self.horizontal.size, self.vertical.size

    def depths(self) -> tuple[int, int]:
        """The depths of the (horizontal, vertical) trees."""
        return self.horizontal.depth, self.vertical.depth

    def check(self, rules: RuleSet | None = None) -> None:
        """Raise :class:`GenotypeError` unless both trees are derivable in their grammars."""
        check_derivable(self.horizontal, HORIZONTAL, rules)
        check_derivable(self.vertical, VERTICAL, rules)

    # -- text forms ----------------------------------------------------------------

    def horizontal_sexpr(self) -> str:
        """The horizontal expression as a prefix S-expression."""
        return to_sexpr(self.horizontal)

    def vertical_sexpr(self) -> str:
        """The vertical expression as a prefix S-expression."""
        return to_sexpr(self.vertical)

    def sexprs(self) -> tuple[str, str]:
        """Both expressions as S-expressions, (horizontal, vertical)."""
        return to_sexpr(self.horizontal), to_sexpr(self.vertical)

    def infix(self) -> tuple[str, str]:
        """Both expressions in infix, for people (:func:`~snakebot.gp.formats.to_infix`)."""
        return to_infix(self.horizontal), to_infix(self.vertical)

    def key(self) -> str:
        """Canonical one-line string of both expressions (equal iff the genotypes are equal)."""
        h, v = self.sexprs()
        return f"{h} | {v}"

    def to_sexp_text(self) -> str:
        """The two-line ``.sexp`` form: ``horizontal: SEXPR`` and ``vertical: SEXPR``."""
        h, v = self.sexprs()
        return f"horizontal: {h}\nvertical: {v}\n"

    def to_xml(self, pretty: bool = False) -> str:
        """The stored XML form (compact by default; ``pretty`` indents it)."""
        indent = "  " if pretty else None
        nl = "\n" if pretty else ""
        h = tree_to_xml(self.horizontal, indent, 2)
        v = tree_to_xml(self.vertical, indent, 2)
        inner = "  " if pretty else ""
        return (
            f'<genotype version="{XML_VERSION}">{nl}{inner}<horizontal>{h}{nl}{inner}'
            f"</horizontal>{nl}{inner}<vertical>{v}{nl}{inner}</vertical>{nl}</genotype>"
        )

    @classmethod
    def from_xml(cls, text: str, rules: RuleSet | None = None, label: str = "XML") -> Genotype:
        """Read the stored XML form (:meth:`to_xml`), each tree checked against ``rules``;
        a :class:`GenotypeError` naming ``label`` otherwise."""
        root = parse_xml_text(text, label)
        if root.tag != "genotype":
            raise GenotypeError(f"{label}: the root element must be <genotype>, not <{root.tag}>")
        version = root.get("version", XML_VERSION)
        if version != XML_VERSION:
            raise GenotypeError(
                f"{label}: genotype XML version {version!r} is not supported (expected "
                f"{XML_VERSION})"
            )
        trees: dict[str, Node] = {}
        for section in root:
            if section.tag not in EXPRESSIONS:
                raise GenotypeError(
                    f"{label}: unexpected element <{section.tag}> in <genotype>; expected "
                    "<horizontal> and <vertical>"
                )
            if section.tag in trees:
                raise GenotypeError(f"{label}: <{section.tag}> appears twice")
            kids = list(section)
            if len(kids) != 1:
                raise GenotypeError(
                    f"{label}: <{section.tag}> must hold exactly one <GP> element, "
                    f"found {len(kids)}"
                )
            trees[section.tag] = tree_from_element(kids[0], section.tag, rules, label)
        for expression in EXPRESSIONS:
            if expression not in trees:
                raise GenotypeError(f"{label}: <{expression}> is missing")
        return cls(trees[HORIZONTAL], trees[VERTICAL])

    @classmethod
    def from_sexp_text(
        cls, text: str, rules: RuleSet | None = None, label: str = "genotype"
    ) -> Genotype:
        """Read the two-line ``.sexp`` form (:meth:`to_sexp_text`; blank lines and ``#``
        or ``;`` comments skipped); else a :class:`GenotypeError` naming ``label`` and the line."""
        found: dict[str, str] = {}
        for number, raw in enumerate(text.splitlines(), start=1):
            line = raw.strip()
            if not line or line.startswith("#") or line.startswith(";"):
                continue
            name, sep, expr = line.partition(":")
            name = name.strip()
            if not sep or name not in EXPRESSIONS:
                raise GenotypeError(
                    f"{label}: line {number}: expected 'horizontal: SEXPR' or "
                    f"'vertical: SEXPR', found {line[:40]!r}"
                )
            if name in found:
                raise GenotypeError(f"{label}: line {number}: a second '{name}:' line")
            found[name] = expr.strip()
        missing = [e for e in EXPRESSIONS if e not in found]
        if missing:
            raise GenotypeError(f"{label}: no '{missing[0]}:' line")
        return genotype_from_sexprs(found[HORIZONTAL], found[VERTICAL], rules, label)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Genotype):
            return NotImplemented
        return self.horizontal == other.horizontal and self.vertical == other.vertical

    def __hash__(self) -> int:
        return hash((self.horizontal, self.vertical))

    def __repr__(self) -> str:
        h, v = self.sexprs()
        return f"Genotype(horizontal={h!r}, vertical={v!r})"


def genotype_from_sexprs(
    horizontal: str, vertical: str, rules: RuleSet | None = None, label: str | None = None
) -> Genotype:
    """Parse both expressions (ADF only in the vertical one)."""
    prefix = f"{label}: " if label else ""
    return Genotype(
        parse_sexpr(horizontal, HORIZONTAL, rules, f"{prefix}horizontal expression"),
        parse_sexpr(vertical, VERTICAL, rules, f"{prefix}vertical expression"),
    )


def load_genotype(path: str | Path, rules: RuleSet | None = None) -> Genotype:
    """Read a genotype file: ``.xml`` or ``.sexp`` by extension, else by content."""
    path = Path(path)
    text = read_text(path, "genotype", GenotypeError)  # a regular file, bounded
    suffix = path.suffix.lower()
    is_xml = suffix == ".xml" or (suffix != ".sexp" and text.lstrip().startswith("<"))
    rules = rules if rules is not None else default_rules()
    if is_xml:
        return Genotype.from_xml(text, rules, label=str(path))
    return Genotype.from_sexp_text(text, rules, label=str(path))


def genotype_file_text(genotype: Genotype, suffix: str) -> str:
    """The text of a genotype file: pretty XML (``.xml``) or the two-line ``.sexp`` form."""
    if suffix.lower() == ".xml":
        return genotype.to_xml(pretty=True) + "\n"
    if suffix.lower() == ".sexp":
        return genotype.to_sexp_text()
    raise GenotypeError(f"a genotype file must end in .xml or .sexp, not {suffix!r}")


def save_genotype(genotype: Genotype, path: str | Path) -> None:
    """Write ``path`` as XML (``.xml``) or the two-line S-expression form (``.sexp``)."""
    path = Path(path)
    if path.suffix.lower() not in (".xml", ".sexp"):
        raise GenotypeError(f"{path}: a genotype file must end in .xml or .sexp")
    text = genotype_file_text(genotype, path.suffix)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding="utf-8")
    except OSError as exc:
        raise GenotypeError(f"{path}: cannot write ({exc.strerror})") from None
