"""Stage track: data/silhouettes/ -> data/tracks.parquet (condensation tracking, Sec. II-B).

Params: ``tracking.*`` (particles, seed, runs, n_jobs, skeleton, noise.*, damping, likelihood.*, init.*,
limits, shoulder_stop, prior.*, min_area, lost_iou, reinit_after, resample_threshold, estimate, refine, refine_by, partitioned,
layers, layer_noise, smooth, smooth_order, smooth_wrap, arm_proposals, leg_proposals, root_proposals).
"""
from __future__ import annotations

import hashlib
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from stages._common import ConfigError, is_int, is_num, log, main, progress, require

SILHOUETTES = Path("data/silhouettes")
TRACKS = Path("data/tracks.parquet")
SEQ_COLS = ("sequence_id", "subject", "activity", "environment")


def sequence_seed(seed: int, sequence_id: str) -> np.random.SeedSequence:
    """Seed of one sequence from the root seed and its id (stable across runs and processes)."""
    digest = hashlib.sha256(sequence_id.encode()).digest()
    return np.random.SeedSequence([int(seed)] + [int.from_bytes(digest[i:i + 4], "little")
                                                 for i in range(0, 16, 4)])


def run_seed(seed: int, sequence_id: str, run: int) -> np.random.SeedSequence:
    """Seed of one tracker run of a sequence (``tracking.runs``): run 0 is :func:`sequence_seed`'s, so one
    run gives the tracks it always gave; run k > 0 appends k to its entropy."""
    base = sequence_seed(seed, sequence_id)
    return base if run == 0 else np.random.SeedSequence(list(base.entropy) + [int(run)])


