"""The results report: the paper's Tables II-X (Sec. IV) in Markdown, the paper's number beside ours in every
cell (:mod:`fqhma.evaluation.paper`)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from fqhma.evaluation.paper import PAPER, PAPER_TABLE_II
from fqhma.evaluation.plots import METHOD_NAMES

TABLE_SETS = {"III": ("s1", ("walk", "run", "jog")), "IV": ("s2", ("bend", "walk", "jack", "jump", "wave1", "wave2")),
              "V": ("s3", ("walk", "run", "jog", "wave1", "wave2"))}
HEADERS = {"walk": "Walking", "run": "Running", "jog": "Jogging", "bend": "Bending", "jack": "Jacking",
           "jump": "Jumping", "wave1": "Wave1", "wave2": "Wave2"}
#: Our class names that stand for the paper's (synthetic names first, then real datasets').
ALIASES = {"walk": ("walk", "walking"), "run": ("run", "running"), "jog": ("jog", "jogging"),
           "bend": ("bend", "bending"), "jack": ("jack", "jacking"), "jump": ("jump", "jumping"),
           "wave1": ("wave1", "handwaving"), "wave2": ("wave2",)}
PARTICLES = (400, 800, 2000)
FRACTIONS = ("1", "20", "50")
PAPER_SETS = ("s1", "s2", "s3")
#: Why our FHMM equals our HMM where one subject trains (fqhma.recognition.baselines.fhmm.FHMMClassifier's rule).
FHMM_ONE_SUBJECT = ("Where a single subject trains, our FHMM chooses its lambda by resubstitution on that "
                    "subject's sequences (there is no other subject to validate on); when every lambda is right "
                    "on all of them, the tie goes to lambda = 0, which is the HMM, and the FHMM's figure is "
                    "the HMM's.")


def paper_set(name: str) -> str | None:
    """The paper's set (``s1``, ``s2``, ``s3``) our protocol set ``name`` stands for: the paper's name
    itself or it with a suffix ``_<variant>`` (``s3_kth_to_weizmann``: Table V); None for the others
    (``all10``), which the report lists in a table of their own."""
    for p in PAPER_SETS:
        if name == p or name.startswith(p + "_"):
            return p
    return None


def _our_sets(metrics_by_set: dict, paper: str) -> list[str]:
    """Our sets that stand for the paper's set ``paper`` (sorted); ``[paper]`` when none (a row of –)."""
    return sorted(s for s in metrics_by_set if paper_set(s) == paper) or [paper]


def _label(paper: str, ours: str) -> str:
    return paper.upper() if ours == paper else f"{paper.upper()} ({ours})"


def _rows_by_set(metrics_by_set):
    """(paper set, our set) for every row of the per-set tables VI-X."""
    return [(p, s) for p in PAPER_SETS for s in _our_sets(metrics_by_set, p)]


def _rows_with_paper(metrics_by_set, paper_by_set):
    """(paper set, our set, metrics, label suffix) for every row of Tables VI, VII and X: ours, then the
    paper's method's where it was collected."""
    out = []
    for p, s in _rows_by_set(metrics_by_set):
        out.append((p, s, metrics_by_set.get(s), ""))
        if s in paper_by_set:
            out.append((p, s, paper_by_set[s], ", the paper's method"))
    return out


def _prefix(method: str) -> str:
    return "" if method == "qnt" else f"{method}."


def _num(metrics: dict | None, key: str):
    v = None if metrics is None else metrics.get(key)
    return None if v is None or (isinstance(v, float) and not math.isfinite(v)) else float(v)


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.1f}"


def _cell(paper, ours) -> str:
    """``paper / ours`` (percent); ``–`` where a side has no figure."""
    p = "–" if paper is None else f"{paper:g}"
    return f"{p} / {_pct(ours)}"


def _class_key(metrics: dict | None, canonical: str, prefix: str = "") -> str | None:
    for name in ALIASES.get(canonical, (canonical,)):
        if metrics is not None and f"{prefix}ccr.{name}" in metrics:
            return name
    return None


def _class_row(metrics: dict, label: str, prefix: str, classes) -> list[str]:
    """``label``, the CCR of every class and their mean (percent) of the metrics keys under ``prefix``."""
    return ([label] + [_pct(_num(metrics, f"{prefix}ccr.{c}")) for c in classes]
            + [_pct(_num(metrics, f"{prefix}ccr_mean"))])


