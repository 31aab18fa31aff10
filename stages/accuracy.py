"""Stage accuracy: Tables I-II of the paper on ground truth (synthetic data): tracking error before
quantisation and state disagreement after it, per joint (Sec. II-C, Table II); Table I's tracked
arm angles and their states at t = 1, 13, 24 of the first sequence.

Reads ``data/tracks.parquet``, ``${dataset.root}/truth.parquet`` (absent for real datasets: the
metrics then say so) and ``data/silhouettes`` with the true masks under ``${dataset.root}/masks``
(the extraction's IoU against the true shadow-free silhouettes). Per environment ``env.<E>.*``: Table
II, the tracks' model IoU, lost and partial-view frames, the extraction's IoU. Params: ``circle.r``, ``circle.s``, ``circle.kappa0``, ``circle.orientation_offset``,
``tracking.skeleton``,
``tracking.particles``, ``dataset.root``. Writes ``metrics/tracking.json`` and
``metrics/quantization.json`` (flat keys, the paper's Table II figures beside ours as ``paper.*``).
"""
from __future__ import annotations

from pathlib import Path

from stages._common import log, main

TRACKS = Path("data/tracks.parquet")
SILHOUETTES = Path("data/silhouettes")
METRICS = Path("metrics")


def run(cfg) -> None:
    from fqhma.fuzzy.circle import circle_params

    from fqhma.config import TEXT, checked, select
    from fqhma.skeleton import SKELETON

    circle = circle_params(cfg)
    skeleton = checked(cfg, "tracking.skeleton", SKELETON)
    particles = select(cfg, "tracking.particles")  # (recorded only; checked by the check stage)
    root = Path(checked(cfg, "dataset.root", TEXT))

    import numpy as np
    import pyarrow.parquet as pq

    from fqhma.fuzzy.circle import UnitCircle, quantization_report
    from fqhma.io import write_json
    from fqhma.evaluation.paper import PAPER_TABLE_II

    if not TRACKS.exists():
        raise FileNotFoundError(f"{TRACKS}: no track table; run the track stage first")
    truth_path = root / "truth.parquet"
    tracks = pq.read_table(TRACKS).to_pandas()
    if "run" in tracks.columns:  # with tracking.runs > 1, the figures of the first run (the one-run tracks)
        tracks = tracks[tracks["run"] == 0].drop(columns="run").reset_index(drop=True)
    base = {"particles": particles, "skeleton": skeleton, "n_sequences": int(tracks["sequence_id"].nunique())}
    tracking = dict(base, mean_iou=float(tracks["iou"].mean()) if "iou" in tracks else None,
                    lost_pct=float(100 * tracks["lost"].mean()) if "lost" in tracks else None)
    if "iou" in tracks:  # per activity: the real-silhouette bar of the tracker (no truth needed)
        tracking.update({f"iou.{a}": float(v) for a, v in tracks.groupby("activity")["iou"].mean().items()})
    if (SILHOUETTES / "index.parquet").exists():  # what each frame shows: lost and partly seen bodies
        from fqhma.evaluation.accuracy import view_frames, view_report

        tracking.update(view_report(tracks, view_frames(SILHOUETTES)))
    if not truth_path.exists():
        log.info("accuracy: %s absent (a real dataset): no ground-truth figures", truth_path)
        write_json(METRICS / "tracking.json", dict(tracking, ground_truth=False))
        write_json(METRICS / "quantization.json", dict(base, ground_truth=False))
        return
    from fqhma.evaluation.accuracy import align_sides

    truth = pq.read_table(truth_path).to_pandas()
    try:
        # a silhouette cannot tell left from right: compare with the side labelling that fits each sequence
        truth = align_sides(truth, tracks, skeleton)
        rep = quantization_report(truth, tracks, skeleton, UnitCircle(**circle))
    except ValueError as e:
        raise ValueError(f"{TRACKS} vs {truth_path}: {e}") from None

    # landmark error in the image (pixels), matched on (sequence_id, frame)
    from fqhma.skeleton import get_skeleton

    lms = list(get_skeleton(skeleton).landmarks)
    cols = ["sequence_id", "frame"] + [f"{lm}_{a}" for lm in lms + ["H"] for a in "xy"]
    m = truth[cols].merge(tracks[cols], on=["sequence_id", "frame"], suffixes=("_t", "_k"))
    px = {lm: float(np.mean(np.hypot(m[f"{lm}_x_t"] - m[f"{lm}_x_k"], m[f"{lm}_y_t"] - m[f"{lm}_y_k"])))
          for lm in lms + ["H"]}

    tracking.update(ground_truth=True, n_frames=rep["n_frames"],
                    landmark_error_px=float(np.mean([px[lm] for lm in lms])))
    quant = dict(base, ground_truth=True, n_frames=rep["n_frames"], **circle)
    for part, v in rep.items():
        if part == "n_frames":
            continue
        if "mae_deg" in v:
            tracking[f"{part}.mae_deg"] = v["mae_deg"]
            tracking[f"{part}.mae_pct_range"] = v["before_pct"]
            for k in ("before_pct", "after_pct", "after_far_pct"):
                quant[f"{part}.{k}"] = v[k]
        else:
            tracking[f"{part}.error_px"] = px[part]
            quant[f"{part}.translation_after_pct"] = v["after_pct"]
            quant[f"{part}.translation_mae_normalized"] = v["mae_normalized"]
    for n, rows in PAPER_TABLE_II.items():
        for joint, (before, after) in rows.items():
            quant[f"paper.N{n}.{joint}.before_pct"], quant[f"paper.N{n}.{joint}.after_pct"] = before, after
    # Table I: the arm chain's tracked angles (degrees) and their states in the first sequence, t = 1, 13, 24
    from fqhma.fuzzy.circle import quantization_table

    first = tracks[tracks["sequence_id"].astype(str) == tracks["sequence_id"].astype(str).min()].sort_values("frame")
    circ = UnitCircle(**circle)
    quant["table_i.sequence_id"] = str(first["sequence_id"].iloc[0])
    for j in ("trunk", "shoulder", "elbow"):
        rows = first[first["frame"].isin([0, 12, 23])]
        for f, cell in zip(rows["frame"], quantization_table(rows[j].to_numpy(), circ)):
            quant[f"table_i.{j}.t{int(f) + 1}.degrees"] = cell["degrees"]
            quant[f"table_i.{j}.t{int(f) + 1}.state"] = cell["state"]
    # per environment: Table II, the tracks' model IoU and the extraction against the true silhouettes
    from fqhma.evaluation.accuracy import per_environment, silhouette_agreement

    sil = silhouette_agreement(SILHOUETTES, root) if (SILHOUETTES / "index.parquet").exists() else None
    if sil is not None and len(sil):
        tracking["silhouette_iou"] = float(sil["iou"].mean())
    tracking.update(per_environment(truth, tracks, skeleton, UnitCircle(**circle), sil))
    write_json(METRICS / "tracking.json", tracking)
    write_json(METRICS / "quantization.json", quant)
    log.info("accuracy: %d frames; hip %.1f%% -> %.1f%%, knee %.1f%% -> %.1f%% (before -> after)", rep["n_frames"],
             rep["hip"]["before_pct"], rep["hip"]["after_pct"], rep["knee"]["before_pct"], rep["knee"]["after_pct"])


if __name__ == "__main__":
    main(run)
