"""Stage track: data/silhouettes/ -> data/tracks.parquet (condensation tracking, Sec. II-B).

Params: ``tracking.*`` (particles, seed, runs, n_jobs, skeleton, noise.*, damping, likelihood.*, init.*,
limits, shoulder_stop, prior.*, min_area, lost_iou, reinit_after, resample_threshold, estimate, refine, refine_by, partitioned,
layers, layer_noise, smooth, smooth_order, smooth_wrap, arm_proposals, leg_proposals, root_proposals).
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from stages._common import log, main, progress

SILHOUETTES = Path("data/silhouettes")
TRACKS = Path("data/tracks.parquet")
SEQ_COLS = ("sequence_id", "subject", "activity", "environment")


def _track_one(job):
    """Worker: one tracker run of one sequence (path, params dict, seed, row of the index, run) -> column dict."""
    path, params, seed, row, run = job
    from fqhma.io import load_masks
    from fqhma.tracking.filter import TrackerParams, track_sequence
    from fqhma.tracking.seeds import run_seed

    masks = load_masks(path)
    if masks.shape[0] != row["n_frames"]:
        raise ValueError(f"{path}: {masks.shape[0]} frames, index says {row['n_frames']}")
    out = track_sequence(masks, TrackerParams.from_dict(params), run_seed(seed, row["sequence_id"], run))
    return row, run, out


def run(cfg) -> None:
    from fqhma.tracking.filter import tracking_params

    tp = tracking_params(cfg)

    import pandas as pd
    import pyarrow as pa

    from fqhma.io import write_parquet
    from fqhma.tracking.filter import track_columns, tracks_schema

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



if __name__ == "__main__":
    main(run)
