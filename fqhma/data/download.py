"""Fetching the official dataset files when they are absent (issue 6), resumable and verified.

``fetch(url, dest)`` downloads one file with HTTP Range resumption of a ``<dest>.part`` left by an
interrupted run; ``download_dataset(base_url, files, root)`` fetches the missing ones of a dataset,
records size and SHA-256 of each on its first download in ``<root>/.download-manifest.json`` and
verifies every later run against that record; zips are unpacked into ``<root>/<zip stem>/`` (the
per-action layouts of Weizmann and KTH). No network: a :class:`DownloadError` says what to do.
"""
from __future__ import annotations

import hashlib
import json
import logging
import os
import shutil
import socket
import urllib.error
import urllib.parse
import urllib.request
import zipfile
from pathlib import Path

log = logging.getLogger("fqhma.data.download")

MANIFEST = ".download-manifest.json"


class DownloadError(ValueError):
    """A file could not be fetched or failed verification; the message names the URL/file and what to do."""


def sha256_of(path, chunk: int = 1 << 20) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(chunk), b""):
            h.update(block)
    return h.hexdigest()


def _no_network(url: str, err, dest: Path) -> DownloadError:
    return DownloadError(
        f"{url}: cannot reach the server ({err}). Without network access, download the file by hand and "
        f"put it at {dest} (the dataset's files and base_url are listed in conf/dataset/<name>.yaml under "
        "download), or point dataset.download.base_url at a mirror, or set dataset.root to a folder that "
        "already holds the dataset.")


def fetch(url: str, dest, *, expected_size: int | None = None, expected_sha256: str | None = None,
          timeout: float = 30.0, chunk: int = 1 << 16) -> dict:
    """Download ``url`` to ``dest`` (atomically: via ``<dest>.part``, renamed when complete and verified).

    An existing ``.part`` is resumed with an HTTP ``Range`` request (a server answering 200 instead of
    206 restarts it). Verified: the byte count against ``Content-Range``/``Content-Length`` and
    ``expected_size``, the SHA-256 against ``expected_sha256``; a mismatch deletes the partial file.
    Returns ``{"size": bytes, "sha256": hex, "resumed_from": bytes}``.
    """
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    part = dest.with_name(dest.name + ".part")
    have = part.stat().st_size if part.exists() else 0
    req = urllib.request.Request(url, headers={"User-Agent": "fqhma-download/1"})
    if have:
        req.add_header("Range", f"bytes={have}-")
    total = None
    try:
        with urllib.request.urlopen(req, timeout=timeout) as resp:
            status = resp.status
            if have and status == 206:
                cr = resp.headers.get("Content-Range", "")  # bytes a-b/total
                if not cr.startswith(f"bytes {have}-"):
                    raise DownloadError(f"{url}: server resumed at {cr!r}, expected byte {have}")
                total = int(cr.rsplit("/", 1)[1]) if cr.rsplit("/", 1)[1].isdigit() else None
                mode = "ab"
            else:
                have, mode = 0, "wb"  # no resumption offered: start over
                cl = resp.headers.get("Content-Length")
                total = int(cl) if cl and cl.isdigit() else None
            resumed = have
            with open(part, mode) as f:
                while True:
                    block = resp.read(chunk)
                    if not block:
                        break
                    f.write(block)
    except urllib.error.HTTPError as e:
        if e.code == 416 and have:  # the .part already holds everything
            total, resumed = have, have
        else:
            raise DownloadError(f"{url}: HTTP {e.code} {e.reason}") from None
    except (urllib.error.URLError, socket.timeout, ConnectionError, TimeoutError) as e:
        reason = getattr(e, "reason", e)
        if part.exists() and part.stat().st_size > have:
            raise DownloadError(f"{url}: transfer interrupted ({reason}) after {part.stat().st_size} bytes; "
                                f"run again to resume from {part}") from None
        raise _no_network(url, reason, dest) from None
    size = part.stat().st_size
    if total is not None and size != total:
        raise DownloadError(f"{url}: incomplete transfer, {size} of {total} bytes in {part}; run again to resume")
    if expected_size is not None and size != expected_size:
        part.unlink()
        raise DownloadError(f"{url}: {size} bytes, expected {expected_size}: file deleted, not the recorded one")
    digest = sha256_of(part)
    if expected_sha256 is not None and digest != expected_sha256:
        part.unlink()
        raise DownloadError(f"{url}: SHA-256 {digest} differs from the recorded {expected_sha256}: file deleted")
    os.replace(part, dest)
    return {"size": size, "sha256": digest, "resumed_from": resumed}


