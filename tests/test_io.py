"""fqhma.io: temporary files left by a killed writer are removed at the next write of the same target,
and outputs get the modes the user's umask gives (issue 28, item 5)."""
from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from fqhma import io


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


def test_a_writer_killed_mid_write_leaves_nothing_after_the_next_write(tmp_path):
    # a real SIGKILL during atomic_path: no `finally` runs, the temporary file stays
    target = tmp_path / "tracks.parquet"
    code = ("import os, signal, sys; from fqhma.io import atomic_path\n"
            f"with atomic_path({str(target)!r}, '.parquet') as t:\n"
            "    t.write_bytes(b'half'); os.kill(os.getpid(), signal.SIGKILL)")
    p = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=os.getcwd()))
    assert p.returncode == -9
    left = [f for f in tmp_path.iterdir() if f.name != "tracks.parquet"]
    assert len(left) == 1 and left[0].name.startswith(".tracks.parquet.")
    io.write_text(target, "whole")
    assert sorted(f.name for f in tmp_path.iterdir()) == ["tracks.parquet"]
    assert target.read_text() == "whole"


def test_stale_siblings_of_dead_or_older_writers_go_live_ones_and_others_stay(tmp_path):
    target = tmp_path / "silhouettes"
    dead = tmp_path / f".silhouettes.{_dead_pid()}-0a1b2c3d.tmp"
    old = tmp_path / ".silhouettes.k2_x9q1f.tmp"  # tempfile's name, before process ids were in it
    live = tmp_path / f".silhouettes.{os.getppid()}-deadbeef.tmp"  # a process that is running
    other = tmp_path / ".states.parquet.k2_x9q1f.tmp.parquet"  # another target's
    for d in (dead, old, live):
        d.mkdir()
        (d / "a.npz").write_bytes(b"x")
    other.write_bytes(b"x")
    with io.atomic_dir(target) as tmp:
        (tmp / "index.parquet").write_bytes(b"y")
    names = sorted(f.name for f in tmp_path.iterdir())
    assert names == sorted(["silhouettes", live.name, other.name])


@pytest.mark.parametrize("umask", [0o022, 0o002, 0o077], ids=oct)
def test_outputs_respect_the_umask(tmp_path, umask):
    before = os.umask(umask)
    try:
        io.write_json(tmp_path / "m.json", {"a": 1})
        io.write_npz(tmp_path / "x.npz", a=np.zeros(2))
        with io.atomic_dir(tmp_path / "d") as d:
            io.save_masks(d / "s.npz", np.zeros((1, 2, 2), bool))
    finally:
        os.umask(before)
    for f in ("m.json", "x.npz", "d/s.npz"):
        assert (tmp_path / f).stat().st_mode & 0o777 == 0o666 & ~umask, f
    assert (tmp_path / "d").stat().st_mode & 0o777 == 0o777 & ~umask
