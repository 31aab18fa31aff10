"""fqhma.recognition.overlay: the annotated video decodes back with the input's frame count and frame
rate (also when frame-rate matching kept every other frame), and the GIF preview is written."""
from __future__ import annotations

import numpy as np
import pytest

from fqhma.recognition.footage import Analysis, Recognition
from fqhma.recognition.inputs import Footage
from fqhma.recognition.overlay import source_frames, write_gif, write_overlay
from tests.conftest import decoded_frames
from tests.recognition.truth_templates import truth


def _footage(T=20):
    from fqhma.data import synthetic as sy

    m, t = truth(2, "walk", 1, T)
    env = sy.make_environment("A")
    frames, masks = sy.render(m, sy.make_subject(0, 2), env, sy.background(env, 0), 0)[:2]
    return Footage(np.asarray(masks, bool), np.asarray(frames), 25.0, {"source_fps": 25.0, "source_frames": len(t)},
                   np.arange(len(t))), Analysis("q", np.asarray(masks, bool), 25.0, [None], [t])


@pytest.mark.parametrize("suffix", [".mp4", ".avi"])
def test_overlay_decodes_with_the_inputs_frames(tmp_path, suffix):
    foot, an = _footage()
    rec = Recognition("walk", {"walk": 1.0, "run": 2.5}, {"sequence_id": "x"}, 1.5, float("nan"), False)
    out = tmp_path / f"o{suffix}"
    write_overlay(out, foot, an, recognition=rec)
    assert decoded_frames(out) == (len(foot.masks), pytest.approx(25.0))
    assert not list(tmp_path.glob(".*tmp*"))
    write_gif(tmp_path / "o.gif", foot, an, recognition=rec)
    from PIL import Image

    with Image.open(tmp_path / "o.gif") as g:
        assert g.n_frames == len(foot.masks)


def test_overlay_of_a_resampled_input_has_the_source_frames(tmp_path):
    """A 50 frames/s input brought to 25 (every other frame kept): 2 T frames at 50 frames/s, each
    showing the working frame nearest it in time."""
    foot, an = _footage(10)
    foot.info.update(source_fps=50.0, source_frames=2 * len(foot.masks))
    foot.source_index = 2 * np.arange(len(foot.masks))
    shown, fps = source_frames(foot)
    assert fps == 50.0 and len(shown) == 20 and (np.abs(foot.source_index[shown] - np.arange(20)) <= 1).all()
    write_overlay(tmp_path / "o.mp4", foot, an)
    assert decoded_frames(tmp_path / "o.mp4") == (20, pytest.approx(50.0))
