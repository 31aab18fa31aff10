"""Shared fixtures. Real data is found at ``$FQHMA_SHARED_DATA`` or ``../shared/data`` from the project
root; tests that need it skip cleanly when it is absent."""
from __future__ import annotations

import os
from pathlib import Path

import pytest
from hypothesis import settings

ROOT = Path(__file__).resolve().parents[1]

# Property tests draw the same examples on every run, so that a CI result is a function of the commit
# (HYPOTHESIS_PROFILE=explore searches afresh, with hypothesis's random seeds, when hunting bugs).
settings.register_profile("deterministic", derandomize=True, database=None)
settings.register_profile("explore")
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "deterministic"))


def _shared_data() -> Path | None:
    env = os.environ.get("FQHMA_SHARED_DATA")
    p = Path(env) if env else ROOT.parent / "shared" / "data"
    return p if p.is_dir() else None


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real-data folder (see its README); skips the test when it is absent."""
    p = _shared_data()
    if p is None:
        pytest.skip("real data folder (../shared/data or $FQHMA_SHARED_DATA) is absent")
    return p


@pytest.fixture(scope="session")
def weizmann_dir(shared_data) -> Path:
    p = shared_data / "weizmann-dev"
    if not (p / "classification_masks.mat").exists():
        pytest.skip("weizmann-dev is absent")
    return p


@pytest.fixture(scope="session")
def kth_dir(shared_data) -> Path:
    p = shared_data / "kth"
    if not p.is_dir():
        pytest.skip("kth is absent")
    return p


def decoded_frames(video) -> tuple[int, float]:
    """``(frames, fps)`` of a video as OpenCV decodes it, frame by frame (not the container's count)."""
    import cv2

    cap = cv2.VideoCapture(str(video))
    n = 0
    while cap.read()[0]:
        n += 1
    fps = cap.get(cv2.CAP_PROP_FPS)
    cap.release()
    return n, fps
