"""extract and track on every executor (fqhma.compute) over the tiny synthetic dataset: the same bytes
on a process pool, a local dask cluster of 1 and of 2 workers; a dask worker killed mid-run changes
nothing; an unreachable scheduler is one line naming it; a stage killed or interrupted leaves no process."""
from __future__ import annotations

import hashlib
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from omegaconf import OmegaConf

from stages.compose import composed, render
from tests.conftest import ROOT

pytest.importorskip("distributed", reason="the dask extra is not installed: pip install -e '.[test,dask]'")

# the tiny configuration, smaller still: two walkers per scene and a person in place (the repair pass)
TINY = ["experiment=tiny", "synthetic.subjects=2", "synthetic.frames=12", "synthetic.environments.A.activities=[walk,jack]",
        "synthetic.environments.B.activities=[walk,wave1]", "tracking.init.samples=200", "tracking.init.rounds=1",
        "tracking.init.sweeps=1", "tracking.init.grid=6"]
EXECUTORS = {"processes-2": ["compute.executor=processes", "compute.n_jobs=2"],
             "dask-1": ["compute.executor=dask", "compute.n_jobs=1"],
             "dask-2": ["compute.executor=dask", "compute.n_jobs=2"]}


def _cfg(*overrides):
    return OmegaConf.create(composed([*TINY, *overrides]))


def _digest(*paths: Path) -> dict[str, str]:
    files = [f for p in paths for f in ([p] if p.is_file() else sorted(p.rglob("*")))]
    return {str(f): hashlib.sha256(f.read_bytes()).hexdigest() for f in files}


def _leftovers(cwd: Path) -> list[Path]:
    return [p for d in (cwd / "data", cwd / "reports") if d.exists() for p in d.iterdir() if p.name.startswith(".")]


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The tiny synthetic dataset, and its silhouettes and tracks computed in this process (n_jobs 1)."""
    from stages import extract, synthesize, track

    cwd = tmp_path_factory.mktemp("tiny")
    old = os.getcwd()
    os.chdir(cwd)
    try:
        synthesize.run(_cfg())
        extract.run(_cfg("compute.n_jobs=1"))
        track.run(_cfg("compute.n_jobs=1"))
    finally:
        os.chdir(old)
    return cwd, _digest(cwd / "data/silhouettes", cwd / "reports/skipped.json"), _digest(cwd / "data/tracks.parquet")


@pytest.mark.parametrize("name", EXECUTORS)
def test_extract_and_track_same_bytes_on_every_executor(tiny, tmp_path, monkeypatch, name):
    from stages import extract, track

    cwd, silhouettes, tracks = tiny
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "synthetic").symlink_to(cwd / "data" / "synthetic")
    monkeypatch.chdir(tmp_path)
    extract.run(_cfg(*EXECUTORS[name]))
    rel = lambda d, base: {str(Path(k).relative_to(base)): v for k, v in d.items()}  # noqa: E731
    assert rel(_digest(tmp_path / "data/silhouettes", tmp_path / "reports/skipped.json"), tmp_path) == \
        rel(silhouettes, cwd)
    track.run(_cfg(*EXECUTORS[name]))
    assert rel(_digest(tmp_path / "data/tracks.parquet"), tmp_path) == rel(tracks, cwd)
    assert not _leftovers(tmp_path)


def test_a_dask_worker_killed_mid_run_changes_nothing(tiny, tmp_path, monkeypatch):
    """SIGKILL to the worker process that runs a tracking task after the first results: the scheduler
    reruns its tasks on the other worker (and the nanny's fresh one); the bytes are the same."""
    import fqhma.compute as compute
    from stages import track

    cwd, _, tracks = tiny
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "silhouettes").symlink_to(cwd / "data" / "silhouettes")
    monkeypatch.chdir(tmp_path)
    killed = []
    real = compute.Dask.imap_unordered

    def imap_killing(self, fn, tasks):
        for k, item in enumerate(real(self, fn, tasks)):
            if k == 2:
                busy = {a for a, keys in self.client.processing().items() if keys}
                pids = self.client.run(os.getpid, workers=sorted(busy)[:1])
                for pid in pids.values():
                    os.kill(pid, signal.SIGKILL)
                    killed.append(pid)
            yield item

    monkeypatch.setattr(compute.Dask, "imap_unordered", imap_killing)
    track.run(_cfg("compute.executor=dask", "compute.n_jobs=2"))
    assert killed and _gone([psutil.Process(killed[0])] if psutil.pid_exists(killed[0]) else []) == []
    assert _digest(tmp_path / "data/tracks.parquet")[str(tmp_path / "data/tracks.parquet")] == \
        tracks[str(cwd / "data/tracks.parquet")]
    assert not _leftovers(tmp_path)


