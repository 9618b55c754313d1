"""DIR/programs.md after `snakegp report`: every best-of-run in its three forms."""

from __future__ import annotations

import json

from snakebot.gp import load_genotype
from snakebot.gp.readable import readable


def test_programs_md_lists_every_best_of_run(evolve_report):
    out = evolve_report["dir"]
    text = (out / "programs.md").read_text()
    summary = json.loads((out / "summary.json").read_text())
    assert text.startswith("# Best-of-run programs: smoke")
    assert "time` is the control step 0..59" in text  # the smoke grid: 60 steps
    for run in summary["runs"]:
        genotype = load_genotype(out / run["best_xml"])
        forms = readable(genotype, steps=60)
        heading = f"## {run['key']}: fitness {run['best_fitness']:.2f}, {run['gait']}"
        assert heading in text
        section = text.split(heading, 1)[1].split("\n## ", 1)[0]
        for form in forms.expressions():
            assert f"S-expression  {form.sexpr}\n" in section
            assert f"infix         {form.infix}\n" in section
            assert f"{form.simplified}\n" in section
            assert f"$${form.latex}$$" in section
        sexp = (out / run["best_sexp"]).read_text()
        assert forms.horizontal.sexpr in sexp and forms.vertical.sexpr in sexp


def test_report_keeps_its_other_outputs(evolve_report):
    out = evolve_report["dir"]
    assert json.loads((out / "summary.json").read_text()) == evolve_report["summary_before"]
    assert not [p.name for p in out.iterdir() if p.name.endswith(".tmp")]


def test_adapt_programs_name_damage_and_grammar(adapt_report):
    text = (adapt_report["dir"] / "programs.md").read_text()
    for arm, label in (("G", "G"), ("Gstar", "G*")):
        for k in range(2):
            assert f"## d2-{arm}-run-{k:02d}: fitness " in text
        assert f"damaged segments 3,10, arm {label}\n" in text
