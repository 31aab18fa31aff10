"""Stage qnt: data/states.parquet -> data/qnt.parquet (the qualitative normalised template, eq. 15).

Params: ``circle`` (``r, s, kappa0, orientation_offset``: checked against the states' metadata) and
``qnt`` (``m, normalization, translation, sides, lost_frames, velocity, angular_velocity,
angular_velocity_scale, hip_speed_scale, velocity_weight, arm_velocity_weight, hip_speed_weight,
symmetry_weight, symmetry_joints, trunk_weight, arm_weight, hip_vertical_weight, hip_vertical_scale,
asymmetry_weight, asymmetry_joints, asymmetry_scale``).
"""
from __future__ import annotations

import json
from pathlib import Path

from stages._common import is_int, is_num, log, main, require
from stages.quantize import circle_params  # the same circle.* checks as the quantize stage

STATES = Path("data/states.parquet")
QNT = Path("data/qnt.parquet")


def qnt_params(cfg) -> dict:
    """Validated ``qnt.*`` values as keyword arguments of :func:`fqhma.qnt.build_qnts`."""
    from omegaconf import ListConfig

    from fqhma.qnt import (ANGULAR_VELOCITY_MODES, ASYMMETRY_JOINTS, LOST_FRAMES, NORMALIZATIONS, SIDES,
                           SYMMETRY_JOINTS, TRANSLATIONS)

    p = {
        "m": require(cfg, "qnt.m", lambda v: is_int(v) and v >= 2, "an integer >= 2"),
        "normalization": require(cfg, "qnt.normalization", lambda v: v in NORMALIZATIONS,
                                 " | ".join(NORMALIZATIONS)),
        "translation": require(cfg, "qnt.translation", lambda v: v in TRANSLATIONS, " | ".join(TRANSLATIONS)),
        "velocity": require(cfg, "qnt.velocity", lambda v: isinstance(v, bool), "true | false"),
        "sides": require(cfg, "qnt.sides", lambda v: v in SIDES, " | ".join(SIDES)),
        "lost_frames": require(cfg, "qnt.lost_frames", lambda v: v in LOST_FRAMES, " | ".join(LOST_FRAMES)),
        "angular_velocity_mode": require(cfg, "qnt.angular_velocity", lambda v: v in ANGULAR_VELOCITY_MODES,
                                         " | ".join(ANGULAR_VELOCITY_MODES)),
    }
    for key in ("angular_velocity_scale", "hip_speed_scale", "hip_vertical_scale", "asymmetry_scale"):
        p[key] = float(require(cfg, f"qnt.{key}", lambda v: is_num(v) and v > 0, "a number > 0"))
    for key in ("velocity_weight", "hip_speed_weight", "hip_vertical_weight", "symmetry_weight", "trunk_weight",
                "arm_weight", "asymmetry_weight"):
        p[key] = float(require(cfg, f"qnt.{key}", lambda v: is_num(v) and v >= 0, "a number >= 0"))
    arm = require(cfg, "qnt.arm_velocity_weight", lambda v: v is None or (is_num(v) and v >= 0),
                  "null (= velocity_weight) or a number >= 0")
    p["arm_velocity_weight"] = None if arm is None else float(arm)
    for key, allowed in (("symmetry_joints", SYMMETRY_JOINTS), ("asymmetry_joints", ASYMMETRY_JOINTS)):
        joints = require(cfg, f"qnt.{key}",
                         lambda v: isinstance(v, (list, tuple, ListConfig)) and len(v) > 0
                         and all(j in allowed for j in v) and len(set(v)) == len(v),
                         f"a list of distinct joints of {', '.join(allowed)}")
        p[key] = tuple(str(j) for j in joints)
    if p["hip_vertical_weight"] > 0 and not p["velocity"]:
        log.warning("qnt.hip_vertical_weight = %g does nothing with qnt.velocity = false (the vertical speed is "
                    "one of the velocity features)", p["hip_vertical_weight"])
    return p


def run(cfg) -> None:
    circle = circle_params(cfg)
    p = qnt_params(cfg)

    import pyarrow.parquet as pq

    from fqhma.io import write_parquet
    from fqhma.qnt import build_qnts, qnt_table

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
            "sides": p["sides"], "lost_frames": p["lost_frames"], "symmetry_weight": p["symmetry_weight"],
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
