"""The results document (fqhma.evaluation.summary): rows by method and seed, mean ± sd, the README's cut."""
from __future__ import annotations

import statistics

import pytest

from fqhma.evaluation import summary as S

OURS = {"tracking": {"seed": 0, "runs": 3, "n_jobs": 2}, "qnt": {"m": 24}, "circle": {"r": 16}, "eval": {"n_jobs": 2}}
PAPER = {"tracking": {"seed": 0, "runs": 1, "n_jobs": 2}, "qnt": {"m": 24}, "circle": {"r": 16}, "eval": {"n_jobs": 2}}
PRESETS = {"ours": OURS, "paper": PAPER}


def _record(seed, runs=3, qnt=0.9, hmm=0.8, n_jobs=1, m=24, rev="abcdef123"):
    p = {"dataset": {"name": "weizmann", "sets": {"s2": {}}}, "extract": {"source": "masks"},
         "tracking": {"seed": seed, "runs": runs, "n_jobs": n_jobs}, "qnt": {"m": m}, "circle": {"r": 16},
         "eval": {"n_jobs": 1}}
    m = {"ccr_mean": qnt, "hmm.ccr_mean": hmm, "ccr.walk": qnt, "ccr.jack": 1.0, "time_evaluate_s": 10.0 + seed}
    return {"params": p, "metrics": {"s2": m}, "rev": rev, "machine": "cpu, 2 cores"}


def _method(r):
    return S.method_of(r["params"], PRESETS)


def test_method_ignores_the_seed_and_worker_counts_only():
    assert _method(_record(3, n_jobs=7)) == "ours"
    r = _record(2)
    r["params"]["eval"]["verification"] = "distance"     # the ROC's score: not another method
    assert _method(r) == "ours"
    r["params"]["eval"]["permutations"] = 10
    assert _method(r) is None
    assert _method(_record(1, runs=1)) == "paper"
    assert _method(_record(0, m=12)) is None


def test_rows_group_seeds_and_the_table_gives_mean_and_sd():
    recs = [_record(0, qnt=0.90), _record(1, qnt=0.95), _record(2, qnt=0.85), _record(0, runs=1, qnt=0.7),
            _record(1, qnt=0.10)]  # seed 1 twice: the first record counts
    grouped = S.rows(recs, _method)
    assert [m["ccr_mean"] for m in grouped[("weizmann", "masks", "s2", "ours")]] == [0.90, 0.95, 0.85]
    table = "\n".join(S.main_table(grouped))
    v = [90.0, 95.0, 85.0]
    assert f"| 3 | {statistics.mean(v):.1f} ± {statistics.stdev(v):.1f} |" in table
    assert "| Weizmann S2, official masks | the paper | 1 | 70.0 |" in table
    ours_row = next(line for line in table.splitlines() if "| ours |" in line)
    assert ours_row.endswith("| – | – |")  # no FHMM or MEI/MHI figure recorded


def test_render_cut_and_splice():
    doc = S.render([_record(0), _record(1, qnt=0.8)], _method)
    table = S.cut(doc)
    assert table.startswith(S.BEGIN) and table.endswith(S.END) and "Weizmann S2" in table
    assert "abcdef1" in doc and "| jack | walk |" in doc and "cpu, 2 cores" in doc
    readme = f"intro\n{S.BEGIN}\nold\n{S.END}\nrest\n"
    assert S.splice(readme, table) == f"intro\n{table}\nrest\n"
    with pytest.raises(ValueError, match="results:begin"):
        S.splice("no markers", table)


def test_view_table_gives_each_part_over_the_seeds():
    def rec(seed, lost):
        r = _record(seed)
        r["params"]["extract"]["source"] = "video"
        r["params"]["dataset"]["name"] = "kth"
        r["metrics"]["tracking"] = {"view.mean_iou": 0.6 + 0.1 * seed, "view.mean_iou_whole": 0.7, "view.lost_pct": lost, "view.lost_whole_pct": 1.0,
                                    "view.edge_pct": 30.0, "view.empty_pct": 20.0,
                                    "env.d2.view.mean_iou": 0.5, "env.d2.view.lost_pct": 2 * lost,
                                    "env.d2.view.lost_whole_pct": 4.0, "env.d2.view.edge_pct": 1.0,
                                    "env.d2.view.empty_pct": 0.0}
        return r
    masks = _record(2)  # official masks: no video silhouettes, left out
    masks["metrics"]["tracking"] = {"view.lost_pct": 99.0}
    lines = S.view_table([rec(0, 10.0), rec(1, 20.0), masks], _method)
    assert lines[0] == "#### kth, ours (2 seeds)"
    assert f"| all | 0.65 ± {statistics.stdev([0.6, 0.7]):.2f} | 0.70 ± 0.00 | 15.0 ± {statistics.stdev([10.0, 20.0]):.1f} |" in lines[4]
    assert lines[5].startswith("| d2 | 0.50 ± 0.00 | – | 30.0 ± 14.1 | 4.0 ± 0.0 |")  # (no whole-body figure recorded)
    assert "99.0" not in "\n".join(lines)


