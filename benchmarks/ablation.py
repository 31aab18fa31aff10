"""From the paper's method to ours, one choice at a time: the QNT's mean CCR on every protocol set.

The steps are cumulative (each keeps the ones above it), in the pipeline's order from the tracker to the
metric, except the tracker's runs, which come last: they multiply the tracking's cost and ensemble any
QNT, so every other step can be measured on one run's tracks (run 0 of a three-run track table is the
one-run track). Steps that change only the circle, the QNT or the evaluation reuse the tracks; the
tracker's steps need their own track tables, given as ``NAME=PATH`` (the track stage's
``data/tracks.parquet`` of a run with that configuration):

* ``paper``: ``experiment=paper`` (half skeleton, plain condensation, one run);
* ``full``: ``experiment=paper tracking.skeleton=full`` (both arms and legs, plain condensation);
* ``ours``: the defaults (``tracking.runs`` 3, or 1: then the last step is left out).

After the steps, check rows change one key of ours with one run (the orientation distance, the offset).

A step whose track table is not given is left out (printed as ``-``). Each figure is the pipeline's
main rate (``ccr_mean`` of ``metrics/<set>.json``): 50 subject-disjoint permutations, half the
training subjects, ``eval.seed``; the QNT as the ``quantize`` and ``qnt`` stages build it, recognised as
the ``evaluate`` stage does.

    python benchmarks/ablation.py --params params.yaml paper=A/data/tracks.parquet \\
        full=B/data/tracks.parquet ours=C/data/tracks.parquet [--json out.json]

``--params``: a composed params.yaml of the dataset (its ``dataset.sets``, ``eval``); the steps' values
are those below, not the file's.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

#: The paper's method (conf/experiment/paper.yaml) for the circle and the QNT.
PAPER_CIRCLE = {"r": 16, "s": 12, "kappa0": 5.0, "orientation_offset": 0.0}
PAPER_QNT = {"m": 24, "normalization": "resample", "translation": "kinematics", "sides": "tracked",
             "lost_frames": "keep", "orientation_distance": "circular", "velocity": False,
             "angular_velocity_mode": "mean", "angular_velocity_scale": 0.3, "hip_speed_scale": 0.25,
             "velocity_weight": 2.0, "arm_velocity_weight": 0.75, "hip_speed_weight": 4.0,
             "symmetry_weight": 0.0, "symmetry_joints": ("hip", "knee"), "trunk_weight": 1.0, "arm_weight": 1.0,
             "hip_vertical_weight": 0.0, "hip_vertical_scale": 0.05, "asymmetry_weight": 0.0,
             "asymmetry_joints": ("hip", "knee"), "asymmetry_scale": 1.0}

#: (label, docs/decisions.md anchor, tracks, runs, circle and qnt changes), cumulative.
STEPS = (
    ("paper's method, linear state positions", "orientation-distance", "paper", 1,
     {"orientation_distance": "linear"}),
    ("paper's method (states compared on the circle)", "orientation-distance", "paper", 1,
     {"orientation_distance": "circular"}),
    ("+ full skeleton", "skeleton", "full", 1, {}),
    ("+ tracker additions", "tracker-additions", "ours", 1, {}),
    ("+ tracked landmarks", "translation", "ours", 1, {"translation": "tracked"}),
    ("+ shift normalisation", "normalization", "ours", 1, {"normalization": "shift"}),
    ("+ orientation offset 0.5", "orientation-offset", "ours", 1, {"orientation_offset": 0.5}),
    ("+ sorted sides", "sides", "ours", 1, {"sides": "sorted"}),
    ("+ lost frames dropped", "lost-frames", "ours", 1, {"lost_frames": "drop"}),
    ("+ velocity features", "velocity", "ours", 1, {"velocity": True}),
    ("+ legs' symmetry", "symmetry", "ours", 1, {"symmetry_weight": 3.0}),
    ("+ legs' asymmetry", "asymmetry", "ours", 1, {"asymmetry_weight": 1.0}),
    ("+ arm weight 0.5", "arm-weight", "ours", 1, {"arm_weight": 0.5}),
    ("+ trunk weight 3 (real-tuned)", "trunk-weight", "ours", 1, {"trunk_weight": 3.0}),
    ("+ hip bounce 1.5 (real-tuned) = ours, one run", "hip-vertical", "ours", 1, {"hip_vertical_weight": 1.5}),
    ("+ three tracker runs = ours", "runs", "ours", 3, {}),
)
#: Rows beside the ablation, each one change from ours with one run (not cumulative).
CHECKS = (
    ("ours, one run, linear state positions", "orientation-distance", "ours", 1, {"orientation_distance": "linear"}),
    ("ours, one run, offset 0", "orientation-offset", "ours", 1, {"orientation_offset": 0.0}),
)


def qnts(tracks, circle: dict, qnt: dict, runs: int):
    """``(meta, X)``: the sequences (sequence_id, subject, activity, environment) and their QNTs, ``(n, m,
    F)`` for one run (run 0), ``(n, runs, m, F)`` for several."""
    from fqhma.fuzzy.circle import UnitCircle, quantize_track, tracker_runs
    from fqhma.recognition.qnt import build_qnts
    from fqhma.skeleton import get_skeleton

    have = int(tracker_runs(tracks).max()) + 1
    if runs > have:
        raise ValueError(f"{runs} runs asked, the tracks have {have}")
    tracks = tracks[tracker_runs(tracks) < runs]
    skeleton = "full" if "shoulder2" in tracks.columns else "half"
    states = quantize_track(tracks, get_skeleton(skeleton), UnitCircle(**circle)).to_pandas()
    ids, X, _ = build_qnts(states, **circle, **qnt)
    order = np.lexsort((ids["run"].to_numpy(), ids["sequence_id"].to_numpy()))
    X = X[order].astype(np.float64)
    meta = ids.iloc[order[::runs]][["sequence_id", "subject", "activity", "environment"]].reset_index(drop=True)
    return meta, (X if runs == 1 else X.reshape(-1, runs, *X.shape[1:]))


def qnt_rate(meta, X, spec: dict, ev: dict, shift: bool) -> float:
    """The QNT's main rate (``ccr_mean``) on one protocol set ``spec`` (activities, environments)."""
    import functools

    from fqhma.evaluation import protocol as P
    from fqhma.recognition.qnt import QNTClassifier

    envs = set(map(str, spec["train_environments"] + spec["test_environments"]))
    keep = meta["activity"].isin(spec["activities"]).to_numpy() & meta["environment"].astype(str).isin(envs).to_numpy()
    m, Xs = meta[keep].reset_index(drop=True), X[keep]
    drop = P.untrained_test(m["environment"].to_numpy(), m["activity"].to_numpy(),
                            spec["train_environments"], spec["test_environments"])
    m, Xs = m[~drop].reset_index(drop=True), Xs[~drop]
    y, subj = m["activity"].to_numpy().astype(str), m["subject"].to_numpy().astype(str)
    tr, te = P.pools(m["environment"].to_numpy(), spec["train_environments"], spec["test_environments"])
    splits = P.random_splits(subj, y, tr, te, ev["train_fraction"], ev["permutations"], ev["seed"])
    fac = functools.partial(QNTClassifier, shift=shift)
    if Xs.ndim == 4:
        fac = functools.partial(P.RunEnsemble, fac)
    res = P.run_splits(fac, Xs, y, splits, np.unique(y), groups=subj)
    return P.summarize(res, y, np.unique(y))["ccr_mean"]


