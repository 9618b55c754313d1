"""S-expressions, XML, infix, derivations and genotype files."""

from __future__ import annotations

import re

import pytest

from snakebot.errors import GenotypeError
from snakebot.gp import (
    Genotype,
    Node,
    genotype_from_sexprs,
    load_genotype,
    parse_sexpr,
    save_genotype,
    to_infix,
    to_sexpr,
    tree_from_xml,
    tree_to_xml,
)

FIG6 = "(- (sqrt (+ 1.5708 time)) segment_id)"
FIG6_DERIVATION = [
    "1",
    "2.2",
    "5",
    "6.2",
    "2.1",
    "3",
    "4.6",
    "2.2",
    "5",
    "6.1",
    "2.5",
    "9.2",
    "2.3",
    "7.1",
    "2.3",
    "7.2",
]


def test_fig6_derivation_size_depth():
    tree = parse_sexpr(FIG6)
    assert tree.derivation() == FIG6_DERIVATION
    assert tree.size == 6  # -, sqrt, +, 1.5708, time, segment_id
    assert tree.depth == 4
    assert to_sexpr(tree) == FIG6
    assert [n.tag for n in tree.preorder()][:5] == ["GP", "STM", "STM2", "OP2", "STM"]
    assert Node.from_derivation(tree.steps()) == tree
    assert Node.from_derivation(FIG6_DERIVATION) == tree


def test_constants_and_k():
    tree = parse_sexpr("(+ 0.50 (* 2 (- 0 3.14160)))")
    assert to_sexpr(tree) == "(+ 0.5 (* 2 (- 0 3.1416)))"
    ks = [(rule, k) for rule, k in tree.steps() if rule == "8"]
    assert ks == [("8", 5), ("8", 20), ("8", 0)]
    assert "9.1" in tree.derivation()
    assert to_sexpr(parse_sexpr("1.3")) == "1.3"
    assert to_sexpr(parse_sexpr("1")) == "1"


def test_unary_minus_forms():
    a, b = parse_sexpr("(- time)"), parse_sexpr("(neg time)")
    assert a == b
    assert a.derivation() == ["1", "2.1", "3", "4.4", "2.3", "7.1"]
    assert to_sexpr(b) == "(- time)"
    assert parse_sexpr("(- time 1)").derivation()[3] == "6.2"


def test_infix():
    tree = parse_sexpr("(* 0.5 (sin (+ (* 0.7 segment_id) (- time (/ 1 2)))))")
    assert to_infix(tree) == "0.5 * sin(0.7 * segment_id + (time - 1 / 2))"
    assert to_infix(parse_sexpr("(- (+ time 1))")) == "-(time + 1)"
    assert to_infix(parse_sexpr("(* (- time) (sqr segment_id))")) == "(-time) * sqr(segment_id)"
    assert to_infix(parse_sexpr("(- (- time 1) (- 2 time))")) == "time - 1 - (2 - time)"


@pytest.mark.parametrize(
    ("text", "column", "expected"),
    [
        ("(sin time", 10, "expected ')' closing 'sin'"),
        ("(foo time)", 2, "unknown function 'foo'"),
        ("(+ time)", 8, "expected the second operand of '+'"),
        ("time)", 5, "expected end of input after the expression, found ')'"),
        ("", 1, "expected an expression, found end of input"),
        ("(sin time time)", 11, "expected ')' closing 'sin' (it takes 1 operand), found 'time'"),
        ("(- time time time)", 14, "takes 1 or 2 operands"),
        ("(* time bogus)", 9, "unknown symbol 'bogus'"),
        ("()", 2, "expected a function name after '('"),
        ("(sin )", 6, "expected the first operand of 'sin'"),
    ],
)
def test_parse_errors_name_position_and_expectation(text, column, expected):
    with pytest.raises(GenotypeError) as info:
        parse_sexpr(text)
    message = str(info.value)
    assert expected in message
    assert message.endswith(f"at column {column}")
    assert "\n" not in message


@pytest.mark.parametrize("bad", ["0.37", "2.5", "-0.5", "2.1", "3.14"])
def test_bad_constants_list_the_allowed_ones(bad):
    with pytest.raises(GenotypeError) as info:
        parse_sexpr(f"(* {bad} time)")
    message = str(info.value)
    assert f"constant {bad} is not in the grammar" in message
    assert "0, 0.1, ..., 2 (k/10 for k = 0..20)" in message
    assert "1.5708" in message and "3.1416" in message
    assert message.endswith("at column 4")


def test_adf_only_in_vertical():
    with pytest.raises(GenotypeError, match=r"ADF is allowed only in the vertical expression"):
        parse_sexpr("(+ ADF time)", "horizontal")
    assert parse_sexpr("(+ ADF time)", "vertical").derivation()[5] == "7.3"
    with pytest.raises(GenotypeError, match="horizontal expression: ADF"):
        genotype_from_sexprs("ADF", "time")
    g = genotype_from_sexprs("time", "ADF")
    assert g.derivation("vertical") == ["1", "2.3", "7.3"]
    with pytest.raises(GenotypeError, match="cannot rewrite VAR in the horizontal grammar"):
        Node.from_derivation(["1", "2.3", "7.3"], "horizontal")


