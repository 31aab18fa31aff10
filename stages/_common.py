"""What every stage shares: reading params.yaml, validating values before any work, progress bars."""
from __future__ import annotations

import logging
import os
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from fqhma.config import ConfigError, is_int, is_num, require  # noqa: F401 (the stages' checks)

PARAMS = Path(os.environ.get("FQHMA_PARAMS", "params.yaml"))

log = logging.getLogger("fqhma")


def load_params(path=None) -> DictConfig:
    """The composed configuration (``params.yaml`` in the working directory unless ``path`` is given)."""
    p = Path(path or PARAMS)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no params file; compose it with `python -m stages.compose`")
    return OmegaConf.load(p)


def main(run):
    """Run a stage function ``run(cfg)`` with logging; a ConfigError or bad input exits with its message
    (status 2), an unreachable cluster too; SIGINT or SIGTERM stops the stage's workers and exits 130 or
    143 with one line."""
    from fqhma.compute import ComputeError, Interrupted, raise_on_signals

    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
                        stream=sys.stderr)
    if not sys.stderr.isatty():
        os.environ.setdefault("TQDM_DISABLE", "1")
    stage = run.__module__.rpartition(".")[2]
    try:
        with raise_on_signals():
            run(load_params())
    except (ConfigError, FileNotFoundError, ValueError, ComputeError) as e:
        log.error("%s", e)
        sys.exit(2)
    except Interrupted as e:
        log.error("%s: %s: stopped, with its workers (no output half-written)", stage, e)
        sys.exit(e.exit_code)


def progress(iterable=None, **kw):
    """tqdm progress bar, quiet when stderr is not a terminal (or TQDM_DISABLE=1); without ``iterable``
    a bar to ``update()`` by hand (a context manager)."""
    from tqdm import tqdm

    kw.setdefault("disable", None if sys.stderr.isatty() else True)
    kw.setdefault("file", sys.stderr)
    return tqdm(iterable, **kw)