def ablation(tracks: dict, sets: dict, ev: dict, steps=STEPS, checks=CHECKS, log=print) -> list[dict]:
    """One row per step (cumulative), then per check (each one change from the last one-run step): label,
    anchor, tracks, runs and ``rates`` (set -> % or None when left out)."""
    import pandas as pd

    tables = {k: pd.read_parquet(p) for k, p in tracks.items()}
    circle, qnt, rows = dict(PAPER_CIRCLE), dict(PAPER_QNT), []
    for i, (label, anchor, name, runs, change) in enumerate(list(steps) + list(checks)):
        if i == len(steps):  # the checks start from ours with one run
            base = (dict(circle), dict(qnt))
        if i >= len(steps):
            circle, qnt = dict(base[0]), dict(base[1])
        for k, v in change.items():
            (circle if k in circle else qnt)[k] = v
        row = {"step": label, "anchor": anchor, "tracks": name, "runs": runs, "rates": {}}
        t0 = time.perf_counter()
        if name in tables and (runs == 1 or "run" in tables[name] and tables[name]["run"].max() + 1 >= runs):
            meta, X = qnts(tables[name], circle, qnt, runs)
            for s, spec in sets.items():
                row["rates"][s] = 100 * qnt_rate(meta, X, spec, ev, qnt["normalization"] == "shift")
        else:
            row["rates"] = {s: None for s in sets}
        rows.append(row)
        log(f"{label}: {row['rates']} ({time.perf_counter() - t0:.0f} s)")
    return rows


def table(rows, sets) -> str:
    """The ablation as a Markdown table."""
    out = ["| step | " + " | ".join(sets) + " |", "|---|" + "---|" * len(sets)]
    for r in rows:
        cells = ["-" if r["rates"][s] is None else f"{r['rates'][s]:.1f}" for s in sets]
        out.append(f"| {r['step']} ([why](../docs/decisions.md#{r['anchor']})) | " + " | ".join(cells) + " |")
    return "\n".join(out)


def main(argv=None):
    from omegaconf import OmegaConf

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("tracks", nargs="+", help="NAME=PATH of a track table, NAME in paper, full, ours")
    ap.add_argument("--params", default="params.yaml", help="a composed params.yaml (dataset.sets, eval)")
    ap.add_argument("--sets", nargs="*", help="protocol sets (default: all of dataset.sets)")
    ap.add_argument("--json", help="also write the rows here, with the dataset and the tracker seed of --params")
    a = ap.parse_args(argv)
    tracks = {}
    for t in a.tracks:
        name, _, path = t.partition("=")
        if name not in ("paper", "full", "ours") or not Path(path).is_file():
            sys.exit(f"ablation: {t!r}: expected NAME=PATH with NAME paper | full | ours and PATH a track table")
        tracks[name] = path
    cfg = OmegaConf.to_container(OmegaConf.load(a.params), resolve=True)
    sets = {k: v for k, v in cfg["dataset"]["sets"].items() if not a.sets or k in a.sets}
    ev = {k: cfg["eval"][k] for k in ("train_fraction", "permutations", "seed")}
    rows = ablation(tracks, sets, ev, log=lambda s: print(s, file=sys.stderr))
    print(table(rows, list(sets)))
    if a.json:  # (python -m stages.results --ablation FILE puts it in docs/results.md)
        entry = {"dataset": cfg["dataset"]["name"], "seed": cfg["tracking"]["seed"], "rows": rows}
        Path(a.json).write_text(json.dumps(entry, indent=1))


if __name__ == "__main__":
    main()
