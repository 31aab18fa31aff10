"""Stage quantize: data/tracks.parquet -> data/states.parquet (the fuzzy qualitative unit circle, eqs. 3-8).

Params: ``circle.r``, ``circle.s``, ``circle.kappa0``, ``circle.orientation_offset``, ``tracking.skeleton``.
"""
from __future__ import annotations

from pathlib import Path

from stages._common import is_int, is_num, log, main, require

TRACKS = Path("data/tracks.parquet")
STATES = Path("data/states.parquet")


def circle_params(cfg) -> dict:
    """Validated ``circle.*`` values as keyword arguments of :class:`fqhma.circle.UnitCircle`."""
    return {
        "r": require(cfg, "circle.r", lambda v: is_int(v) and v >= 2, "an integer >= 2"),
        "s": require(cfg, "circle.s", lambda v: is_int(v) and v >= 2, "an integer >= 2"),
        "kappa0": float(require(cfg, "circle.kappa0", lambda v: is_num(v) and v > 0, "a number > 0")),
        "orientation_offset": float(require(cfg, "circle.orientation_offset", lambda v: is_num(v) and 0 <= v < 1,
                                            "a number in [0, 1) (state spacings)")),
    }


def run(cfg) -> None:
    circle = circle_params(cfg)
    skeleton = require(cfg, "tracking.skeleton", lambda v: v in ("half", "full"), "half | full")

    import pyarrow.parquet as pq

    from fqhma.circle import UnitCircle, quantize_track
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
