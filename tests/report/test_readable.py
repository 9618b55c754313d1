"""Readable forms of expressions: sympy keeps evaluate.py's meaning, and stays fast."""

from __future__ import annotations

import numpy as np
import pytest
import sympy
from hypothesis import given, settings
from hypothesis import strategies as st

from snakebot.config import TreeLimits
from snakebot.gp import (
    FULL,
    genotype_from_sexprs,
    grid_tables,
    ramped_population,
    random_genotype,
    raw_values,
)
from snakebot.gp.readable import SIMPLIFY_MAX_OPS, numpy_function, readable
from snakebot.grammar import context_free_grammar

G = context_free_grammar()
REF_H = "(* 0.5 (* 0.5 (sin (+ (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id)) 1.5708))))"
REF_V = "(* 0.5 (sin (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id))))"
#: Simplification rewrites the arithmetic, so values agree to rounding, amplified
#: where the expression is ill-conditioned (e.g. cos of a quotient by a small cosine).
RELATIVE_TOLERANCE = 1e-6


def simplified(h: str, v: str = "0", **grid) -> tuple[str, str]:
    forms = readable(genotype_from_sexprs(h, v), **grid)
    return forms.horizontal.simplified, forms.vertical.simplified


def test_reference_gait_reads_as_the_serpenoid():
    forms = readable(genotype_from_sexprs(REF_H, REF_V))
    assert forms.horizontal.simplified == "0.25*sin(0.7*segment_id + 0.31416*time + 1.5708)"
    assert forms.vertical.simplified == "0.5*sin(0.7*segment_id + 0.31416*time)"
    assert forms.horizontal.sexpr == REF_H and forms.vertical.sexpr == REF_V
    assert forms.horizontal.infix.startswith("0.5 * (0.5 * sin(")
    assert forms.vertical.latex == r"0.5 \sin{\left(0.7 j + 0.31416 t \right)}"
    assert forms.horizontal.clamped == 0 and forms.horizontal.simplified_ok


@pytest.mark.parametrize(
    ("sexpr", "expected"),
    [
        ("(/ time 0)", "1"),  # the divisor is always below 1e-6
        ("(/ time (- (+ 0.1 0.2) 0.3))", "1"),  # 5.6e-17 in IEEE doubles: protected too
        ("(/ time (+ segment_id 1))", "time/(segment_id + 1)"),  # never 0 on the grid
        ("(/ segment_id time)", "pdiv(segment_id, time)"),  # 0 at time 0: stays protected
        ("(/ (- time 1) (- time 1))", "1"),  # x / x is 1, and so is the protection
        ("(sqrt (- time))", "sqrt(time)"),  # sqrt |x|, time >= 0
        ("(sqrt (- 0.5 segment_id))", "sqrt(Abs(segment_id - 0.5))"),
        ("(nop (- (- segment_id)))", "segment_id"),
        ("(sqr (sqr time))", "clip(time**4)"),  # 179**4 > 1e6: the clip acts
        ("(sqr (sqr segment_id))", "segment_id**4"),  # 13**4 < 1e6: it does not
        ("(- (* 2 time) (+ time time))", "0"),
        ("(cos 1.5708)", "-3.67321e-6"),  # 1.5708 is not pi/2
    ],
)
def test_protected_primitives(sexpr, expected):
    assert simplified(sexpr)[0] == expected


def test_guards_are_decided_on_the_grid_given():
    # 60 steps: time * time <= 3481 and (time * time)**2 <= 1.2e7, so only the outer clip
    assert simplified("(sqr (* time time))", steps=60)[0] == "clip(time**4)"
    assert simplified("(sqr (* time time))", steps=20)[0] == "time**4"
    eight = "(* 2 (* 2 2))"  # segment_id - 8 is 0 only if there is a joint 8
    assert simplified(f"(/ 1 (- segment_id {eight}))", joints=14)[0] == "pdiv(1, segment_id - 8)"
    assert simplified(f"(/ 1 (- segment_id {eight}))", joints=8)[0] == "1/(segment_id - 8)"


def test_adf_stands_for_the_unclamped_horizontal_value():
    forms = readable(genotype_from_sexprs("(* 2 time)", "(- (* 0.5 ADF) time)"))
    assert forms.vertical.simplified == "0.5*ADF - time"
    assert forms.horizontal.clamped > 0.9  # 2 time > pi/4 from time 1 on
    assert forms.vertical.clamped == 0  # 0.5 * (2 time) - time = 0: ADF is not clamped
    assert "pdiv" in readable(genotype_from_sexprs("time", "(/ 1 ADF)")).vertical.simplified


