"""Stage ``evaluate``: the paper's protocol (Sec. III-B, III-C) on one protocol set, every method.

Usage: ``python -m stages.evaluate <set>`` (``<set>`` a key of ``dataset.sets``), from the repo root.
Reads ``data/qnt.parquet`` (QNT), ``data/tracks.parquet`` (HMM, FHMM), ``data/silhouettes/`` (MEI/MHI);
params ``eval.*`` and ``dataset.sets.<set>``. Writes ``metrics/<set>.json`` (flat keys; QNT unprefixed,
the others prefixed ``hmm.``, ``fhmm.``, ``mhi.``) and ``plots/<set>/`` (``confusion.csv``,
``roc.csv`` of the first method, ``confusion.png``, ``roc.png`` of all).

Sets across environments (S3): test sequences of a class that has no sequence in the training
environments are left out (no recogniser can name it) and counted as ``untrained.<class>`` (and
``n_untrained_test_sequences``); a class without test sequences still trains but its ``ccr.<class>``
and ``auc.<class>`` are null and ``ccr_mean`` averages the tested classes (``n_tested_classes``).
"""
from __future__ import annotations

import functools
import json
import sys
import time
from pathlib import Path

import numpy as np

from stages._common import ConfigError, log, main, progress

from fqhma.evaluation.protocol import METHODS  # noqa: E402,F401 (the order of the methods)
DATA = Path("data")


def _validate(cfg, set_name):
    """``eval.*`` and the set ``dataset.sets.<set_name>``, checked (fqhma.evaluation.protocol's dataclasses)."""
    from fqhma.config import build, from_config, select
    from fqhma.evaluation.protocol import EvalParams, SetParams

    sets = select(cfg, "dataset.sets")
    if not isinstance(sets, dict) or not sets:
        raise ConfigError(f"config key 'dataset.sets' = {sets!r} is invalid: allowed a mapping of protocol sets")
    if set_name is None or set_name not in sets:
        raise ConfigError(f"protocol set {set_name!r} is not a key of dataset.sets: allowed {sorted(sets)}")
    st = build(SetParams, sets[set_name], f"dataset.sets.{set_name}")
    e = from_config(EvalParams, cfg, "eval")
    v = {"activities": list(st.activities), "train_env": list(st.train_environments),
         "test_env": list(st.test_environments), "seed": e.seed, "permutations": e.permutations,
         "train_fraction": e.train_fraction, "train_fractions": list(e.train_fractions), "methods": list(e.methods),
         "n_jobs": e.n_jobs, "verification": e.verification}
    if any(m in v["methods"] for m in ("hmm", "fhmm")):
        v["hmm"] = {k: getattr(e.hmm, k) for k in ("n_states", "codebook_size", "n_iter", "tol", "pseudocount")}
        v["hmm"]["seed"] = e.seed
        v["lost_frames"], v["hmm_sides"] = e.hmm.lost_frames, e.hmm.sides
    if "fhmm" in v["methods"]:
        v["fhmm"] = {"lambdas": list(e.fhmm.lambdas), "inner_folds": e.fhmm.inner_folds}
    if "mhi" in v["methods"]:
        v["mhi"] = {"tau": e.mhi.tau, "shrinkage": e.mhi.shrinkage}
    return v


# ----------------------------------------------------------------------------- inputs
_META = ["sequence_id", "subject", "activity", "environment"]


def _read_qnt(path: Path):
    from fqhma.recognition.qnt import read_qnt

    if not path.exists():
        raise FileNotFoundError(f"{path}: missing (run the qnt stage)")
    X, ids, info = read_qnt(path)
    missing = [c for c in _META if c not in ids.columns]
    if missing:
        raise ValueError(f"{path}: lacks columns {missing}")
    runs = _check_runs(path, ids)
    if runs == 1:
        return ids[_META], X.astype(np.float64), info
    # several tracker runs: one (K, m, F) array per sequence, runs in order
    order = np.lexsort((ids["run"].to_numpy(), ids["sequence_id"].to_numpy()))
    X = X[order].astype(np.float64).reshape(-1, runs, *X.shape[1:])
    meta = ids.iloc[order[::runs]][_META].reset_index(drop=True)
    return meta, X, info


