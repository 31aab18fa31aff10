"""Stage download: the official files of ``dataset.name`` into ``dataset.root`` when absent (issue 6).

Reads ``dataset.name``, ``dataset.root``, ``dataset.download.base_url``, ``dataset.download.files``
(and optionally ``dataset.download.timeout``); writes the files (zips unpacked beside them),
``<root>/.download-manifest.json`` (size and SHA-256 recorded on first download) and
``reports/download.json`` (what was verified, recorded or downloaded). A dataset without a
``download`` section (the synthetic one) has nothing to fetch: the report says so. A combined dataset
(``dataset.parts``: KTH + Weizmann) has one section per part, ``dataset.download.<part>``, fetched
into ``<root>/<dataset.parts.<part>>``; each file's record names its ``part``.
"""
from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import OmegaConf

from fqhma.data.download import download_dataset
from fqhma.io import write_json
from stages._common import is_num, main, require

log = logging.getLogger("fqhma.data.download")

REPORT = "reports/download.json"


def run(cfg) -> None:
    name = require(cfg, "dataset.name", lambda v: isinstance(v, str) and v != "", "a dataset name")
    root = require(cfg, "dataset.root", lambda v: isinstance(v, str) and v != "", "a folder path")
    if OmegaConf.select(cfg, "dataset.download", default=None) is None:
        write_json(REPORT, {"dataset": name, "root": root, "files": [], "note": "nothing to download"})
        return
    parts = OmegaConf.select(cfg, "dataset.parts", default=None)
    if parts is None:
        write_json(REPORT, dict({"dataset": name, "root": root}, **_fetch(cfg, "dataset.download", Path(root))))
        return
    # a combined dataset (S3): each part's files into its own sub-folder, as its own dataset would
    require(cfg, "dataset.parts", lambda v: len(v) >= 1 and all(isinstance(f, str) and f for f in v.values()),
            "a mapping dataset name -> sub-folder of dataset.root")
    report = {"dataset": name, "root": root, "files": [], "parts": {}}
    for part, folder in parts.items():
        key = f"dataset.download.{part}"
        if OmegaConf.select(cfg, key, default=None) is None:
            report["parts"][part] = {"root": str(Path(root) / folder), "note": "nothing to download"}
            continue
        rec = _fetch(cfg, key, Path(root) / folder)
        report["parts"][part] = {"root": str(Path(root) / folder), **{k: v for k, v in rec.items() if k != "files"}}
        report["files"] += [dict(r, part=part) for r in rec["files"]]
    write_json(REPORT, report)


def _fetch(cfg, key: str, rootp: Path) -> dict:
    """The files of the download section ``key`` into ``rootp`` unless it already holds a dataset."""
    manifest = rootp / ".download-manifest.json"
    if rootp.is_dir() and not manifest.exists() and any(rootp.iterdir()):
        # "download when absent": a dataset the user placed there by hand is used as it is, offline
        log.info("download: %s already holds data; nothing fetched", rootp)
        return {"files": [], "note": "dataset present (not downloaded by fqhma): nothing fetched"}
    base = require(cfg, f"{key}.base_url", lambda v: isinstance(v, str) and "://" in v, "a URL")
    files = require(cfg, f"{key}.files",
                    lambda v: len(v) > 0 and all(isinstance(x, str) and x for x in v), "a list of file names")
    timeout = OmegaConf.select(cfg, f"{key}.timeout", default=30.0)
    if not is_num(timeout) or timeout <= 0:
        require(cfg, f"{key}.timeout", lambda v: False, "seconds > 0")
    recs = download_dataset(base, list(files), str(rootp), timeout=float(timeout))
    log.info("download: %s", ", ".join(f"{r['name']} {r['status']}" for r in recs))
    return {"files": recs}


if __name__ == "__main__":
    main(run)
