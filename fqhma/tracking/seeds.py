"""Seeds of the tracker's runs: derived from the root seed (``tracking.seed``) and the sequence's id, so a
sequence's tracks do not depend on which process, worker or order tracks it."""
from __future__ import annotations

import hashlib

import numpy as np


def sequence_seed(seed: int, sequence_id: str) -> np.random.SeedSequence:
    """Seed of one sequence from the root seed and its id (stable across runs and processes)."""
    digest = hashlib.sha256(sequence_id.encode()).digest()
    return np.random.SeedSequence([int(seed)] + [int.from_bytes(digest[i:i + 4], "little")
                                                 for i in range(0, 16, 4)])


def run_seed(seed: int, sequence_id: str, run: int) -> np.random.SeedSequence:
    """Seed of one tracker run of a sequence (``tracking.runs``): run 0 is :func:`sequence_seed`'s, so one
    run gives the tracks it always gave; run k > 0 appends k to its entropy."""
    base = sequence_seed(seed, sequence_id)
    return base if run == 0 else np.random.SeedSequence(list(base.entropy) + [int(run)])
