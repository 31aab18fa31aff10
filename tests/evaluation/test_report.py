"""Results report (fqhma.evaluation.report, stages.report): the paper's numbers beside ours in every cell."""
from __future__ import annotations

import json
import re

import numpy as np
import pytest
from omegaconf import OmegaConf

from fqhma.evaluation.protocol import n_training_subjects
from fqhma.evaluation.paper import PAPER
from fqhma.evaluation.plots import plot_confusions, plot_rocs
from fqhma.evaluation.report import parse_experiments, render_results
from stages.report import run
from tests.conftest import ROOT

SETS = {"s1": ("walk", "jog", "run"), "s2": ("bend", "walk", "jack", "jump", "wave1", "wave2"),
        "s3": ("walk", "jog", "run", "wave1", "wave2")}


def _metrics(offset=0.0):
    out = {}
    for k, (s, classes) in enumerate(SETS.items()):
        m = {"n_sequences": 50, "n_subjects": 9, "n_classes": len(classes), "n_train_subjects": 4,
             "time_evaluate_s": 12.5}
        for j, meth in enumerate(("", "hmm.", "fhmm.", "mhi.")):
            base = 0.5 + 0.1 * j + 0.01 * k + offset
            m[f"{meth}ccr_mean"] = base
            for i, c in enumerate(classes):
                m[f"{meth}ccr.{c}"] = base + 0.001 * i
                m[f"{meth}auc.{c}"] = 0.9 + 0.01 * i
            for f in ("1", "20", "50"):
                m[f"{meth}train_pct_{f}.ccr_mean"] = base + 0.02 * int(f) / 50
                for i, c in enumerate(classes):
                    m[f"{meth}train_pct_{f}.ccr.{c}"] = base + 0.02 * int(f) / 50 + 0.001 * i
            m[f"{meth}one_subject.mean"], m[f"{meth}one_subject.worst"], m[f"{meth}one_subject.best"] = base, base - 0.1, base + 0.1
            m[f"{meth}time_per_recognition_s"] = 1e-4 * (j + 1)
        for f in ("1", "20", "50"):
            m[f"train_pct_{f}.n_train_subjects"] = n_training_subjects(9, int(f) / 100)
        out[s] = m
    return out


def _params(particles=400, name="synthetic"):
    p = OmegaConf.to_container(OmegaConf.load(ROOT / "params.yaml"), resolve=True)
    p["tracking"]["particles"] = particles
    p["dataset"]["name"] = name
    return p


def _table(text, title):
    block = text.split(f"## Table {title}")[1].split("\n## ")[0]
    return [line for line in block.splitlines() if line.startswith("| ")]


def test_every_cell_has_the_papers_number_beside_ours():
    text = render_results(_metrics(), _params())
    options = next(line for line in text.splitlines() if line.startswith("- the QNT's other options"))
    assert "sides = " in options and "arm_weight = " in options and "hip_vertical_weight = " in options
    assert "asymmetry_weight = " in options
    protocol = next(line for line in text.splitlines() if line.startswith("- protocol:"))
    assert "sides `sorted`" in protocol and "lost frames `drop`" in protocol  # the HMMs' features
    assert "m = 24," not in options  # m and normalization are on the line before
    t3 = _table(text, "III")
    assert t3[2] == "| (400) | 80 / 50.0 | 81 / 50.2 | 92 / 50.1 |"  # walk, run, jog columns; our jog is index 1
    assert t3[3].startswith("| (800) | 82 / – |")
    t4 = _table(text, "IV")
    assert t4[2] == "| (400) | " + " | ".join(f"100 / {50 + 1 + 0.1 * i:.1f}" for i in (0, 1, 2, 3, 4, 5)) + " |"
    t6 = _table(text, "VI")
    s2 = t6[3].split(" | ")
    assert s2[1:8] == ["62 / 61.0", "88 / 61.8", "91 / 63.0", "70 / 71.0", "91 / 71.8", "100 / 73.0", "100 / 51.0"]
    t7 = _table(text, "VII")
    assert "54 (38) [88] / 60 (50) [70]" in t7[2]
    t8 = _table(text, "VIII")
    assert t8[2].split(" | ")[1:3] == ["38 / 60.0", "78 / –"]
    for tab, rows in PAPER["VI"].items():
        assert all(f"{v:g} / " in text for v in rows["hmm"])
    assert "0.966" in text and "0.010591" in text
    t10 = _table(text, "X")
    assert "O(4048) / O(848)" in t10[2] and "82 / 60.0" in t10[2]


