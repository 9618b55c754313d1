"""Strongly typed GP over the grammar of Fig. 4: trees, operators, evaluation, formats.

See docs/gp.md for the definitions (size, depth, protected operators, ADF) and
the file formats.
"""

from __future__ import annotations

from snakebot.gp.evaluate import evaluate, evaluate_raw, evaluate_tree
from snakebot.gp.formats import (
    format_k,
    parse_sexpr,
    to_infix,
    to_sexpr,
    tree_from_xml,
    tree_to_xml,
)
from snakebot.gp.generate import FULL, GROW, derive, ramped_population, random_genotype, random_tree
from snakebot.gp.genotype import Genotype, genotype_from_sexprs, load_genotype, save_genotype
from snakebot.gp.limits import TreeLimits
from snakebot.gp.operators import crossover, mutate
from snakebot.gp.tree import Node, Step, check_derivable

__all__ = [
    "FULL",
    "GROW",
    "Genotype",
    "Node",
    "Step",
    "TreeLimits",
    "check_derivable",
    "crossover",
    "derive",
    "evaluate",
    "evaluate_raw",
    "evaluate_tree",
    "format_k",
    "genotype_from_sexprs",
    "load_genotype",
    "mutate",
    "parse_sexpr",
    "ramped_population",
    "random_genotype",
    "random_tree",
    "save_genotype",
    "to_infix",
    "to_sexpr",
    "tree_from_xml",
    "tree_to_xml",
]
