"""Speed of the foreground evidence kernel (numba) against the plain numpy formulation it replaced,
measured in the same run on the same frames; also checks that both give identical maps.

Usage: ``python benchmarks/bench_silhouettes.py [--frames 60] [--repeat 5]``.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def numpy_evidence(frames, bg, params):
    """The numpy baseline (no texture test, as before the kernel): same formulas, whole arrays."""
    from fqhma.data.silhouettes import illumination_gain

    f = frames.astype(np.float32)
    a = (f * bg).sum(-1) / ((bg * bg).sum(-1) + 1e-6)
    gain = illumination_gain(a, params.illumination_window)
    b = bg * gain[..., None]
    a = a / gain
    d = np.sqrt(((f - b) ** 2).sum(-1))
    chroma = np.sqrt(((f - a[..., None] * b) ** 2).sum(-1))
    shadow = (a > params.shadow_min) & (a < params.shadow_max) & (chroma < params.shadow_chroma)
    return (d > params.low) & ~shadow, (d > params.high) & ~shadow


def main(argv=None) -> int:
    import dataclasses

    from fqhma.data.silhouettes import SubtractionParams, foreground_evidence, median_background
    from tests._scenes import render

    ap = argparse.ArgumentParser()
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--repeat", type=int, default=5)
    a = ap.parse_args(argv)
    frames, _ = render("walk", t=a.frames, h=144, w=180, seed=0, shadow=True)
    bg = median_background(frames)
    p = dataclasses.replace(SubtractionParams(), shadow_texture=0.0)
    foreground_evidence(frames[:2], bg, p)  # compile
    w1, s1 = foreground_evidence(frames, bg, p)
    w0, s0 = numpy_evidence(frames, bg, p)
    agree = float(((w0 == w1) & (s0 == s1)).mean())

    def best(fn):
        ts = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            fn()
            ts.append(time.perf_counter() - t0)
        return min(ts)

    t_np = best(lambda: numpy_evidence(frames, bg, p))
    t_nb = best(lambda: foreground_evidence(frames, bg, p))
    t_tx = best(lambda: foreground_evidence(frames, bg, SubtractionParams()))
    n = len(frames)
    print(f"{n} frames 180x144: numpy {1e3 * t_np / n:.2f} ms/frame, numba kernel {1e3 * t_nb / n:.2f} ms/frame "
          f"(x{t_np / t_nb:.1f}); with the texture test {1e3 * t_tx / n:.2f} ms/frame; maps agree on {agree:.6f}")
    return 0 if agree > 0.9999 else 1


if __name__ == "__main__":
    sys.exit(main())
