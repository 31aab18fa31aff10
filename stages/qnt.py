"""Stage qnt: data/states.parquet -> data/qnt.parquet (the qualitative normalised template, eq. 15).

Params: ``circle`` (``r, s, kappa0, orientation_offset``: checked against the states' metadata) and
``qnt`` (``m, normalization, translation, sides, lost_frames, orientation_distance, velocity, angular_velocity_mode,
angular_velocity_scale, hip_speed_scale, velocity_weight, arm_velocity_weight, hip_speed_weight,
symmetry_weight, symmetry_joints, trunk_weight, arm_weight, hip_vertical_weight, hip_vertical_scale,
asymmetry_weight, asymmetry_joints, asymmetry_scale``).
"""
from __future__ import annotations

import json
from pathlib import Path

from stages._common import log, main

STATES = Path("data/states.parquet")
QNT = Path("data/qnt.parquet")


def run(cfg) -> None:
    from fqhma.fuzzy.circle import circle_params
    from fqhma.recognition.qnt import qnt_params

    circle = circle_params(cfg)
    p = qnt_params(cfg)

    import pyarrow.parquet as pq

    from fqhma.io import write_parquet
    from fqhma.recognition.qnt import build_qnts, qnt_table

    if not STATES.exists():
        raise FileNotFoundError(f"{STATES}: no states table; run the quantize stage first")
    table = pq.read_table(STATES)
    md = {k.decode(): v.decode() for k, v in (table.schema.metadata or {}).items()}
    for key, want in circle.items():  # the states must come from the same circle
        if key in md and float(md[key]) != float(want):
            raise ValueError(f"{STATES}: quantised with {key} = {md[key]} but circle.{key} = {want}; "
                             "rerun the quantize stage")
    states = table.to_pandas()
    try:
        ids, X, features = build_qnts(states, **circle, **p)
    except ValueError as e:
        raise ValueError(f"{STATES}: {e}") from None
    info = {"normalization": p["normalization"], "translation": p["translation"], "velocity": p["velocity"],
            "sides": p["sides"], "lost_frames": p["lost_frames"],
            "orientation_distance": p["orientation_distance"], "symmetry_weight": p["symmetry_weight"],
            "symmetry_joints": list(p["symmetry_joints"]), "trunk_weight": p["trunk_weight"],
            "arm_weight": p["arm_weight"], "asymmetry_weight": p["asymmetry_weight"],
            "asymmetry_joints": list(p["asymmetry_joints"]), "asymmetry_scale": p["asymmetry_scale"],
            **circle, "skeleton": md.get("skeleton", ""),
            "velocity_features": {k: p[k] for k in ("angular_velocity_mode", "angular_velocity_scale",
                                                     "hip_speed_scale", "velocity_weight", "arm_velocity_weight",
                                                     "hip_speed_weight", "hip_vertical_weight",
                                                     "hip_vertical_scale")}}
    write_parquet(QNT, qnt_table(ids, X, features, info))
    log.info("qnt: %d sequences -> %s (m=%d, F=%d, %s)", len(ids), QNT, p["m"], X.shape[-1],
             json.dumps(p))


if __name__ == "__main__":
    main(run)
