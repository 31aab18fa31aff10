"""The results document: every recorded experiment's metrics in one place (``docs/results.md``).

A *record* is one pipeline run: ``{"name", "params" (its params.yaml), "metrics" ({file stem: metrics}),
"machine"}``, as :func:`fqhma.evaluation.report.parse_experiments` reads them from ``dvc exp show --json``.
Records are grouped into *rows* by dataset, extraction and method (``ours``: the default configuration,
``paper``: ``experiment=paper``, judged by the keys that preset sets); the tracker's seed is what varies
within a row, and a row's figure is the mean ± standard deviation over its seeds. Nothing here reads files.
"""
from __future__ import annotations

import hashlib
import json
import math
from collections import defaultdict

METHODS = (("qnt", "QNT", ""), ("hmm", "HMM", "hmm."), ("fhmm", "FHMM", "fhmm."), ("mhi", "MEI/MHI", "mhi."))
#: What a set of each dataset is called in the tables.
SET_LABELS = {
    ("synthetic", "s1"): "synthetic s1 (walk, jog, run)",
    ("synthetic", "s2"): "synthetic s2 (bend, walk, jack, jump, wave1, wave2)",
    ("synthetic", "s3"): "synthetic s3 (templates from environment A, tested on B)",
    ("weizmann", "s2"): "Weizmann S2",
    ("weizmann", "all10"): "Weizmann, all 10 actions",
    ("kth", "s1"): "KTH S1 (walk, jog, run)",
}
#: Keys that tell runs of one row apart without making them different methods.
SEED_KEY = ("tracking", "seed")
#: Keys that change a record's ROC areas and nothing the tables give (the rates): runs that differ only
#: in them are runs of one method (each record keeps its own value in its params).
ROC_ONLY_KEYS = (("eval", "verification"),)


def incidental(path: tuple) -> bool:
    """Whether the key at ``path`` changes neither what a run computes nor the rates the tables give: a
    worker count, or one of :data:`ROC_ONLY_KEYS`."""
    return path[-1] == "n_jobs" or path in ROC_ONLY_KEYS
BEGIN, END = "<!-- results:begin -->", "<!-- results:end -->"


def _get(d: dict, path):
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d


def _leaves(d: dict, prefix=()):
    """``(path, value)`` of every leaf of a nested dict."""
    for k, v in d.items():
        if isinstance(v, dict) and v:
            yield from _leaves(v, prefix + (k,))
        else:
            yield prefix + (k,), v


def method_of(params: dict, presets: dict) -> str | None:
    """The name of the preset (``{"ours": composed params, "paper": ...}``) whose every tracking, circle,
    qnt and eval value the record's params equal, the tracker's seed and the :func:`incidental` keys
    aside; else None."""
    def key(p):
        return {path: v for path, v in _leaves({g: p.get(g) or {} for g in ("tracking", "circle", "qnt", "eval")})
                if path != SEED_KEY and not incidental(path)}

    mine = key(params)
    for name, preset in presets.items():
        if key(preset) == mine:
            return name
    return None


def rows(records: list, method) -> dict:
    """``{(dataset, source, set, method): [metrics of each seed, in seed order]}`` over the records whose
    ``method(record)`` is not None; a seed recorded twice counts once (the first record)."""
    out = defaultdict(dict)
    for r in records:
        p = r.get("params") or {}
        method_name = method(r)
        if method_name is None:
            continue
        ds = _get(p, ("dataset", "name"))
        source = _get(p, ("extract", "source")) or "video"
        seed = _get(p, SEED_KEY)
        for s in (_get(p, ("dataset", "sets")) or {}):
            m = (r.get("metrics") or {}).get(s)
            if m and "ccr_mean" in m:
                out[(ds, source, s, method_name)].setdefault(seed, m)
    return {k: _in_seed_order(v) for k, v in out.items()}


def _in_seed_order(by_seed: dict) -> list:
    """The values of ``{seed: metrics}`` in seed order (an unknown seed, None, last)."""
    return [by_seed[k] for k in sorted(by_seed, key=lambda x: (x is None, x))]