def _check_runs(path, table) -> int:
    """The number of tracker runs per sequence of a table with a ``run`` column (the same for all)."""
    if "run" not in table.columns:
        return 1
    per = table.drop_duplicates(["sequence_id", "run"]).groupby("sequence_id")["run"].agg(["count", "max"])
    k = set(per["count"])
    if len(k) != 1 or (per["max"] + 1 != per["count"]).any():
        raise ValueError(f"{path}: sequences have different tracker runs ({sorted(k)}); rerun the track stage")
    return k.pop()


def _read_tracks(path: Path, lost_frames: str = "keep", sides: str = "tracked"):
    import pandas as pd

    from fqhma.recognition.baselines import frame_features

    if not path.exists():
        raise FileNotFoundError(f"{path}: missing (run the track stage)")
    tracks = pd.read_parquet(path)
    runs = _check_runs(path, tracks)
    try:
        if runs == 1:
            feats = frame_features(tracks, lost_frames=lost_frames, sides=sides)
        else:  # sequence_id -> the list of its runs' features
            per_run = [frame_features(tracks[tracks["run"] == r], lost_frames=lost_frames, sides=sides)
                       for r in range(runs)]
            feats = {sid: [f[sid] for f in per_run] for sid in per_run[0]}
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None
    meta = tracks[_META].drop_duplicates("sequence_id").reset_index(drop=True)
    return meta, feats


def _read_silhouette_index(root: Path):
    import pandas as pd

    idx = root / "index.parquet"
    if not idx.exists():
        raise FileNotFoundError(f"{idx}: missing (run the extract stage)")
    return pd.read_parquet(idx)[_META]


# ----------------------------------------------------------------------------- evaluation
def _factories(v, qnt_info=None):
    from fqhma.recognition.baselines.fhmm import FHMMClassifier
    from fqhma.recognition.baselines.hmm import HMMClassifier
    from fqhma.recognition.baselines.mhi import MHIClassifier

    out = {}
    if "qnt" in v["methods"]:
        from fqhma.recognition.qnt import QNTClassifier

        # the recogniser that matches the templates' normalisation (qnt.normalization)
        out["qnt"] = functools.partial(QNTClassifier, **QNTClassifier.from_info(qnt_info or {}).get_params())
    if "hmm" in v:
        out["hmm"] = functools.partial(HMMClassifier, **v["hmm"])
    if "fhmm" in v:
        out["fhmm"] = functools.partial(FHMMClassifier, **v["hmm"], **v["fhmm"])
    if "mhi" in v:
        out["mhi"] = functools.partial(MHIClassifier, **v["mhi"])
    return out


def _pct(f: float) -> str:
    return f"{f * 100:g}".replace(".", "_")


def _put_rates(m: dict, prefix: str, summary: dict, classes) -> None:
    """``m[prefix + "ccr_mean"]`` and ``m[prefix + "ccr.<class>"]`` from a :func:`fqhma.evaluation.protocol.summarize`."""
    m[f"{prefix}ccr_mean"] = summary["ccr_mean"]
    for c in classes:
        m[f"{prefix}ccr.{c}"] = summary["ccr"][c]


def _same_splits(a, b) -> bool:
    """Whether two lists of splits hold the same training and test sequences, split by split."""
    return len(a) == len(b) and all(np.array_equal(x.train, z.train) and np.array_equal(x.test, z.test)
                                    for x, z in zip(a, b))


