"""Stage `synthesize`: render the embedded synthetic dataset into `data/synthetic/` (issue 2).

Writes, as one atomic folder: `videos/<sequence_id>.avi` (decoded back and checked frame for frame;
lossy codecs: its size),
`backgrounds/<env>.png` (the empty scene), `masks/<sequence_id>.npz` (true silhouettes, if
`synthetic.masks`), `index.parquet` and `truth.parquet` (docs/architecture.md). Reads `synthetic.*`.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

from stages._common import log, main, progress

OUT = Path("data/synthetic")


def _config(cfg) -> tuple[dict, dict]:
    """All `synthetic.*` values, validated before any work (ConfigError names key, value, allowed): as a
    mapping (each environment's `subjects` and `codec` resolved) and the renderer's environments by name."""
    from fqhma.config import as_mapping, from_config
    from fqhma.data import synthetic as sy

    params = from_config(sy.SyntheticParams, cfg, "synthetic")
    c = as_mapping(params)
    for e in c["environments"].values():
        e["subjects"] = c["subjects"] if e["subjects"] is None else e["subjects"]
        e["codec"] = c["codec"] if e["codec"] is None else e["codec"]
    return c, {name: sy.environment(name, e, params) for name, e in params.environments.items()}


def _render_one(job):
    """Simulate, render, write and verify one sequence; returns (Motion, index row)."""
    from fqhma.data import render as rd
    from fqhma.data import synthetic as sy

    c, root, env, bg, subject_index, activity, rep, codec = job
    seed = c["seed"]
    subject = sy.make_subject(seed, subject_index)
    rng = np.random.default_rng([seed, 41, subject_index, sy._code(activity), sy._code(env.name), rep])
    n = c["frames"] + int(rng.integers(-c["frames_jitter"], c["frames_jitter"] + 1))
    if env.wild:
        from fqhma.data import wild

        motion = wild.simulate(subject, activity, env, rep, n, seed)
        frames, masks, _ = wild.render(motion, subject, env, bg, seed, wild.figure_for(subject, env, seed))
    else:
        motion = sy.simulate(subject, activity, env, rep, n, seed)
        frames, masks = sy.render(motion, subject, env, bg, seed)
    video = Path("videos") / f"{motion.sequence_id}.avi"
    rd.write_avi(root / video, frames, env.fps, codec)
    decoded = rd.read_avi(root / video)
    if decoded.shape != frames.shape or (codec == "FFV1" and not np.array_equal(decoded, frames)):
        raise ValueError(f"{root / video}: decoded {decoded.shape} differs from the {frames.shape} written")
    mask_path = Path("masks") / f"{motion.sequence_id}.npz"
    if c["masks"]:
        rd.write_masks(root / mask_path, masks)
    row = dict(sequence_id=motion.sequence_id, subject=motion.subject, activity=activity,
               environment=env.name, repetition=rep, n_frames=motion.n_frames, height=env.height,
               width=env.width, fps=env.fps, video=video.as_posix(),
               background=f"backgrounds/{env.name}.png",
               masks=mask_path.as_posix() if c["masks"] else "", view=motion.view,
               direction=motion.direction)
    return motion, row


def run(cfg) -> None:
    import cv2

    from fqhma.data import synthetic as sy
    from fqhma.io import atomic_dir, atomic_path, write_parquet

    c, envs = _config(cfg)
    with atomic_dir(OUT) as root:
        (root / "videos").mkdir()
        (root / "backgrounds").mkdir()
        if c["masks"]:
            (root / "masks").mkdir()
        jobs = []
        for name, env in envs.items():
            if env.wild:
                from fqhma.data import wild

                bg = wild.background(env, c["seed"])
                view = wild.base_view(bg)
            else:
                bg = view = sy.background(env, c["seed"])
            with atomic_path(root / "backgrounds" / f"{name}.png", ".png") as tmp:
                if not cv2.imwrite(str(tmp), np.rint(view).astype(np.uint8)[..., ::-1]):
                    raise ValueError(f"{tmp}: cannot write the background image")
            e = c["environments"][name]
            for s in range(e["subjects"]):
                for a in e["activities"]:
                    for r in range(1, e["repetitions"] + 1):
                        jobs.append((c, root, env, bg, s, a, r, e["codec"]))
        log.info("synthesize: %d sequences in %d environments -> %s", len(jobs), len(envs), OUT)
        if c["n_jobs"] > 1:
            with ProcessPoolExecutor(c["n_jobs"]) as ex:
                results = list(progress(ex.map(_render_one, jobs, chunksize=4), total=len(jobs),
                                        desc="synthesize", unit="seq"))
        else:
            results = [_render_one(j) for j in progress(jobs, desc="synthesize", unit="seq")]
        motions = [m for m, _ in results]
        write_parquet(root / "truth.parquet", sy.truth_table(motions))
        write_parquet(root / "index.parquet", sy.index_table(r for _, r in results))
        log.info("synthesize: %d frames written", sum(m.n_frames for m in motions))


if __name__ == "__main__":
    main(run)
