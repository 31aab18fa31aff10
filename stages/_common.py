"""What every stage shares: reading params.yaml, validating values before any work, progress bars."""
from __future__ import annotations

import logging
import math
import os
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

PARAMS = Path(os.environ.get("FQHMA_PARAMS", "params.yaml"))

log = logging.getLogger("fqhma")


class ConfigError(ValueError):
    """A configuration value is out of range; the message names the key, the value and what is allowed."""


def load_params(path=None) -> DictConfig:
    """The composed configuration (``params.yaml`` in the working directory unless ``path`` is given)."""
    p = Path(path or PARAMS)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no params file; compose it with `python -m stages.compose`")
    return OmegaConf.load(p)


def require(cfg: DictConfig, key: str, check, allowed: str):
    """Return ``cfg[key]`` (dotted) after ``check(value)``; else ConfigError naming key, value, allowed."""
    value = OmegaConf.select(cfg, key, throw_on_missing=False, default="<missing>")
    ok = False
    if value != "<missing>":
        try:
            ok = bool(check(value))
        except Exception:  # a value of the wrong type is out of range too
            ok = False
    if not ok:
        raise ConfigError(f"config key {key!r} = {value!r} is invalid: allowed {allowed}")
    return value


def is_int(v) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def is_num(v) -> bool:
    """A finite int or float (not a bool): config numbers are never inf or NaN."""
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def main(run):
    """Run a stage function ``run(cfg)`` with logging; a ConfigError or bad input exits with its message."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
                        stream=sys.stderr)
    if not sys.stderr.isatty():
        os.environ.setdefault("TQDM_DISABLE", "1")
    try:
        run(load_params())
    except (ConfigError, FileNotFoundError, ValueError) as e:
        log.error("%s", e)
        sys.exit(2)


def progress(iterable, **kw):
    """tqdm progress bar, quiet when stderr is not a terminal (or TQDM_DISABLE=1)."""
    from tqdm import tqdm

    kw.setdefault("disable", None if sys.stderr.isatty() else True)
    kw.setdefault("file", sys.stderr)
    return tqdm(iterable, **kw)