def _load_manifest(root: Path) -> dict:
    p = root / MANIFEST
    if not p.exists():
        return {}
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError as e:
        raise DownloadError(f"{p}: corrupt download manifest ({e}); delete it to record checksums anew") from None


def _save_manifest(root: Path, manifest: dict) -> None:
    from fqhma.io import write_json

    write_json(root / MANIFEST, manifest)


def unpack(zip_path, into) -> Path:
    """Unpack ``zip_path`` into the folder ``into`` atomically (a temporary folder renamed at the end).

    Members with absolute paths or ``..`` are refused (zip slip).
    """
    zip_path, into = Path(zip_path), Path(into)
    if into.exists():
        return into
    from fqhma.io import temp_dir

    tmp = temp_dir(into)
    try:
        with zipfile.ZipFile(zip_path) as z:
            for m in z.namelist():
                if m.startswith("/") or ".." in Path(m).parts:
                    raise DownloadError(f"{zip_path}: unsafe member path {m!r}")
            z.extractall(tmp)
        os.replace(tmp, into)
    except zipfile.BadZipFile as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise DownloadError(f"{zip_path}: not a valid zip ({e})") from None
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return into


def download_dataset(base_url: str, files, root, *, timeout: float = 30.0, unzip: bool = True) -> list[dict]:
    """Fetch the ``files`` (names relative to ``base_url``) that are absent from ``root``; verify all.

    A file present and recorded in the manifest is checked (size, SHA-256); present but unrecorded
    (placed by hand) is recorded as it is; absent is downloaded (resumably) and recorded. Zips are
    unpacked into ``root/<stem>/``. Returns one record per file: name, url, size, sha256, status
    (``verified`` | ``recorded`` | ``downloaded``).
    """
    root = Path(root)
    root.mkdir(parents=True, exist_ok=True)
    manifest = _load_manifest(root)
    out = []
    base = base_url if base_url.endswith("/") else base_url + "/"
    for name in files:
        if "/" in name or name.startswith("."):
            raise DownloadError(f"download file name {name!r} must be a plain file name")
        url = urllib.parse.urljoin(base, urllib.parse.quote(name))
        dest = root / name
        rec = manifest.get(name)
        if dest.exists():
            size = dest.stat().st_size
            digest = sha256_of(dest)
            if rec is not None:
                if size != rec["size"] or digest != rec["sha256"]:
                    raise DownloadError(f"{dest}: {size} bytes, SHA-256 {digest}; the first download recorded "
                                        f"{rec['size']} bytes, {rec['sha256']}: the file changed or is corrupt; "
                                        "delete it to download it again")
                status = "verified"
            else:
                status = "recorded"
            info = {"size": size, "sha256": digest}
        else:
            log.info("downloading %s", url)
            info = fetch(url, dest, expected_size=rec["size"] if rec else None,
                         expected_sha256=rec["sha256"] if rec else None, timeout=timeout)
            status = "downloaded"
        manifest[name] = {"url": url, "size": info["size"], "sha256": info["sha256"]}
        _save_manifest(root, manifest)  # after every file, so an interruption keeps what is known
        if unzip and name.lower().endswith(".zip"):
            unpack(dest, root / Path(name).stem)
        out.append({"name": name, "url": url, "size": info["size"], "sha256": info["sha256"], "status": status})
    return out
