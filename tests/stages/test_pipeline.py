"""End to end: the DVC pipeline on the tiny configuration in a temporary git repository.

Proves the stage cache's granularity: changing ``circle.r`` reruns quantize and what follows only,
``tracking.particles`` reruns track and what follows only, an ``eval`` key reruns evaluation only; and
that a bad value is refused by the first stage, ``check``, before any other stage loses its outputs.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import ROOT, decoded_frames

pytestmark = pytest.mark.slow

UPSTREAM = ("synthesize", "extract", "track", "quantize", "qnt")


def _run(cmd, cwd, env, check=True):
    p = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True)
    if check and p.returncode != 0:
        raise AssertionError(f"{' '.join(cmd)} failed ({p.returncode}):\n{p.stdout}\n{p.stderr}")
    return p


def _ran(output: str) -> set[str]:
    """Stages whose outputs changed: run, or restored from DVC's run cache (an experiment another test ran
    before with the same inputs), not those skipped as unchanged."""
    return set(re.findall(r"Running stage '([^']+)'", output)) | \
        set(re.findall(r"Stage '([^']+)' is cached - skipping run", output))


@pytest.fixture(scope="module")
def _reproduced(tmp_path_factory):
    if shutil.which("git") is None:
        pytest.skip("git is not installed")
    repo = tmp_path_factory.mktemp("pipeline")
    files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                           cwd=ROOT, capture_output=True, text=True, check=True).stdout.split()
    for f in files:
        src = ROOT / f
        if src.is_file() and not f.startswith(("tests/", "benchmarks/")):
            dst = repo / f
            dst.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, dst)
    cfg = repo / "conf" / "config.yaml"
    cfg.write_text(cfg.read_text().replace("  - experiment: null", "  - experiment: tiny"))
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env.update(DVC_NO_ANALYTICS="1", DVC_IGNORE_ISATTY="1", TQDM_DISABLE="1",
               GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t",
               GIT_COMMITTER_EMAIL="t@t", PYTHONPATH=str(repo))
    _run([sys.executable, "-m", "stages.compose"], repo, env)
    _run(["git", "init", "-q"], repo, env)
    _run(["git", "add", "-A"], repo, env)
    _run(["git", "commit", "-qm", "tiny"], repo, env)
    out = _run([sys.executable, "-m", "dvc", "repro"], repo, env)
    # the reproduced state is a commit of its own, so that every test can start from it (below)
    _run(["git", "add", "-A"], repo, env)
    _run(["git", "commit", "-qm", "reproduced"], repo, env)
    return repo, env, out.stdout + out.stderr


@pytest.fixture
def repo(_reproduced):
    """The reproduced tiny pipeline, reset before each test to the reproduced commit: the params, the
    lock and the metrics from git, the outputs from DVC's cache, so that no test sees another's
    experiment whatever their order."""
    path, env, _ = _reproduced
    _run(["git", "reset", "-q", "--hard", "HEAD"], path, env)
    _run([sys.executable, "-m", "dvc", "checkout", "--force", "-q"], path, env)
    return _reproduced


def _exp(repo, env, *overrides):
    args = [sys.executable, "-m", "dvc", "exp", "run"]
    for o in overrides:
        args += ["-S", o]
    p = _run(args, repo, env)
    return p.stdout + p.stderr


def test_full_run_produces_metrics_and_plots(repo):
    path, _, out = repo
    assert {"synthesize", "extract", "track", "quantize", "qnt"} <= _ran(out)
    for s in ("s1", "s2", "s3"):
        m = json.loads((path / "metrics" / f"{s}.json").read_text())
        for key in ("ccr_mean", "n_sequences", "n_permutations", "time_per_recognition_s"):
            assert key in m, (s, key)
        assert 0.0 <= m["ccr_mean"] <= 1.0
        assert any(k.startswith("ccr.") for k in m) and any(k.startswith("auc.") for k in m)
        head = (path / "plots" / s / "confusion.csv").read_text().splitlines()[0]
        assert head == "actual,predicted"
        assert (path / "plots" / s / "roc.csv").read_text().startswith("class,fpr,tpr")
    assert not list(path.glob("data/**/*.tmp*")), "a temporary file was left behind"


def test_circle_change_reruns_quantize_and_after_only(repo):
    path, env, _ = repo
    ran = _ran(_exp(path, env, "circle.r=8"))
    assert {"quantize", "qnt"} <= ran
    assert not ran & {"synthesize", "download", "extract", "track"}  # (check reruns, its output unchanged)


def test_particle_change_reruns_track_and_after_only(repo):
    path, env, _ = repo
    ran = _ran(_exp(path, env, "tracking.particles=40"))
    assert "track" in ran
    assert not ran & {"synthesize", "extract"}


def test_a_bad_value_is_refused_before_any_stage_deletes_its_outputs(repo):
    """`dvc exp run -S tracking.particles=-5`: the check stage refuses it first, in one line; no other
    stage runs and data/tracks.parquet keeps its bytes. params.yaml keeps the bad value (DVC composed it),
    which the message says; `dvc repro` on it refuses the same way."""
    path, env, _ = repo
    tracks = (path / "data" / "tracks.parquet").read_bytes()
    try:
        for cmd in (["exp", "run", "-S", "tracking.particles=-5"], ["repro"]):
            p = _run([sys.executable, "-m", "dvc", *cmd], path, env, check=False)
            out = p.stdout + p.stderr
            assert p.returncode != 0 and _ran(out) == {"check"}, out
            assert "config key 'tracking.particles' = -5 is invalid: allowed an integer >= 1" in out
            assert "params.yaml keeps this value" in out
            assert (path / "data" / "tracks.parquet").read_bytes() == tracks
    finally:
        _run([sys.executable, "-m", "stages.compose"], path, env)


def test_compute_change_reruns_nothing(repo):
    """compute.* says where tasks run, not what they compute: dvc status is the same, and dvc exp run
    with other compute values runs no stage."""
    path, env, _ = repo
    status = lambda: json.loads(_run([sys.executable, "-m", "dvc", "status", "--json"], path, env).stdout)  # noqa: E731
    before = status()
    params = path / "params.yaml"
    text = params.read_text()
    try:
        import yaml

        p = yaml.safe_load(text)
        p["compute"] = {"executor": "dask", "address": "tcp://127.0.0.1:9", "n_jobs": 7}
        params.write_text(yaml.safe_dump(p, sort_keys=False))
        assert status() == before
    finally:
        params.write_text(text)
    _exp(path, env)  # back to the committed config (whatever an earlier test left)
    assert not _ran(_exp(path, env, "compute.executor=dask", "compute.n_jobs=3"))


def test_eval_change_reruns_evaluation_only(repo):
    path, env, _ = repo
    ran = _ran(_exp(path, env, "eval.seed=7"))
    assert ran and all(s.startswith(("check", "evaluate", "report")) for s in ran), ran


# ------------------------------------------------------------------ stages.recognise on the tiny run
def _recognise(repo, env, *args):
    return _run([sys.executable, "-m", "stages.recognise", *args], repo, env, check=False)


def _fqhma(repo, env, *args):
    return _run([sys.executable, "-m", "fqhma.cli", *args], repo, env, check=False)


def test_fqhma_overlay_describe_and_segment(repo, tmp_path):
    """The fqhma command on the tiny run: recognise with an overlay that decodes with the input's frame
    count and rate; a description of a walk that tells the knee's bend and the cycle; two clips'
    silhouettes joined end to end cut into segments covering every frame, as JSON and CSV."""
    import numpy as np

    from fqhma.io import load_masks, save_masks

    path, env, _ = repo
    video = "data/synthetic/videos/s01_walk_A_1.avi"
    p = _fqhma(path, env, "recognise", video, "--overlay", str(tmp_path / "o.mp4"), "--gif", str(tmp_path / "o.gif"))
    assert p.returncode == 0, p.stderr
    assert decoded_frames(tmp_path / "o.mp4") == decoded_frames(path / video)
    assert (tmp_path / "o.gif").stat().st_size > 0
    p = _fqhma(path, env, "describe", video, "--exclude-subject", "s01", "--out", str(tmp_path / "d.json"))
    assert p.returncode == 0, p.stderr
    assert "the knee bends to" in p.stdout and "a cycle every" in p.stdout
    d = json.loads((tmp_path / "d.json").read_text())["descriptions"][0]
    assert d["activity"]["name"] and 0 <= d["activity"]["confidence"] <= 1 and d["period_s"] > 0
    a, b = (load_masks(path / f"data/silhouettes/s01_{x}_A_1.npz") for x in ("jack", "walk"))
    save_masks(tmp_path / "joined.npz", np.concatenate([a, b]))
    p = _fqhma(path, env, "segment", str(tmp_path / "joined.npz"), "--exclude-subject", "s01",
               "--out", str(tmp_path / "s.json"), "--csv", str(tmp_path / "s.csv"))
    assert p.returncode == 0, p.stderr
    out = json.loads((tmp_path / "s.json").read_text())
    segs = out["segments"]
    assert segs[0]["start"] == 0 and segs[-1]["end"] == len(a) + len(b)
    assert set(out["cuts"]) <= {len(a)} and [s["shot"] for s in segs] == sorted(s["shot"] for s in segs)
    assert all(x["end"] == y["start"] for x, y in zip(segs, segs[1:]))
    csv = (tmp_path / "s.csv").read_text().splitlines()
    assert csv[0] == "start,end,start_s,end_s,activity,margin" and len(csv) == len(segs) + 1


def test_recognise_reproduces_the_pipelines_template(repo, tmp_path):
    """A video of the dataset, recognised by the command, has the very QNT the pipeline built for it:
    silhouettes, track, states and template come out the same, so its nearest template is its own. (A
    run, whose person crosses the field: the stage repairs the tiny set's short walks from donor videos
    of the scene, which the command does not have.)"""
    path, env, _ = repo
    out = tmp_path / "r.json"
    video = "data/synthetic/videos/s02_run_A_1.avi"
    p = _recognise(path, env, video, "--out", str(out), "--sheet", str(tmp_path / "sheets"))
    assert p.returncode == 0, p.stderr
    ans = json.loads(out.read_text())["answers"][0]
    assert ans["activity"] == "run" and ans["nearest"]["sequence_id"] == "s02_run_A_1"
    assert ans["nearest"]["distance"] < 1e-4 and not ans["novel"]
    assert ans["frames"] == ans["source_frames"] and ans["fps"] == 25.0
    assert (tmp_path / "sheets" / "s02_run_A_1.png").stat().st_size > 0
    assert "s02_run_A_1.avi: run" in p.stdout
    # without its own subject's templates the answer comes from the other subjects
    p = _recognise(path, env, video, "--exclude-subject", "s02", "--set", "s1", "--out", str(out))
    assert p.returncode == 0, p.stderr
    d = json.loads(out.read_text())
    ans = d["answers"][0]
    assert d["templates"]["classes"] == ["jog", "run", "walk"] and d["templates"]["excluded_subjects"] == ["s02"]
    assert ans["nearest"]["subject"] != "s02" and set(ans["distances"]) == {"jog", "run", "walk"}
    assert ans["nearest"]["distance"] > 0 and ans["margin"] >= 0


def test_recognise_refuses_bad_inputs_before_any_work(repo, tmp_path):
    path, env, _ = repo
    bad = tmp_path / "broken.avi"
    bad.write_bytes(b"RIFF\x00\x00not a video at all")
    masks = "data/silhouettes/s02_jack_A_1.npz"
    out = tmp_path / "r.json"
    p = _recognise(path, env, str(bad), masks, str(tmp_path / "missing.avi"), "--out", str(out))
    assert p.returncode == 2 and not out.exists()
    errors = [line for line in p.stderr.splitlines() if " ERROR " in line]
    assert len(errors) == 2 and str(bad) in errors[0] and "missing.avi" in errors[1]
    p = _recognise(path, env, masks, "--out", str(out))
    assert p.returncode == 0, p.stderr
    a = json.loads(out.read_text())["answers"]
    assert a[0]["activity"] == "jack" and a[0]["silhouettes"] == "given"
    # a person who stays in place: the background from the video alone, with a warning that names
    # --background, and with the empty scene given (--background) the answer
    video = "data/synthetic/videos/s02_wave2_A_1.avi"
    p = _recognise(path, env, video, "--exclude-subject", "s02", "--out", str(out))
    assert p.returncode == 0, p.stderr
    ans = json.loads(out.read_text())["answers"][0]
    assert "stays in place" in ans["silhouettes"] and any("--background" in w for w in ans["warnings"])
    p = _recognise(path, env, video, "--exclude-subject", "s02", "--background", "data/synthetic/backgrounds/A.png",
                   "--out", str(out))
    assert p.returncode == 0, p.stderr
    assert json.loads(out.read_text())["answers"][0]["silhouettes"].startswith("against data/synthetic/backgrounds")


def test_recognise_refuses_stale_templates(repo):
    path, env, _ = repo
    params = path / "params.yaml"
    text = params.read_text()
    try:
        params.write_text(text.replace("trunk_weight: 3.0", "trunk_weight: 2.0", 1))
        assert params.read_text() != text
        p = _recognise(path, env, "data/silhouettes/s02_jack_A_1.npz")
        assert p.returncode == 2 and "out of date" in p.stderr and "qnt" in p.stderr
        p = _recognise(path, env, "data/silhouettes/s02_jack_A_1.npz", "--allow-stale")
        assert p.returncode == 2 and "trunk_weight" in p.stderr  # the templates' own record disagrees
    finally:
        params.write_text(text)


def test_tracker_runs_rerun_track_and_reach_the_recogniser(repo, tmp_path):
    """tracking.runs = 2: track and what follows rerun; evaluate ensembles the runs; the recogniser tracks
    its query twice, seeded as the track stage seeds the runs, so a dataset video matches its own
    templates in both runs (class distance 0). With compute.n_jobs = 2 (no stage depends on it) the
    track stage and the recogniser track in two processes; on a local dask cluster of one worker the
    recogniser's answer is the same to the last bit (every distance, the nearest template, the track's quality)."""
    import yaml

    path, env, _ = repo
    ran = _ran(_exp(path, env, "tracking.runs=2", "compute.n_jobs=2"))
    assert "track" in ran and not {"synthesize", "extract"} & ran
    assert json.loads((path / "metrics" / "s1.json").read_text())["tracker_runs"] == 2
    out = tmp_path / "r.json"
    video = "data/synthetic/videos/s02_run_A_1.avi"  # (see test_recognise_reproduces_the_pipelines_template)
    p = _recognise(path, env, video, "--out", str(out))
    assert p.returncode == 0, p.stderr
    ans = json.loads(out.read_text())["answers"][0]
    assert ans["runs"] == 2 and ans["activity"] == "run" and ans["distances"]["run"] < 1e-4
    pytest.importorskip("distributed", reason="the dask extra is not installed: pip install -e '.[test,dask]'")
    params = yaml.safe_load((path / "params.yaml").read_text())
    params["compute"].update(executor="dask", n_jobs=1)
    (tmp_path / "dask.yaml").write_text(yaml.safe_dump(params, sort_keys=False))
    p = _recognise(path, env, video, "--out", str(tmp_path / "d.json"), "--params", str(tmp_path / "dask.yaml"))
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "d.json").read_text())["answers"][0] == ans


def test_recogniser_reports_a_dying_tracker_process_and_goes_on(repo, tmp_path, monkeypatch):
    """A worker of the recogniser's process pool (fqhma.compute's ``processes`` executor) that dies (out of
    memory, killed) fails its input with one clear line; its pool's processes are gone, and the next
    input is tracked on a fresh pool, with the answer it has without the death (its own template, class
    distance 0). Here every worker of the first pool exits at once."""
    import concurrent.futures
    from concurrent.futures import ProcessPoolExecutor

    import psutil

    from fqhma.cli import main

    path, env, _ = repo
    _exp(path, env, "tracking.runs=2", "compute.n_jobs=2")
    pools, pids = [], []

    class DyingPool(ProcessPoolExecutor):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            self.dies = not pools
            pools.append(self)

        def submit(self, fn, *args, **kw):
            f = super().submit(os._exit, 3) if self.dies else super().submit(fn, *args, **kw)
            pids.extend(self._processes or ())
            return f

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", DyingPool)
    monkeypatch.chdir(path)
    out = tmp_path / "r.json"
    video, masks = "data/synthetic/videos/s01_walk_A_1.avi", "data/silhouettes/s02_jack_A_1.npz"
    code = main(["recognise", video, masks, "--out", str(out), "--allow-stale"])
    assert code == 2
    assert len(pools) == 2 and pools[0]._broken and not pools[1]._broken
    assert pids and not [pid for pid in set(pids) if psutil.pid_exists(pid)], "a worker process was left behind"
    died, ans = json.loads(out.read_text())["answers"]
    assert died["input"] == video and "error" in died and "activity" not in died
    assert died["error"].startswith(f"{video}: a tracker worker process died") and "\n" not in died["error"]
    assert ans["runs"] == 2 and ans["activity"] == "jack" and ans["distances"]["jack"] < 1e-4
