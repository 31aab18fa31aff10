"""fqhma.evaluation.accuracy: tracking errors against ground truth, with left/right side matching."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma import skeleton as sk
from fqhma.evaluation.accuracy import align_sides, tracking_errors
from fqhma.skeleton import mirror_angle
from tests.tracking.test_tracking import walk  # noqa: F401  (fixture)


def test_tracking_errors_oracles(walk):
    _, truth = walk
    e = tracking_errors(truth, truth, "full")
    assert all(v == pytest.approx(0, abs=1e-9) for v in e["angle_error_deg"].values())
    assert e["landmark_error_px"] == pytest.approx(0, abs=1e-9)
    off = truth.copy()
    off["hip"] = sk.wrap(off["hip"] + 0.1)
    off["knee"] = sk.wrap(off["knee"] - 6.2)  # circular: -6.2 rad is +0.083 rad
    e = tracking_errors(truth, off, "full")
    assert e["angle_error_deg"]["hip"] == pytest.approx(np.degrees(0.1))
    assert e["angle_error_deg"]["knee"] == pytest.approx(np.degrees(2 * np.pi - 6.2))
    rom = np.degrees(truth.hip.max() - truth.hip.min())
    assert e["angle_error_pct_rom"]["hip"] == pytest.approx(100 * np.degrees(0.1) / rom)
    # the same body with its legs labelled the other way round: zero error once sides are matched
    sw = truth.copy()
    for a, b in (("hip", "hip2"), ("knee", "knee2")):
        sw[a], sw[b] = sk.mirror_angle(b, truth[b]), sk.mirror_angle(a, truth[a])
    for a, b in (("K", "K2"), ("A", "A2")):
        for c in "xy":
            sw[f"{a}_{c}"], sw[f"{b}_{c}"] = truth[f"{b}_{c}"], truth[f"{a}_{c}"]
    e = tracking_errors(truth, sw, "full")
    assert e["angle_error_deg"]["hip"] == pytest.approx(0, abs=1e-9)
    assert e["landmark_error_px"] == pytest.approx(0, abs=1e-9)
    assert e["strict"]["angle_error_deg"]["hip"] > 10
    half = tracking_errors(truth, truth[["sequence_id", "frame", *sk.get_skeleton("half").joints,
                                            *[f"{L}_{c}" for L in "SEWKA" for c in "xy"]]], "half")
    assert set(half["angle_error_deg"]) == set(sk.get_skeleton("half").joints)
    with pytest.raises(ValueError, match="lack"):
        tracking_errors(truth, truth.drop(columns="hip"), "full")


def test_align_sides_undoes_a_left_right_swap():
    """Tracks that follow the truth with legs (and arms) relabelled give zero error once sides are matched,
    and large strict errors; the relabelled truth describes the same segment directions (forward kinematics)."""
    from tests.stages.test_stage_quantize import make_tracks

    truth = make_tracks(n_per_class=1, n_frames=30, skeleton="full", noise=0.0)
    for j in ("hip2", "knee2", "shoulder2", "elbow2"):  # make the two sides differ
        truth[j] = sk.wrap(truth[j] + 0.4)
    tracks = truth.copy()
    for a, b in (("hip", "hip2"), ("knee", "knee2"), ("shoulder", "shoulder2"), ("elbow", "elbow2")):
        tracks[a], tracks[b] = mirror_angle(b, truth[b]), mirror_angle(a, truth[a])
    for a, b in (("K", "K2"), ("A", "A2"), ("E", "E2"), ("W", "W2")):
        for c in "xy":
            tracks[f"{a}_{c}"], tracks[f"{b}_{c}"] = truth[f"{b}_{c}"], truth[f"{a}_{c}"]
    aligned = align_sides(truth, tracks, "full")
    for j in ("hip", "knee2", "shoulder", "elbow2"):
        np.testing.assert_allclose(sk.angle_difference(aligned[j], tracks[j]), 0.0, atol=1e-9)
    err = tracking_errors(truth, tracks, "full")
    assert max(err["angle_error_deg"].values()) < 1e-6 and err["landmark_error_px"] < 1e-6
    assert err["strict"]["angle_error_deg"]["hip"] > 1.0
    # mirrored angles give the same segment directions
    d_t = sk.segment_directions({j: truth[j].to_numpy() for j in sk.get_skeleton("full").joints})
    d_a = sk.segment_directions({j: aligned[j].to_numpy() for j in sk.get_skeleton("full").joints})
    np.testing.assert_allclose(sk.angle_difference(d_a["thigh"], d_t["thigh2"]), 0.0, atol=1e-9)