def _stat(values) -> str:
    v = [100.0 * x for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    if not v:
        return "–"
    if len(v) == 1:
        return f"{v[0]:.1f}"
    mean = sum(v) / len(v)
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1))
    return f"{mean:.1f} ± {sd:.1f}"


def _label(ds, source, s) -> str:
    base = SET_LABELS.get((ds, s), f"{ds} {s}")
    if source != "masks":
        return base
    return base + (", true silhouettes" if ds == "synthetic" else ", official masks")


def _order(key):
    ds, source, s, method = key
    return (["synthetic", "weizmann", "kth"].index(ds) if ds in ("synthetic", "weizmann", "kth") else 9,
            ds, s, source != "video", method != "ours")


def main_table(grouped: dict) -> list[str]:
    """The sets' table: one row per set and method, the CCR (%) of every recogniser, mean ± sd over seeds."""
    lines = ["| set | method | seeds | " + " | ".join(n for _, n, _ in METHODS) + " |",
             "|---|---|---|" + "---|" * len(METHODS)]
    for key in sorted(grouped, key=_order):
        ds, source, s, method = key
        ms = grouped[key]
        cells = [_stat([m.get(f"{pre}ccr_mean") for m in ms]) for _, _, pre in METHODS]
        lines.append(f"| {_label(ds, source, s)} | {'ours' if method == 'ours' else 'the paper'} | {len(ms)} | "
                     + " | ".join(cells) + " |")
    return lines


def seed_table(grouped: dict) -> list[str]:
    """The QNT's CCR (%) of each tracker seed, per set and method."""
    lines = ["| set | method | QNT per tracker seed |", "|---|---|---|"]
    for key in sorted(grouped, key=_order):
        ds, source, s, method = key
        per = ", ".join(f"{100 * m['ccr_mean']:.1f}" for m in grouped[key])
        lines.append(f"| {_label(ds, source, s)} | {'ours' if method == 'ours' else 'the paper'} | {per} |")
    return lines


def class_tables(grouped: dict) -> list[str]:
    """Per set: one row per recogniser and method, one column per class, CCR (%) mean ± sd over seeds."""
    out = []
    for key in sorted(grouped, key=_order):
        ds, source, s, method = key
        ms = grouped[key]
        classes = sorted({k[4:] for k in ms[0] if k.startswith("ccr.")})
        if not classes:
            continue
        out += [f"#### {_label(ds, source, s)}, {'ours' if method == 'ours' else 'the paper'}", "",
                "| recogniser | " + " | ".join(classes) + " |", "|---|" + "---|" * len(classes)]
        for _, name, pre in METHODS:
            cells = [_stat([m.get(f"{pre}ccr.{c}") for m in ms]) for c in classes]
            if any(c != "–" for c in cells):
                out.append(f"| {name} | " + " | ".join(cells) + " |")
        out.append("")
    return out


def person_tables(grouped: dict) -> list[str]:
    """Per real set and method: leave-one-subject-out, person by person (``loso.<subject>.ccr``), one
    row per person, one column per recogniser, mean ± sd over the tracker seeds."""
    out = []
    for key in sorted(grouped, key=_order):
        ds, source, s, method = key
        ms = grouped[key]
        people = sorted({k.split(".")[1] for k in ms[0] if k.startswith("loso.") and k.endswith(".ccr")})
        if ds == "synthetic" or not people:
            continue
        out += [f"#### {_label(ds, source, s)}, {'ours' if method == 'ours' else 'the paper'}", "",
                "| person | sequences | " + " | ".join(n for _, n, _ in METHODS) + " |",
                "|---|---|" + "---|" * len(METHODS)]
        for who in people + ["mean"]:
            k = "ccr_mean" if who == "mean" else f"{who}.ccr"
            n = "" if who == "mean" else str(ms[0].get(f"loso.{who}.n", "–"))
            out.append(f"| {who} | {n} | " + " | ".join(_stat([m.get(f"{pre}loso.{k}") for m in ms])
                                                     for _, _, pre in METHODS) + " |")
        out.append("")
    return out


