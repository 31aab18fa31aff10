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


def test_no_window_straddles_a_cut_and_a_cut_is_a_boundary():
    shots = np.array([[0, 50], [50, 70], [70, 72], [72, 130]])
    bounds, of = sg.shot_windows(shots, 25.0, 1.6, 0.2)
    for (a, b), k in zip(bounds, of):
        assert shots[k, 0] <= a < b <= shots[k, 1]
    assert bounds[of == 1].tolist() == [[50, 70]]         # shorter than a window: one window of it
    assert not (of == 2).any()                             # shorter than MIN_SHOT: none
    assert not (sg.shot_windows(shots, 25.0, 1.6, 0.2, skip=(0,))[1] == 0).any()
    # the same class everywhere: one segment per recognised shot, the short one unrecognised
    costs = np.tile([0.0, 5.0], (len(bounds), 1))
    segs = sg.segment_shots(costs, bounds, of, shots, ["walk", "run"], 2.0)
    assert [(s.start, s.end, s.activity, s.shot) for s in segs] == [
        (0, 50, "walk", 0), (50, 70, "walk", 1), (70, 72, None, 2), (72, 130, "walk", 3)]
    assert "shorter" in segs[2].note
    assert sg.segment_shots(costs, bounds, of, shots, ["walk", "run"], 2.0, empty=[3])[-1].activity is None


@pytest.mark.parametrize("subject", [13])
def test_joined_activities_with_their_cuts_are_cut_at_the_cuts(subject):
    rng = np.random.default_rng(subject)
    order = [str(a) for a in rng.permutation(S2)]
    track, true_bounds, _ = joined(subject, order)
    tp, st = templates(), settings()
    an = Analysis("joined", None, 25.0, [None], [track])
    shots = np.stack([np.r_[0, true_bounds], np.r_[true_bounds, len(track)]], axis=1)
    bounds, of = sg.shot_windows(shots, 25.0, sg.DEFAULT_WINDOW_S, sg.DEFAULT_STEP_S)
    segs = sg.segment_shots(sg.window_costs(an, bounds, tp, st), bounds, of, shots, tp.classes)
    assert [s.activity for s in segs] == order
    assert [s.end for s in segs[:-1]] == true_bounds.tolist()


def _cheap():
    import dataclasses

    st = settings()
    init = dict(st.tracking["params"]["init"], samples=100, rounds=1, keep=10, sweeps=1, grid=6, shape=False)
    tp = dict(st.tracking, runs=2, params=dict(st.tracking["params"], particles=30, refine=0, init=init))
    return dataclasses.replace(st, tracking=tp)


def test_the_tracker_starts_afresh_at_each_cut():
    """Each shot's track is its own silhouettes' alone, seeded by the shot's first frame: the tracking of
    the whole clip in one piece carries the pose across the cut instead."""
    from fqhma.data import synthetic as sy
    from fqhma.recognition.footage import analyse, track_runs
    from tests.recognition.truth_templates import truth

    parts = []
    for act, subject, x in (("walk", 13, 0), ("jack", 14, 50)):
        m, _ = truth(subject, act, 1, 14)
        env = sy.make_environment("A")
        masks = sy.render(m, sy.make_subject(0, subject), env, sy.background(env, 0), 0)[1]
        parts.append(np.roll(masks, x, axis=2))
    masks = np.concatenate(parts)
    cut = len(parts[0])
    st = _cheap()
    shots = np.array([[0, cut], [cut, len(masks)]])
    an, empty = sg.analyse_shots(masks, 25.0, st, "j", shots)
    assert empty == [] and len(an.tracks) == 2
    whole = analyse(masks, 25.0, st, "j")
    first = track_runs(parts[0], st.tracking, "j")
    second = track_runs(parts[1], st.tracking, f"j@{cut}")
    for r in range(2):
        t = an.tracks[r]
        assert t["frame"].tolist() == list(range(len(masks)))
        np.testing.assert_array_equal(t["tx"].to_numpy()[:cut], first[r]["tx"])
        np.testing.assert_array_equal(t["tx"].to_numpy()[cut:], second[r]["tx"])
        assert not np.array_equal(t["tx"].to_numpy()[cut:], whole.tracks[r]["tx"].to_numpy()[cut:])
