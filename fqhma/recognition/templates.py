"""The pipeline's templates as the footage recogniser uses them: a folder holding ``qnt.parquet`` (the
``qnt`` stage's output) and, optionally, ``silhouettes/index.parquet`` (the templates' frame rate and
frame height, to which a query is brought)."""
from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from fqhma.config import ConfigError, require
from fqhma.recognition.footage import novelty_threshold
from fqhma.recognition.qnt import QNTClassifier, read_qnt

log = logging.getLogger("fqhma.recognition.templates")

#: Where the pipeline writes them, relative to the project's root.
DEFAULT_FOLDER = Path("data")
#: Frame rate (frames/s) and frame height (px) assumed when the folder has no silhouette index.
FALLBACK_FPS, FALLBACK_HEIGHT = 25.0, 144


@dataclass
class Templates:
    """The fitted classifier, its training rows (``ids``: sequence_id, subject, activity,
    environment, run), the qnt table's metadata (``info``), the templates' median frame rate
    (frames/s) and frame height (px), the novelty threshold
    (:func:`fqhma.recognition.footage.novelty_threshold`) and the file they came from."""

    clf: QNTClassifier
    ids: object
    info: dict
    fps: float
    height: int
    threshold: float
    file: Path

    @property
    def classes(self) -> list[str]:
        return [str(c) for c in self.clf.classes_]

    @property
    def runs(self) -> int:
        """Tracker runs per sequence the templates hold (one value, checked by :func:`load_templates`)."""
        return int(self.ids.groupby("sequence_id")["run"].nunique().iloc[0])


def templates_file(folder) -> Path:
    """``<folder>/qnt.parquet``; FileNotFoundError saying how to make it when it is absent."""
    f = Path(folder) / "qnt.parquet"
    if not f.exists():
        raise FileNotFoundError(f"{f}: no templates; run `dvc repro` first, or pass --templates DIR "
                                "(a folder holding the qnt stage's qnt.parquet)")
    return f


def select(ids, sets, set_name=None, exclude_subjects=()) -> np.ndarray:
    """Rows of the templates ``ids`` to keep: those of protocol set ``set_name`` (its activities and
    training environments, ``sets`` being ``dataset.sets``), without ``exclude_subjects``. ConfigError
    naming the option when the set or a subject is unknown or nothing is left."""
    keep = np.ones(len(ids), bool)
    if set_name is not None:
        if sets is None or set_name not in sets:
            raise ConfigError(f"--set {set_name!r} is not a key of dataset.sets: allowed {sorted(sets or [])}")
        from omegaconf import OmegaConf

        cfg = OmegaConf.create({"s": sets[set_name]})
        acts = list(require(cfg, "s.activities", lambda a: len(a) >= 2, "a list of activities"))
        envs = [str(e) for e in require(cfg, "s.train_environments", lambda a: len(a) >= 1, "a non-empty list")]
        keep &= ids["activity"].isin(acts).to_numpy() & ids["environment"].astype(str).isin(envs).to_numpy()
    if exclude_subjects:
        unknown = sorted(set(exclude_subjects) - set(ids["subject"]))
        if unknown:
            raise ConfigError(f"--exclude-subject {unknown}: no template has that subject")
        keep &= ~ids["subject"].isin(list(exclude_subjects)).to_numpy()
    if not keep.any():
        raise ConfigError(f"no templates left for --set {set_name!r} without subjects {list(exclude_subjects)}")
    return keep


def load_templates(folder=DEFAULT_FOLDER, sets=None, set_name=None, exclude_subjects=()) -> Templates:
    """The templates of ``folder`` (see :func:`select`), fitted; fps and height are the medians over
    the chosen templates' sequences of ``<folder>/silhouettes/index.parquet``."""
    import pandas as pd

    f = templates_file(folder)
    X, ids, info = read_qnt(f)
    keep = select(ids, sets, set_name, exclude_subjects)
    ids = ids[keep].reset_index(drop=True)
    runs = sorted(set(ids.groupby("sequence_id")["run"].nunique()))
    if len(runs) != 1:
        raise ConfigError(f"{f}: sequences hold different numbers of tracker runs {runs}: rebuild it with `dvc repro`")
    clf = QNTClassifier.from_info(info).fit(X[keep], ids["activity"].to_numpy())
    fps, height = FALLBACK_FPS, FALLBACK_HEIGHT
    index = Path(folder) / "silhouettes" / "index.parquet"
    if index.exists():
        idx = pd.read_parquet(index, columns=["sequence_id", "fps", "height"])
        idx = idx[idx["sequence_id"].isin(ids["sequence_id"])]
        if len(idx):
            fps, height = float(idx["fps"].median()), int(idx["height"].median())
    else:
        log.warning("%s: missing; taking the templates as %g frames/s, %d px high", index, fps, height)
    return Templates(clf, ids, info, fps, height, novelty_threshold(clf, ids["subject"].to_numpy()), f)


def check_templates(info: dict, circle: dict, qnt: dict, skeleton: str, file="qnt.parquet") -> None:
    """The templates' own record of their circle, skeleton and QNT options (the qnt table's metadata)
    against the configuration; a difference is a ConfigError naming the key."""
    record = {**info, **(info.get("velocity_features") or {})}
    for k, v in {**circle, "skeleton": skeleton, **qnt}.items():
        if k not in record or record[k] == "":
            continue
        have = record[k]
        same = (list(have) == list(v)) if isinstance(v, (list, tuple)) else \
            (have is None and v is None) or have == v or _same_number(have, v)
        if not same:
            raise ConfigError(f"{file} was built with {k} = {have!r}, params.yaml says {v!r}: "
                              "run `dvc repro` to rebuild the templates")


def _same_number(a, b) -> bool:
    try:
        return not isinstance(a, bool) and not isinstance(b, bool) and float(a) == float(b)
    except (TypeError, ValueError):
        return False