#: Columns of :func:`view_table`: the tracking metric (``metrics/tracking.json``) and its header.
VIEW_COLUMNS = (("view.mean_iou", "model IoU"), ("view.mean_iou_whole", "model IoU, whole body in view"),
                ("view.lost_pct", "lost, % of frames"),
                ("view.lost_whole_pct", "lost, % of frames with a whole body"),
                ("view.edge_pct", "body partly in view, %"), ("view.empty_pct", "no silhouette, %"))


def _num(values, scale: float = 1.0, digits: int = 1) -> str:
    v = [scale * x for x in values if isinstance(x, (int, float)) and math.isfinite(x)]
    if not v:
        return "–"
    if len(v) == 1:
        return f"{v[0]:.{digits}f}"
    mean = sum(v) / len(v)
    sd = math.sqrt(sum((x - mean) ** 2 for x in v) / (len(v) - 1))
    return f"{mean:.{digits}f} ± {sd:.{digits}f}"


def view_table(records: list, method) -> list[str]:
    """Per dataset (video silhouettes) and method: the drawn model against what each frame shows, overall,
    per activity and per environment (scenario), mean ± sd over the tracker seeds recorded."""
    groups = defaultdict(dict)
    for r in records:
        p, m = r.get("params") or {}, (r.get("metrics") or {}).get("tracking") or {}
        name = method(r)
        if name is None or "view.lost_pct" not in m or (_get(p, ("extract", "source")) or "video") != "video":
            continue
        groups[(_get(p, ("dataset", "name")), name, _synthetic_variant(p))].setdefault(_get(p, SEED_KEY), m)
    labels = _variant_labels(groups)
    out = []
    for key, by_seed in sorted(groups.items(), key=lambda kv: (str(kv[0][0]), kv[0][1] != "ours", kv[0][2])):
        ds, name, _ = key
        ms = _in_seed_order(by_seed)
        parts = sorted({k.rsplit(".view.", 1)[0] for m in ms for k in m if ".view." in k})
        out += [f"#### {ds}, {'ours' if name == 'ours' else 'the paper'}{labels[key]} ({len(ms)} seeds)", "",
                "| frames | " + " | ".join(h for _, h in VIEW_COLUMNS) + " |", "|---|" + "---|" * len(VIEW_COLUMNS)]
        for part in [""] + parts:
            pre = f"{part}." if part else ""
            cells = [_num([m.get(pre + k) for m in ms],
                          digits=2 if k.startswith("view.mean_iou") else 1) for k, _ in VIEW_COLUMNS]
            label = part.replace("activity.", "").replace("env.", "") if part else "all"
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
    return out


#: Columns of :func:`truth_table` (Table II of Sec. III-B, with the silhouettes' own error first):
#: ``metrics/tracking.json`` key (after ``env.<E>.``), header, digits.
TRUTH_COLUMNS = (("silhouette_iou", "silhouette IoU against truth", 2), ("mean_iou", "model IoU", 2),
                 ("lost_pct", "lost, %", 1), ("trunk.mae_deg", "trunk, deg", 1),
                 ("shoulder.mae_deg", "shoulder, deg", 1), ("elbow.mae_deg", "elbow, deg", 1),
                 ("hip.mae_deg", "hip, deg", 1), ("knee.mae_deg", "knee, deg", 1),
                 ("landmark_error_px", "landmarks, px", 2))
#: How :func:`truth_table` names a silhouette source.
TRUTH_SOURCES = {"video": "silhouettes from video", "masks": "true silhouettes"}


def _synthetic_variant(params: dict) -> str:
    """What tells apart two synthetic sets of the same method: a digest of ``synthetic.*`` (worker
    counts aside) and the protocol sets; '' for the other datasets."""
    if _get(params, ("dataset", "name")) != "synthetic":
        return ""
    syn = {k: v for k, v in (params.get("synthetic") or {}).items() if k != "n_jobs"}
    blob = json.dumps({"synthetic": syn, "sets": _get(params, ("dataset", "sets"))}, sort_keys=True, default=str)
    return hashlib.sha1(blob.encode()).hexdigest()[:8]


def _variant_labels(keys) -> dict:
    """``{key: ''}`` where a group's (dataset or method, source) has one synthetic variant, else
    ``{key: ', synthetic set <digest>'}``: runs of different synthetic data are never averaged."""
    count = defaultdict(set)
    for k in keys:
        count[k[:-1]].add(k[-1])
    return {k: (f", synthetic set {k[-1]}" if len(count[k[:-1]]) > 1 else "") for k in keys}