def test_particle_sweeps_from_dvc_exp_show_fill_table_viii():
    runs_now = _params()["tracking"]["runs"]

    def node(name, particles, offset, dataset="synthetic", runs=runs_now):
        return {"rev": name, "name": name, "data": {
            "params": {"params.yaml": {"data": {"tracking": {"particles": particles, "runs": runs},
                                                "dataset": {"name": dataset}}}},
            "metrics": {f"metrics/{s}.json": {"data": m} for s, m in _metrics(offset).items()}}}
    show = [{"rev": "workspace", "name": None, **node("workspace", 400, 0.0), "experiments": None},
            {**node("main", 400, 0.0), "experiments": [
                {"revs": [node("exp-a", 800, 0.2)], "name": "exp-a"},
                {"revs": [node("exp-b", 2000, 0.3, dataset="weizmann")], "name": "exp-b"},
                {"revs": [node("exp-c", 2000, 0.4, runs=runs_now + 1)], "name": "exp-c"}]}]
    recs = parse_experiments(json.loads(json.dumps(show)))
    assert [r["name"] for r in recs] == ["workspace", "main", "exp-a", "exp-b", "exp-c"]
    assert recs[2]["params"]["tracking"]["particles"] == 800 and set(recs[2]["metrics"]) == set(SETS)
    text = render_results(_metrics(), _params(), recs)
    t8 = _table(text, "VIII")
    # neither the weizmann run nor the one of another tracker-run count is mixed in
    assert t8[2].split(" | ")[1:4] == ["38 / 60.0", "78 / 80.0", "82 / –"]
    t3 = _table(text, "III")
    assert t3[3] == "| (800) | 82 / 70.0 | 81 / 70.2 | 92 / 70.1 |"


