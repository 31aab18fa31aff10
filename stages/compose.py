"""Compose params.yaml from conf/ (what `dvc exp run` does before each run; `dvc repro` never does).

Usage: ``python -m stages.compose [override ...] [--check]``, overrides in Hydra's grammar
(``circle.r=8``, ``dataset=weizmann``). The composition is checked as a whole
(:func:`fqhma.checks.check_config`) before anything is written: a bad or unknown value, or an override
Hydra cannot apply, prints one line and exits 2 with params.yaml untouched. ``--check`` compares instead
of writing and exits 1 on a difference.
"""
from __future__ import annotations

import re
import sys

from omegaconf import OmegaConf

from stages._common import ROOT, composed, render  # noqa: F401 (this command's, and the tests')


def hydra_message(e: BaseException) -> str:
    """A Hydra or OmegaConf error (many lines, a chain of causes) as one line."""
    parts, seen = [], set()
    while e is not None:
        for line in str(e).splitlines():
            line = line.strip().rstrip(".")
            if line.startswith("Config search path"):
                break  # (Hydra's search path follows: not the user's concern)
            if line and line != "None" and not re.match(r"(full_key|object_type|reference_type|provider)[:=]", line) \
                    and line not in seen:
                seen.add(line)
                parts.append(line)
        e = e.__cause__ or e.__context__
    text = "; ".join(parts)
    return re.sub(r";\s*Available options in '([^']+)':;\s*(.*)$",
                  lambda m: f"; available options in '{m.group(1)}': " + ", ".join(s.strip() for s in m.group(2).split(";")),
                  text)


def main(argv=None) -> int:
    from hydra.errors import HydraException
    from omegaconf.errors import OmegaConfBaseException

    from fqhma.checks import check_config
    from fqhma.config import ConfigError

    args = list(sys.argv[1:] if argv is None else argv)
    check = "--check" in args
    overrides = [a for a in args if a != "--check"]
    try:
        cfg = composed(overrides)
        check_config(cfg)
    except (HydraException, OmegaConfBaseException) as e:
        print(f"stages.compose: {hydra_message(e)} (params.yaml not written)", file=sys.stderr)
        return 2
    except ConfigError as e:
        print(f"stages.compose: {e} (params.yaml not written)", file=sys.stderr)
        return 2
    target = ROOT / "params.yaml"
    if check:
        current = OmegaConf.to_container(OmegaConf.load(target)) if target.exists() else None
        if current != cfg:
            print("params.yaml differs from the composition of conf/: run `python -m stages.compose`",
                  file=sys.stderr)
            return 1
        return 0
    from fqhma.io import write_text

    write_text(target, render(cfg))
    return 0


if __name__ == "__main__":
    sys.exit(main())