def truth_table(records: list, method) -> list[str]:
    """Per method and silhouette source of the records with ground truth (the synthetic set): the
    tracking error against truth per environment, mean ± sd over the tracker seeds recorded. The true
    silhouettes' rows are the tracker's own error; the gap to the video's rows is the extraction's."""
    groups = defaultdict(dict)
    for r in records:
        p, m = r.get("params") or {}, (r.get("metrics") or {}).get("tracking") or {}
        name = method(r)
        if name is None or not m.get("ground_truth"):
            continue
        source = _get(p, ("extract", "source")) or "video"
        groups[(name, source, _synthetic_variant(p))].setdefault(_get(p, SEED_KEY), m)
    labels = _variant_labels(groups)
    out = []
    for key, by_seed in sorted(groups.items(), key=lambda kv: (kv[0][0] != "ours", kv[0][1] != "video", kv[0][2])):
        name, source, _ = key
        ms = _in_seed_order(by_seed)
        envs = sorted({k.split(".")[1] for m in ms for k in m if k.startswith("env.") and k.endswith(".silhouette_iou")},
                      key=lambda e: (len(e) > 1, e))
        out += [f"#### {'ours' if name == 'ours' else 'the paper'}, {TRUTH_SOURCES.get(source, source)}"
                f"{labels[key]} ({len(ms)} seeds)", "",
                "| environment | " + " | ".join(h for _, h, _ in TRUTH_COLUMNS) + " |",
                "|---|" + "---|" * len(TRUTH_COLUMNS)]
        for env in envs:
            cells = [_num([m.get(f"env.{env}.{k}") for m in ms], digits=d) for k, _, d in TRUTH_COLUMNS]
            out.append(f"| {env} | " + " | ".join(cells) + " |")
        out.append("")
    return out


def timing_table(grouped: dict, machines: dict) -> list[str]:
    """Seconds of one set's whole evaluation (every recogniser, every fraction), per set, with the machine."""
    lines = ["| set | method | evaluation, s | machine |", "|---|---|---|---|"]
    for key in sorted(grouped, key=_order):
        ds, source, s, method = key
        t = [m["time_evaluate_s"] for m in grouped[key] if "time_evaluate_s" in m]
        if t:
            lines.append(f"| {_label(ds, source, s)} | {'ours' if method == 'ours' else 'the paper'} | "
                         f"{min(t):.1f}–{max(t):.1f} | {machines.get(key, '–')} |")
    return lines


def render(records: list, method, ablation: list = ()) -> str:
    """``docs/results.md``: the sets' table, the seeds, the classes and the timings of ``records``, each
    record's method (``ours``, ``paper`` or None: left out) given by ``method(record)``, and the ablation
    of ``ablation`` (:func:`ablation_table`)."""
    grouped = rows(records, method)
    machines = {}
    for key in grouped:
        ds, source, _, name = key
        for r in records:
            p = r.get("params") or {}
            if (r.get("machine") and method(r) == name and _get(p, ("dataset", "name")) == ds
                    and (_get(p, ("extract", "source")) or "video") == source):
                machines.setdefault(key, r["machine"])
    head = ["# Results", "",
            "Generated by `python -m stages.results` from the recorded experiments in `docs/results.json`; do",
            "not edit. Correct classification rates (%), 50 subject-disjoint permutations, mean ± standard",
            "deviation over the tracker seeds recorded (`seeds`). *ours* is the default configuration, *the paper*",
            "is `experiment=paper` (docs/decisions.md lists what differs).", "",
            f"Code of the records (commits): {', '.join(_revs(records, method)) or '–'}.", ""]
    return "\n".join(head + ["## The sets", "", BEGIN, *main_table(grouped), END, "",
                             "## The tracker's seeds", "", *seed_table(grouped), "",
                             "## Class by class", "", *class_tables(grouped),
                             "## Person by person", "",
                             "Leave-one-subject-out on the real sets: each person recognised with every other person's",
                             "sequences as the templates (`loso.<person>.ccr` of the evaluate stage's metrics).", "",
                             *(person_tables(grouped) or ["No record has these figures yet.", ""]),
                             "## Tracking on video", "",
                             "The drawn model's IoU with each frame's silhouette and the frames the tracker marks lost",
                             "(`metrics/tracking.json`, `view.*`; a whole body is a silhouette clear of the image's",
                             "border).", "", *(view_table(records, method) or ["No record has these figures yet.", ""]),
                             "## Tracking against truth", "",
                             "Table II of the paper per synthetic environment (`metrics/tracking.json`, `env.<E>.*`):",
                             "the silhouettes against the true ones (the body without its cast shadow), and the tracked",
                             "joint angles (mean absolute error) and landmarks against the rendered pose. On the true",
                             "silhouettes (`extract=masks`) the error is the tracker's alone.", "",
                             *(truth_table(records, method) or ["No record has these figures yet.", ""]),
                             "## The ablation", "",
                             "From the paper's method to ours, one choice at a time, cumulatively (`benchmarks/ablation.py`;",
                             "docs/decisions.md#ablation gives the order and the track tables): the QNT's rate, mean ± sd over",
                             "the tracker seeds recorded (`docs/ablation.json`).", "",
                             *(ablation_table(list(ablation)) if ablation else ["No ablation recorded yet."]), "",
                             "## Time", "", *timing_table(grouped, machines), ""])


