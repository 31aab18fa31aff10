"""A qualitative description of a tracked motion, in words and as JSON, from its fuzzy qualitative states.

The paper's reason for the fuzzy qualitative unit circle (Sec. II-C) is that its states are symbols a
person can read. Here each joint's tracked angle is quantised onto the orientation states of the
circle (eqs. 3-8) and the states visited are read back as angles through the states' own intervals
(:meth:`fqhma.fuzzy.circle.UnitCircle.state_angles`: the crossings of adjacent states, where the
angle is quantised to the state), so ``circle.r`` and ``circle.kappa0`` set the wording's resolution:
with 16 states a knee's bend is told to within 22.5 degrees. Each joint has a reading in the body's
terms (:data:`READINGS`): a knee's or an elbow's flexion, a thigh's swing from hanging down, an arm's
elevation, the trunk's lean. Then, from the track itself: each limb's cycle period (autocorrelation
of its states, :func:`fqhma.recognition.qnt.estimate_period`, refined to a fraction of a frame), which
limbs move together or in alternation (correlation of the limbs' directions in the image), and the
travel (the hip's path, in body heights per second). The activity and its confidence come from the
recogniser (:func:`fqhma.recognition.footage.confidence`).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fqhma import skeleton as sk
from fqhma.fuzzy.circle import UnitCircle, quantize_arrays

#: The limbs of the ``full`` skeleton (the ``half`` one has the first arm and leg) and their joints.
LIMBS = {"leg": ("hip", "knee"), "leg 2": ("hip2", "knee2"), "arm": ("shoulder", "elbow"),
         "arm 2": ("shoulder2", "elbow2")}
#: The segment whose direction in the image stands for the limb when limbs are compared.
LIMB_SEGMENT = {"leg": "thigh", "leg 2": "thigh2", "arm": "upper_arm", "arm 2": "upper_arm2"}
#: The pairs of limbs whose coordination is told.
PAIRS = (("leg", "leg 2"), ("arm", "arm 2"), ("arm", "leg 2"))
#: Limbs moving less than this (standard deviation of the segment's direction, degrees) are still.
STILL_DEG = 6.0
#: A body whose hip moves less than this (body heights per second) stays in place.
IN_PLACE_SPEED = 0.15
#: Correlations of two limbs' directions beyond this (either sign) count as coordinated.
COORDINATED = 0.5


def _flexion(angle):
    """Knee or elbow: degrees bent from straight (pi), in [0, 180]."""
    return np.degrees(np.abs(sk.angle_difference(angle, np.pi)))


def _swing(joint):
    """Hip or shoulder: the thigh's or the upper arm's signed degrees from hanging down (the arm's
    relative to the trunk), positive to the image's right: 90 held out, 180 overhead."""
    sign = -1.0 if joint.endswith("2") else 1.0
    down = np.pi if joint.startswith("hip") else 0.5 * np.pi
    return lambda angle: sign * np.degrees(sk.angle_difference(angle, down))


def _lean(angle):
    """Trunk: signed degrees from upright (pi), positive leaning to the image's right."""
    return -np.degrees(sk.angle_difference(angle, np.pi))


@dataclass(frozen=True)
class Reading:
    """How a joint's angle reads in words: ``quantity`` (what the degrees measure) and ``fn``
    (radians -> degrees)."""

    quantity: str
    fn: object


READINGS = {"knee": Reading("flexion", _flexion), "elbow": Reading("flexion", _flexion),
            "trunk": Reading("lean", _lean)}


def reading(joint: str) -> Reading:
    """The reading of a joint (its second side's too)."""
    if joint.rstrip("2") in ("hip", "shoulder"):
        return Reading("swing", _swing(joint))
    return READINGS[joint.rstrip("2")]


def state_interval(circle: UnitCircle, state: int, fn) -> tuple[float, float, float]:
    """The reading (degrees) of an orientation state: ``(low, high, about)`` over the angles quantised
    to it (between its crossings with its neighbours), ``about`` at the centre of its core."""
    qs = circle.orientation
    cross = np.concatenate([[0.0], qs.crossings(), [1.0]])
    lo, hi = cross[state - 1], cross[state]
    # normalised positions -> radians (less the circle's turn); sampled finely: the readings fold
    grid = (np.linspace(lo, hi, 65) - circle.orientation_shift) * sk.TWO_PI
    vals = fn(grid)
    a, b = qs.params[state - 1, :2]
    about = float(fn(np.array(0.5 * (a + b) - circle.orientation_shift) * sk.TWO_PI))
    if vals.max() - vals.min() > 180.0:  # a signed reading's fold at +-180 (overhead): unsigned there
        return float(np.abs(vals).min()), 180.0, abs(about)
    return float(vals.min()), float(vals.max()), about


