"""``python -m stages.recognise``: the same as ``fqhma recognise`` (fqhma/cli.py), kept as an alias.

Not a DVC stage: a command on the pipeline's outputs (``data/qnt.parquet``, ``params.yaml``).
"""
from __future__ import annotations

import sys

from fqhma.cli import main

if __name__ == "__main__":
    sys.exit(main(["recognise", *sys.argv[1:]]))
