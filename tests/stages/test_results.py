"""The README's results table and docs/results.md are what `python -m stages.results` generates from the
recorded experiments of docs/results.json."""
from __future__ import annotations

from stages import results
from tests.conftest import ROOT


def test_readme_and_results_doc_are_generated_from_the_records(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert results.main(["--check"]) == 0, capsys.readouterr().err


def test_check_fails_on_a_hand_edited_table(tmp_path, monkeypatch):
    for f in ("README.md", "docs/results.md", "docs/results.json"):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text((ROOT / f).read_text())
    readme = tmp_path / "README.md"
    readme.write_text(readme.read_text().replace("| set | method |", "| set | typed |", 1))
    monkeypatch.chdir(tmp_path)
    assert results.main(["--check"]) == 1


def test_a_newer_run_replaces_the_one_before_a_change_of_the_extraction():
    def rec(texture, seed, source="video", ccr=0.9):
        return {"params": {"dataset": {"name": "kth"}, "extract": {"source": source, "shadow_texture": texture},
                           "tracking": {"seed": seed, "n_jobs": 2}, "qnt": {"m": 24}, "circle": {"r": 16},
                           "eval": {"n_jobs": 2}}, "metrics": {"s1": {"ccr_mean": ccr}}}

    old = [rec(0.3, 0), rec(0.3, 1), rec(0.3, 0, source="masks")]
    new = results.merged(old, [rec(0.15, 0, ccr=0.8)])
    assert len(new) == 3
    assert [r["params"]["extract"]["shadow_texture"] for r in new if r["params"]["tracking"]["seed"] == 0
            and r["params"]["extract"]["source"] == "video"] == [0.15]
    rival = rec(0.15, 1, ccr=0.85)
    rival["params"]["eval"]["verification"] = "rival"          # only the ROC's score differs
    assert len(results.merged(new, [rival])) == 3
    other = rec(0.15, 1)
    other["params"]["eval"]["permutations"] = 10
    assert len(results.merged(new, [other])) == 4


def test_ablation_files_are_checked_and_one_is_kept_per_dataset_and_seed(tmp_path):
    import json

    import pytest

    a, b, bad = tmp_path / "a.json", tmp_path / "b.json", tmp_path / "bad.json"
    a.write_text(json.dumps({"dataset": "kth", "seed": 0, "rows": [1]}))
    b.write_text(json.dumps({"dataset": "kth", "seed": 0, "rows": [2]}))
    bad.write_text(json.dumps([{"step": "x"}]))
    got = results.merged_ablation([{"dataset": "weizmann", "seed": 1, "rows": []}], [a, b])
    assert [(e["dataset"], e["seed"], e["rows"]) for e in got] == [("kth", 0, [2]), ("weizmann", 1, [])]
    with pytest.raises(ValueError, match="bad.json: not an ablation file"):
        results.merged_ablation([], [bad])