def test_stage_writes_results_with_figures(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    cfg = OmegaConf.load(ROOT / "params.yaml")
    with pytest.raises(FileNotFoundError, match="metrics"):
        run(cfg, [])
    (tmp_path / "metrics").mkdir()
    (tmp_path / "metrics" / "s2.json").write_text(json.dumps(_metrics()["s2"]))
    classes = list(SETS["s2"])
    plot_confusions(tmp_path / "plots" / "s2" / "confusion.png",
                    {"qnt": np.eye(6, dtype=int) * 5, "hmm": np.ones((6, 6), int)}, classes)
    plot_rocs(tmp_path / "plots" / "s2" / "roc.png",
              {"qnt": {c: (np.array([0, 0, 1]), np.array([0, 1, 1]), 1.0) for c in classes}})
    run(cfg, [])
    text = (tmp_path / "reports" / "results.md").read_text()
    assert "![s2: confusion](../plots/s2/confusion.png)" in text and "![s2: roc](../plots/s2/roc.png)" in text
    assert re.search(r"\| S2 \| 62 / 61\.0 \|", text) and "| S1 | 54 / – |" in text
    assert (tmp_path / "plots" / "s2" / "roc.png").read_bytes()[:4] == b"\x89PNG"


def test_table_ii_puts_the_papers_figures_beside_ours():
    from fqhma.evaluation.report import accuracy_table

    q = {"ground_truth": True, "particles": 800, "r": 16, "hip.before_pct": 5.25, "hip.after_pct": 40.0,
         "knee.before_pct": 6.0, "knee.after_pct": 45.5}
    lines = accuracy_table(q, {"hip.mae_deg": 14.2, "knee.mae_deg": 19.0})
    assert lines[0].startswith("## Table II") and "N = 800" in lines[0]
    hip = next(x for x in lines if x.startswith("| hip "))
    assert "14.2" in hip and "5.2" in hip and "40.0" in hip and "6.5 -> 0" in hip and "5.1 -> 0" in hip
    assert accuracy_table({"ground_truth": False}) == []


def test_sets_of_other_names_map_to_the_papers_tables():
    """S3 as two directions (s3_<variant>) both go to Table V and the S3 rows; other sets (all10)
    get a table of their own; a class with no rate (null) reads –."""
    from fqhma.evaluation.report import paper_set

    assert [paper_set(s) for s in ("s1", "s3", "s3_kth_to_weizmann", "s2_x", "all10", "s30")] == \
        ["s1", "s3", "s3", "s2", None, None]
    base = _metrics()
    k2w = dict(base["s3"], **{"ccr.jog": None, "ccr.wave1": None, "ccr.walk": 0.86, "ccr.run": 0.5})
    w2k = dict(base["s3"], **{"ccr.walk": 0.75, "n_untrained_test_sequences": 8, "untrained.jog": 8})
    for k in [k for k in w2k if k.endswith("ccr.jog")]:
        del w2k[k]
    all10 = {"n_sequences": 63, "ccr_mean": 0.7, "ccr.skip": 0.25, "ccr.side": 0.5, "hmm.ccr.skip": 0.125}
    text = render_results({"s1": base["s1"], "s3_kth_to_weizmann": k2w, "s3_weizmann_to_kth": w2k,
                           "all10": all10}, _params())
    t5 = _table(text, "V")
    assert "| (400) s3_kth_to_weizmann | 86 / 86.0 | 81 / 50.0 | 92 / – | 100 / – |" in "\n".join(t5)
    assert any(r.startswith("| (400) s3_weizmann_to_kth | 86 / 75.0 |") for r in t5)
    assert any(r.startswith("| HMM (400) s3_weizmann_to_kth, not in the paper |") for r in t5)
    t6 = _table(text, "VI")
    assert [r.split(" | ")[0] for r in t6[2:]] == ["| S1", "| S2", "| S3 (s3_kth_to_weizmann)", "| S3 (s3_weizmann_to_kth)"]
    assert "left out 8 test sequences of classes without training sequences (jog: 8)" in text
    other = text.split("## Other protocol sets")[1].split("\n## ")[0]
    assert "Set `all10`:" in other and "| QNT | 50.0 | 25.0 | 70.0 |" in other and "| HMM | – | 12.5 | – |" in other
    assert "S3 (s3_weizmann_to_kth)" in _table(text, "IX")[0] and "| S3 (s3_kth_to_weizmann) |" in "\n".join(_table(text, "X"))


def test_table_vi_per_class_has_every_method_and_fraction():
    m = _metrics()
    text = render_results(m, _params())
    block = text.split("## Table VI per class")[1].split("\n## ")[0]
    assert "Set `s2` (1 %: 1, 20 %: 2, 50 %: 5 training subjects):" in block
    s2 = block.split("Set `s2`")[1].split("Set `")[0]
    rows = [line for line in s2.splitlines() if line.startswith("| ")]
    # header: the classes sorted by name, then the class mean
    assert rows[0] == "| method, training | Bending | Jacking | Jumping | Walking | Wave1 | Wave2 | mean |"
    assert len(rows) == 2 + 4 * 3  # four methods, three fractions
    for line in rows[2:]:
        label, *cells = [c.strip() for c in line.strip("|").split("|")]
        meth, frac = label.rsplit(" ", 2)[0], label.rsplit(" ", 2)[1]
        p = {"QNT": "", "HMM": "hmm.", "FHMM": "fhmm.", "MEI/MHI": "mhi."}[meth]
        want = [m["s2"][f"{p}train_pct_{frac}.ccr.{c}"] for c in sorted(SETS["s2"])]
        want.append(m["s2"][f"{p}train_pct_{frac}.ccr_mean"])
        assert cells == [f"{100 * v:.1f}" for v in want], line
    # a set without some methods' figures has no rows for them; a missing rate reads –
    part = {s: dict(d) for s, d in m.items()}
    part["s2"] = {k: v for k, v in m["s2"].items() if not k.startswith(("fhmm.", "mhi."))}
    part["s2"]["hmm.train_pct_1.ccr.jump"] = None
    s2 = render_results(part, _params()).split("## Table VI per class")[1].split("Set `s2`")[1].split("Set `")[0]
    rows = [line for line in s2.splitlines() if line.startswith("| ")]
    assert [r.split(" | ")[0] for r in rows[2:]] == ["| QNT 1 %", "| QNT 20 %", "| QNT 50 %",
                                                     "| HMM 1 %", "| HMM 20 %", "| HMM 50 %"]
    assert rows[5].split(" | ")[3] == "–"  # HMM 1 %, the third class (Jumping)
    # a run without the per-class figures (older metrics) leaves the table out
    old = {s: {k: v for k, v in d.items() if not re.search(r"train_pct_\d+\.ccr\.", k)} for s, d in m.items()}
    assert "## Table VI per class" not in render_results(old, _params())


def test_tables_vi_and_vii_say_why_the_fhmm_equals_the_hmm_where_one_subject_trains():
    from fqhma.evaluation.report import FHMM_ONE_SUBJECT

    text = render_results(_metrics(), _params())
    for title in ("VI: comparison", "VII"):
        block = text.split(f"## Table {title}")[1].split("\n## ")[0]
        assert FHMM_ONE_SUBJECT in block
    p = _params()
    p["eval"]["methods"] = ["qnt", "hmm"]  # no FHMM evaluated: nothing to explain
    assert FHMM_ONE_SUBJECT not in render_results(_metrics(), p)


def test_table_ii_by_environment_sets_old_and_new_side_by_side():
    from fqhma.evaluation.report import environment_table

    t = {"env.A.n_sequences": 4, "env.A.silhouette_iou": 0.91, "env.A.mean_iou": 0.85, "env.A.hip.mae_deg": 9.5,
         "env.indoor.n_sequences": 3, "env.indoor.silhouette_iou": 0.55, "env.indoor.hip.mae_deg": 21.0,
         "env.B.n_sequences": 2, "env.B.hip.mae_deg": 11.0}
    lines = environment_table(t)
    assert lines[0].startswith("## Table II by environment")
    head = next(x for x in lines if x.startswith("|  |"))
    assert head.split("|")[2:5] == [" A ", " B ", " indoor "]
    sil = next(x for x in lines if x.startswith("| silhouette IoU"))
    assert "0.910" in sil and "0.550" in sil and "–" in sil
    assert "| hip (deg) | 9.5 | 11.0 | 21.0 |" in lines
    assert environment_table({"mean_iou": 0.8}) == []


def test_the_papers_method_gets_a_row_beside_ours_in_every_table():
    from fqhma.evaluation.report import is_paper_method

    preset = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "experiment" / "paper.yaml"))
    ours = _params()
    paper = json.loads(json.dumps(ours))
    for group, values in preset.items():
        for k, v in values.items():
            paper[group][k] = v if not isinstance(v, dict) else {**paper[group].get(k, {}), **v}
    assert is_paper_method(paper, preset) and not is_paper_method(ours, preset)
    other_data = json.loads(json.dumps(paper))
    other_data["dataset"]["name"] = "weizmann"
    recs = [{"name": "paper-w", "params": other_data, "metrics": {"s1": _metrics(0.3)["s1"]}},
            {"name": "paper", "params": paper, "metrics": _metrics(-0.2)}]
    text = render_results(_metrics(), ours, recs, paper_preset=preset)
    comp = [line for line in text.split("## Ours against the paper's method")[1].split("\n## ")[0].splitlines()
            if line.startswith("| ")]
    # ours then the paper's method (not the other dataset's run), every method's main rate
    assert comp[2] == "| `s1` | ours | 50.0 | 60.0 | 70.0 | 80.0 |"
    assert comp[3] == "| `s1` | the paper's method | 30.0 | 40.0 | 50.0 | 60.0 |"
    row = next(r for r in _table(text, "III") if r.startswith("| the paper's method (400) |"))
    assert row.split(" | ")[1].endswith("/ 30.0")  # walk: the paper's figure / the paper's method's
    for title in ("VI", "VII", "X"):
        assert any("S2, the paper's method" in row for row in _table(text, title)), title
    # without the experiment, or when this run is the paper's method, no such rows
    assert "Ours against" not in render_results(_metrics(), ours, recs[:1], paper_preset=preset)
    assert "Ours against" not in render_results(_metrics(), paper, recs, paper_preset=preset)
    assert render_results(_metrics(), ours).startswith("# Results")


