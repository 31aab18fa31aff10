"""What every stage shares: reading params.yaml, validating values before any work, progress bars."""
from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
from pathlib import Path

from omegaconf import DictConfig, OmegaConf

from fqhma.config import ConfigError, is_int, is_num, require  # noqa: F401 (the stages' checks)

PARAMS = Path(os.environ.get("FQHMA_PARAMS", "params.yaml"))
ROOT = Path(__file__).resolve().parents[1]

log = logging.getLogger("fqhma")


def load_params(path=None) -> DictConfig:
    """The composed configuration (``params.yaml`` in the working directory unless ``path`` is given)."""
    p = Path(path or PARAMS)
    if not p.exists():
        raise FileNotFoundError(f"{p}: no params file; compose it with `python -m stages.compose`")
    return OmegaConf.load(p)


def main(run):
    """Run a stage function ``run(cfg)`` with logging; a ConfigError or bad input exits with its message
    (status 2), an unreachable cluster too (``fqhma.compute.ComputeError``); SIGINT or SIGTERM stops the
    stage and its workers and exits 130 or 143 with one line."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s",
                        stream=sys.stderr)
    if not sys.stderr.isatty():
        os.environ.setdefault("TQDM_DISABLE", "1")
    stage = Path(sys.modules[run.__module__].__file__).stem  # (its module is __main__ under python -m)
    try:
        with raise_on_signals():
            run(load_params())
    except (ConfigError, FileNotFoundError, ValueError) as e:
        log.error("%s", e)
        sys.exit(2)
    except Interrupted as e:
        log.error("%s: %s: stopped, with its workers (no output half-written)", stage, e)
        sys.exit(e.exit_code)


class Interrupted(BaseException):
    """SIGINT or SIGTERM arrived (see :func:`raise_on_signals`); ``signum`` is the signal."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def exit_code(self) -> int:
        return 128 + self.signum  # the shell's convention: 130 for SIGINT, 143 for SIGTERM

    def __str__(self) -> str:
        return f"interrupted by {signal.Signals(self.signum).name}"


@contextlib.contextmanager
def raise_on_signals(signums=(signal.SIGINT, signal.SIGTERM)):
    """Turn the first SIGINT or SIGTERM into :class:`Interrupted` in the main thread (later ones are ignored
    while it unwinds), so that ``with`` blocks (fqhma.compute's executors) stop their workers; handlers
    restored after. A signal ignored on entry (``nohup``, a shell's background job for SIGINT) stays ignored."""
    def handler(signum, frame):
        for s in signums:
            signal.signal(s, signal.SIG_IGN)
        raise Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in signums if signal.getsignal(s) is not signal.SIG_IGN}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def progress(iterable=None, **kw):
    """tqdm progress bar, quiet when stderr is not a terminal (or TQDM_DISABLE=1); without ``iterable``
    a bar to ``update()`` by hand (a context manager)."""
    from tqdm import tqdm

    kw.setdefault("disable", None if sys.stderr.isatty() else True)
    kw.setdefault("file", sys.stderr)
    return tqdm(iterable, **kw)


def composed(overrides=(), config_dir=None) -> dict:
    """The configuration composed from ``conf/`` with Hydra ``overrides``, as a plain resolved dict."""
    from hydra import compose, initialize_config_dir

    cdir = Path(config_dir or ROOT / "conf").resolve()
    with initialize_config_dir(config_dir=str(cdir), version_base=None):
        cfg = compose(config_name="config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)


def render(cfg: dict) -> str:
    """``cfg`` as params.yaml's YAML."""
    return OmegaConf.to_yaml(OmegaConf.create(cfg))
