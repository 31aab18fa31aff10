"""fqhma.cli: every argument, output path and input is checked before any work, with one line naming
it; the printed distances are of one kind. The commands end to end: tests/stages/test_pipeline.py."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from fqhma import cli
from tests.conftest import ROOT


@pytest.fixture
def templates_dir(tmp_path):
    """A templates folder (qnt.parquet) from the synthetic ground truth, with params.yaml's tracker runs."""
    import pandas as pd

    from fqhma.io import write_parquet
    from fqhma.recognition.qnt import qnt_table
    from tests.recognition.truth_templates import settings, templates

    t = templates(subjects=(1, 2), activities=("walk", "jack"))
    runs = settings().tracking["runs"]
    ids = pd.concat([t.ids.assign(run=r) for r in range(runs)], ignore_index=True).assign(n_frames=50)
    X = np.concatenate([t.clf.templates_[np.argsort(t.clf.template_index_)]] * runs)
    folder = tmp_path / "templates"
    write_parquet(folder / "qnt.parquet", qnt_table(ids, X, [f"f{i}" for i in range(X.shape[2])], t.info))
    return folder


@pytest.fixture
def no_work(monkeypatch):
    """Fails the test if any input is read."""
    import fqhma.recognition.inputs as inputs

    def boom(*a, **k):
        raise AssertionError("an input was read before the arguments were checked")

    monkeypatch.setattr(inputs, "read_footage", boom)


def _run(capsys, *argv):
    code = cli.main(list(argv))
    return code, capsys.readouterr()


def test_help_lists_the_commands():
    text = cli.build_parser().format_help()
    for c in ("recognise", "describe", "segment"):
        assert c in text
    with pytest.raises(SystemExit):
        cli.parse_args(["--help"])


def test_argument_values(capsys):
    a = cli.parse_args(["recognise", "v.avi", "--frames", "10:50", "--exclude-subject", "daria",
                        "--exclude-subject", "eli"])
    assert a.frames == (10, 50) and a.exclude_subject == ["daria", "eli"] and a.match_fps and a.height == "auto"
    assert cli.parse_args(["recognise", "v.avi", "--frames", "5:"]).frames == (5, None)
    assert cli.parse_args(["segment", "v.avi"]).window > cli.parse_args(["segment", "v.avi"]).step
    for bad, says in ((["--frames", "-5:10"], "needs 0 <= START"), (["--frames", "9:10"], "at least two frames"),
                      (["--frames", "a:b"], "START:STOP"), (["--fps", "0"], "must be > 0"),
                      (["--height", "3"], "auto, none or an integer")):
        with pytest.raises(SystemExit):
            cli.parse_args(["recognise", "v.avi", *bad])
        assert says in capsys.readouterr().err
    for bad in (["recognise", "a.avi", "b.avi", "--id", "x"], ["recognise", "a.avi", "b.avi", "--overlay", "o.mp4"],
                ["segment", "a.avi", "--window", "1", "--step", "2"], ["segment", "a.avi", "b.avi"]):
        with pytest.raises(SystemExit):
            cli.parse_args(bad)


def test_shot_options_are_the_detectors_parameters(capsys):
    from fqhma.data.shots import ShotParams

    assert cli.shot_params(cli.parse_args(["segment", "v.avi"])) == ShotParams()
    assert cli.shot_params(cli.parse_args(["segment", "v.avi", "--no-shots"])) is None
    assert cli.shot_params(cli.parse_args(["segment", "v.avi", "--shot-min-frames", "12"])).min_frames == 12
    for bad, says in ((["--shot-ratio", "1"], "--shot-ratio: '1': allowed a number > 1"),
                      (["--shot-bins", "8.5"], "--shot-bins: '8.5': allowed an integer in [2, 64]"),
                      (["--shot-floor", "nan"], "--shot-floor: 'nan': allowed a number in [0, 1)")):
        with pytest.raises(SystemExit):
            cli.parse_args(["segment", "v.avi", *bad])
        assert says in capsys.readouterr().err


def test_outputs_are_checked(tmp_path):
    f = tmp_path / "file"
    f.write_text("x")
    with pytest.raises(cli.InputError, match=r"--out .*file/r.json: .*file is a file, not a folder"):
        cli.check_output(f / "r.json", "--out")
    with pytest.raises(cli.InputError, match="is a folder"):
        cli.check_output(tmp_path, "--out")
    with pytest.raises(cli.InputError, match=r"must end in \.mp4 or \.avi"):
        cli.check_output(tmp_path / "o.mov", "--overlay", suffixes=cli.OVERLAY_SUFFIXES)
    with pytest.raises(cli.InputError, match="is a file, a folder is needed"):
        cli.check_output(f, "--sheet", directory=True)
    cli.check_output(tmp_path / "new" / "deeper" / "r.json", "--out")  # folders to be made: fine


def test_no_templates_says_how_to_make_them(tmp_path, capsys, monkeypatch, no_work, caplog):
    monkeypatch.chdir(tmp_path)
    code, _ = _run(capsys, "recognise", "v.avi", "--params", str(ROOT / "params.yaml"))
    assert code == 2 and "run `dvc repro` first, or pass --templates DIR" in caplog.text


def test_everything_is_checked_before_any_work(tmp_path, templates_dir, capsys, no_work, caplog):
    """A bad output path, an image, a missing file, a --frames range past the end: each refused with one
    line naming it, before any input is read, and nothing written."""
    from fqhma.io import save_masks

    save_masks(tmp_path / "m.npz", np.zeros((12, 40, 30), bool))
    cv2.imwrite(str(tmp_path / "p.png"), np.zeros((40, 30, 3), np.uint8))
    (tmp_path / "file").write_text("x")
    common = ["--templates", str(templates_dir), "--params", str(ROOT / "params.yaml")]
    cases = [(["recognise", str(tmp_path / "m.npz"), "--out", str(tmp_path / "file" / "r.json")], "is a file, not a folder"),
             (["recognise", str(tmp_path / "m.npz"), str(tmp_path / "p.png"), "--out", str(tmp_path / "r.json")],
              "p.png: a single image is not a motion"),
             (["describe", str(tmp_path / "missing.avi")], "missing.avi: no such file"),
             (["segment", str(tmp_path / "m.npz"), "--frames", "20:"], "--frames starts at 20, the input has 12"),
             (["recognise", str(tmp_path / "m.npz"), "--set", "nope"], "--set 'nope' is not a key of dataset.sets"),
             (["recognise", str(tmp_path / "m.npz"), "--exclude-subject", "nobody"], "no template has that subject")]
    for argv, says in cases:
        caplog.clear()
        code, _ = _run(capsys, *argv, *common)
        assert code == 2 and says in caplog.text, (argv, caplog.text)
        assert len([r for r in caplog.records if r.levelname == "ERROR"]) == 1
    assert not (tmp_path / "r.json").exists()


def test_the_printed_distances_are_class_distances():
    """The answer's and the next class's distances are the same kind (class distances averaged over the
    runs), so the next is never printed below the answer; the nearest template is named, not compared."""
    from fqhma.recognition.footage import Recognition

    res = Recognition("walk", {"walk": 6.30, "run": 6.22 + 0.5, "jog": 9.0}, {"sequence_id": "t", "distance": 6.41},
                      0.42, float("nan"), False)
    line = cli.answer_line("clip.avi", res)
    assert line.startswith("clip.avi: walk at 6.3; next run at 6.72; margin 0.42") and "6.41" not in line
