"""Compose params.yaml from conf/ (what `dvc exp run` does before each run; `dvc repro` never does).

Usage: ``python -m stages.compose [override ...] [--check]``, overrides in Hydra's grammar
(``circle.r=8``, ``dataset=weizmann``). ``--check`` compares instead of writing and exits 1 on a difference.
"""
from __future__ import annotations

import sys
from pathlib import Path

from hydra import compose, initialize_config_dir
from omegaconf import OmegaConf

ROOT = Path(__file__).resolve().parents[1]


def composed(overrides=(), config_dir=None) -> dict:
    """The configuration composed from ``conf/`` with ``overrides``, as a plain resolved dict."""
    cdir = Path(config_dir or ROOT / "conf").resolve()
    with initialize_config_dir(config_dir=str(cdir), version_base=None):
        cfg = compose(config_name="config", overrides=list(overrides))
    return OmegaConf.to_container(cfg, resolve=True)


def render(cfg: dict) -> str:
    return OmegaConf.to_yaml(OmegaConf.create(cfg))


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    check = "--check" in args
    overrides = [a for a in args if a != "--check"]
    text = render(composed(overrides))
    target = ROOT / "params.yaml"
    if check:
        current = OmegaConf.to_container(OmegaConf.load(target)) if target.exists() else None
        if current != composed(overrides):
            print("params.yaml differs from the composition of conf/: run `python -m stages.compose`",
                  file=sys.stderr)
            return 1
        return 0
    from fqhma.io import write_text

    write_text(target, text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