def _joint(circle, states, angles, joint) -> dict:
    """A joint's states visited and what they read as: the states of least and largest reading."""
    rd = reading(joint)
    visited = np.unique(states)
    iv = {int(s): state_interval(circle, int(s), rd.fn) for s in visited}
    lo_s = min(iv, key=lambda s: iv[s][2])
    hi_s = max(iv, key=lambda s: iv[s][2])
    if any(v[1] >= 180.0 and v[0] >= 0 and rd.quantity == "swing" for v in iv.values()):
        # overhead visited (unsigned at the fold): from the lowest position up to overhead
        lo_s = min(iv, key=lambda s: abs(iv[s][2]))
        hi_s = max(iv, key=lambda s: abs(iv[s][2]))
    return {"quantity": rd.quantity, "states": [int(lo_s), int(hi_s)], "n_states_visited": int(len(visited)),
            "about_deg": [round(iv[lo_s][2], 1), round(iv[hi_s][2], 1)],
            "low_deg": [round(iv[lo_s][0], 1), round(iv[lo_s][1], 1)],
            "high_deg": [round(iv[hi_s][0], 1), round(iv[hi_s][1], 1)],
            "range_deg": [round(min(v[0] for v in iv.values()), 1), round(max(v[1] for v in iv.values()), 1)],
            "tracked_deg": [round(float(np.min(rd.fn(angles))), 1), round(float(np.max(rd.fn(angles))), 1)]}


def cycle_period(normalized, min_period: int = 4) -> float | None:
    """Period (frames, a fraction of a frame) of normalised angles ``(T, K)`` (period 1): the first
    autocorrelation peak (:func:`fqhma.recognition.qnt.estimate_period`), refined by a parabola through
    the autocorrelation at the lags around it; None when aperiodic."""
    from fqhma.recognition.qnt import estimate_period

    x = np.asarray(normalized, float)
    per = np.ones(x.shape[1], bool)
    p = estimate_period(x, per, min_period)
    if p is None:
        return None
    sig = np.concatenate([np.cos(2 * np.pi * x), np.sin(2 * np.pi * x)], axis=1)
    sig = sig - sig.mean(axis=0)
    T = len(sig)

    def ac(lag):
        return float(np.sum(sig[lag:] * sig[:T - lag]) / (T - lag))

    a, b, c = ac(p - 1), ac(p), ac(p + 1)
    den = a - 2 * b + c
    return float(p + (0.5 * (a - c) / den if den < 0 else 0.0))


def _holds_zero(interval) -> bool:
    return interval[0] <= 0.0 <= interval[1]


def _coordination(dirs: dict, moving: dict) -> list[dict]:
    """For each pair of moving limbs: the correlation of their directions' deviations in the image,
    and what it means: ``together`` (in step), ``alternate`` (one forward as the other goes back:
    they cross), ``mirror`` (opening and closing together, each on its own side) or
    ``independent``."""
    out = []
    for a, b in PAIRS:
        if a not in dirs or b not in dirs or not (moving[a] and moving[b]):
            continue
        da, db = dirs[a] - dirs[a].mean(), dirs[b] - dirs[b].mean()
        r = float(np.corrcoef(da, db)[0, 1])
        side = np.sign(dirs[a] - dirs[b])
        crossing = float(min(np.mean(side > 0), np.mean(side < 0)))
        if r >= COORDINATED:
            rel = "together"
        elif r <= -COORDINATED:
            rel = "alternate" if crossing >= 0.15 else "mirror"
        else:
            rel = "independent"
        out.append({"limbs": [a, b], "relation": rel, "correlation": round(r, 2), "crossing": round(crossing, 2)})
    return out


