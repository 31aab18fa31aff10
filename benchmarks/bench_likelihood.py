"""Speed of the likelihood path's kernels on one core against straightforward numpy/scipy versions of
the same functions, same run: ``render_stats`` + ``log_likelihood_from_stats`` per particle against
:func:`fqhma.tracking.likelihood.loop_log_likelihood` (one full-image mask per particle), on condensation-like
particles (all different) and on a local-search batch (particles differing in one or two joints);
``particle_capsules`` against :func:`fqhma.skeleton.forward` and stacking; ``prepare_frame`` against
an opencv edge map and scipy's distance transform (tests/tracking/test_likelihood.py's reference) plus
``np.packbits``; ``log_likelihood_from_stats`` against its formula in numpy (the tests' reference).

Usage: ``python benchmarks/bench_likelihood.py [--repeat 7] [--loop-particles 40]``

Times are process CPU time (one thread), best of ``--repeat``; 180 x 144 silhouettes of a rendered
walk (80 px tall body). Every row also checks that the two agree.
"""
from __future__ import annotations

import os
import sys

for _v in ("NUMBA_NUM_THREADS", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_v] = "1"
sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))  # the repo: tests/

import argparse  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

from bench_tracking import rendered_walk  # noqa: E402
from fqhma.tracking import likelihood as lk  # noqa: E402
from fqhma import skeleton as sk  # noqa: E402
from fqhma.tracking import filter as tr  # noqa: E402
from tests.test_likelihood import reference_dt, reference_log_likelihood  # noqa: E402


def best(f, repeat, min_time=0.05):
    """Best CPU time (s) per call of ``f`` over ``repeat`` rounds of at least ``min_time`` s."""
    f()
    n = 1
    while True:
        t0 = time.process_time()
        for _ in range(n):
            f()
        if time.process_time() - t0 >= min_time:
            break
        n *= 2
    out = np.inf
    for _ in range(repeat):
        t0 = time.process_time()
        for _ in range(n):
            f()
        out = min(out, (time.process_time() - t0) / n)
    return out


def local_search_states(model, x0, n=5, span=0.15):
    """A local-search batch like the tracker's: tx, ty, trunk on 9 values each, then each limb's two
    joints on an n x n grid."""
    one = np.linspace(-1.0, 1.0, 9)
    blocks = []
    for d, s in ((0, 0.04 * model.height), (1, 0.04 * model.height), (2, 0.1)):
        X = np.repeat(x0[None], 9, axis=0)
        X[:, d] += one * s
        blocks.append(X)
    g = np.linspace(-span, span, n)
    gi, gj = (a.ravel() for a in np.meshgrid(g, g, indexing="ij"))
    for i in range(3, model.dim - 1, 2):
        X = np.repeat(x0[None], n * n, axis=0)
        X[:, i] += gi
        X[:, i + 1] += gj
        blocks.append(X)
    return model.clip(np.concatenate(blocks))


def forward_capsules(angles, tx, ty, lengths, radii, skel):
    """Capsules (P, C, 5) from :func:`fqhma.skeleton.forward`'s landmarks (the head disc last)."""
    lm = {k: sk.to_image(v, tx, ty) for k, v in sk.forward(angles, lengths).items()}
    ends = [(lm[a], lm[b], radii[wk]) for wk, a, b in sk.capsules(skel)] + [(lm["Hd"], lm["Hd"], lengths["head_radius"])]
    return np.stack([np.concatenate([a, b, np.full((len(tx), 1), r)], axis=1) for a, b, r in ends], axis=1)


def numpy_frame(mask, clip):
    """The packed silhouette and its clipped edge distances, with numpy/scipy/opencv."""
    bits = np.packbits(np.pad(mask, ((0, 0), (0, -mask.shape[1] % 64))), axis=1, bitorder="little")
    return np.ascontiguousarray(bits).view("<u8"), reference_dt(mask, clip)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--loop-particles", type=int, default=40)
    args = ap.parse_args()
    masks, pose, _ = rendered_walk(20)
    skel = sk.get_skeleton("full")
    model = tr.BodyModel(skel, pose["height"], tr.TrackerParams())
    x0 = np.array([pose["tx"], pose["ty"]] + [pose[j] for j in skel.joints])
    rng = np.random.default_rng(0)
    params = lk.LikelihoodParams()
    mask = masks[5]
    frame = lk.prepare_frame(mask, params.edge_clip)
    bits, dt = numpy_frame(mask, params.edge_clip)
    assert np.array_equal(frame.fg_bits, bits) and np.array_equal(frame.dt, dt), "prepare_frame differs"

    rows = []

    def row(what, unit, t_ref, t_new):
        rows.append(f"| {what} | {t_ref * 1e6:.2f} {unit} | {t_new * 1e6:.2f} {unit} | {t_ref / t_new:.0f}x |")

    for label, X in (("condensation", model.clip(x0 + rng.normal(0, 0.05, (400, model.dim)))),
                     ("condensation", model.clip(x0 + rng.normal(0, 0.05, (2000, model.dim)))),
                     ("local search", local_search_states(model, x0))):
        caps = model.capsules(X)
        P, sub = len(caps), caps[:: max(1, len(caps) // args.loop_particles)]
        ll = lk.log_likelihood(caps, frame, params)
        assert np.allclose(lk.loop_log_likelihood(sub, mask, params), ll[:: max(1, len(caps) // args.loop_particles)])
        row(f"render_stats + log_likelihood_from_stats, {label}, {P} particles", "us/particle",
            best(lambda: lk.loop_log_likelihood(sub, mask, params), args.repeat) / len(sub),
            best(lambda: lk.log_likelihood(caps, frame, params), args.repeat) / P)
    for P in (1, 127, 400, 2000):
        X = model.clip(x0 + rng.normal(0, 0.05, (P, model.dim)))
        ang, L, R = model.angles(X), model.lengths, model.radii
        assert np.allclose(lk.particle_capsules(ang, X[:, 0], X[:, 1], L, R, skel),
                           forward_capsules(ang, X[:, 0], X[:, 1], L, R, skel), rtol=0, atol=1e-9)
        row(f"particle_capsules, {P} particles", "us/call",
            best(lambda: forward_capsules(ang, X[:, 0], X[:, 1], L, R, skel), args.repeat),
            best(lambda: lk.particle_capsules(ang, X[:, 0], X[:, 1], L, R, skel), args.repeat))
    row("prepare_frame", "us/frame", best(lambda: numpy_frame(mask, params.edge_clip), args.repeat),
        best(lambda: lk.prepare_frame(mask, params.edge_clip), args.repeat))
    for P in (1, 400):
        st = lk.render_stats(model.capsules(model.clip(x0 + rng.normal(0, 0.05, (P, model.dim)))), frame)
        assert np.array_equal(lk.log_likelihood_from_stats(st, frame.fg_area, params),
                              reference_log_likelihood(st, frame.fg_area, params))
        row(f"log_likelihood_from_stats, {P} particles", "us/call",
            best(lambda: reference_log_likelihood(st, frame.fg_area, params), args.repeat),
            best(lambda: lk.log_likelihood_from_stats(st, frame.fg_area, params), args.repeat))
    print(f"# one core, CPU time, best of {args.repeat}; 180 x 144 silhouette, 80 px body; results agree")
    print("| what | straightforward numpy | fqhma.tracking.likelihood | speed-up |")
    print("|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