def evaluate_set(meta, inputs: dict, factories: dict, v: dict, extra_time: dict | None = None):
    """All methods on the same splits. ``meta``: DataFrame (sequence_id, subject, activity,
    environment) of the set's sequences; ``inputs[method]``: X aligned with ``meta``.
    Returns ``(metrics dict, per-method details)``."""
    from fqhma.evaluation import protocol as P

    y = meta["activity"].to_numpy().astype(str)
    subj = meta["subject"].to_numpy().astype(str)
    classes = np.array(sorted(set(y)))
    tr_pool, te_pool = P.pools(meta["environment"].to_numpy(), v["train_env"], v["test_env"])
    main_splits = P.random_splits(subj, y, tr_pool, te_pool, v["train_fraction"], v["permutations"], v["seed"])
    # fractions that give the same number of training subjects draw the same splits (1 % and 20 % of a small
    # set): they share one list, and each list is recognised once per method
    frac_splits = {}
    for f in v["train_fractions"]:
        sp = main_splits if f == v["train_fraction"] else \
            P.random_splits(subj, y, tr_pool, te_pool, f, v["permutations"], v["seed"])
        frac_splits[f] = next((o for o in (main_splits, *frac_splits.values()) if _same_splits(o, sp)), sp)
    one_splits = P.one_subject_splits(subj, y, tr_pool, te_pool)
    loso = P.leave_one_subject_out(subj, y, tr_pool, te_pool)
    te_classes = np.unique(y[te_pool])
    m = {"n_sequences": int(len(meta)), "n_permutations": int(v["permutations"]),
         "n_subjects": int(len(np.unique(subj))), "n_classes": int(len(classes)),
         "n_tested_classes": int(len(te_classes)),
         "n_train_subjects": int(len(main_splits[0].train_subjects)),
         "n_test_sequences_per_permutation": float(np.mean([len(s.test) for s in main_splits]))}
    for f, sp in frac_splits.items():
        m[f"train_pct_{_pct(f)}.n_train_subjects"] = int(len(sp[0].train_subjects))
    details = {}
    for method in progress(list(factories), desc="methods"):
        t0 = time.perf_counter()
        fac, X = factories[method], inputs[method]
        p = "" if method == "qnt" else f"{method}."
        kw = dict(classes=classes, groups=subj, n_jobs=v["n_jobs"])
        res = P.run_splits(fac, X, y, main_splits, **kw)
        s = P.summarize(res, y, classes)
        _put_rates(m, p, s, classes)
        done = {id(main_splits): s}
        for f, sp in frac_splits.items():
            if id(sp) not in done:
                done[id(sp)] = P.summarize(P.run_splits(fac, X, y, sp, **kw), y, classes)
            _put_rates(m, f"{p}train_pct_{_pct(f)}.", done[id(sp)], classes)
        one = P.summarize(P.run_splits(fac, X, y, one_splits, **kw), y, classes)["per_split"]
        m[f"{p}one_subject.mean"] = float(np.mean(one))
        m[f"{p}one_subject.worst"] = float(np.min(one))
        m[f"{p}one_subject.best"] = float(np.max(one))
        lo = P.run_splits(fac, X, y, loso, with_scores=True, **kw)
        m.update(P.per_subject_rates(lo, y, subj, prefix=f"{p}loso."))
        scores = np.concatenate([r.scores for r in lo])
        actual = np.concatenate([y[r.test] for r in lo])
        roc = P.roc_per_class(actual, scores, classes, v["verification"])
        for c in classes:
            m[f"{p}auc.{c}"] = roc[c][2] if c in roc else float("nan")
        m[f"{p}time_per_recognition_s"] = s["time_per_recognition_s"] + (extra_time or {}).get(method, 0.0)
        m[f"{p}time_per_fit_s"] = s["fit_s"]
        lams = [r.extra["lambda"] for r in res if r.extra]
        if lams:
            m[f"{p}lambda_mean"] = float(np.mean(lams))
        m[f"{p}time_method_s"] = time.perf_counter() - t0
        details[method] = {"results": res, "summary": s, "roc": roc}
        log.info("%s: ccr_mean %.3f (%.1f s)", method, s["ccr_mean"], m[f"{p}time_method_s"])
    return m, details, classes