def describe_track(track, fps: float, circle: UnitCircle, skeleton: str = "full") -> dict:
    """The description (JSON-ready) of one track table (:func:`fqhma.recognition.footage.track_table`
    or the synthetic truth's columns), ``fps`` frames/s, quantised on ``circle``. Frames the tracker
    flagged lost are left out."""
    skel = sk.get_skeleton(skeleton)
    q = quantize_arrays(track, skel, circle)
    t = track.iloc[q["frame_index"]]
    keep = ~t["lost"].to_numpy(bool) if "lost" in t.columns else np.ones(len(t), bool)
    if keep.sum() < 2:
        keep = np.ones(len(t), bool)
    J = skel.n_joints
    states = q["state"][keep, :J]
    angles = q["value"][keep, :J]
    norm = q["normalized"][keep, :J]
    col = {j: k for k, j in enumerate(skel.joints)}
    dirs_all = sk.segment_directions({j: angles[:, col[j]] for j in skel.joints})
    limbs, dirs, moving = {}, {}, {}
    for limb, joints in LIMBS.items():
        if not all(j in col for j in joints):
            continue
        d = np.degrees(sk.angle_difference(dirs_all[LIMB_SEGMENT[limb]], 0.0))  # from hanging down
        dirs[limb] = d
        moving[limb] = bool(np.std(d) >= STILL_DEG or np.std(_flexion(angles[:, col[joints[1]]])) >= STILL_DEG)
        period = cycle_period(norm[:, [col[j] for j in joints]]) if moving[limb] else None
        limbs[limb] = {"joints": {j.rstrip("2"): _joint(circle, states[:, col[j]], angles[:, col[j]], j)
                                  for j in joints},
                       "moving": moving[limb], "period_s": None if period is None else round(period / fps, 3)}
    trunk = _joint(circle, states[:, col["trunk"]], angles[:, col["trunk"]], "trunk")
    trunk["upright_states"] = [int(s) for s in np.unique(states[:, col["trunk"]])
                               if _holds_zero(state_interval(circle, int(s), _lean))]
    travel = _travel(t[keep], fps)
    periods = [v["period_s"] for v in limbs.values() if v["period_s"] is not None]
    mobility = {k: float(np.std(dirs[k])) for k in limbs if limbs[k]["period_s"] is not None}
    main = max(mobility, key=mobility.get) if mobility else None
    return {"fps": float(fps), "frames": int(keep.sum()), "duration_s": round(float(len(t) / fps), 3),
            "circle": {"r": circle.r, "kappa0": float(circle.kappa0),
                       "resolution_deg": round(360.0 / circle.r, 2)},
            "limbs": limbs, "coordination": _coordination(dirs, moving), "trunk": trunk, "travel": travel,
            "period_s": limbs[main]["period_s"] if main else None, "period_limb": main,
            "n_periodic_limbs": len(periods)}


def _travel(t, fps: float) -> dict:
    """Direction and speed (body heights per second, from a straight-line fit of the hip's path)."""
    height = float(np.median(t["len_trunk"].to_numpy(float))) / sk.PROPORTIONS["trunk"]
    time = np.arange(len(t)) / fps
    hx, hy = t["H_x"].to_numpy(float), t["H_y"].to_numpy(float)
    vx = float(np.polyfit(time, hx, 1)[0]) / height if len(t) > 1 else 0.0
    vy = float(np.polyfit(time, hy, 1)[0]) / height if len(t) > 1 else 0.0
    speed = float(np.hypot(vx, vy))
    direction = "in place" if speed < IN_PLACE_SPEED else ("to the image's right" if vx > 0 else "to the image's left")
    return {"direction": direction, "speed_body_heights_per_s": round(speed, 3),
            "velocity_body_heights_per_s": [round(vx, 3), round(-vy, 3)], "body_height_px": round(height, 1)}


# ------------------------------------------------------------------------------------- in words
def _forward(d: dict, travel: dict) -> str | None:
    """'right' or 'left': which way is forward (the travel's), None in place."""
    if travel["direction"] == "in place":
        return None
    return "right" if "right" in travel["direction"] else "left"


def _span(iv) -> str:
    lo, hi = sorted(abs(v) for v in iv)
    lo = 0.0 if iv[0] <= 0.0 <= iv[1] else lo
    return f"{lo:.0f}–{hi:.0f}°"


