"""fqhma.recognition.describe on the synthetic data's ground truth: the described ranges contain the
true ones, the period and the speed are those the motion was made with, and the circle sets the
wording's resolution."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma.fuzzy.circle import UnitCircle
from fqhma.recognition.describe import describe_text, describe_track
from tests.recognition.truth_templates import truth


def _flexion_deg(a):
    return np.degrees(np.abs(np.mod(a - np.pi + np.pi, 2 * np.pi) - np.pi))


@pytest.mark.parametrize("subject", [1, 4, 7])
def test_walk_knee_range_and_period(subject):
    m, t = truth(subject, "walk", 1, 120)
    d = describe_track(t, m.fps, UnitCircle(), "full")
    for limb, knee in (("leg", "knee"), ("leg 2", "knee2")):
        rng = d["limbs"][limb]["joints"]["knee"]["range_deg"]
        true = _flexion_deg(m.angles[knee])
        assert rng[0] <= true.min() and true.max() <= rng[1], (limb, rng, true.min(), true.max())
        period = d["limbs"][limb]["period_s"]
        assert period == pytest.approx(1.0 / m.style["freq"], rel=0.10)
    speed = m.style["speed_px_s"] / m.style["height_px"]
    assert d["travel"]["speed_body_heights_per_s"] == pytest.approx(speed, rel=0.10)
    text = describe_text(d)
    assert "the knee bends to" in text and "a cycle every" in text
    assert any(c["limbs"] == ["leg", "leg 2"] and c["relation"] == "alternate" for c in d["coordination"])


def test_wave_and_jack():
    """wave1: one arm moves, the other is still, nobody travels; jack: the arms open and close as mirror
    images; the period is the motion's."""
    m, t = truth(2, "wave1", 1, 100)
    d = describe_track(t, m.fps, UnitCircle(), "full")
    moving = [k for k, v in d["limbs"].items() if v["moving"]]
    assert len(moving) == 1 and moving[0].startswith("arm") and d["travel"]["direction"] == "in place"
    assert d["period_s"] == pytest.approx(1.0 / m.style["freq"], rel=0.10)
    m, t = truth(2, "jack", 1, 100)
    d = describe_track(t, m.fps, UnitCircle(), "full")
    assert any(c["limbs"] == ["arm", "arm 2"] and c["relation"] == "mirror" for c in d["coordination"])
    assert d["period_s"] == pytest.approx(1.0 / m.style["freq"], rel=0.10)


def test_the_circle_sets_the_resolution():
    """With r = 8 states the knee's extremes are told in 45-degree states, with r = 16 in 22.5: the
    described intervals are the states' (their widths are 360 / r), and both contain the truth."""
    m, t = truth(3, "walk", 1, 120)
    true = _flexion_deg(m.angles["knee"])
    widths = {}
    for r in (8, 16, 32):
        d = describe_track(t, m.fps, UnitCircle(r=r), "full")
        k = d["limbs"]["leg"]["joints"]["knee"]
        assert k["range_deg"][0] <= true.min() and true.max() <= k["range_deg"][1]
        widths[r] = k["high_deg"][1] - k["high_deg"][0]
        assert widths[r] == pytest.approx(360.0 / r, abs=1.0)
    # kappa0 moves the crossings: a different state boundary
    a = describe_track(t, m.fps, UnitCircle(r=8, kappa0=1.0), "full")["limbs"]["leg"]["joints"]["knee"]
    b = describe_track(t, m.fps, UnitCircle(r=8, kappa0=5.0), "full")["limbs"]["leg"]["joints"]["knee"]
    assert a["range_deg"][0] <= true.min() and true.max() <= a["range_deg"][1]
    assert describe_text(describe_track(t, m.fps, UnitCircle(r=8), "full")) != \
        describe_text(describe_track(t, m.fps, UnitCircle(r=16), "full"))
    assert a["high_deg"] != b["high_deg"]  # (the crossings move with kappa0)
