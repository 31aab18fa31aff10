"""stages.compose and the DVC stage check refuse a bad configuration with one line, before any work and
without writing (issue 28, item 1). The pipeline itself: tests/stages/test_pipeline.py."""
from __future__ import annotations

import os
import subprocess
import sys

import pytest
from omegaconf import OmegaConf

from stages import compose
from stages.compose import composed, render
from tests.conftest import ROOT


def _compose(tmp_path, *args):
    """``python -m stages.compose`` writing into a copy of the project's conf/ under ``tmp_path``."""
    import shutil

    shutil.copytree(ROOT / "conf", tmp_path / "conf", dirs_exist_ok=True)
    (tmp_path / "stages").mkdir(exist_ok=True)
    code = ("import sys; from pathlib import Path; from stages import compose; "
            f"compose.ROOT = Path({str(tmp_path)!r}); sys.exit(compose.main(sys.argv[1:]))")
    return subprocess.run([sys.executable, "-c", code, *args], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)})


@pytest.mark.parametrize("override,message", [
    ("tracking.particles=-5", "config key 'tracking.particles' = -5 is invalid: allowed an integer >= 1"),
    ("tracking.particles=abc", "config key 'tracking.particles' = 'abc' is invalid: allowed an integer >= 1"),
    ("circle.r=0", "config key 'circle.r' = 0 is invalid: allowed an integer >= 2"),
    ("+dataset.on_eror=skip", "config key 'dataset.on_eror' is unknown: the keys of dataset are"),
    ("+extract.lowz=1", "config key 'extract.lowz' is unknown: the keys of extract are"),
    ("tracking.particlez=400", "Could not override 'tracking.particlez'"),
    ("dataset=nonexistent", "Could not find 'dataset/nonexistent'; available options in 'dataset': kth, kth_weizmann,"),
])
def test_compose_refuses_with_one_line_and_writes_nothing(tmp_path, override, message):
    (tmp_path / "params.yaml").write_text("kept: as it was\n")
    p = _compose(tmp_path, override)
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and message in p.stderr, p.stderr
    assert "Traceback" not in p.stderr and "params.yaml not written" in p.stderr
    assert (tmp_path / "params.yaml").read_text() == "kept: as it was\n"


def test_compose_writes_a_good_configuration(tmp_path):
    assert _compose(tmp_path, "circle.r=8").returncode == 0
    assert OmegaConf.load(tmp_path / "params.yaml").circle.r == 8


def _check(tmp_path, cfg):
    (tmp_path / "params.yaml").write_text(render(cfg))
    return subprocess.run([sys.executable, "-m", "stages.check"], cwd=tmp_path, capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT), "FQHMA_PARAMS": "params.yaml"})


def test_check_stage_output_is_the_same_for_every_valid_config(tmp_path):
    outs = []
    for over in ([], ["circle.r=8", "tracking.particles=40"], ["dataset=kth", "experiment=tiny"], ["experiment=paper"]):
        assert _check(tmp_path, composed(over)).returncode == 0
        outs.append((tmp_path / "reports" / "checked.txt").read_bytes())
    assert outs[0] == outs[1] == outs[2]


def test_check_stage_refuses_a_bad_params_file_and_says_it_keeps_the_value(tmp_path):
    cfg = composed()
    cfg["tracking"]["particles"] = -5  # as `dvc exp run -S tracking.particles=-5` leaves params.yaml
    p = _check(tmp_path, cfg)
    assert p.returncode == 2 and not (tmp_path / "reports" / "checked.txt").exists()
    line = [ln for ln in p.stderr.splitlines() if "ERROR" in ln]
    assert len(line) == 1 and "Traceback" not in p.stderr
    for part in ("params.yaml: config key 'tracking.particles' = -5 is invalid: allowed an integer >= 1",
                 "Nothing was run", "params.yaml keeps this value", "python -m stages.compose"):
        assert part in line[0]