def _joint_words(joint: str, j: dict, fwd, resolution: float) -> str:
    """One joint in words: the states of least and largest reading, as the angles they stand for."""
    (a, b), (sa, sb) = j["about_deg"], j["states"]
    if abs(b - a) < 0.5 * resolution:  # two states either side of a fold read alike: one position
        sa = sb
    if j["quantity"] == "flexion":
        if sa == sb:
            return f"the {joint} stays bent {_span(j['high_deg'])}"
        return f"the {joint} bends to {_span(j['high_deg'])} and straightens to {_span(j['low_deg'])}"

    def where(iv):  # swing: signed, + to the image's right
        mid = 0.5 * (iv[0] + iv[1])
        if iv[0] <= 0.0 <= iv[1]:
            return f"down ({_span(iv)})"
        if iv[1] >= 180.0:
            return f"overhead ({_span(iv)})"
        side = "right" if mid > 0 else "left"
        name = ("in front" if side == fwd else "behind") if fwd else f"to the {side}"
        return f"{_span(iv)} {name}"
    seg = "thigh" if joint == "hip" else "arm"
    if sa == sb:
        return f"the {seg} stays {where(j['high_deg'])}"
    return f"the {seg} swings between {where(j['low_deg'])} and {where(j['high_deg'])}"


RELATION_WORDS = {"together": "move together, in step", "alternate": "alternate (one forward as the other goes back)",
                  "mirror": "open and close together, mirror images of each other",
                  "independent": "move independently"}


def describe_text(d: dict, activity: dict | None = None) -> str:
    """The description in sentences."""
    fwd = _forward(d, d["travel"])
    lines = []
    if activity:
        lines.append(f"Activity: {activity['name']} (confidence {activity['confidence']:.2f}, margin "
                     f"{activity['margin']:.3g}" + ("; unlike every template" if activity.get("novel") else "") + ").")
    lines.append(f"{d['frames']} frames over {d['duration_s']:.2f} s; states of {d['circle']['r']} orientations "
                 f"(about {d['circle']['resolution_deg']:.0f}° each).")
    for limb, v in d["limbs"].items():
        parts = [_joint_words(j, jd, fwd, d["circle"]["resolution_deg"]) for j, jd in v["joints"].items()]
        head = limb.capitalize() + ": "
        if not v["moving"]:
            lines.append(head + "still; " + "; ".join(parts) + ".")
            continue
        cyc = f", a cycle every {v['period_s']:.2f} s" if v["period_s"] else ", with no clear cycle"
        lines.append(head + "; ".join(parts) + cyc + ".")
    for c in d["coordination"]:
        a, b = c["limbs"]
        lines.append(f"The {a} and the {b} {RELATION_WORDS[c['relation']]} (correlation {c['correlation']:+.2f}).")
    tr = d["trunk"]
    a, b = tr["about_deg"]
    far = a if abs(a) > abs(b) else b
    if len(tr["upright_states"]) < tr["n_states_visited"]:  # a state of no upright angle was visited
        side = "right" if far > 0 else "left"
        name = ("forward" if side == fwd else "backward") if fwd else f"to the image's {side}"
        back = " and straightens up again" if tr["upright_states"] else ""
        lines.append(f"The trunk leans {name}, to about {abs(far):.0f}°{back}.")
    else:
        lines.append(f"The trunk stays upright (within {max(map(abs, tr['range_deg'])):.0f}° at this resolution).")
    t = d["travel"]
    if t["direction"] == "in place":
        lines.append(f"The body stays in place ({t['speed_body_heights_per_s']:.2f} body heights/s).")
    else:
        lines.append(f"The body travels {t['direction']} at {t['speed_body_heights_per_s']:.2f} body heights/s.")
    return "\n".join(lines)


def describe(analysis, settings, recognition=None) -> dict:
    """The description of a tracked query (:class:`fqhma.recognition.footage.Analysis`, its first
    run), with the recogniser's answer when given; ``text`` holds it in words."""
    from fqhma.recognition.footage import confidence

    d = describe_track(analysis.track, analysis.fps, UnitCircle(**settings.circle), settings.skeleton)
    act = None
    if recognition is not None:
        act = {"name": recognition.activity, "confidence": round(confidence(recognition), 3),
               "margin": float(recognition.margin), "novel": bool(recognition.novel)}
    d["activity"] = act
    d["text"] = describe_text(d, act)
    return d
