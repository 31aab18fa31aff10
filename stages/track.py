"""Stage track: data/silhouettes/ -> data/tracks.parquet (condensation tracking, Sec. II-B).

Params: ``tracking.*`` (particles, seed, runs, skeleton, noise.*, damping, likelihood.*, init.*,
limits, shoulder_stop, prior.*, min_area, lost_iou, reinit_after, resample_threshold, estimate, refine, refine_by, partitioned,
layers, layer_noise, smooth, smooth_order, smooth_wrap, arm_proposals, leg_proposals, root_proposals); where it runs:
``compute.*`` (:mod:`fqhma.compute`; not a DVC param: it never changes the bytes written).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from stages._common import log, main, progress

SILHOUETTES = Path("data/silhouettes")
TRACKS = Path("data/tracks.parquet")
SEQ_COLS = ("sequence_id", "subject", "activity", "environment")


def _track_one(job):
    """Task: one tracker run of one sequence (path, params dict, seed, row of the index, run) -> its rows,
    a pyarrow table of :func:`fqhma.tracking.filter.tracks_schema`."""
    path, params, seed, row, run = job
    import pyarrow as pa

    from fqhma.io import load_masks
    from fqhma.tracking.filter import TrackerParams, track_columns, track_sequence, tracks_schema
    from fqhma.tracking.seeds import run_seed

    masks = load_masks(path)
    if masks.shape[0] != row["n_frames"]:
        raise ValueError(f"{path}: {masks.shape[0]} frames, index says {row['n_frames']}")
    out = track_sequence(masks, TrackerParams.from_dict(params), run_seed(seed, row["sequence_id"], run))
    n = len(out["frame"])
    part = {c: np.full(n, row[c], dtype=object) for c in SEQ_COLS}
    part["run"] = np.full(n, run, dtype=np.int32)
    part.update({c: out[c] for c in track_columns(params["skeleton"])})
    return pa.table(part, schema=tracks_schema(params["skeleton"]))


def _jobs(tp) -> tuple[list, int]:
    """The tasks (absolute paths: a cluster's workers have their own working directories), sequences."""
    import pandas as pd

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
        jobs += [(str(path.resolve()), tp["params"], tp["seed"], row, run) for run in range(tp["runs"])]
    return jobs, len(index)


def run(cfg) -> None:
    import pyarrow.parquet as pq

    from fqhma.compute import compute_params, executor
    from fqhma.io import combine_parquet, scratch_dir
    from fqhma.tracking.filter import tracking_params, tracks_schema

    tp = tracking_params(cfg)
    comp = compute_params(cfg)
    jobs, n_seq = _jobs(tp)
    schema = tracks_schema(tp["params"]["skeleton"])
    # each run's rows go to a part file as it arrives, in any order; the parts are then combined in the
    # jobs' order: the same bytes for any executor and number of workers, and the client holds one part
    with scratch_dir(TRACKS) as parts, executor(comp, len(jobs)) as ex:
        names = [parts / f"{i:07d}.parquet" for i in range(len(jobs))]
        for i, table in progress(ex.imap_unordered(_track_one, jobs), total=len(jobs), desc="track", unit="run"):
            pq.write_table(table, names[i])
        n_rows = combine_parquet(TRACKS, names, schema)
    lost = pq.read_table(TRACKS, columns=["lost"]).column("lost").to_numpy()
    log.info("track: %d sequences x %d runs, %d frames (%d lost) -> %s", n_seq, tp["runs"], n_rows,
             int(np.sum(lost)), TRACKS)


if __name__ == "__main__":
    main(run)
