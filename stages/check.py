"""Stage check: the whole of params.yaml checked before any stage deletes or computes anything.

Why a stage. ``dvc repro`` and ``dvc exp run`` delete a stage's outputs from the workspace just before
they run its command (unless ``persist: true``), and run the stages in the order of the DAG. A stage
that refused a bad value itself would have lost its outputs already, after its upstream stages had
run for nothing. So ``check`` is the DAG's first step: it declares every group of params.yaml as its
params, every other stage depends on its output, and it refuses a bad or unknown key with one line
(:func:`fqhma.checks.check_config`) before DVC has touched any other stage.

Why granular reruns survive. The output, ``reports/checked.txt``, has the same bytes for every valid
configuration. A change of any key reruns ``check`` (its params changed), but its output's hash does
not change, so a stage downstream reruns only when its own params, code or data changed: ``circle.r``
still reruns quantize and what follows only (tests/stages/test_pipeline.py).

``dvc exp run -S key=value`` composes params.yaml (Hydra) before it runs anything, and does not undo
that when a stage fails, nor does it check that the key exists (DVC issues 5477, 6282): the message
says that params.yaml now holds the refused value and how to restore it.
"""
from __future__ import annotations

from pathlib import Path

from fqhma.checks import check_config
from fqhma.config import ConfigError
from fqhma.io import write_text
from stages._common import PARAMS, main

OUT = Path("reports/checked.txt")
TEXT = "params.yaml passed `python -m stages.check`: every group and key is known and in range.\n"


def run(cfg) -> None:
    try:
        check_config(cfg)
    except ConfigError as e:
        raise ConfigError(f"{PARAMS}: {e}. Nothing was run and no output changed; {PARAMS} keeps this value "
                          "(`dvc exp run -S` leaves it there): fix conf/ or the override, or restore "
                          f"{PARAMS} with `python -m stages.compose`") from None
    write_text(OUT, TEXT)


if __name__ == "__main__":
    main(run)
