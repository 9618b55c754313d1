"""Vectorised evaluation: the reference gait, protected operators, ADF, determinism."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from snakebot.config import TreeLimits
from snakebot.errors import ConfigError
from snakebot.gp import (
    genotype_from_sexprs,
    grid_tables,
    parse_sexpr,
    random_genotype,
    raw_values,
    to_sexpr,
    tree_values,
)
from snakebot.grammar import context_free_grammar

REF_H = "(* 0.5 (* 0.5 (sin (+ (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id)) 1.5708))))"
REF_V = "(* 0.5 (sin (+ (* (* 3.1416 0.1) time) (* 0.7 segment_id))))"
T = np.arange(180.0)[:, None]
J = np.arange(14.0)[None, :]


def test_reference_gait():
    g = genotype_from_sexprs(REF_H, REF_V)
    assert g.sizes() == (16, 12) and g.depths() == (8, 6)
    assert TreeLimits().fits(g.horizontal)
    pitch, yaw = grid_tables(g, steps=180, joints=14, limit=math.pi / 4)
    np.testing.assert_allclose(pitch, 0.25 * np.sin(0.31416 * T + 0.7 * J + np.pi / 2), atol=1e-4)
    np.testing.assert_allclose(yaw, 0.5 * np.sin(0.31416 * T + 0.7 * J), atol=1e-4)
    assert pitch.dtype == np.float64 and pitch.flags.c_contiguous and pitch.shape == (180, 14)


def tables(h: str, v: str = "0", **kw) -> tuple[np.ndarray, np.ndarray]:
    return grid_tables(genotype_from_sexprs(h, v), **kw)


def raw(h: str) -> np.ndarray:
    return tree_values(parse_sexpr(h))


def test_protected_operators():
    assert (raw("(/ time 0)") == 1).all()
    assert (raw("(/ segment_id (- time time))") == 1).all()
    tiny = "(- (+ 0.1 0.2) 0.3)"  # 5.6e-17: not zero, but below 1e-6
    assert (raw(f"(/ time {tiny})") == 1).all()
    big = raw("(/ time (* (* 0.1 0.1) (* (* 0.1 0.1) 0.1)))")  # time / 1e-5
    assert big.max() == 1e6 and big[1, 0] == pytest.approx(1e5)
    np.testing.assert_allclose(raw("(/ time 2)"), np.broadcast_to(T / 2, (180, 14)))
    np.testing.assert_array_equal(raw("(sqrt (- time))"), np.broadcast_to(np.sqrt(T), (180, 14)))
    np.testing.assert_array_equal(raw("(sqr segment_id)"), np.broadcast_to(J * J, (180, 14)))
    np.testing.assert_array_equal(raw("(nop (- segment_id))"), np.broadcast_to(-J, (180, 14)))
    huge = raw("(sqr (sqr (sqr (sqr (* time time)))))")
    assert np.isfinite(huge).all() and huge.max() == 1e6 and huge[0, 0] == 0
    assert raw("(- 0 (sqr (sqr (sqr time))))").min() == -1e6
    assert np.isfinite(raw("(sin (sqr (sqr (sqr (sqr (* time 2))))))")).all()


def test_clamp_to_joint_limits():
    pitch, yaw = tables("time", "(- time)", limit=0.5)
    assert pitch.max() == 0.5 and pitch[0, 0] == 0 and yaw.min() == -0.5
    pitch, _ = tables("(* 0.1 time)", limit=math.pi / 4)
    assert pitch.max() == pytest.approx(math.pi / 4) and pitch[5, 3] == pytest.approx(0.5)


def test_adf_is_the_unclamped_horizontal_value():
    pitch, yaw = tables("(* 2 time)", "(- ADF (* 2 time))")
    assert pitch.max() == pytest.approx(math.pi / 4)  # clamped
    assert (yaw == 0).all()  # ADF was 2*time, not its clamped value
    h, v = raw_values(genotype_from_sexprs("(sqr (sqr (sqr (sqr time))))", "ADF"))
    np.testing.assert_array_equal(np.broadcast_to(h, (180, 14)), np.broadcast_to(v, (180, 14)))
    assert np.broadcast_to(v, (180, 14)).max() == 1e6  # protected (clipped) value


def test_constants_broadcast_to_full_shape():
    pitch, yaw = tables("0.5", "(sin 1.5708)", steps=7, joints=3)
    assert pitch.shape == yaw.shape == (7, 3) and (pitch == 0.5).all()
    assert yaw.flags.c_contiguous and yaw.flags.writeable


def test_grid_arguments_checked():
    g = genotype_from_sexprs("time", "time")
    with pytest.raises(ConfigError, match="steps must be an integer >= 1"):
        grid_tables(g, steps=0)
    with pytest.raises(ConfigError, match="joint limit"):
        grid_tables(g, limit=-1.0)


def test_results_do_not_alias_each_other_or_the_grid():
    pitch, yaw = tables("time", "time")
    pitch[:] = 0
    again, _ = tables("time", "time")
    assert again[10, 0] == pytest.approx(math.pi / 4) and yaw[10, 0] == pytest.approx(math.pi / 4)


def reference_value(text: str, adf: np.ndarray | None = None) -> np.ndarray:
    """An independent evaluator on the full grid that clips after every + - * / sqr."""
    tokens = text.replace("(", " ( ").replace(")", " ) ").split()
    full_t, full_j = np.broadcast_to(T, (180, 14)), np.broadcast_to(J, (180, 14))

    def clip(x):
        return np.clip(x, -1e6, 1e6)

    def parse(i):
        tok = tokens[i]
        if tok != "(":
            if tok == "time":
                return full_t.copy(), i + 1
            if tok == "segment_id":
                return full_j.copy(), i + 1
            if tok == "ADF":
                return adf.copy(), i + 1
            return np.full((180, 14), float(tok)), i + 1
        op = tokens[i + 1]
        args, i = [], i + 2
        while tokens[i] != ")":
            value, i = parse(i)
            args.append(value)
        if len(args) == 1:
            (x,) = args
            result = {
                "sin": np.sin,
                "cos": np.cos,
                "nop": lambda a: a,
                "-": np.negative,
                "sqr": lambda a: clip(a * a),
                "sqrt": lambda a: np.sqrt(np.abs(a)),
            }[op](x)
        else:
            x, y = args
            if op == "/":
                result = clip(np.where(np.abs(y) < 1e-6, 1.0, x / np.where(y == 0, 1, y)))
            else:
                result = clip({"+": np.add, "-": np.subtract, "*": np.multiply}[op](x, y))
        return result, i + 1

    with np.errstate(all="ignore"):
        return parse(0)[0]


@settings(max_examples=80, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_matches_an_always_clipping_reference_and_is_deterministic(seed):
    limits = TreeLimits(max_depth=8, max_size=40, init_min_depth=3, init_max_depth=8)
    g = random_genotype(context_free_grammar(), np.random.default_rng(seed), limits)
    h, v = raw_values(g)
    want_h = reference_value(to_sexpr(g.horizontal))
    want_v = reference_value(to_sexpr(g.vertical), adf=want_h)
    np.testing.assert_allclose(np.broadcast_to(h, (180, 14)), want_h, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(np.broadcast_to(v, (180, 14)), want_v, rtol=1e-9, atol=1e-9)
    pitch, yaw = grid_tables(g)
    pitch2, yaw2 = grid_tables(g.copy())
    assert pitch.tobytes() == pitch2.tobytes() and yaw.tobytes() == yaw2.tobytes()
    assert np.isfinite(pitch).all() and np.isfinite(yaw).all()