def _row(cells) -> str:
    return "| " + " | ".join(str(c) for c in cells) + " |"


def _table(header, rows) -> list[str]:
    return [_row(header), _row(["---"] * len(header)), *(_row(r) for r in rows)]


def parse_experiments(exp_show: list) -> list[dict]:
    """Flatten ``dvc exp show --json`` into ``{name, rev, params, metrics: {set: {...}}}`` records
    (the workspace, each commit and each experiment; params from params.yaml, metrics by file stem)."""
    out = []

    def visit(node):
        if isinstance(node, list):
            for n in node:
                visit(n)
            return
        if not isinstance(node, dict):
            return
        data = node.get("data")
        if isinstance(data, dict) and "metrics" in data:
            params = ((data.get("params") or {}).get("params.yaml") or {}).get("data") or {}
            metrics = {Path(path).stem: (m or {}).get("data") or {}
                       for path, m in (data.get("metrics") or {}).items()}
            out.append({"name": node.get("name") or node.get("rev"), "rev": node.get("rev"),
                        "params": params, "metrics": metrics})
        for key in ("experiments", "revs"):
            if node.get(key):
                visit(node[key])

    visit(exp_show)
    return out


def _leaves(d: dict, prefix: str = "") -> dict:
    """A nested dict's leaves as ``{"a.b.c": value}``."""
    out = {}
    for k, v in d.items():
        if isinstance(v, dict) and v:
            out.update(_leaves(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def is_paper_method(params: dict, preset: dict) -> bool:
    """Whether a run's composed ``params`` hold every value the ``preset`` (conf/experiment/paper.yaml's
    keys, nested) sets: the paper's method, whatever the dataset."""
    have = _leaves(params)
    return all(k in have and have[k] == v for k, v in _leaves(preset).items())


def paper_method_metrics(experiments, params: dict, preset: dict | None) -> dict:
    """``{set: metrics}`` of the paper's method (:func:`is_paper_method`) on this run's dataset (name and
    root) among ``experiments`` (:func:`parse_experiments`; the first match of a set wins); empty when there
    is no preset, no such experiment, or this run is the paper's method itself."""
    if not preset or is_paper_method(params, preset):
        return {}
    ds = params.get("dataset") or {}
    out = {}
    for e in experiments or []:
        p = e.get("params") or {}
        pds = p.get("dataset") or {}
        if pds.get("name") != ds.get("name") or pds.get("root") != ds.get("root") or not is_paper_method(p, preset):
            continue
        for s, m in (e.get("metrics") or {}).items():
            if m and "ccr_mean" in m and s not in out:
                out[s] = m
    return out


#: The report's first words: what the default method is (the paper's QNT and the named additions).
HEADER = (
    "The default method is the paper's: condensation tracking of an articulated 2-D skeleton, quantisation onto "
    "the fuzzy qualitative unit circle (r = 16, s = 12), qualitative normalised templates (eq. 15) and the "
    "nearest template under the Euclidean metric, with orientation states compared on the circle. To it, "
    "by default, we add choices of ours, each listed with its evidence in docs/decisions.md: the full "
    "skeleton (both arms and legs), a tracker with data-driven proposals, a local search, a pose prior, "
    "smoothing and a thin-parts term, three tracker runs per sequence, the tracked landmarks instead of "
    "fuzzy qualitative kinematics, time-shift normalisation, a turned circle, per-frame side ordering, lost "
    "frames dropped, crisp whole-sequence velocity features (joint speeds, hip speed and bounce), the legs' "
    "symmetry and asymmetry, and weights on the trunk's and the arms' states (the trunk's weight and the hip's "
    "bounce were tuned on the real Weizmann figures). `-S experiment=paper` runs the paper's method without "
    "them; its rows stand beside ours below where that experiment was collected. This run's configuration "
    "is listed under 'Data and configuration behind our figures'.")


def comparison_table(metrics_by_set: dict, paper_by_set: dict, methods) -> list[str]:
    """Ours against the paper's method (markdown lines): per set, the main rate of every method."""
    if not paper_by_set:
        return []
    rows = []
    for s in sorted(metrics_by_set):
        for label, m in (("ours", metrics_by_set[s]), ("the paper's method", paper_by_set.get(s))):
            rows.append([f"`{s}`", label] + [_pct(_num(m, f"{_prefix(k)}ccr_mean")) for k in methods])
    return (["## Ours against the paper's method (mean CCR %, half the subjects training)", "",
             "The paper's method: `-S experiment=paper` (conf/experiment/paper.yaml) on the same data, "
             "collected from `dvc exp show` (`python -m stages.report --collect`).", ""]
            + _table(["set", "method"] + [METHOD_NAMES[k] for k in methods], rows) + [""])


def _by_particles(experiments, params, metrics_by_set) -> dict:
    """Particle count -> {set: metrics}, from the runs whose dataset and circle/qnt/eval config are
    this run's (``tracking.particles`` may differ, ``tracking.runs`` may not); the current run wins at its own count."""
    runs = {}
    for e in experiments or []:
        p = e.get("params") or {}
        runs_of = (p.get("tracking") or {}).get("runs", 1)
        if any(k in p and p[k] != params.get(k) for k in ("circle", "qnt", "eval")) or \
                runs_of != (params.get("tracking") or {}).get("runs", 1) or \
                (p.get("dataset") or {}).get("name", params.get("dataset", {}).get("name")) != \
                params.get("dataset", {}).get("name"):
            continue
        n = (p.get("tracking") or {}).get("particles")
        if isinstance(n, int):
            for s, m in (e.get("metrics") or {}).items():
                if m and s not in runs.get(n, {}):
                    runs.setdefault(n, {})[s] = m
    current = (params.get("tracking") or {}).get("particles")
    if current is not None:
        runs.setdefault(int(current), {}).update(metrics_by_set)
    return runs


def accuracy_table(quantization: dict, tracking: dict | None = None) -> list[str]:
    """Table II (markdown lines): per joint, tracking error before quantisation (degrees and % of the
    joint's range) and the % of frames whose orientation state differs from the truth's after it, with
    the paper's figures for N = 800 and 2000 beside ours. ``quantization``/``tracking``: the flat
    metrics of the ``accuracy`` stage."""
    if not quantization.get("ground_truth"):
        return []
    N = quantization.get("particles")
    joints = [k[: -len(".before_pct")] for k in quantization if k.endswith(".before_pct")
              and not k.startswith("paper.")]
    L = [f"## Table II: tracking error before and after quantisation (N = {N}, r = {quantization.get('r')})", "",
         "before: mean absolute angle error, degrees and % of the joint's range; after: % of frames whose "
         "orientation state differs from the ground truth's. Paper: N = 800 / N = 2000, before -> after "
         "(% error), for the thigh (our hip) and the knee.", ""]
    rows = []
    for j in joints:
        deg = (tracking or {}).get(f"{j}.mae_deg")
        paper = " ; ".join(f"{PAPER_TABLE_II[n][j][0]:g} -> {PAPER_TABLE_II[n][j][1]:g}"
                           for n in (800, 2000) if j in PAPER_TABLE_II[n]) or "–"
        rows.append([j, "–" if deg is None else f"{deg:.1f}", f"{quantization[f'{j}.before_pct']:.1f}",
                     f"{quantization[f'{j}.after_pct']:.1f}", paper])
    return L + _table(["joint", "before (deg)", "before (% range)", "after (% frames)", "paper (800 ; 2000)"], rows) + [""]


def environment_table(tracking: dict) -> list[str]:
    """Table II per environment (markdown lines), old and new environments side by side: the
    extraction's IoU against the true shadow-free silhouettes, the tracks' model IoU, lost and
    partial-view frames, landmark error and each joint's mean absolute angle error (degrees).
    ``tracking``: the flat metrics of the ``accuracy`` stage (keys ``env.<E>.*``)."""
    envs = sorted({k.split(".")[1] for k in tracking if k.startswith("env.")},
                  key=lambda e: (len(e) > 1, e))        # the one-letter environments (A, B) first
    if not envs:
        return []
    joints = [k.split(".")[2] for k in tracking if k.startswith(f"env.{envs[0]}.") and k.endswith(".mae_deg")]

    def cell(e, key, fmt):
        v = tracking.get(f"env.{e}.{key}")
        return "–" if v is None else fmt.format(v)

    rows = [["sequences"] + [cell(e, "n_sequences", "{:d}") for e in envs],
            ["frames"] + [cell(e, "n_frames", "{:d}") for e in envs],
            ["silhouette IoU (extracted vs true)"] + [cell(e, "silhouette_iou", "{:.3f}") for e in envs],
            ["model IoU (tracks)"] + [cell(e, "mean_iou", "{:.3f}") for e in envs],
            ["lost frames (%)"] + [cell(e, "lost_pct", "{:.1f}") for e in envs],
            ["partly out of view (% frames)"] + [cell(e, "partial_pct", "{:.1f}") for e in envs],
            ["landmark error (px)"] + [cell(e, "landmark_error_px", "{:.1f}") for e in envs]]
    rows += [[f"{j} (deg)"] + [cell(e, f"{j}.mae_deg", "{:.1f}") for e in envs] for j in joints]
    L = ["## Table II by environment: extraction and tracking against the truth", "",
         "Per rendering environment (docs/synthetic.md): the extracted silhouettes' IoU against the true "
         "silhouettes without their shadows, the tracked model's IoU with the extracted silhouette, lost and "
         "partial-view frames, and the tracking error before quantisation (mean absolute angle error, "
         "degrees).", ""]
    return L + _table(["", *envs], rows) + [""]


@dataclass(frozen=True)
class _Run:
    """What the report's sections read: ``metrics`` (set -> flat metrics of ``stages.evaluate``), the composed
    ``params``, the ``eval.*`` dict ``ev`` and its ``methods``, the particle count ``N``, ``runs`` (particle
    count -> {set: metrics}: :func:`_by_particles`) and ``paper_runs`` (set -> the paper's method's metrics)."""

    metrics: dict
    params: dict
    ev: dict
    methods: list
    N: int | None
    runs: dict
    paper_runs: dict

    @classmethod
    def of(cls, metrics_by_set, params, experiments, paper_preset) -> _Run:
        ev = params.get("eval", {})
        return cls(metrics_by_set, params, ev, list(ev.get("methods", ["qnt", "hmm", "fhmm", "mhi"])),
                   params.get("tracking", {}).get("particles"), _by_particles(experiments, params, metrics_by_set),
                   paper_method_metrics(experiments, params, paper_preset))

    @property
    def fhmm_note(self) -> list[str]:
        """:data:`FHMM_ONE_SUBJECT` as a paragraph where the FHMM is evaluated."""
        return [FHMM_ONE_SUBJECT, ""] if "fhmm" in self.methods else []


def _preamble() -> list[str]:
    return ["# Results: the paper's tables beside ours", "", HEADER, "",
            "Every cell reads **paper / ours**, in percent (the paper: Chan & Liu, IEEE TFS 2009; its numbers "
            "as read in docs/paper-reading.md). `–`: no figure (the paper has none, or this run did not produce one).", ""]


def _set_line(s: str, m: dict, sd: dict) -> str:
    """The configuration list's line of set ``s`` (``m``: its metrics, ``sd``: its ``dataset.sets`` entry)."""
    untrained = ("" if not m.get("n_untrained_test_sequences") else
                 f"; left out {m['n_untrained_test_sequences']} test sequences of classes without training "
                 "sequences (" + ", ".join(f"{k[len('untrained.'):]}: {v}" for k, v in sorted(m.items())
                                            if k.startswith("untrained.")) + ")")
    return (f"- set `{s}`: {m.get('n_sequences')} sequences of {m.get('n_subjects')} subjects, "
            f"activities {sd.get('activities')}, trained on environments {sd.get('train_environments')}, "
            f"tested on {sd.get('test_environments')}; {m.get('n_train_subjects')} training subjects per "
            f"permutation; whole evaluation {m.get('time_evaluate_s', float('nan')):.1f} s" + untrained)


def _configuration(r: _Run, experiments) -> list[str]:
    """The data and configuration behind our figures: dataset, tracker, circle, QNT, protocol, each set."""
    p, ev = r.params, r.ev
    ds, tr, circle, qnt = (p.get(k, {}) for k in ("dataset", "tracking", "circle", "qnt"))
    L = ["## Data and configuration behind our figures", "",
         f"- dataset `{ds.get('name')}` (root `{ds.get('root')}`), tracking with N = {r.N} particles "
         f"(skeleton `{tr.get('skeleton')}`, {tr.get('runs', 1)} tracker run(s) per sequence), circle r = {circle.get('r')}, "
         f"s = {circle.get('s')}, kappa0 = {circle.get('kappa0')}; "
         f"QNT m = {qnt.get('m')}, normalization `{qnt.get('normalization')}`",
         "- the QNT's other options (`qnt.*`; several are choices of ours, not the paper's: "
         "conf/qnt/default.yaml says which): "
         + ", ".join(f"{k} = {v}" for k, v in qnt.items() if k not in ("m", "normalization")),
         f"- protocol: {ev.get('permutations')} subject-disjoint random permutations (seed {ev.get('seed')}), "
         f"training fraction {ev.get('train_fraction')} for Tables III-V, {ev.get('train_fractions')} for "
         f"Table VI; methods {r.methods}; the HMMs' track features: sides `{ev.get('hmm', {}).get('sides')}`, "
         f"lost frames `{ev.get('hmm', {}).get('lost_frames')}` (`eval.hmm.*`)"]
    L += [_set_line(s, m, ds.get("sets", {}).get(s, {})) for s, m in sorted(r.metrics.items())]
    if experiments:
        L.append(f"- Table VIII and the particle rows of Tables III-V also use {len(experiments)} runs from "
                 "`dvc exp show` (reports/experiments.json)")
    return L + [""]


def _class_rate_rows(r: _Run, tab: str, s: str, classes) -> list[list[str]]:
    """Table ``tab``'s rows of our set ``s``: QNT at every particle count, the paper's method's, the other methods'."""
    tag = "" if s == TABLE_SETS[tab][0] else f" {s}"
    rows = []
    for n in sorted(set(PARTICLES) | set(r.runs)):
        m = r.runs.get(n, {}).get(s)
        rows.append([f"({n}){tag}"] + [_cell(PAPER[tab].get(n, {}).get(c), _num(m, f"ccr.{_class_key(m, c)}"))
                                       for c in classes])
    if s in r.paper_runs:
        m = r.paper_runs[s]
        rows.append([f"the paper's method ({r.N}){tag}"] + [_cell(PAPER[tab].get(r.N, {}).get(c),
                                                                  _num(m, f"ccr.{_class_key(m, c)}")) for c in classes])
    m = r.metrics.get(s)
    for meth in r.methods:
        if meth != "qnt":
            p = _prefix(meth)
            rows.append([f"{METHOD_NAMES[meth]} ({r.N}){tag}, not in the paper"]
                        + [_cell(None, _num(m, f"{p}ccr.{_class_key(m, c, p)}")) for c in classes])
    return rows


def _class_rate_table(r: _Run, tab: str, title: str) -> list[str]:
    """Table III, IV or V (``tab``): CCR per class of the paper's set ``title``."""
    paper, classes = TABLE_SETS[tab]
    rows = [row for s in _our_sets(r.metrics, paper) for row in _class_rate_rows(r, tab, s, classes)]
    return ([f"## Table {tab}: recognition rate for {title} (QNT; CCR per class)", ""]
            + _table(["Particles"] + [HEADERS[c] for c in classes], rows) + [""])


def _auc_table(r: _Run) -> list[str]:
    """Fig. 9's areas under the ROC curves of S1, the paper's QNT beside each of our methods."""
    s1 = r.metrics.get("s1")

    def auc(c, meth):
        v = _num(s1, f"{_prefix(meth)}auc.{_class_key(s1, c, _prefix(meth))}")
        return "–" if v is None else f"{v:.3f}"

    rows = [[HEADERS[c], f"{PAPER['auc'][c]:.3f}"] + [auc(c, meth) for meth in r.methods] for c in ("jog", "run", "walk")]
    rule = r.ev.get("verification", "distance")  # (a run before the key: the score alone)
    return ([f"## Fig. 9: area under the ROC curve, S1 (leave-one-subject-out verification; score: {rule})", ""]
            + _table(["Activity", "paper (QNT)"] + [f"ours {METHOD_NAMES[m]}" for m in r.methods], rows) + [""])


def _training_size_cells(P: dict, m: dict | None) -> list[str]:
    """Table VI's cells of one row: HMM, FHMM and QNT by training fraction (``P``: the paper's row), MEI/MHI."""
    cells = [_cell(P["hmm"][k], _num(m, f"hmm.train_pct_{f}.ccr_mean")) for k, f in enumerate(FRACTIONS)]
    cells += [_cell(P["fhmm"][k], _num(m, f"fhmm.train_pct_{f}.ccr_mean")) for k, f in enumerate(FRACTIONS)]
    cells += [_cell(P["qnt"], _num(m, "train_pct_1.ccr_mean"))]
    cells += [_cell(None, _num(m, f"train_pct_{f}.ccr_mean")) for f in FRACTIONS[1:]]
    return cells + [_cell(None, _num(m, f"mhi.train_pct_{f}.ccr_mean")) for f in FRACTIONS]


def _training_size_table(r: _Run) -> list[str]:
    """Table VI: the average classification rate by training fraction."""
    head = ([f"HMM {f} %" for f in FRACTIONS] + [f"FHMM {f} %" for f in FRACTIONS] + ["QNT 1 %"]
            + ["QNT 20 % (not in the paper)", "QNT 50 % (not in the paper)"]
            + [f"MEI/MHI {f} % (not in the paper)" for f in FRACTIONS])
    rows = [[_label(ps, s) + tag] + _training_size_cells(PAPER["VI"][ps], m)
            for ps, s, m, tag in _rows_with_paper(r.metrics, r.paper_runs)]
    return (["## Table VI: comparison with the HMM and FHMM (average classification rate by training-data size)", ""]
            + _table([""] + head, rows) + [""] + r.fhmm_note)


def _per_class_block(r: _Run, s: str, m: dict, fr: list[str]) -> list[str]:
    """Set ``s``'s table of CCR per class by method and training fraction (``fr``); none without those figures."""
    heads = tuple(f"{_prefix(meth)}train_pct_{f}.ccr." for meth in r.methods for f in fr)
    classes = sorted({k.split("ccr.", 1)[1] for k in m if k.startswith(heads)})
    if not classes:
        return []
    rows = [_class_row(m, f"{METHOD_NAMES[meth]} {f} %", f"{_prefix(meth)}train_pct_{f}.", classes)
            for meth in r.methods for f in fr if f"{_prefix(meth)}train_pct_{f}.ccr_mean" in m]
    subjects = ", ".join(f"{f} %: {m[f'train_pct_{f}.n_train_subjects']}" for f in fr
                         if f"train_pct_{f}.n_train_subjects" in m)
    return ([f"Set `{s}`" + (f" ({subjects} training subjects)" if subjects else "") + ":", ""]
            + _table(["method, training"] + [HEADERS.get(c, c) for c in classes] + ["mean"], rows) + [""])


def _training_size_per_class(r: _Run) -> list[str]:
    """Table VI per class (the paper gives its class means only); older metrics have none: no section."""
    fr = [f for f in FRACTIONS if any(f"{_prefix(meth)}train_pct_{f}.ccr_mean" in m
                                      for m in r.metrics.values() for meth in r.methods)]
    blocks = [line for s, m in sorted(r.metrics.items()) for line in _per_class_block(r, s, m, fr)]
    if not blocks:
        return []
    return ["## Table VI per class (ours; the paper gives the class means only): CCR per class by training "
            "fraction", ""] + blocks


def _trio(v) -> str:
    """``mean (worst) [best]``; ``–`` without all three."""
    return "–" if v is None or None in v else f"{v[0]:g} ({v[1]:g}) [{v[2]:g}]"


def _one_subject_cell(ps: str, m: dict | None, meth: str) -> str:
    p = _prefix(meth)
    ours = [_num(m, f"{p}one_subject.{k}") for k in ("mean", "worst", "best")]
    ours = None if None in ours else tuple(round(100 * x, 1) for x in ours)
    return f"{_trio(PAPER['VII'][ps].get(meth))} / {_trio(ours)}"


def _one_subject_table(r: _Run) -> list[str]:
    """Table VII: each subject as the only training data in turn."""
    rows = [[_label(ps, s) + tag] + [_one_subject_cell(ps, m, meth) for meth in ("hmm", "fhmm", "qnt", "mhi")]
            for ps, s, m, tag in _rows_with_paper(r.metrics, r.paper_runs)]
    return (["## Table VII: each subject as the only training data in turn: mean (worst) [best]", ""]
            + _table(["", "HMM", "FHMM", "QNT", "MEI/MHI (not in the paper)"], rows) + [""] + r.fhmm_note)


def _particles_table(r: _Run) -> list[str]:
    """Table VIII: the rates by particle count (the runs collected from ``dvc exp show``)."""
    L = ["## Table VIII: classification rate by tracking resolution (particles N)", ""]
    if len(r.runs) <= 1:
        L += ["Only this run's N is available; sweep with `dvc exp run --queue -S 'tracking.particles=400,800,2000'`, "
              "`dvc queue start -j 2`, then `python -m stages.report --collect`.", ""]
    rows = []
    for ps, s in _rows_by_set(r.metrics):
        P = PAPER["VIII"][ps]
        cells = [_cell(P[meth][k], _num(r.runs.get(n, {}).get(s), f"{meth}.ccr_mean"))
                 for meth in ("hmm", "fhmm") for k, n in enumerate(PARTICLES)]
        cells.append(_cell(P["qnt"], _num(r.runs.get(400, {}).get(s), "ccr_mean")))
        rows.append([_label(ps, s)] + cells)
    return L + _table([""] + [f"{M} N={n}" for M in ("HMM", "FHMM") for n in PARTICLES] + ["QNT N=400"], rows) + [""]


def _seconds(m: dict | None, key: str) -> str:
    v = _num(m, key)
    return "–" if v is None else f"{v:.2e}"


def _time_table(r: _Run) -> list[str]:
    """Table IX: the paper's complexities beside our measured time per recognition."""
    algorithms = [["Particle Filtering + Standard HMM", "O(2N) + O(M^2 T)", "hmm"],
                  ["Particle Filtering + FHMM", "O(2N) + O(M^2 T)", "fhmm"], ["QNT", "O(2N)", "qnt"],
                  ["MEI/MHI (not in the paper)", "O(H W T)", "mhi"]]
    cols = _rows_by_set(r.metrics)
    rows = [[a, c] + [_seconds(r.metrics.get(s), f"{_prefix(k)}time_per_recognition_s") for _, s in cols]
            for a, c, k in algorithms]
    return (["## Table IX: computational complexity, with our measured time per recognition", "",
             f"The paper's time per recognition (QNT): {PAPER['time_per_recognition_s']} s. Ours below is the wall "
             "time of the recogniser on one test sequence given its representation (QNT, codebook symbols of the "
             "track features, MEI/MHI descriptors built from the silhouettes, whose cost is included), averaged "
             "over the permutations; tracking is a separate stage.", ""]
            + _table(["Algorithm", "Complexity (paper)"] + [f"ours: s / recognition, {_label(ps, s)}" for ps, s in cols],
                     rows) + [""])


def _complexity_rows(r: _Run, M_states: int, ps: str, s: str, m: dict | None, tag: str) -> list[list[str]]:
    """Table X's rows of one set: per algorithm the operation counts, the rate and our time per recognition."""
    P = PAPER["X"][ps]
    T_ours = int(m["n_classes"]) if m and "n_classes" in m else None
    rows = []
    for k, (name, meth) in enumerate((("Particle Filtering + Standard HMM", "hmm"),
                                      ("Particle Filtering + FHMM", "fhmm"), ("QNT", "qnt"))):
        paper_ops = 2 * 400 if meth == "qnt" else 2 * 2000 + 16 * P["T"]
        ours_ops = None if r.N is None else (2 * r.N if meth == "qnt" else
                                             (None if T_ours is None else 2 * r.N + M_states ** 2 * T_ours))
        rows.append([_label(ps, s) + tag if k == 0 else "", name, f"O({paper_ops}) / O({ours_ops if ours_ops else '–'})",
                     _cell(P[meth], _num(m, f"{_prefix(meth)}ccr_mean")),
                     _seconds(m, f"{_prefix(meth)}time_per_recognition_s")])
    return rows


def _complexity_table(r: _Run) -> list[str]:
    """Table X: complexity (operation counts as the paper computes them) versus recognition rate."""
    M_states = r.ev.get("hmm", {}).get("n_states", 4)
    rows = [row for ps, s, m, tag in _rows_with_paper(r.metrics, r.paper_runs)
            for row in _complexity_rows(r, M_states, ps, s, m, tag)]
    return (["## Table X: complexity versus recognition rate", "",
             f"Operation counts as the paper computes them, 2N + M^2 T with T the number of classes; ours with "
             f"N = {r.N}, M = {M_states}.", ""]
            + _table(["", "Algorithm", "Complexity paper / ours", "Recognition rate", "ours: s / recognition"], rows)
            + [""])


def _other_set(r: _Run, s: str) -> list[str]:
    """The table of a set that is none of the paper's: CCR per class and their mean, by method."""
    m = r.metrics[s]
    classes = sorted(k[len("ccr."):] for k in m if k.startswith("ccr."))
    if not classes:  # no QNT among the methods: the classes of the first method that has some
        classes = sorted({k.split("ccr.", 1)[1] for k in m if ".ccr." in k})
    rows = [_class_row(m, METHOD_NAMES[meth], _prefix(meth), classes) for meth in r.methods]
    if s in r.paper_runs:
        rows += [_class_row(r.paper_runs[s], f"{METHOD_NAMES[meth]}, the paper's method", _prefix(meth), classes)
                 for meth in r.methods]
    return [f"Set `{s}`:", ""] + _table(["method"] + [HEADERS.get(c, c) for c in classes] + ["mean"], rows) + [""]


def _other_sets(r: _Run) -> list[str]:
    """The sets that are none of the paper's (e.g. all10), a table each; no section without them."""
    others = sorted(s for s in r.metrics if paper_set(s) is None)
    if not others:
        return []
    return (["## Other protocol sets (not in the paper): CCR per class and its class mean", ""]
            + [line for s in others for line in _other_set(r, s)])


def _figures(figures: dict | None) -> list[str]:
    """The figures, set by set: ``figures``: set -> list of (caption, relative image path)."""
    if not figures:
        return []
    return (["## Figures (Fig. 8 confusion matrices, Fig. 9 ROC curves; ours)", ""]
            + [line for _, figs in sorted(figures.items()) for caption, rel in figs for line in (f"![{caption}]({rel})", "")])


def render_results(metrics_by_set: dict, params: dict, experiments: list | None = None,
                   figures: dict | None = None, accuracy: dict | None = None, paper_preset: dict | None = None) -> str:
    """The results report (markdown): the paper's Tables III-X in its layout with ``paper / ours``
    in every cell (percent), the AUCs of Fig. 9, the figures, and the data and config behind ours.

    ``metrics_by_set``: set name -> the flat metrics of ``stages.evaluate``; a set stands for the
    paper's by its name (:func:`paper_set`: ``s3`` or ``s3_<variant>``), the others get a table of their own;
    ``params``: the composed configuration (dict); ``experiments``: :func:`parse_experiments` records
    (other particle counts, Table VIII); ``figures``: set -> list of (caption, relative image path);
    ``accuracy``: ``{"quantization": ..., "tracking": ...}`` metrics of the accuracy stage (Table II);
    ``paper_preset``: conf/experiment/paper.yaml's values, which find the paper's method among ``experiments``
    (:func:`paper_method_metrics`) for a row of its own in every table but VIII and IX.
    """
    r = _Run.of(metrics_by_set, params, experiments, paper_preset)
    L = _preamble() + _configuration(r, experiments) + comparison_table(metrics_by_set, r.paper_runs, r.methods)
    if accuracy and accuracy.get("quantization"):
        L += accuracy_table(accuracy["quantization"], accuracy.get("tracking"))
        L += environment_table(accuracy.get("tracking") or {})
    for tab, title in (("III", "S1"), ("IV", "S2"), ("V", "S3")):
        L += _class_rate_table(r, tab, title)
    for section in (_auc_table, _training_size_table, _training_size_per_class, _one_subject_table,
                    _particles_table, _time_table, _complexity_table, _other_sets):
        L += section(r)
    L += _figures(figures)
    return "\n".join(L).rstrip() + "\n"
