"""Speed of the condensation tracker on one core: frames/s at 400, 800, 2000 particles on 180 x 144
silhouettes, against a straightforward per-particle loop of the same likelihood, same run.

Usage: ``python benchmarks/bench_tracking.py [--frames 60] [--loop-particles 40]``

The silhouettes are a rendered walk (80 px tall body). The tracker starts from a manual pose, so the
figures are per-frame costs (prediction, likelihood, weights, resampling, estimate), not the initial
search. ``default`` is the pipeline's tracker (condensation plus 4 rounds of local search on the
best particle), ``plain`` one condensation step per frame, ``partitioned`` moves and weighs the torso
and then each limb in turn. ``default`` is the tracker a body that travels gets, without the terms for
bodies in place (``tracking.prior.arm_exclusion_scope`` and ``tracking.likelihood.thin_scope``: ``in_place``;
the rows set them off, as a walk of a few frames may not travel far enough to count); ``in-place terms for
every body`` is the default with both scopes ``all``, the tracker a body in place gets: the cost of the
arms' exclusion and of the thin parts' frames (and of the different particles they lead to). The loop's frame rate is 1 / (E x its measured time per particle), E the
tracker's likelihood evaluations per frame (counted); "likelihood-only" scores N particles per frame. Rates are
from the process's CPU time (one thread: the figure for one core even on a shared machine), best of
``--repeat`` runs; the tracker's wall-clock rate is in parentheses. "tracker / loop" is the speed-up
of the tracker over the same tracker scoring its particles with the loop.
"""
from __future__ import annotations

import os

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from fqhma.tracking import likelihood as lk  # noqa: E402
from fqhma import skeleton as sk  # noqa: E402
from fqhma.tracking import filter as tr  # noqa: E402


def rendered_walk(T, height=80.0, H=144, W=180):
    t = np.arange(T)
    w = 2 * np.pi / 24
    a = {"trunk": np.pi + 0.04 * np.sin(2 * w * t), "shoulder": np.pi / 2 + 0.35 * np.sin(w * t + np.pi),
         "elbow": np.pi + 0.3 + 0.2 * np.sin(w * t), "hip": np.pi + 0.4 * np.sin(w * t),
         "knee": np.pi - 0.35 - 0.3 * np.sin(w * t + 1.2),
         "shoulder2": sk.mirror_angle("shoulder", np.pi / 2 + 0.35 * np.sin(w * t)),
         "elbow2": sk.mirror_angle("elbow", np.pi + 0.3 + 0.2 * np.sin(w * t + np.pi)),
         "hip2": sk.mirror_angle("hip", np.pi + 0.4 * np.sin(w * t + np.pi)),
         "knee2": sk.mirror_angle("knee", np.pi - 0.35 - 0.3 * np.sin(w * t + np.pi + 1.2))}
    tx, ty = 50 + 1.0 * t, np.full(T, 72.0)
    L, R = lk.body_dimensions(height)
    caps = lk.particle_capsules(a, tx, ty, L, R, sk.get_skeleton("full"))
    masks = np.stack([lk.rasterize(c, (H, W)) for c in caps])
    pose = {"tx": tx[0], "ty": ty[0], "height": height, **{j: float(sk.wrap(a[j][0])) for j in a}}
    return masks, pose, caps


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--loop-particles", type=int, default=40)
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs of each measurement")
    args = ap.parse_args()
    masks, pose, _ = rendered_walk(args.frames)
    # warm up the numba kernels
    tr.track_sequence(masks[:3], tr.TrackerParams(particles=50, init=tr.InitParams(pose=pose)), 0)

    # the straightforward loop: time per particle of the same likelihood
    params = lk.LikelihoodParams()
    rng = np.random.default_rng(0)
    model = tr.BodyModel(sk.get_skeleton("full"), pose["height"], tr.TrackerParams())
    x0 = np.array([pose["tx"], pose["ty"]] + [pose[j] for j in sk.get_skeleton("full").joints])
    X = model.clip(x0 + rng.normal(0, 0.05, (args.loop_particles, model.dim)))
    caps = model.capsules(X)
    loop_per_particle = np.inf
    for _ in range(args.repeat):
        t0 = time.process_time()
        ll_loop = lk.loop_log_likelihood(caps, masks[0], params)
        loop_per_particle = min(loop_per_particle, (time.process_time() - t0) / len(caps))
    ll_vec = lk.log_likelihood(caps, lk.prepare_frame(masks[0], params.edge_clip), params)
    assert np.allclose(ll_loop, ll_vec), "loop and kernel disagree"

    print(f"# one core; {args.frames} frames of 180 x 144; loop measured on {len(caps)} particles "
          f"({loop_per_particle * 1e3:.3f} ms per particle)")
    print("| particles | tracker | likelihood evaluations / frame | tracker frames/s (wall) "
          "| likelihood-only frames/s | loop frames/s | tracker / loop |")
    print("|---|---|---|---|---|---|---|")
    # the default for a body that travels (both terms off, as tr.track_sequence gives a walk), whatever --frames
    configs = [("default", {"prior": tr.PriorParams(arm_exclusion=0.0), "likelihood": lk.LikelihoodParams(w_thin=0.0)}),
               ("in-place terms for every body", {"prior": tr.PriorParams(arm_exclusion_scope="all"),
                                                  "likelihood": lk.LikelihoodParams(thin_scope="all")}),
               ("plain (refine 0)", {"refine": 0}),
               ("partitioned", {"refine": 0, "partitioned": True})]
    for (label, kw), n in ((c, n) for c in configs for n in (400, 800, 2000)):
        # facing right, as the walk is: the pipeline's automatic start always fixes a facing
        p = tr.TrackerParams(particles=n, init=tr.InitParams(pose=pose, facing="right"), **kw)
        # likelihood evaluations per frame, counted on one run: the loop would do as many
        count = [0]
        orig = lk.render_stats

        def counting(caps, frame, _orig=orig):
            count[0] += len(caps)
            return _orig(caps, frame)
        lk.render_stats = counting
        tr.track_sequence(masks, p, 0)
        lk.render_stats = orig
        evals = count[0] / args.frames
        cpu, wall, cpu_ll = np.inf, np.inf, np.inf
        Xn = model.clip(x0 + rng.normal(0, 0.05, (n, model.dim)))
        for _ in range(args.repeat):
            t0, w0 = time.process_time(), time.perf_counter()
            tr.track_sequence(masks, p, 0)
            cpu, wall = min(cpu, time.process_time() - t0), min(wall, time.perf_counter() - w0)
            t0 = time.process_time()
            for m in masks:
                lk.log_likelihood(model.capsules(Xn), lk.prepare_frame(m, params.edge_clip), params)
            cpu_ll = min(cpu_ll, time.process_time() - t0)
        fps, fps_wall, fps_ll = args.frames / cpu, args.frames / wall, args.frames / cpu_ll
        fps_loop = 1.0 / (evals * loop_per_particle)
        print(f"| {n} | {label} | {evals:.0f} | {fps:.0f} ({fps_wall:.0f}) | {fps_ll:.0f} | "
              f"{fps_loop:.3f} | {fps / fps_loop:.0f}x |")


if __name__ == "__main__":
    main()