def test_from_derivation_errors():
    with pytest.raises(GenotypeError, match="still to be derived"):
        Node.from_derivation(["1", "2.2", "5", "6.1", "2.3", "7.1"])
    with pytest.raises(GenotypeError, match="after the tree is complete"):
        Node.from_derivation(["1", "2.3", "7.1", "7.2"])
    with pytest.raises(GenotypeError, match="needs k"):
        Node.from_derivation(["1", "2.4", "8"])
    with pytest.raises(GenotypeError, match="out of 0..20"):
        Node.from_derivation(["1", "2.4", ("8", 21)])


def test_xml_round_trip_and_form():
    g = genotype_from_sexprs(FIG6, "(* 1.3 ADF)")
    text = g.to_xml()
    assert text.startswith('<genotype version="1"><horizontal><GP rule="1"><STM rule="2.2">')
    assert '<CONST_x10 rule="8" k="13">1.3</CONST_x10>' in text
    assert '<VAR rule="7.3">ADF</VAR>' in text
    assert Genotype.from_xml(text) == g
    assert Genotype.from_xml(text).to_xml() == text
    assert Genotype.from_xml(g.to_xml(pretty=True)) == g
    assert tree_from_xml(tree_to_xml(g.horizontal)) == g.horizontal


@pytest.mark.parametrize(
    ("xml", "expected"),
    [
        ("<genotype><horizontal>", "malformed XML at line 1"),
        ("<gen/>", "root element must be <genotype>"),
        (
            '<genotype><horizontal><GP rule="1"><STM rule="2.3"><VAR rule="7.3">ADF</VAR></STM>'
            "</GP></horizontal></genotype>",
            "not allowed in the horizontal expression",
        ),
        (
            '<genotype><horizontal><GP rule="1"><STM rule="2.9"/></GP></horizontal></genotype>',
            "rule '2.9', which is not a rule of STM (expected 2.1-2.5)",
        ),
        (
            '<genotype><horizontal><GP rule="1"><STM rule="2.4"><CONST_x10 rule="8" k="30"/>'
            "</STM></GP></horizontal></genotype>",
            "k=30 is not in 0..20",
        ),
        (
            '<genotype><horizontal><GP rule="1"><STM rule="2.3"><VAR rule="7.1">cos</VAR></STM>'
            "</GP></horizontal></genotype>",
            "holds 'cos', expected 'time'",
        ),
        (
            '<genotype><horizontal><GP rule="1"><STM rule="2.3"><VAR rule="7.1"/></STM></GP>'
            "</horizontal></genotype>",
            "<vertical> is missing",
        ),
    ],
)
def test_xml_errors(xml, expected):
    with pytest.raises(GenotypeError, match=re.escape(expected)):
        Genotype.from_xml(xml)


def test_genotype_files(tmp_path):
    g = genotype_from_sexprs(FIG6, "(sin (+ ADF 0.5))")
    for name in ("a.xml", "b.sexp"):
        save_genotype(g, tmp_path / name)
        assert load_genotype(tmp_path / name) == g
    text = (tmp_path / "b.sexp").read_text()
    assert text == f"horizontal: {FIG6}\nvertical: (sin (+ ADF 0.5))\n"
    (tmp_path / "c.txt").write_text((tmp_path / "a.xml").read_text())
    (tmp_path / "d.txt").write_text("# comment\nvertical: (sin (+ ADF 0.5))\nhorizontal: " + FIG6)
    assert load_genotype(tmp_path / "c.txt") == g
    assert load_genotype(tmp_path / "d.txt") == g
    assert g.key() == f"{FIG6} | (sin (+ ADF 0.5))"
    assert g.horizontal_sexpr() == FIG6 and g.vertical_sexpr() == "(sin (+ ADF 0.5))"


def test_genotype_file_errors(tmp_path):
    with pytest.raises(GenotypeError, match=r"nope\.sexp: no such genotype file"):
        load_genotype(tmp_path / "nope.sexp")
    bad = tmp_path / "bad.sexp"
    bad.write_text("horizontal: (sin time)\n")
    with pytest.raises(GenotypeError, match=r"bad\.sexp: no 'vertical:' line"):
        load_genotype(bad)
    bad.write_text("horizontal: (sin time\nvertical: time\n")
    with pytest.raises(GenotypeError, match=r"bad\.sexp: horizontal expression: .* at column 10"):
        load_genotype(bad)
    xml = tmp_path / "bad.xml"
    xml.write_text("<genotype>")
    with pytest.raises(GenotypeError, match=r"bad\.xml: malformed XML"):
        load_genotype(xml)
    with pytest.raises(GenotypeError, match=r"must end in \.xml or \.sexp"):
        save_genotype(genotype_from_sexprs("time", "time"), tmp_path / "x.json")
    with pytest.raises(GenotypeError, match="is a directory"):
        load_genotype(tmp_path)
