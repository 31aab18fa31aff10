"""Stage quantize: data/tracks.parquet -> data/states.parquet (the fuzzy qualitative unit circle, eqs. 3-8).

Params: ``circle.r``, ``circle.s``, ``circle.kappa0``, ``circle.orientation_offset``, ``tracking.skeleton``.
"""
from __future__ import annotations

from pathlib import Path

from stages._common import log, main

TRACKS = Path("data/tracks.parquet")
STATES = Path("data/states.parquet")


def run(cfg) -> None:
    from fqhma.fuzzy.circle import circle_params

    from fqhma.config import checked
    from fqhma.skeleton import SKELETON

    circle = circle_params(cfg)
    skeleton = checked(cfg, "tracking.skeleton", SKELETON)

    import pyarrow.parquet as pq

    from fqhma.fuzzy.circle import UnitCircle, quantize_track
    from fqhma.io import write_parquet
    from fqhma.skeleton import get_skeleton

    if not TRACKS.exists():
        raise FileNotFoundError(f"{TRACKS}: no track table; run the track stage first")
    tracks = pq.read_table(TRACKS).to_pandas()
    try:
        table = quantize_track(tracks, get_skeleton(skeleton), UnitCircle(**circle))
    except ValueError as e:
        raise ValueError(f"{TRACKS}: {e}") from None
    write_parquet(STATES, table)
    log.info("quantize: %d frames of %d sequences -> %d state rows in %s", len(tracks),
             tracks["sequence_id"].nunique(), table.num_rows, STATES)

if __name__ == "__main__":
    main(run)
