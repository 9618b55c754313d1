"""benchmarks/comparisons.py: which tests are confirmatory, and the exploratory family
Holm-corrected, on the committed results and with a lead confirmation added."""

from __future__ import annotations

import json
import shutil

from benchmark_helpers import load_benchmark

from snakebot.analysis.stats import holm_adjusted


def test_the_paper_s_four_levels_are_confirmatory_and_the_rest_one_corrected_family():
    comparisons = load_benchmark("comparisons")
    tests, missing = comparisons.collect()
    decisive = [t for t in tests if t["source"] == "decisive" and t["confirmatory"]]
    assert sorted(t["damage"] for t in decisive) == [1, 2, 4, 8]
    assert all(t["test"] == "G* - G, final" for t in decisive)
    lead = [t for t in tests if t["source"] == "lead" and t["confirmatory"]]
    assert len(lead) == (0 if any(m.startswith("lead") for m in missing) else 1)
    assert all(t["source"] in ("decisive", "lead") for t in tests if t["confirmatory"])
    exploratory = [t for t in tests if not t["confirmatory"]]
    expected = holm_adjusted([t["p"] for t in exploratory])  # one family, all of them
    assert [t["p_holm"] for t in exploratory] == expected
    for t in tests:
        judged = t["p"] if t["confirmatory"] else t["p_holm"]
        assert t["significant"] == (judged < comparisons.ALPHA)


def test_the_declared_lead_test_joins_the_confirmatory_ones(tmp_path):
    comparisons = load_benchmark("comparisons")
    lead = load_benchmark("lead_confirmation")
    # the committed results without the lead's test, then with a made-up one
    without = tmp_path / "without"
    shutil.copytree(comparisons.REPLICATION, without)
    shutil.rmtree(without / "confirm-damage1", ignore_errors=True)
    replication = tmp_path / "replication"
    shutil.copytree(without, replication)
    g = [1.30 + 0.01 * k for k in range(40)]
    gstar = [x + (0.02 if k % 3 else -0.01) for k, x in enumerate(g)]
    data = {"new_auc": lead.tests(g, gstar), "new_final": lead.tests(g, g[::-1])}
    (replication / "confirm-damage1").mkdir(exist_ok=True)
    (replication / "confirm-damage1" / "confirmation.json").write_text(json.dumps(data))
    before, missing_before = comparisons.collect(without)
    assert any(m.startswith("lead") for m in missing_before)
    assert not any(t["source"] == "lead" for t in before)
    tests, missing = comparisons.collect(replication)
    assert not any(m.startswith("lead") for m in missing)
    (declared,) = [t for t in tests if t["source"] == "lead" and t["confirmatory"]]
    assert declared["pairs"] == 40 and declared["p"] == data["new_auc"]["wilcoxon_p"]
    # the secondary test joins the exploratory family, which grows by one
    family = [t for t in tests if not t["confirmatory"]]
    assert len(family) == len([t for t in before if not t["confirmatory"]]) + 1


def test_the_committed_lead_test_is_what_its_committed_summaries_give():
    lead = load_benchmark("lead_confirmation")
    replication = load_benchmark("comparisons").REPLICATION
    committed = json.loads((replication / "confirm-damage1" / "confirmation.json").read_text())
    new = lead.pairs(replication / "confirm-damage1" / "summary.json")
    earlier = lead.pairs(replication / "paper" / "adapt" / "summary.json")
    assert len(new["auc"][0]) == lead.NEW_PAIRS
    assert committed["new_auc"] == json.loads(json.dumps(lead.tests(*new["auc"])))
    pooled = [earlier["final"][i] + new["final"][i] for i in (0, 1)]
    assert committed["pooled_final"] == json.loads(json.dumps(lead.tests(*pooled)))
    assert committed["result"].startswith("not confirmed")  # p >= 0.05, as written up
