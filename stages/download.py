"""Stage download: the official files of ``dataset.name`` into ``dataset.root`` when absent (issue 6).

Reads ``dataset.name``, ``dataset.root``, ``dataset.download.base_url``, ``dataset.download.files``
(and optionally ``dataset.download.timeout``); writes the files (zips unpacked beside them),
``<root>/.download-manifest.json`` (size and SHA-256 recorded on first download) and
``reports/download.json`` (what was verified, recorded or downloaded). A dataset without a
``download`` section (the synthetic one) has nothing to fetch: the report says so.
"""
from __future__ import annotations

import logging
from pathlib import Path

from omegaconf import OmegaConf

from fqhma.download import download_dataset
from fqhma.io import write_json
from stages._common import is_num, main, require

log = logging.getLogger("fqhma.download")

REPORT = "reports/download.json"


def run(cfg) -> None:
    name = require(cfg, "dataset.name", lambda v: isinstance(v, str) and v != "", "a dataset name")
    root = require(cfg, "dataset.root", lambda v: isinstance(v, str) and v != "", "a folder path")
    if OmegaConf.select(cfg, "dataset.download", default=None) is None:
        write_json(REPORT, {"dataset": name, "root": root, "files": [], "note": "nothing to download"})
        return
    rootp = Path(root)
    manifest = rootp / ".download-manifest.json"
    if rootp.is_dir() and not manifest.exists() and any(rootp.iterdir()):
        # "download when absent": a dataset the user placed there by hand is used as it is, offline
        write_json(REPORT, {"dataset": name, "root": root, "files": [],
                            "note": "dataset present (not downloaded by fqhma): nothing fetched"})
        log.info("download: %s already holds data; nothing fetched", root)
        return
    base = require(cfg, "dataset.download.base_url", lambda v: isinstance(v, str) and "://" in v, "a URL")
    files = require(cfg, "dataset.download.files",
                    lambda v: len(v) > 0 and all(isinstance(x, str) and x for x in v), "a list of file names")
    timeout = OmegaConf.select(cfg, "dataset.download.timeout", default=30.0)
    if not is_num(timeout) or timeout <= 0:
        require(cfg, "dataset.download.timeout", lambda v: False, "seconds > 0")
    recs = download_dataset(base, list(files), root, timeout=float(timeout))
    write_json(REPORT, {"dataset": name, "root": root, "files": recs})
    log.info("download: %s", ", ".join(f"{r['name']} {r['status']}" for r in recs))


if __name__ == "__main__":
    main(run)