def test_the_sections_come_in_order_each_where_its_figures_are():
    """Every section of the report, in order, with all inputs given (the paper's method collected,
    Table II's accuracy, a set of no paper's, figures); with none of them, only the sections that need
    nothing but this run's metrics, in the same order."""
    preset = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "experiment" / "paper.yaml"))
    ours = _params()
    paper = json.loads(json.dumps(ours))
    for group, values in preset.items():
        for k, v in values.items():
            paper[group][k] = v if not isinstance(v, dict) else {**paper[group].get(k, {}), **v}
    metrics = {**_metrics(), "all10": {"n_sequences": 63, "ccr_mean": 0.7, "ccr.skip": 0.25}}
    recs = [{"name": "paper", "params": paper, "metrics": _metrics(-0.2)}]
    accuracy = {"quantization": {"ground_truth": True, "particles": 400, "r": 16, "hip.before_pct": 5.0,
                                 "hip.after_pct": 40.0},
                "tracking": {"hip.mae_deg": 14.2, "env.A.n_sequences": 4, "env.A.hip.mae_deg": 9.5}}
    figures = {"s1": [("s1: roc", "../plots/s1/roc.png")]}
    full = render_results(metrics, ours, recs, figures, accuracy, preset)
    heads = [line[3:].split(":")[0].split(" (")[0] for line in full.splitlines() if line.startswith("## ")]
    always_before = ["Data and configuration behind our figures"]
    always = ["Table III", "Table IV", "Table V", "Fig. 9", "Table VI", "Table VI per class", "Table VII",
              "Table VIII", "Table IX", "Table X"]
    assert heads == always_before + ["Ours against the paper's method", "Table II", "Table II by environment"] + \
        always + ["Other protocol sets", "Figures"]
    assert full.startswith("# Results") and full.count("\n# ") == 0 and full.endswith("\n") and not full.endswith("\n\n")
    assert full.index("![s1: roc](../plots/s1/roc.png)") > full.index("## Figures")
    bare = render_results(_metrics(), ours)
    assert [line[3:].split(":")[0].split(" (")[0] for line in bare.splitlines() if line.startswith("## ")] == \
        always_before + always
