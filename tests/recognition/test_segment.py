"""fqhma.recognition.segment: the Viterbi against brute force, and synthetic activities joined end to
end (ground-truth tracks of subjects the templates do not hold, cuts at the joins) cut back into their
activities: every boundary within half a window, every segment named right, in batch and streaming."""
from __future__ import annotations

import itertools

import numpy as np
import pytest

from fqhma.recognition import segment as sg
from fqhma.recognition.footage import Analysis
from tests.recognition.truth_templates import S2, joined, settings, templates


def test_viterbi_is_the_cheapest_path():
    rng = np.random.default_rng(0)
    for _ in range(20):
        n, K, lam = rng.integers(1, 6), rng.integers(1, 4), rng.uniform(0, 2)
        C = rng.random((n, K))
        got = sg.viterbi(C, lam)

        def cost(path):
            return C[np.arange(n), path].sum() + lam * np.count_nonzero(np.diff(path))
        best = min(itertools.product(range(K), repeat=n), key=lambda p: cost(np.array(p)))
        assert cost(got) == pytest.approx(cost(np.array(best)))


def test_window_bounds():
    b = sg.window_bounds(100, 25.0, 1.6, 0.2)
    assert (b[:, 1] - b[:, 0] == 40).all() and (np.diff(b[:, 0]) == 5).all() and b[-1, 1] <= 100
    assert sg.window_bounds(30, 25.0, 1.6, 0.2).tolist() == [[0, 30]]
    # a streaming decision comes at most one window after the segment's last frame
    W, S = sg.window_frames(25.0, 1.6, 0.2)
    lag = sg.decision_lag(25.0, 1.6, 0.2)
    assert lag >= 1 and (lag + 0.5) * S + W / 2 <= W < (lag + 1.5) * S + W / 2


@pytest.mark.parametrize("subject", [13, 14, 15])
def test_joined_activities_are_cut_back(subject):
    rng = np.random.default_rng(subject)
    order = [str(a) for a in rng.permutation(S2)]
    track, true_bounds, _ = joined(subject, order)
    tp, st = templates(), settings()
    an = Analysis("joined", None, 25.0, [None], [track])
    window, step = sg.DEFAULT_WINDOW_S, sg.DEFAULT_STEP_S
    bounds = sg.window_bounds(len(track), 25.0, window, step)
    costs = sg.window_costs(an, bounds, tp, st)
    segs = sg.segment_costs(costs, bounds, tp.classes, len(track))
    assert [s.activity for s in segs] == order
    ends = np.array([s.end for s in segs[:-1]])
    assert np.abs(ends - true_bounds).max() <= 0.5 * window * 25.0
    assert segs[0].start == 0 and segs[-1].end == len(track)
    assert all(a.end == b.start for a, b in zip(segs, segs[1:]))
    # streaming, the windows pushed one by one and decided within a window's latency: every true
    # boundary has a printed one within half a window, and every segment longer than half a window is
    # named right (a window straddling two activities can read as a third for a few windows)
    online = sg.OnlineSegmenter(tp.classes, sg.DEFAULT_SWITCH_COST, sg.decision_lag(25.0, window, step))
    got = []
    for c, b in zip(costs, bounds):
        got += online.push(c, b)
    got += online.finish(len(track))
    printed = np.array([s.end for s in got[:-1]])
    assert all(np.abs(printed - b).min() <= 0.5 * window * 25.0 for b in true_bounds)
    starts = np.r_[0, true_bounds]
    for s in got:
        if s.end - s.start > 0.5 * window * 25.0:
            mid = 0.5 * (s.start + s.end)
            assert s.activity == order[int(np.searchsorted(starts, mid, side="right")) - 1]
    assert sum(s.end - s.start for s in got) == len(track)
