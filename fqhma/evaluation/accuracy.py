"""Tracking accuracy against ground truth (Sec. III-B, Table II "before"): circular joint-angle errors
and landmark errors, with the left/right labelling that fits each sequence (a silhouette cannot tell a
left limb from a right one). Kept apart from :mod:`fqhma.tracking.filter` so that editing a metric does not
invalidate the tracks DVC has cached."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from fqhma import skeleton as sk
from fqhma.skeleton import mirror_angle


#: Limb groups whose sides a silhouette cannot tell apart: (side-1 name, side-2 name) pairs.
_SIDE_GROUPS = ((("shoulder", "shoulder2"), ("elbow", "elbow2"), ("E", "E2"), ("W", "W2")),
                (("hip", "hip2"), ("knee", "knee2"), ("K", "K2"), ("A", "A2")))


def _check_columns(truth_df, tracks_df, skel):
    full = sk.get_skeleton("full")
    need_t = list(full.joints) + [f"{L}_{c}" for L in full.landmarks for c in "xy"]
    miss = [c for c in ["sequence_id", "frame"] + need_t if c not in truth_df.columns]
    if miss:
        raise ValueError(f"truth lacks columns {miss}")
    need_k = list(skel.joints) + [f"{L}_{c}" for L in skel.landmarks for c in "xy"]
    miss = [c for c in ["sequence_id", "frame"] + need_k if c not in tracks_df.columns]
    if miss:
        raise ValueError(f"tracks lack columns {miss}")
    if "run" in tracks_df.columns and tracks_df["run"].nunique() > 1:
        raise ValueError("tracks have several tracker runs: pass one run at a time (each truth row would match every run)")
    return need_t, need_k


def align_sides(truth_df, tracks_df, skeleton_name: str):
    """The truth with, per sequence, its arms (and separately its legs) relabelled side 1 <-> side 2
    wherever the swap fits the tracks better (mean circular angle error over the sequence).

    A silhouette cannot tell a left limb from a right one, so errors are measured against the labelling
    that fits; swapped angles are mirrored (:func:`mirror_angle`) so they describe the same segment
    directions. Returns a copy of ``truth_df`` (same columns); rows of sequences absent from the tracks
    are unchanged.
    """
    import pandas as pd

    skel = sk.get_skeleton(skeleton_name)
    need_t, need_k = _check_columns(truth_df, tracks_df, skel)
    out = truth_df.copy()
    m = pd.merge(truth_df[["sequence_id", "frame"] + need_t].reset_index(),
                 tracks_df[["sequence_id", "frame"] + need_k], on=["sequence_id", "frame"],
                 suffixes=("_true", ""))
    if m.empty:
        raise ValueError("truth and tracks share no (sequence_id, frame) rows")

    def tcol(c):
        return f"{c}_true" if c in need_k else c

    def err(jk, jt, rows, mirrored):
        truth = rows[tcol(jt)].to_numpy()
        if mirrored:
            truth = mirror_angle(jt, truth)
        return np.abs(sk.angle_difference(rows[jk].to_numpy(), truth)).mean()

    for _, rows in m.groupby("sequence_id", sort=False):
        for group in _SIDE_GROUPS:
            joints = [(a, b) for a, b in group if a in skel.joints]
            if not joints:
                continue
            keep = sum(err(a, a, rows, False) + (err(b, b, rows, False) if b in skel.joints else 0.0)
                       for a, b in joints)
            swap = sum(err(a, b, rows, True) + (err(b, a, rows, True) if b in skel.joints else 0.0)
                       for a, b in joints)
            if swap < keep:
                idx = rows["index"].to_numpy()
                for a, b in group:
                    if a in sk.get_skeleton("full").joints:
                        va, vb = truth_df.loc[idx, a].to_numpy(), truth_df.loc[idx, b].to_numpy()
                        out.loc[idx, a], out.loc[idx, b] = mirror_angle(b, vb), mirror_angle(a, va)
                    else:
                        for c in "xy":
                            va = truth_df.loc[idx, f"{a}_{c}"].to_numpy()
                            vb = truth_df.loc[idx, f"{b}_{c}"].to_numpy()
                            out.loc[idx, f"{a}_{c}"], out.loc[idx, f"{b}_{c}"] = vb, va
    return out


def tracking_errors(truth_df, tracks_df, skeleton_name: str, match_sides: bool = True) -> dict:
    """Tracking errors of ``tracks_df`` against ``truth_df`` (rows matched on sequence_id, frame).

    Per joint of ``skeleton_name``: mean absolute circular angle difference (degrees) and that as a
    percentage of the joint's range of motion in the truth (max - min over the matched frames); mean
    landmark distance (pixels) over the skeleton's landmarks. With ``match_sides`` the truth is first
    relabelled by :func:`align_sides` (a silhouette cannot tell left from right); ``strict`` then holds
    the errors without that matching.
    """
    import pandas as pd

    skel = sk.get_skeleton(skeleton_name)
    need_t, need_k = _check_columns(truth_df, tracks_df, skel)

    def errors(truth):
        m = pd.merge(truth[["sequence_id", "frame"] + need_t], tracks_df[["sequence_id", "frame"] + need_k],
                     on=["sequence_id", "frame"], suffixes=("_true", ""))
        if m.empty:
            raise ValueError("truth and tracks share no (sequence_id, frame) rows")

        def tcol(c):
            return f"{c}_true" if c in need_k else c

        ang = {j: np.degrees(np.abs(sk.angle_difference(m[j].to_numpy(), m[tcol(j)].to_numpy())))
               for j in skel.joints}
        lmk = {L: np.hypot(m[f"{L}_x"] - m[tcol(f"{L}_x")], m[f"{L}_y"] - m[tcol(f"{L}_y")]).to_numpy()
               for L in skel.landmarks}
        rom = {j: float(np.degrees(m[tcol(j)].max() - m[tcol(j)].min())) for j in skel.joints}
        return {
            "angle_error_deg": {j: float(ang[j].mean()) for j in skel.joints},
            "angle_error_pct_rom": {j: (float(100.0 * ang[j].mean() / rom[j]) if rom[j] > 0 else None)
                                    for j in skel.joints},
            "range_of_motion_deg": rom,
            "landmark_error_px": float(np.mean([lmk[L].mean() for L in skel.landmarks])),
            "landmark_error_px_by_landmark": {L: float(lmk[L].mean()) for L in skel.landmarks},
        }, m

    strict, m = errors(truth_df)
    out = errors(align_sides(truth_df, tracks_df, skeleton_name))[0] if match_sides else dict(strict)
    out["n_frames"] = int(len(m))
    out["n_sequences"] = int(m["sequence_id"].nunique())
    out["skeleton"] = skel.name
    out["side_matching"] = "per_sequence" if match_sides else "none"
    out["strict"] = strict if match_sides else None
    return out


def silhouette_agreement(silhouettes_dir, root) -> "pd.DataFrame":
    """Per frame, the IoU of the extracted silhouettes (``silhouettes_dir/<sequence_id>.npz``, listed in
    its ``index.parquet``) against the true ones of the synthetic dataset at ``root``
    (``masks/<sequence_id>.npz``: the body without its shadow). Columns ``sequence_id, environment,
    frame, iou``; sequences without true masks are left out. Two empty masks agree (IoU 1)."""
    from pathlib import Path

    import pandas as pd
    import pyarrow.parquet as pq

    from fqhma.data.silhouettes import iou
    from fqhma.io import load_masks

    silhouettes_dir, root = Path(silhouettes_dir), Path(root)
    sil = pq.read_table(silhouettes_dir / "index.parquet").to_pandas()
    index = pq.read_table(root / "index.parquet").to_pandas()
    truth_masks = dict(zip(index["sequence_id"], index["masks"])) if "masks" in index else {}
    parts = []
    for r in sil.itertuples():
        rel = truth_masks.get(r.sequence_id) or ""
        if not rel:
            continue
        got = load_masks(silhouettes_dir / f"{r.sequence_id}.npz")
        want = load_masks(root / rel)[r.start_frame:r.start_frame + len(got)]
        if want.shape != got.shape:
            raise ValueError(f"{silhouettes_dir / (r.sequence_id + '.npz')}: shape {got.shape}, "
                             f"the true masks {root / rel} give {want.shape}")
        parts.append(pd.DataFrame({"sequence_id": r.sequence_id, "environment": r.environment,
                                   "frame": np.arange(len(got)), "iou": iou(got, want)}))
    cols = ["sequence_id", "environment", "frame", "iou"]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


def per_environment(truth, tracks, skeleton_name: str, circle, silhouettes=None) -> dict:
    """Flat metrics per environment ``env.<E>.*`` of side-aligned ``truth`` and ``tracks`` (track
    tables matched on sequence_id, frame): Table II (``<joint>.mae_deg``, ``<joint>.after_pct``),
    ``landmark_error_px``, the model-silhouette IoU of the tracks (``mean_iou``), ``lost_pct``,
    ``partial_pct`` (frames with the body partly out of view, from truth's ``visible``), and, given
    ``silhouettes`` (:func:`silhouette_agreement`), ``silhouette_iou`` of extraction against truth."""
    from fqhma.fuzzy.circle import quantization_report

    skel = sk.get_skeleton(skeleton_name)
    out = {}
    env_of = truth.drop_duplicates("sequence_id").set_index("sequence_id")["environment"]
    tr_env = tracks["sequence_id"].map(env_of)
    for env in sorted(env_of.unique()):
        t, k = truth[truth["environment"] == env], tracks[tr_env == env]
        if k.empty:
            continue
        p = f"env.{env}."
        rep = quantization_report(t, k, skel, circle)
        out[p + "n_sequences"] = int(k["sequence_id"].nunique())
        out[p + "n_frames"] = int(rep["n_frames"])
        for j in skel.joints:
            out[p + f"{j}.mae_deg"] = rep[j]["mae_deg"]
            out[p + f"{j}.after_pct"] = rep[j]["after_pct"]
        m = t.merge(k, on=["sequence_id", "frame"], suffixes=("_t", "_k"))
        out[p + "landmark_error_px"] = float(np.mean([np.hypot(m[f"{L}_x_t"] - m[f"{L}_x_k"],
                                                               m[f"{L}_y_t"] - m[f"{L}_y_k"]).mean()
                                                      for L in skel.landmarks]))
        if "iou" in k:
            out[p + "mean_iou"] = float(k["iou"].mean())
        if "lost" in k:
            out[p + "lost_pct"] = float(100 * k["lost"].mean())
        if "visible" in t:
            out[p + "partial_pct"] = float(100 * (t["visible"] < 0.99).mean())
        if silhouettes is not None and (silhouettes["environment"] == env).any():
            out[p + "silhouette_iou"] = float(silhouettes.loc[silhouettes["environment"] == env, "iou"].mean())
    return out


def view_frames(silhouettes_dir) -> "pd.DataFrame":
    """Per frame of every extracted sequence (``data/silhouettes``): ``empty`` (no silhouette pixel)
    and ``edge`` (the silhouette touches the image's border: the body is partly out of view), with
    the sequence's ``activity`` and ``environment``. Needs no ground truth."""
    import pandas as pd
    import pyarrow.parquet as pq

    from fqhma.io import load_masks

    silhouettes_dir = Path(silhouettes_dir)
    sil = pq.read_table(silhouettes_dir / "index.parquet").to_pandas()
    parts = []
    for r in sil.itertuples():
        m = load_masks(silhouettes_dir / f"{r.sequence_id}.npz").astype(bool)
        border = m[:, 0].any(1) | m[:, -1].any(1) | m[:, :, 0].any(1) | m[:, :, -1].any(1)
        parts.append(pd.DataFrame({"sequence_id": r.sequence_id, "activity": r.activity,
                                   "environment": r.environment, "frame": np.arange(len(m)),
                                   "empty": ~m.reshape(len(m), -1).any(1), "edge": border}))
    cols = ["sequence_id", "activity", "environment", "frame", "empty", "edge"]
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=cols)


def view_report(tracks, views) -> dict:
    """Flat metrics of the tracks against what each frame shows (:func:`view_frames`, matched on
    sequence_id, frame), overall and per ``activity.<a>.`` and ``env.<E>.``: ``mean_iou`` (the tracks'
    model-silhouette IoU over frames with a silhouette), ``mean_iou_whole`` (the same over frames with a
    whole body in view: a silhouette clear of the border), ``lost_pct`` (% of all frames lost),
    ``lost_whole_pct`` (% of the frames with a whole body in view, a silhouette clear of the border,
    that are lost), ``edge_pct`` (% of frames whose body is partly out of view) and ``empty_pct``
    (% of frames with no silhouette)."""
    m = tracks[["sequence_id", "frame", "iou", "lost"]].merge(
        views, on=["sequence_id", "frame"], how="inner", validate="one_to_one")
    out = {}
    groups = [("", m)] + [(f"activity.{a}.", g) for a, g in m.groupby("activity")] \
        + [(f"env.{e}.", g) for e, g in m.groupby("environment")]
    for p, g in groups:
        seen, whole = ~g["empty"], ~g["empty"] & ~g["edge"]
        out[p + "view.mean_iou"] = float(g.loc[seen, "iou"].mean()) if seen.any() else None
        out[p + "view.mean_iou_whole"] = float(g.loc[whole, "iou"].mean()) if whole.any() else None
        out[p + "view.lost_pct"] = float(100 * g["lost"].mean())
        out[p + "view.lost_whole_pct"] = float(100 * g.loc[whole, "lost"].mean()) if whole.any() else 0.0
        out[p + "view.edge_pct"] = float(100 * (seen & g["edge"]).mean())
        out[p + "view.empty_pct"] = float(100 * g["empty"].mean())
    return out
