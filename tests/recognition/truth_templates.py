"""Templates and queries from the synthetic data's ground truth (no tracker: fast and exact), for the
tests of the description, the segmentation and the overlay. The configuration is the project's
params.yaml."""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from tests.conftest import ROOT

S2 = ("walk", "jack", "wave1", "wave2", "bend", "jump")


@lru_cache(maxsize=None)
def settings():
    from omegaconf import OmegaConf

    from fqhma.recognition.footage import Settings

    return Settings.from_config(OmegaConf.load(ROOT / "params.yaml"))


def truth(subject: int, activity: str, repetition: int = 1, n_frames: int = 50, width: int | None = None):
    """``(Motion, track table)`` of one synthetic sequence's ground truth (seed 0)."""
    from fqhma.data import synthetic as sy

    m = sy.simulate(sy.make_subject(0, subject), activity, sy.make_environment("A", width=width), repetition,
                    n_frames, 0)
    t = sy.truth_table([m]).to_pandas()
    t["lost"] = False
    return m, t


@lru_cache(maxsize=None)
def templates(subjects=(1, 2, 3, 4, 5, 6), activities=S2):
    """:class:`fqhma.recognition.templates.Templates` of two repetitions of each activity per subject."""
    from fqhma.recognition.footage import novelty_threshold, sequence_qnt
    from fqhma.recognition.qnt import QNTClassifier
    from fqhma.recognition.templates import Templates

    st = settings()
    X, rows = [], []
    for i in subjects:
        for a in activities:
            for rep in (1, 2):
                m, t = truth(i, a, rep)
                X.append(sequence_qnt(t, st.skeleton, st.circle, st.qnt)[0])
                rows.append((m.sequence_id, m.subject, a, "A", 0))
    ids = pd.DataFrame(rows, columns=["sequence_id", "subject", "activity", "environment", "run"])
    info = {"normalization": st.qnt["normalization"]}
    clf = QNTClassifier.from_info(info).fit(np.stack(X), ids["activity"].to_numpy())
    return Templates(clf, ids, info, 25.0, 144, novelty_threshold(clf, ids["subject"].to_numpy()), "truth")


def joined(subject: int, activities, n_frames: int = 75, width: int = 900):
    """One subject's activities joined end to end (each clip's positions as rendered: the joins are cuts):
    ``(track table, the true boundaries (frames), the clips' lengths)``."""
    parts = [truth(subject, a, 1, n_frames, width)[1] for a in activities]
    t = pd.concat(parts, ignore_index=True)
    t["frame"] = np.arange(len(t))
    t["sequence_id"] = "joined"
    lens = [len(p) for p in parts]
    return t, np.cumsum(lens)[:-1], lens
