"""fqhma.data.download and stage download against a local HTTP server serving fixture files (Range support,
an interrupted transfer, a server without Range, no network)."""
from __future__ import annotations

import hashlib
import http.server
import io
import json
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
from omegaconf import OmegaConf

from fqhma.data.download import MANIFEST, DownloadError, download_dataset, fetch, unpack


class Handler(http.server.BaseHTTPRequestHandler):
    files: dict = {}
    cut_after: dict = {}  # name -> bytes sent before the connection drops (once)
    honour_range = True
    log: list = []

    def log_message(self, *a):
        pass

    def do_GET(self):
        name = self.path.lstrip("/").split("/")[-1]
        data = self.files.get(name)
        self.log.append((name, self.headers.get("Range")))
        if data is None:
            self.send_error(404)
            return
        start = 0
        rng = self.headers.get("Range")
        if rng and self.honour_range:
            start = int(rng.split("=")[1].split("-")[0])
            if start >= len(data):
                self.send_response(416)
                self.send_header("Content-Range", f"bytes */{len(data)}")
                self.end_headers()
                return
            self.send_response(206)
            self.send_header("Content-Range", f"bytes {start}-{len(data) - 1}/{len(data)}")
        else:
            self.send_response(200)
        body = data[start:]
        self.send_header("Content-Length", str(len(body)))
        self.end_headers()
        cut = self.cut_after.pop(name, None)
        if cut is not None:
            self.wfile.write(body[:cut])
            self.wfile.flush()
            self.connection.shutdown(2)  # drop mid-transfer
            return
        self.wfile.write(body)


@pytest.fixture
def server():
    Handler.files, Handler.cut_after, Handler.honour_range, Handler.log = {}, {}, True, []
    httpd = http.server.ThreadingHTTPServer(("127.0.0.1", 0), Handler)
    t = threading.Thread(target=httpd.serve_forever, kwargs={"poll_interval": 0.02}, daemon=True)
    t.start()
    yield f"http://127.0.0.1:{httpd.server_address[1]}/DB/", Handler
    httpd.shutdown()
    httpd.server_close()


def blob(n, seed=0) -> bytes:
    return np.random.default_rng(seed).integers(0, 256, n, dtype=np.uint8).tobytes()


def test_fetch_and_verify(server, tmp_path):
    url, h = server
    h.files["a.bin"] = data = blob(300_000)
    info = fetch(url + "a.bin", tmp_path / "a.bin")
    assert (tmp_path / "a.bin").read_bytes() == data
    assert info == {"size": len(data), "sha256": hashlib.sha256(data).hexdigest(), "resumed_from": 0}
    assert not (tmp_path / "a.bin.part").exists()


def test_interrupted_download_resumes_with_range(server, tmp_path):
    url, h = server
    h.files["walk.zip"] = data = blob(500_000, 1)
    h.cut_after["walk.zip"] = 123_456
    with pytest.raises(DownloadError, match="(interrupted|incomplete).*run again to resume"):
        fetch(url + "walk.zip", tmp_path / "walk.zip")
    assert not (tmp_path / "walk.zip").exists()  # nothing half-written under the real name
    assert (tmp_path / "walk.zip.part").stat().st_size == 123_456
    info = fetch(url + "walk.zip", tmp_path / "walk.zip")
    assert info["resumed_from"] == 123_456 and h.log[-1] == ("walk.zip", "bytes=123456-")
    assert (tmp_path / "walk.zip").read_bytes() == data


def test_server_without_range_restarts(server, tmp_path):
    url, h = server
    h.files["x.bin"] = data = blob(50_000, 2)
    h.honour_range = False
    (tmp_path / "x.bin.part").write_bytes(b"stale bytes")
    info = fetch(url + "x.bin", tmp_path / "x.bin")
    assert info["resumed_from"] == 0 and (tmp_path / "x.bin").read_bytes() == data


def test_checksum_and_size_mismatch(server, tmp_path):
    url, h = server
    h.files["m.mat"] = blob(1000, 3)
    with pytest.raises(DownloadError, match="m.mat: SHA-256 .* differs from the recorded"):
        fetch(url + "m.mat", tmp_path / "m.mat", expected_sha256="0" * 64)
    with pytest.raises(DownloadError, match="1000 bytes, expected 999"):
        fetch(url + "m.mat", tmp_path / "m.mat", expected_size=999)
    assert not list(tmp_path.iterdir())
    with pytest.raises(DownloadError, match="HTTP 404"):
        fetch(url + "absent.zip", tmp_path / "absent.zip")


def test_no_network_message(tmp_path):
    with pytest.raises(DownloadError, match=r"cannot reach the server.*download the file by hand.*base_url"):
        fetch("http://127.0.0.1:9/DB/walk.zip", tmp_path / "walk.zip", timeout=5)  # port 9: nobody listens


def _zip(members: dict) -> bytes:
    b = io.BytesIO()
    with zipfile.ZipFile(b, "w") as z:
        for k, v in members.items():
            z.writestr(k, v)
    return b.getvalue()