def tracking_params(cfg) -> dict:
    """Validated ``tracking.*`` as a plain dict for :class:`fqhma.tracking.TrackerParams`."""
    from omegaconf import OmegaConf

    from fqhma.likelihood import THIN_SCOPES
    from fqhma.tracking import ARM_EXCLUSION_SCOPES, ESTIMATES, FACINGS, REFINE_BYS, SHOULDER_STOPS, SMOOTH_WRAPS, STARTS

    require(cfg, "tracking.particles", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    require(cfg, "tracking.seed", is_int, "an integer")
    require(cfg, "tracking.n_jobs", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    require(cfg, "tracking.skeleton", lambda v: v in ("half", "full"), "half | full")
    for k in ("translation", "angle", "trunk", "translation_velocity", "angle_velocity"):
        require(cfg, f"tracking.noise.{k}", lambda v: is_num(v) and v >= 0, "a number >= 0")
    require(cfg, "tracking.noise.wide_fraction", lambda v: is_num(v) and 0 <= v <= 1, "a number in [0, 1]")
    require(cfg, "tracking.noise.wide_factor", lambda v: is_num(v) and v >= 0, "a number >= 0")
    require(cfg, "tracking.damping", lambda v: is_num(v) and 0 <= v <= 1, "a number in [0, 1]")
    for k in ("beta", "w_bg", "w_fg", "w_edge", "width_scale", "w_thin", "thin_radius"):
        require(cfg, f"tracking.likelihood.{k}", lambda v: is_num(v) and v >= 0, "a number >= 0")
    require(cfg, "tracking.likelihood.thin_scope", lambda v: v in THIN_SCOPES, " | ".join(THIN_SCOPES))
    require(cfg, "tracking.likelihood.edge_clip", lambda v: is_num(v) and 0 < v <= 1000, "a number in (0, 1000] (px)")
    for k in ("height_frames", "samples", "keep", "grid"):
        require(cfg, f"tracking.init.{k}", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    for k in ("rounds", "sweeps"):
        require(cfg, f"tracking.init.{k}", lambda v: is_int(v) and v >= 0, "an integer >= 0")
    require(cfg, "tracking.init.spread", lambda v: is_num(v) and v >= 0, "a number >= 0")
    require(cfg, "tracking.init.pose", lambda v: v is None or hasattr(v, "keys"),
            "null or a mapping {tx, ty, height, <joint>: rad}")
    require(cfg, "tracking.init.facing", lambda v: v in FACINGS, " | ".join(FACINGS))
    require(cfg, "tracking.init.start", lambda v: v in STARTS, " | ".join(STARTS))
    require(cfg, "tracking.init.facing_travel", lambda v: is_num(v) and v >= 0, "a number >= 0 (body heights)")
    require(cfg, "tracking.init.facing_slack", lambda v: is_num(v) and 0 <= v < 3.14159,
            "a number in [0, pi) (rad)")
    require(cfg, "tracking.init.shape", lambda v: isinstance(v, bool), "true | false")
    require(cfg, "tracking.init.height", lambda v: v in ("sequence", "first"), "sequence | first")
    require(cfg, "tracking.init.height_percentile", lambda v: is_num(v) and 0 <= v <= 100, "a number in [0, 100]")
    require(cfg, "tracking.init.head_width", lambda v: is_num(v) and 0 <= v < 1, "a number in [0, 1)")
    require(cfg, "tracking.refine", lambda v: is_int(v) and v >= 0, "an integer >= 0")
    require(cfg, "tracking.refine_by", lambda v: v in REFINE_BYS, " | ".join(REFINE_BYS))
    require(cfg, "tracking.partitioned", lambda v: isinstance(v, bool), "true | false")
    require(cfg, "tracking.layers", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    require(cfg, "tracking.layer_noise", lambda v: is_num(v) and 0 <= v <= 1, "a number in [0, 1]")
    require(cfg, "tracking.limits", lambda v: v is None or hasattr(v, "keys"),
            "null or a mapping {joint: [lo, hi]}")
    require(cfg, "tracking.shoulder_stop", lambda v: v in SHOULDER_STOPS, " | ".join(SHOULDER_STOPS))
    require(cfg, "tracking.smooth_wrap", lambda v: v in SMOOTH_WRAPS, " | ".join(SMOOTH_WRAPS))
    for k in ("hip", "knee", "shoulder", "elbow"):
        require(cfg, f"tracking.prior.{k}", lambda v: v is None or (is_num(v) and 0 <= v <= math.pi),
                "null or a number in [0, pi] (rad)")
    require(cfg, "tracking.prior.shoulder_tilt", lambda v: is_num(v) and v >= 0, "a number >= 0 (nats)")
    require(cfg, "tracking.prior.arm_exclusion", lambda v: is_num(v) and v >= 0, "a number >= 0 (nats)")
    require(cfg, "tracking.prior.arm_exclusion_scope", lambda v: v in ARM_EXCLUSION_SCOPES,
            " | ".join(ARM_EXCLUSION_SCOPES))
    require(cfg, "tracking.prior.scale", lambda v: is_num(v) and v > 0, "a number > 0 (rad)")
    require(cfg, "tracking.min_area", lambda v: is_int(v) and v >= 0, "an integer >= 0 (px)")
    require(cfg, "tracking.lost_iou", lambda v: is_num(v) and 0 <= v <= 1, "a number in [0, 1]")
    require(cfg, "tracking.reinit_after", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    require(cfg, "tracking.resample_threshold", lambda v: is_num(v) and 0 <= v <= 1, "a number in [0, 1]")
    require(cfg, "tracking.smooth", lambda v: is_int(v) and v >= 0 and (v == 0 or v % 2 == 1),
            "0 (off) or an odd integer >= 3 (frames)")
    for k in ("arm_proposals", "leg_proposals", "root_proposals"):
        require(cfg, f"tracking.{k}", lambda v: isinstance(v, bool), "true or false")
    require(cfg, "tracking.smooth_order", lambda v: is_int(v) and v >= 0, "an integer >= 0 (< smooth)")
    require(cfg, "tracking.estimate", lambda v: v in ESTIMATES, " | ".join(ESTIMATES))
    require(cfg, "tracking.runs", lambda v: is_int(v) and v >= 1, "an integer >= 1")
    d = OmegaConf.to_container(cfg.tracking, resolve=True)
    seed, n_jobs, runs = d.pop("seed"), d.pop("n_jobs"), d.pop("runs")
    from fqhma.tracking import TrackerParams

    try:
        TrackerParams.from_dict(d)  # every remaining check, before any work
    except (TypeError, ValueError) as e:
        raise ConfigError(f"tracking: {e}") from None
    return {"params": d, "seed": seed, "n_jobs": n_jobs, "runs": runs}


def _track_one(job):
    """Worker: one tracker run of one sequence (path, params dict, seed, row of the index, run) -> column dict."""
    path, params, seed, row, run = job
    from fqhma.silhouettes import load_masks
    from fqhma.tracking import TrackerParams, track_sequence

    masks = load_masks(path)
    if masks.shape[0] != row["n_frames"]:
        raise ValueError(f"{path}: {masks.shape[0]} frames, index says {row['n_frames']}")
    out = track_sequence(masks, TrackerParams.from_dict(params), run_seed(seed, row["sequence_id"], run))
    return row, run, out


def run(cfg) -> None:
    tp = tracking_params(cfg)

    import pandas as pd
    import pyarrow as pa

    from fqhma.io import write_parquet
    from fqhma.tracking import track_columns, tracks_schema

    index_path = SILHOUETTES / "index.parquet"
    if not index_path.exists():
        raise FileNotFoundError(f"{index_path}: no silhouette index; run the extract stage first")
    index = pd.read_parquet(index_path)
    miss = [c for c in (*SEQ_COLS, "n_frames") if c not in index.columns]
    if miss:
        raise ValueError(f"{index_path}: lacks columns {miss}")
    jobs = []
    for row in index[[*SEQ_COLS, "n_frames"]].to_dict("records"):
        path = SILHOUETTES / f"{row['sequence_id']}.npz"
        if not path.exists():
            raise FileNotFoundError(f"{path}: listed in {index_path} but missing")
        jobs += [(str(path), tp["params"], tp["seed"], row, run) for run in range(tp["runs"])]

    if tp["n_jobs"] == 1 or len(jobs) <= 1:
        results = map(_track_one, jobs)
        pool = None
    else:
        import multiprocessing as mp

        pool = ProcessPoolExecutor(max_workers=tp["n_jobs"], mp_context=mp.get_context("spawn"))
        results = pool.map(_track_one, jobs)
    skeleton = tp["params"]["skeleton"]
    cols = track_columns(skeleton)
    schema = tracks_schema(skeleton)
    parts = []
    try:
        for row, run, out in progress(results, total=len(jobs), desc="track", unit="run"):
            n = len(out["frame"])
            part = {c: np.full(n, row[c], dtype=object) for c in SEQ_COLS}
            part["run"] = np.full(n, run, dtype=np.int32)
            part.update({c: out[c] for c in cols})
            parts.append(pa.table(part, schema=schema))
    finally:
        if pool is not None:
            pool.shutdown()
    table = pa.concat_tables(parts) if parts else schema.empty_table()
    write_parquet(TRACKS, table)
    n_lost = int(np.sum(table.column("lost").to_numpy())) if table.num_rows else 0
    log.info("track: %d sequences x %d runs, %d frames (%d lost) -> %s", len(index), tp["runs"], table.num_rows,
             n_lost, TRACKS)


__all__ = ["run", "tracking_params", "sequence_seed", "run_seed", "ConfigError"]

if __name__ == "__main__":
    main(run)