def test_opaque_functions_print_in_latex():
    forms = readable(genotype_from_sexprs("(/ segment_id time)", "(sqr (sqr (sqr time)))"))
    assert r"\operatorname{pdiv}" in forms.horizontal.latex
    assert r"\operatorname{clip}" in forms.vertical.latex


def grid_values(
    forms, which: str, steps: int, joints: int, adf: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Both expressions' values computed from their sympy form with numpy.

    ADF is given evaluate.py's horizontal value, so that each expression is checked
    on its own (the vertical one can amplify the rounding of ADF enormously).
    """
    t = np.arange(steps, dtype=float)[:, None]
    j = np.arange(joints, dtype=float)[None, :]
    shape = (steps, joints)
    adf = np.broadcast_to(adf, shape)
    h = np.broadcast_to(numpy_function(getattr(forms.horizontal, which))(t, j, 0.0), shape)
    v = np.broadcast_to(numpy_function(getattr(forms.vertical, which))(t, j, adf), shape)
    return h.astype(float), v.astype(float)


def assert_close(ours: np.ndarray, theirs: np.ndarray, what: str) -> None:
    theirs = np.broadcast_to(theirs, ours.shape)
    error = np.abs(ours - theirs) / (1.0 + np.abs(theirs))
    assert np.all(error <= RELATIVE_TOLERANCE), (what, float(error.max()))


@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    seed=st.integers(0, 2**32 - 1),
    grid=st.sampled_from([(180, 14), (60, 14), (7, 5)]),
)
def test_simplified_forms_compute_what_evaluate_computes(seed, grid):
    """The honest check: lambdify the simplified sympy form, compare on the whole grid."""
    steps, joints = grid
    limit = np.pi / 4
    population = ramped_population(G, np.random.default_rng(seed), 10, TreeLimits())
    for genotype in population:
        forms = readable(genotype, steps, joints, limit)
        raw_h, raw_v = raw_values(genotype, steps, joints)
        pitch, yaw = grid_tables(genotype, steps, joints, limit)
        for which in ("value", "simplified_value"):
            h, v = grid_values(forms, which, steps, joints, raw_h)
            label = f"{which} of {genotype!r}"
            assert_close(h, raw_h, f"horizontal {label}")
            assert_close(v, raw_v, f"vertical {label}")
            assert_close(np.clip(h, -limit, limit), pitch, f"pitch {label}")
            assert_close(np.clip(v, -limit, limit), yaw, f"yaw {label}")
        for form, raw in ((forms.horizontal, raw_h), (forms.vertical, raw_v)):
            share = np.mean(np.abs(np.broadcast_to(raw, (steps, joints))) > limit)
            assert form.clamped == pytest.approx(share)


def test_big_trees_are_bounded_in_work():
    # The bound is on the work, not the clock (a wall-time limit failed on a loaded
    # machine): only an expression within SIMPLIFY_MAX_OPS goes through the cheap
    # steps; a bigger one is shown as built.
    rng = np.random.default_rng(11)
    for _ in range(8):
        genotype = random_genotype(G, rng, TreeLimits(), depth=8, method=FULL)
        forms = readable(genotype)
        for form in (forms.horizontal, forms.vertical):
            small = sympy.count_ops(form.value) <= SIMPLIFY_MAX_OPS
            assert form.simplified_ok == small, genotype
            if not small:
                assert form.simplified_value == form.value
        raw_h, raw_v = raw_values(genotype)
        h, v = grid_values(forms, "simplified_value", 180, 14, raw_h)
        assert_close(h, raw_h, repr(genotype))
        assert_close(v, raw_v, repr(genotype))
    # over the cap, the built form is kept as it is
    terms = [f"(sin (* time (+ segment_id {k / 10:g})))" for k in range(1, 21)]
    huge = terms[0]
    for term in terms[1:]:
        huge = f"(+ {huge} (* {term} (cos (- segment_id time))))"
    forms = readable(genotype_from_sexprs(huge, "0"))

    assert sympy.count_ops(forms.horizontal.value) > SIMPLIFY_MAX_OPS
    assert not forms.horizontal.simplified_ok
    assert forms.horizontal.simplified_value == forms.horizontal.value