#: Short column labels of the ablation table, in its order.
ABLATION_COLUMNS = (("synthetic", "s1", "synthetic s1"), ("synthetic", "s2", "s2"), ("synthetic", "s3", "s3"),
                    ("weizmann", "s2", "Weizmann S2"), ("weizmann", "all10", "all 10"), ("kth", "s1", "KTH S1"))


def ablation_table(entries: list) -> list[str]:
    """The ablation (``benchmarks/ablation.py --json``: ``{"dataset", "seed", "rows"}`` per dataset and
    tracker seed) as one table: a row per step, a column per set, mean ± sd of the QNT's rate over the
    seeds recorded for that dataset (``–``: not measured)."""
    by_ds = defaultdict(dict)
    for e in entries:
        by_ds[e["dataset"]].setdefault(e["seed"], e["rows"])
    steps, found = [], defaultdict(list)  # found: (dataset, step) -> that step's row of each seed
    for ds, seeds in by_ds.items():
        for rows_ in seeds.values():
            for r in rows_:
                found[(ds, r["step"])].append(r)
                if (r["step"], r["anchor"]) not in steps:
                    steps.append((r["step"], r["anchor"]))
    cols = [c for c in ABLATION_COLUMNS if c[0] in by_ds]
    head = [f"{label} ({len(by_ds[ds])} seed{'s' if len(by_ds[ds]) > 1 else ''})" for ds, _, label in cols]
    out = ["| step | tracks | " + " | ".join(head) + " |", "|---|---|" + "---|" * len(cols)]
    for step, anchor in steps:
        first = next((found[(ds, step)][0] for ds, _, _ in cols if found[(ds, step)]), None)
        tracks = "" if first is None else f"{first['tracks']}, {first['runs']} run{'s' if first['runs'] > 1 else ''}"
        cells = [_stat([r["rates"][s] / 100.0 for r in found[(ds, step)] if r["rates"].get(s) is not None])
                 for ds, s, _ in cols]
        out.append(f"| {step} ([why](decisions.md#{anchor})) | {tracks} | " + " | ".join(cells) + " |")
    return out


def _revs(records, method) -> list[str]:
    return sorted({str(r["rev"])[:7] for r in records if r.get("rev") and method(r) is not None})


def cut(document: str) -> str:
    """The sets' table of a rendered document, markers included (what the README shows)."""
    a, b = document.index(BEGIN), document.index(END) + len(END)
    return document[a:b]


def splice(readme: str, table: str) -> str:
    """``readme`` with its marked table replaced by ``table``; a README without the markers is refused."""
    if BEGIN not in readme or END not in readme:
        raise ValueError(f"README: no {BEGIN} ... {END} block to put the results table in")
    a, b = readme.index(BEGIN), readme.index(END) + len(END)
    return readme[:a] + table + readme[b:]