def test_truth_table_gives_each_environment_per_source_over_the_seeds():
    def rec(seed, source, knee):
        r = _record(seed)
        r["params"]["extract"]["source"] = source
        r["params"]["dataset"]["name"] = "synthetic"
        r["metrics"]["tracking"] = {"ground_truth": True, "env.A.silhouette_iou": 0.9, "env.A.knee.mae_deg": knee,
                                    "env.indoor.silhouette_iou": 0.4 if source == "video" else 1.0,
                                    "env.indoor.knee.mae_deg": 3 * knee, "env.indoor.landmark_error_px": 12.0}
        return r
    no_truth = _record(3)  # Weizmann: no ground truth, left out
    no_truth["metrics"]["tracking"] = {"env.weizmann.knee.mae_deg": 1.0}
    lines = S.truth_table([rec(1, "masks", 4.0), rec(0, "video", 5.0), rec(1, "video", 7.0), no_truth], _method)
    heads = [x for x in lines if x.startswith("####")]
    assert heads == ["#### ours, silhouettes from video (2 seeds)", "#### ours, true silhouettes (1 seeds)"]
    video = lines[lines.index(heads[0]):lines.index(heads[1])]
    knee = [h for _, h, _ in S.TRUTH_COLUMNS].index("knee, deg") + 1
    cells = lambda row: [c.strip() for c in row.strip("|").split("|")]  # noqa: E731
    a = cells(next(x for x in video if x.startswith("| A |")))
    indoor = cells(next(x for x in video if x.startswith("| indoor |")))
    assert a[1] == "0.90 ± 0.00" and a[knee] == f"6.0 ± {statistics.stdev([5.0, 7.0]):.1f}"
    assert indoor[1] == "0.40 ± 0.00" and indoor[knee] == f"18.0 ± {statistics.stdev([15.0, 21.0]):.1f}"
    assert indoor[-1] == "12.00 ± 0.00" and a[-1] == "–"
    true = cells(next(x for x in lines[lines.index(heads[1]):] if x.startswith("| indoor |")))
    assert true[1] == "1.00" and true[knee] == "12.0"
    # another synthetic set (here more subjects) is its own table, never averaged in; an environment
    # recorded by one seed only still has its row
    wild = rec(0, "video", 9.0)
    wild["params"]["synthetic"] = {"subjects": 12}
    wild["metrics"]["tracking"]["env.scale.silhouette_iou"] = 0.6
    lines = S.truth_table([rec(0, "video", 5.0), wild, rec(1, "video", 7.0)], _method)
    heads = [x for x in lines if x.startswith("####")]
    assert len(heads) == 2 and all(", synthetic set " in h for h in heads), heads
    assert {h.rsplit("(", 1)[1] for h in heads} == {"2 seeds)", "1 seeds)"}
    one = lines[lines.index(next(h for h in heads if "1 seeds" in h)):]
    assert any(x.startswith("| scale | 0.60 |") for x in one)
    assert cells(next(x for x in one if x.startswith("| A |")))[knee] == "9.0"


def test_sets_table_names_the_true_silhouettes_and_puts_them_after_the_video():
    def rec(source, method_runs, qnt):
        r = _record(0, runs=method_runs, qnt=qnt)
        r["params"]["dataset"] = {"name": "synthetic", "sets": {"s1": {}}}
        r["params"]["extract"]["source"] = source
        r["metrics"] = {"s1": r["metrics"]["s2"]}
        return r
    grouped = S.rows([rec("masks", 3, 0.99), rec("video", 1, 0.6), rec("video", 3, 0.95)], _method)
    body = S.main_table(grouped)[2:]
    assert [x.split(" | ")[0:2] for x in body] == [["| synthetic s1 (walk, jog, run)", "ours"],
                                                  ["| synthetic s1 (walk, jog, run)", "the paper"],
                                                  ["| synthetic s1 (walk, jog, run), true silhouettes", "ours"]]


def test_person_tables_give_each_person_over_the_seeds():
    recs = []
    for seed, a in ((0, 1.0), (1, 0.5)):
        r = _record(seed)
        r["metrics"]["s2"].update({"loso.ido.ccr": a, "loso.ido.n": 4, "loso.eli.ccr": 1.0, "loso.eli.n": 3,
                                   "loso.ccr_mean": (a + 1.0) / 2, "hmm.loso.ido.ccr": 0.25})
        recs.append(r)
    lines = S.person_tables(S.rows(recs, _method))
    assert lines[0] == "#### Weizmann S2, official masks, ours"
    assert lines[4] == "| eli | 3 | 100.0 ± 0.0 | – | – | – |"
    assert lines[5].startswith(f"| ido | 4 | 75.0 ± {statistics.stdev([100.0, 50.0]):.1f} | 25.0 ± 0.0 |")
    assert lines[6].startswith("| mean |  | 87.5 ± 17.7 |")


def test_ablation_table_gives_each_step_over_each_datasets_seeds():
    def entry(ds, seed, rates, full=None):
        rows = [{"step": "paper's method", "anchor": "a", "tracks": "paper", "runs": 1, "rates": rates},
                {"step": "+ full skeleton", "anchor": "b", "tracks": "full", "runs": 1,
                 "rates": {s: full for s in rates}}]
        return {"dataset": ds, "seed": seed, "rows": rows}

    entries = [entry("weizmann", 0, {"s2": 30.0, "all10": 10.0}), entry("weizmann", 1, {"s2": 40.0, "all10": 20.0}),
               entry("kth", 0, {"s1": 33.0}, full=50.0)]
    lines = S.ablation_table(entries)
    assert lines[0] == "| step | tracks | Weizmann S2 (2 seeds) | all 10 (2 seeds) | KTH S1 (1 seed) |"
    sd = statistics.stdev([30.0, 40.0])
    assert lines[2] == f"| paper's method ([why](decisions.md#a)) | paper, 1 run | 35.0 ± {sd:.1f} | 15.0 ± {sd:.1f} | 33.0 |"
    assert lines[3] == "| + full skeleton ([why](decisions.md#b)) | full, 1 run | – | – | 50.0 |"
    assert "## The ablation" in S.render([_record(0)], _method, entries)