def test_download_dataset_records_then_verifies(server, tmp_path):
    url, h = server
    h.files["classification_masks.mat"] = mat = blob(2000, 4)
    h.files["walk.zip"] = _zip({"daria_walk.avi": b"RIFF....", "lena_walk1.avi": b"RIFF...."})
    root = tmp_path / "weizmann"
    recs = download_dataset(url, ["classification_masks.mat", "walk.zip"], root)
    assert [r["status"] for r in recs] == ["downloaded", "downloaded"]
    assert sorted(p.name for p in (root / "walk").iterdir()) == ["daria_walk.avi", "lena_walk1.avi"]
    man = json.loads((root / MANIFEST).read_text())
    assert man["classification_masks.mat"]["sha256"] == hashlib.sha256(mat).hexdigest()
    n = len(h.log)
    recs = download_dataset(url, ["classification_masks.mat", "walk.zip"], root)
    assert [r["status"] for r in recs] == ["verified", "verified"] and len(h.log) == n  # no traffic
    (root / "classification_masks.mat").write_bytes(mat[:-1] + b"\0")  # silently corrupted on disk
    with pytest.raises(DownloadError, match="classification_masks.mat: .* the file changed or is corrupt"):
        download_dataset(url, ["classification_masks.mat"], root)


def test_files_placed_by_hand_are_recorded(tmp_path):
    root = tmp_path / "kth"
    root.mkdir()
    (root / "00sequences.txt").write_text("person01_walking_d1\tframes\t1-75\n")
    (rec,) = download_dataset("http://127.0.0.1:9/", ["00sequences.txt"], root)
    assert rec["status"] == "recorded"


def test_unpack_refuses_zip_slip_and_bad_zip(tmp_path):
    evil = tmp_path / "evil.zip"
    evil.write_bytes(_zip({"../outside.txt": b"x"}))
    with pytest.raises(DownloadError, match="unsafe member"):
        unpack(evil, tmp_path / "evil")
    bad = tmp_path / "bad.zip"
    bad.write_bytes(b"not a zip")
    with pytest.raises(DownloadError, match="bad.zip: not a valid zip"):
        unpack(bad, tmp_path / "bad")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.zip", "evil.zip"]


def test_download_stage(server, tmp_path, monkeypatch):
    from stages.compose import composed
    from stages.download import run

    url, h = server
    h.files["00sequences.txt"] = b"person01_walking_d1\t\tframes\t1-75\r\n"
    h.files["walking.zip"] = _zip({"person01_walking_d1_uncomp.avi": b"RIFF"})
    monkeypatch.chdir(tmp_path)
    cfg = OmegaConf.create(composed(["dataset=kth", f"dataset.root={tmp_path / 'kth'}",
                                     f"dataset.download.base_url={url}",
                                     "dataset.download.files=[00sequences.txt,walking.zip]"]))
    run(cfg)
    rep = json.loads(Path("reports/download.json").read_text())
    assert [f["status"] for f in rep["files"]] == ["downloaded", "downloaded"]
    assert (tmp_path / "kth" / "walking" / "person01_walking_d1_uncomp.avi").exists()
    run(OmegaConf.create(composed([f"dataset.root={tmp_path / 'syn'}"])))  # synthetic: nothing to fetch
    assert json.loads(Path("reports/download.json").read_text())["files"] == []


def test_stage_leaves_a_dataset_placed_by_hand_alone(tmp_path, monkeypatch):
    """'Download when absent': a root that already holds data (no manifest) is used offline as it is."""
    import json

    from omegaconf import OmegaConf

    from stages import download as stage

    root = tmp_path / "weizmann"
    root.mkdir()
    (root / "classification_masks.mat").write_bytes(b"placed by hand")
    monkeypatch.chdir(tmp_path)
    from stages.compose import composed

    cfg = OmegaConf.create(composed(["dataset=weizmann", f"dataset.root={root}",
                                     "dataset.download.base_url=http://127.0.0.1:9/unreachable/",
                                     "dataset.download.files=[classification_masks.mat,walk.zip]"]))
    stage.run(cfg)
    rep = json.loads((tmp_path / "reports" / "download.json").read_text())
    assert rep["files"] == [] and "present" in rep["note"]
    assert sorted(p.name for p in root.iterdir()) == ["classification_masks.mat"]


def test_download_stage_combined_dataset(server, tmp_path, monkeypatch):
    """S3's KTH + Weizmann: each part's files into its own sub-folder; a part placed by hand is kept."""
    import json

    from stages.compose import composed
    from stages.download import run

    url, h = server
    h.files["00sequences.txt"] = b"person01_walking_d1\t\tframes\t1-75\r\n"
    h.files["walking.zip"] = _zip({"person01_walking_d1_uncomp.avi": b"RIFF"})
    monkeypatch.chdir(tmp_path)
    root = tmp_path / "both"
    (root / "weizmann-dev").mkdir(parents=True)
    (root / "weizmann-dev" / "classification_masks.mat").write_bytes(b"placed by hand")
    cfg = OmegaConf.create(composed(["dataset=kth_weizmann", f"dataset.root={root}",
                                     "dataset.parts.weizmann=weizmann-dev", f"dataset.download.kth.base_url={url}",
                                     "dataset.download.kth.files=[00sequences.txt,walking.zip]",
                                     "dataset.download.weizmann.base_url=http://127.0.0.1:9/unreachable/"]))
    run(cfg)
    rep = json.loads(Path("reports/download.json").read_text())
    assert [(f["part"], f["name"], f["status"]) for f in rep["files"]] == [
        ("kth", "00sequences.txt", "downloaded"), ("kth", "walking.zip", "downloaded")]
    assert "present" in rep["parts"]["weizmann"]["note"]
    assert (root / "kth" / "walking" / "person01_walking_d1_uncomp.avi").exists()
    assert sorted(p.name for p in (root / "weizmann-dev").iterdir()) == ["classification_masks.mat"]