# ------------------------------------------------------------------ the stage as a command
def _stage_env(tmp_path):
    return {**os.environ, "PYTHONPATH": str(ROOT), "FQHMA_PARAMS": "params.yaml", "TQDM_DISABLE": "1",
            "DASK_DISTRIBUTED__COMM__TIMEOUTS__CONNECT": "2s"}


def _command(tiny, tmp_path, *overrides):
    cwd, _, _ = tiny
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "silhouettes").symlink_to(cwd / "data" / "silhouettes")
    (tmp_path / "params.yaml").write_text(render(composed([*TINY, *overrides])))
    return subprocess.Popen([sys.executable, "-m", "stages.track"], cwd=tmp_path, env=_stage_env(tmp_path),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=_default_sigint)


def _default_sigint():
    """In the stage's process: SIGINT as a terminal gives it. A suite started in the background by a
    shell without job control inherits SIGINT ignored, and the stage rightly keeps an ignored signal
    ignored (stages._common.raise_on_signals)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def test_unreachable_scheduler_is_one_line_naming_it(tiny, tmp_path):
    with socket_closed() as address:
        p = _command(tiny, tmp_path, "compute.executor=dask", f"compute.address={address}")
        _, err = p.communicate(timeout=60)
    assert p.returncode == 2
    lines = err.strip().splitlines()
    assert len(lines) == 1 and address in lines[0] and "no dask scheduler" in lines[0], err
    assert not (tmp_path / "data/tracks.parquet").exists() and not _leftovers(tmp_path)


class socket_closed:
    """A local TCP address nobody listens on (bound, then closed)."""

    def __enter__(self):
        import socket

        s = socket.socket()
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        s.close()
        return f"tcp://127.0.0.1:{port}"

    def __exit__(self, *exc):
        return False


def _workers(p, n, timeout=90):
    """Wait until the stage ``p`` has ``n`` spawned worker processes, and a second more for them to take
    tasks; return all its descendants then."""
    proc = psutil.Process(p.pid)
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        kids = proc.children(recursive=True)
        spawned = [k for k in kids if "spawn_main" in " ".join(_cmdline(k))]
        if len(spawned) >= n:
            time.sleep(1.0)
            return proc.children(recursive=True)
        assert p.poll() is None, p.communicate()
        time.sleep(0.2)
    raise AssertionError("the stage's workers did not start")


def _cmdline(proc) -> list[str]:
    try:
        return proc.cmdline()
    except psutil.Error:
        return []


def _gone(procs, timeout=5.0) -> list:
    """Those of ``procs`` still running after ``timeout`` s (a zombie awaiting its reaper is not running)."""
    t0 = time.monotonic()
    while True:
        alive = []
        for k in procs:
            try:
                if k.status() != psutil.STATUS_ZOMBIE:
                    alive.append(k)
            except psutil.NoSuchProcess:
                pass
        if not alive or time.monotonic() - t0 > timeout:
            return alive
        time.sleep(0.2)


# tracking heavy enough to be running when the signal comes
HEAVY = ["tracking.particles=400", "tracking.runs=50", "compute.n_jobs=2"]


@pytest.mark.parametrize("executor", ["processes", "dask"])
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT, signal.SIGKILL])
def test_stopping_the_stage_stops_its_workers(tiny, tmp_path, executor, sig):
    p = _command(tiny, tmp_path, f"compute.executor={executor}", *HEAVY)
    try:
        kids = _workers(p, 2)
        p.send_signal(sig)
        _, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
    assert _gone(kids) == []
    if sig == signal.SIGKILL:
        assert p.returncode == -signal.SIGKILL
    else:
        assert p.returncode == 128 + sig
        lines = err.strip().splitlines()
        assert len(lines) == 1 and f"interrupted by {signal.Signals(sig).name}" in lines[0], err
        assert not _leftovers(tmp_path)
    assert not (tmp_path / "data/tracks.parquet").exists()
