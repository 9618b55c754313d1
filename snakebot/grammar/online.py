"""G*+: the learned grammar G*, learned further online during adaptation (beyond the paper).

G* is learned once, from the healthy best-of-run programs, and then frozen. The
online grammar starts from the same table and, after every generation of a run,
moves it toward what that generation's best programs did, as PGE and PSGE
(Mégane, Lourenço and Machado) move their probabilistic grammars:

1. the ``programs`` fittest distinct individuals of the generation are read as
   derivations exactly as G* learning reads them
   (:meth:`LearnedGrammar.learn <snakebot.grammar.learned.LearnedGrammar.learn>`,
   with G*'s own context depth, reward and smoothing), which gives the
   generation's distribution P_gen of every context they visit;
2. each visited context's distribution moves toward it with the learning rate:
   ``P <- (1 - rate) P + rate P_gen``. A context G* never learned starts from the
   distribution G* used for it (its context-free fallback, else uniform).
   Contexts the programs do not visit keep their P, and the context-free
   fallback stays G*'s.

Before its first update the online grammar draws exactly as G* does (the same
weights), so generation 0 of a G*+ run is that of the G* run with the same seed;
with ``rate`` 0 the whole run is. :meth:`OnlineGrammar.learn_generation` returns
the rows it moved (JSON-ready); the evolution loop keeps them in each
generation's record, and :meth:`OnlineGrammar.replay` puts them back, so a
resumed run continues from exactly the table it stopped with. Choosing, counters, fallbacks and
:func:`~snakebot.grammar.cfg.counting` copies work as for G*.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

from snakebot.errors import StoreError
from snakebot.grammar.cfg import EXPRESSIONS
from snakebot.grammar.learned import (
    Entry,
    Key,
    LearnedGrammar,
    Program,
    SourceProgram,
    table_order,
    total_variation,
)

#: The key of a generation record's ``extra`` that holds the rows G*+ moved then.
RECORD_KEY = "online_grammar"


class OnlineGrammar(LearnedGrammar):
    """G*+: G*'s table, updated after every generation from its best programs."""

    name = "G*+"
    record_key = RECORD_KEY  # a LearningGrammar: the loop keeps its updates under this key

    def __init__(self, start: LearnedGrammar, *, programs: int, rate: float) -> None:
        if not 0 <= rate <= 1:
            raise ValueError(f"the learning rate must be in [0, 1], got {rate!r}")
        if programs < 1:
            raise ValueError(f"the online grammar learns from 1 or more programs, got {programs}")
        super().__init__(
            start.table(),
            context_depth=start.context_depth,
            reward=start.reward,
            smoothing=start.smoothing,
            rules=start.rules,
            source=start.source,
            programs=start.programs,
        )
        self.start = start
        self.learning_programs = programs
        self.rate = float(rate)
        self.updates = 0  # generations learned from (or replayed)

    # -- learning ------------------------------------------------------------------

    def learn_generation(self, ranked: Iterable[tuple[Program, float]]) -> dict[str, Any]:
        """Learn from one generation: ``ranked`` are its individuals from the fittest
        down, ``(program, fitness)``. Returns what changed (for :meth:`replay`):
        ``programs`` (how many were read) and ``rows``, each ``[expression,
        context, lhs, {rule id: new probability}]`` in table order."""
        chosen = self._distinct_best(ranked)
        rows: list[list[Any]] = []
        if chosen and self.rate > 0:
            generation = LearnedGrammar.learn(
                chosen,
                context_depth=self.context_depth,
                reward=self.reward,
                smoothing=self.smoothing,
                rules=self.rules,
            )
            for key in generation.keys():
                target = generation.distribution(*key)
                if target is None:  # no mass (the fitness reward of programs at 0)
                    continue
                expression, context, lhs = key
                now, _level = self.effective_distribution(expression, context, lhs)
                moved = {
                    rule_id: (1.0 - self.rate) * now[rule_id] + self.rate * target[rule_id]
                    for rule_id in now
                }
                rows.append([expression, list(context), lhs, moved])
        update = {"programs": len(chosen), "rows": rows}
        self.replay(update)
        return update

    def _distinct_best(self, ranked: Iterable[tuple[Program, float]]) -> list[SourceProgram]:
        """The first ``programs`` distinct programs of ``ranked`` a reward can be read
        from (the fitness reward needs a finite fitness >= 0)."""
        chosen: list[SourceProgram] = []
        seen: set[tuple[str, str]] = set()
        for program, fitness in ranked:
            if len(chosen) == self.learning_programs:
                break
            text = program.sexprs()
            if text in seen:
                continue
            if self.reward == "fitness" and not (math.isfinite(fitness) and fitness >= 0):
                continue
            seen.add(text)
            chosen.append(SourceProgram.of(program, fitness))
        return chosen

    def replay(self, update: Mapping[str, Any]) -> None:
        """Apply one generation's update (what :meth:`learn_generation` returned, or
        the copy a generation record holds)."""
        rows: dict[Key, dict[str, float]] = {}
        try:
            for expression, context, lhs, distribution in update["rows"]:
                key = (str(expression), tuple(str(c) for c in context), str(lhs))
                rows[key] = self._checked(key, distribution)
        except (KeyError, TypeError, ValueError) as exc:
            raise StoreError(
                f"a stored update of the online grammar G*+ does not fit its grammar ({exc})"
            ) from None
        # A new dict, never one changed in place: counting() copies share the tables.
        self._weights = {**self._weights, **rows}
        self.updates += 1

    def replay_all(self, updates: Iterable[Mapping[str, Any] | None]) -> None:
        """Apply the updates of a run's committed generations, in order (a generation
        that recorded none, e.g. under another arm, counts as an empty update)."""
        for update in updates:
            self.replay(update or {"programs": 0, "rows": []})

    def _checked(self, key: Key, distribution: Mapping[str, Any]) -> dict[str, float]:
        expression, context, lhs = key
        if expression not in EXPRESSIONS or len(context) != self.context_depth:
            raise ValueError(f"context {list(context)} of the {expression} grammar")
        known = [a.rule_id for a in self.rules.alternatives(lhs, expression)]
        if sorted(distribution) != sorted(known):
            raise ValueError(f"rules {sorted(distribution)} of {lhs}")
        values = {rule_id: float(distribution[rule_id]) for rule_id in known}
        if not all(math.isfinite(v) and v >= 0 for v in values.values()):
            raise ValueError(f"probabilities {list(values.values())}")
        return values

    # -- the table -----------------------------------------------------------------

    def keys(self) -> list[Key]:
        """Every context with a distribution of its own: G*'s and those learned online."""
        return sorted(self._weights, key=table_order(self.rules))

    def entries(self) -> list[Entry]:
        """Every alternative of every context, with G*'s reward values (0 for a context
        learned online) and the current probabilities."""
        out: list[Entry] = []
        for key in self.keys():
            expression, context, lhs = key
            arv = self.start.arv(expression, context, lhs) or {}
            pd = self.distribution(expression, context, lhs) or {}
            for alt in self.rules.alternatives(lhs, expression):
                out.append(
                    Entry(
                        expression,
                        context,
                        lhs,
                        alt.rule_id,
                        alt.rhs,
                        arv.get(alt.rule_id, 0.0),
                        pd.get(alt.rule_id, 0.0),
                    )
                )
        return out

    def drift(self) -> dict[str, float | int]:
        """How far the table moved from G*: ``contexts`` (with a distribution of their
        own), ``moved`` (those whose distribution differs from G*'s), the mean and
        the largest total variation distance from G*'s distribution over all of them."""
        distances = []
        for key in self.keys():
            expression, context, lhs = key
            now, _ = self.effective_distribution(expression, context, lhs)
            before, _ = self.start.effective_distribution(expression, context, lhs)
            distances.append(total_variation(now, before))
        return {
            "updates": self.updates,
            "contexts": len(distances),
            "moved": sum(d > 0 for d in distances),
            "mean_tv": math.fsum(distances) / len(distances) if distances else 0.0,
            "max_tv": max(distances, default=0.0),
        }

    def __repr__(self) -> str:
        return (
            f"OnlineGrammar(programs={self.learning_programs}, rate={self.rate}, "
            f"updates={self.updates}, contexts={len(self._weights)})"
        )


def online_grammar(
    start: LearnedGrammar,
    programs: int,
    rate: float,
    updates: Sequence[Mapping[str, Any] | None] = (),
) -> OnlineGrammar:
    """G*+ starting from ``start`` (the sweep's G*), with ``updates`` already applied."""
    grammar = OnlineGrammar(start, programs=programs, rate=rate)
    grammar.replay_all(updates)
    return grammar
