"""The fuzzy qualitative unit circle and Tables I/II helpers (Sec. II-C, eqs. 3-8)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from fqhma.fuzzy.circle import (UnitCircle, circular_state_distance, joint_ranges, quantization_accuracy,
                          quantization_table, state_disagreement)


def test_orientation_states_follow_the_crossings_in_degrees():
    c = UnitCircle(orientation_offset=0.0)
    deg = np.array([0.0, 20.0, 21.0, 50.0, 179.9, 180.1, 339.0, 339.5, 359.99])
    st, mu, v = c.quantize_orientation(np.radians(deg))
    assert list(st) == [1, 1, 2, 3, 8, 9, 15, 16, 16]
    assert np.allclose(v, deg / 360)
    assert np.all((mu >= 0.5) & (mu <= 1))
    # 2 pi wraps to 0 (state 1), negative angles wrap around
    assert c.quantize_orientation(2 * np.pi)[0] == 1 and c.quantize_orientation(-0.01)[0] == 16


def test_translation_normalised_by_chain_length_and_clipped():
    c = UnitCircle(s=12)
    st, mu, v = c.quantize_translation(np.array([0.0, 50.0, 100.0, 130.0]), 100.0)
    assert np.allclose(v, [0, 0.5, 1, 1]) and st[0] == 1 and st[2] == st[3] == 12
    assert st[1] == 6  # 0.5 is the crossing of states 6 and 7: ties to the lower


def test_circular_state_distance():
    assert circular_state_distance(1, 16, 16) == 1
    assert circular_state_distance(3, 11, 16) == 8
    assert circular_state_distance(np.array([1, 2]), np.array([1, 15]), 16).tolist() == [0, 3]


def test_state_disagreement_against_a_counting_oracle():
    rng = np.random.default_rng(0)
    truth = rng.uniform(0, 2 * np.pi, (500, 3))
    tracked = truth + rng.normal(0, 0.1, truth.shape)
    got = state_disagreement(truth, tracked, UnitCircle(orientation_offset=0.0))
    edges = np.radians([20.84, 43.58, 66.32, 89.05, 111.79, 134.53, 157.26, 180.00, 202.74, 225.47,
                        248.21, 270.95, 293.68, 316.42, 339.16])

    def st(a):
        return np.digitize(np.mod(a, 2 * np.pi), edges)

    expect = 100 * np.mean(st(truth) != st(tracked), axis=0)
    assert np.allclose(got, expect, atol=100 / 500 * 2)  # digitize at 2 decimals may differ on a boundary
    assert state_disagreement(truth, truth).tolist() == [0, 0, 0]
    with pytest.raises(ValueError, match="shape"):
        state_disagreement(truth, tracked[:10])


def test_quantization_accuracy_table_ii():
    rng = np.random.default_rng(1)
    n = 400
    joints = ["trunk", "shoulder", "elbow", "hip", "knee"]
    truth = pd.DataFrame({"sequence_id": "a", "frame": np.arange(n),
                          **{j: rng.uniform(1.0, 5.0, n) for j in joints}})
    tracks = truth.copy()
    tracks["knee"] = tracks["knee"] + 0.05
    res = quantization_accuracy(truth, tracks.sample(frac=1, random_state=0), "half", UnitCircle(orientation_offset=0.0))
    assert res["hip"]["mae_deg"] == pytest.approx(0) and res["hip"]["state_disagreement_pct"] == 0
    assert res["knee"]["mae_deg"] == pytest.approx(np.degrees(0.05))
    assert res["knee"]["mae_pct_range"] == pytest.approx(100 * 0.05 / joint_ranges("half")["knee"])
    assert 0 < res["knee"]["state_disagreement_pct"] < 100 and res["knee"]["n_frames"] == n


def test_quantization_table_i():
    rows = quantization_table(np.radians([40, 65, 18, 120]), UnitCircle(orientation_offset=0.0))
    assert [r["state"] for r in rows] == [2, 3, 1, 6]
    assert rows[0]["degrees"] == pytest.approx(40)


def test_orientation_offset_centres_a_state_on_pi():
    c0, c5 = UnitCircle(orientation_offset=0.0), UnitCircle(orientation_offset=0.5)
    qs = c5.orientation
    assert c0.normalize_orientation(np.pi) == pytest.approx(qs.crossings()[7])  # a crossing at pi
    st, mu, v = c5.quantize_orientation(np.pi)
    a, b = qs.params[st - 1, :2]
    assert mu == 1.0 and v == pytest.approx(0.5 * (a + b))  # pi at the centre of its state's core
    # state_angles inverts the turn: pi lies in the core of its state's fuzzy angle
    fa = c5.state_angles(st)
    assert fa.a <= np.pi <= fa.b
    # the turn is a rotation: disagreements of a constant offset are the same whatever the angle's origin
    rng = np.random.default_rng(0)
    x = rng.uniform(0, 2 * np.pi, 2000)
    assert state_disagreement(x, x + 0.05, c5) == pytest.approx(state_disagreement(x, x + 0.05, c0), abs=1.5)
