"""Stage download: the official files of ``dataset.name`` into ``dataset.root`` when absent (issue 6).

Reads ``dataset.name``, ``dataset.root``, ``dataset.download.base_url``, ``dataset.download.files``
(and optionally ``dataset.download.timeout``, seconds, 30 when absent); writes the files (zips unpacked beside them),
``<root>/.download-manifest.json`` (size and SHA-256 recorded on first download) and
``reports/download.json`` (what was verified, recorded or downloaded). A dataset without a
``download`` section (the synthetic one) has nothing to fetch: the report says so. A combined dataset
(``dataset.parts``: KTH + Weizmann) has one section per part, ``dataset.download.<part>``, fetched
into ``<root>/<dataset.parts.<part>>``; each file's record names its ``part``.
"""
from __future__ import annotations

import logging
from pathlib import Path

from fqhma.config import from_config
from fqhma.data.datasets import DatasetParams
from fqhma.data.download import download_dataset
from fqhma.io import write_json
from stages._common import main

log = logging.getLogger("fqhma.data.download")

REPORT = "reports/download.json"


def run(cfg) -> None:
    ds = from_config(DatasetParams, cfg, "dataset")
    name, root = ds.name, ds.root
    if ds.download is None:
        write_json(REPORT, {"dataset": name, "root": root, "files": [], "note": "nothing to download"})
        return
    if ds.parts is None:
        write_json(REPORT, dict({"dataset": name, "root": root}, **_fetch(ds.download, Path(root))))
        return
    # a combined dataset (S3): each part's files into its own sub-folder, as its own dataset would
    report = {"dataset": name, "root": root, "files": [], "parts": {}}
    for part, folder in ds.parts.items():
        sec = ds.download.get(part)
        if sec is None:
            report["parts"][part] = {"root": str(Path(root) / folder), "note": "nothing to download"}
            continue
        rec = _fetch(sec, Path(root) / folder)
        report["parts"][part] = {"root": str(Path(root) / folder), **{k: v for k, v in rec.items() if k != "files"}}
        report["files"] += [dict(r, part=part) for r in rec["files"]]
    write_json(REPORT, report)


def _fetch(sec: dict, rootp: Path) -> dict:
    """The files of the (checked) download section ``sec`` into ``rootp`` unless it already holds a dataset."""
    manifest = rootp / ".download-manifest.json"
    if rootp.is_dir() and not manifest.exists() and any(rootp.iterdir()):
        # "download when absent": a dataset the user placed there by hand is used as it is, offline
        log.info("download: %s already holds data; nothing fetched", rootp)
        return {"files": [], "note": "dataset present (not downloaded by fqhma): nothing fetched"}
    recs = download_dataset(sec["base_url"], list(sec["files"]), str(rootp), timeout=float(sec.get("timeout", 30.0)))
    log.info("download: %s", ", ".join(f"{r['name']} {r['status']}" for r in recs))
    return {"files": recs}


if __name__ == "__main__":
    main(run)