def run(cfg, set_name=None):
    """Evaluate every method of ``eval.methods`` on the protocol set ``set_name`` (argv[1] if None)."""
    if set_name is None:
        set_name = sys.argv[1] if len(sys.argv) > 1 else None
    v = _validate(cfg, set_name)
    t_start = time.perf_counter()
    metas, raw, qnt_info = {}, {}, None
    if "qnt" in v["methods"]:
        metas["qnt"], X, qnt_info = _read_qnt(DATA / "qnt.parquet")
        raw["qnt"] = dict(zip(metas["qnt"]["sequence_id"], X))
    if any(m in v["methods"] for m in ("hmm", "fhmm")):
        metas["tracks"], feats = _read_tracks(DATA / "tracks.parquet", v["lost_frames"], v["hmm_sides"])
        raw["hmm"] = raw["fhmm"] = feats
    if "mhi" in v["methods"]:
        metas["mhi"] = _read_silhouette_index(DATA / "silhouettes")
    # the sequences every method can see, restricted to the set
    meta = next(iter(metas.values()))
    for other in metas.values():
        meta = meta[meta["sequence_id"].isin(other["sequence_id"])]
    envs = set(map(str, v["train_env"] + v["test_env"]))
    meta = meta[meta["activity"].isin(v["activities"]) & meta["environment"].astype(str).isin(envs)]
    meta = meta.sort_values("sequence_id").reset_index(drop=True)
    missing = sorted(set(v["activities"]) - set(meta["activity"]))
    if missing:
        raise ValueError(f"set {set_name!r}: no sequences of activities {missing} in the inputs")
    from fqhma.evaluation.protocol import untrained_test

    drop = untrained_test(meta["environment"].to_numpy(), meta["activity"].to_numpy(), v["train_env"], v["test_env"])
    untrained = meta.loc[drop, "activity"].value_counts().sort_index()
    if drop.any():
        log.warning("set %s: %d test sequence(s) of classes without training sequences left out: %s", set_name,
                    int(drop.sum()), {c: int(n) for c, n in untrained.items()})
    meta = meta[~drop].reset_index(drop=True)
    ids = meta["sequence_id"].tolist()
    factories = _factories(v, qnt_info)
    inputs, extra_time = {}, {}
    if "qnt" in v["methods"]:
        inputs["qnt"] = np.stack([raw["qnt"][i] for i in ids])
    for k in ("hmm", "fhmm"):
        if k in v["methods"]:
            inputs[k] = [raw[k][i] for i in ids]
    if "mhi" in v["methods"]:
        from fqhma.recognition.baselines.mhi import mhi_descriptor
        from fqhma.io import load_masks

        desc, t_desc = [], 0.0
        for i in progress(ids, desc="MEI/MHI"):
            masks = load_masks(DATA / "silhouettes" / f"{i}.npz")
            t0 = time.perf_counter()
            desc.append(mhi_descriptor(masks, v["mhi"]["tau"]))
            t_desc += time.perf_counter() - t0
        inputs["mhi"] = np.stack(desc)
        extra_time["mhi"] = t_desc / len(ids)  # building the template is part of recognising
    runs = 1
    for k in ("qnt", "hmm", "fhmm"):  # several tracker runs per sequence (tracking.runs): ensembles of runs
        multi = k in inputs and (inputs[k].ndim == 4 if k == "qnt" else isinstance(inputs[k][0], list))
        if multi:
            from fqhma.evaluation.protocol import RunEnsemble

            runs = len(inputs[k][0])
            factories[k] = functools.partial(RunEnsemble, factories[k])
    log.info("set %s: %d sequences, %d subjects, methods %s", set_name, len(meta),
             meta["subject"].nunique(), v["methods"])
    metrics, details, classes = evaluate_set(meta, inputs, {k: factories[k] for k in v["methods"]}, v, extra_time)
    metrics["tracker_runs"] = runs
    metrics["n_untrained_test_sequences"] = int(drop.sum())
    metrics.update({f"untrained.{c}": int(n) for c, n in untrained.items()})
    metrics["time_evaluate_s"] = time.perf_counter() - t_start
    write_outputs(set_name, metrics, details, classes, meta, v["methods"])
    return metrics


def write_outputs(set_name, metrics, details, classes, meta, methods):
    from fqhma.io import write_json, write_text
    from fqhma.evaluation.plots import plot_confusions, plot_rocs

    y = meta["activity"].to_numpy().astype(str)
    first = methods[0]
    out = Path("plots") / set_name
    res = details[first]["results"]
    rows = ["actual,predicted"]
    for r in res:
        rows += [f"{a},{p}" for a, p in zip(y[r.test], r.predicted)]
    write_text(out / "confusion.csv", "\n".join(rows) + "\n")
    rows = ["class,fpr,tpr"]
    for c, (fpr, tpr, _) in details[first]["roc"].items():
        rows += [f"{c},{a:.6g},{b:.6g}" for a, b in zip(fpr, tpr)]
    write_text(out / "roc.csv", "\n".join(rows) + "\n")
    plot_confusions(out / "confusion.png", {m: details[m]["summary"]["confusion"] for m in methods}, classes,
                    title=f"{set_name}: confusion matrices ({metrics['n_permutations']} permutations)")
    plot_rocs(out / "roc.png", {m: details[m]["roc"] for m in methods},
              title=f"{set_name}: ROC, leave-one-subject-out verification")
    clean = {k: (None if isinstance(val, float) and not np.isfinite(val) else val) for k, val in metrics.items()}
    write_json(Path("metrics") / f"{set_name}.json", clean)
    log.info("wrote metrics/%s.json: %s", set_name, json.dumps({k: clean[k] for k in clean if "ccr_mean" in k}))


if __name__ == "__main__":
    main(run)
