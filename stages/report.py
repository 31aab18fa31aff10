"""Stage ``report``: ``reports/results.md``, the paper's Tables III-X with the paper's numbers beside ours.

Usage: ``python -m stages.report`` (from the repo root). Reads ``metrics/<set>.json`` for every key of
``dataset.sets`` that has one, ``params.yaml`` (the config behind the figures), the figures under
``plots/<set>/`` and, when present, ``reports/experiments.json`` (other particle counts: Table VIII).
``python -m stages.report --collect`` first writes ``reports/experiments.json`` from
``dvc exp show --json`` (run it after a sweep, outside ``dvc repro``). An experiment that holds every value of
``conf/experiment/paper.yaml`` on this run's dataset is the paper's method: its rows stand beside ours
(``dvc repro``, ``dvc exp run -S experiment=paper``, then ``python -m stages.report --collect``).
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

from omegaconf import OmegaConf

from stages._common import log, main

METRICS, PLOTS, REPORTS = Path("metrics"), Path("plots"), Path("reports")
#: The paper's method's values: its experiment's rows stand beside ours.
PAPER_PRESET = Path("conf/experiment/paper.yaml")


def collect_experiments(path=REPORTS / "experiments.json") -> None:
    """Write ``dvc exp show --json`` (all experiments of the repository) to ``path``."""
    from fqhma.io import write_text

    p = subprocess.run([sys.executable, "-m", "dvc", "exp", "show", "--json", "-A"],
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise ValueError(f"`dvc exp show --json` failed: {p.stderr.strip()[-500:]}")
    json.loads(p.stdout)  # it must be JSON
    write_text(path, p.stdout)


def run(cfg, argv=None):
    from fqhma.io import write_text
    from fqhma.evaluation.report import parse_experiments, render_results

    argv = sys.argv[1:] if argv is None else argv
    from fqhma.config import checked, spec_of
    from fqhma.data.datasets import DatasetParams

    sets = checked(cfg, "dataset.sets", spec_of(DatasetParams, "sets"))
    if "--collect" in argv:
        collect_experiments()
    metrics = {}
    for s in sets:
        f = METRICS / f"{s}.json"
        if f.exists():
            try:
                metrics[s] = json.loads(f.read_text())
            except json.JSONDecodeError as e:
                raise ValueError(f"{f}: not JSON ({e})") from None
    if not metrics:
        raise FileNotFoundError(f"no metrics/<set>.json for any of {list(sets)}: run the evaluate stages")
    experiments = None
    exp = REPORTS / "experiments.json"
    if exp.exists():
        try:
            experiments = parse_experiments(json.loads(exp.read_text()))
        except json.JSONDecodeError as e:
            raise ValueError(f"{exp}: not JSON ({e})") from None
    figures = {s: [(f"{s}: {name}", f"../plots/{s}/{name}.png") for name in ("confusion", "roc")
                   if (PLOTS / s / f"{name}.png").exists()] for s in metrics}
    accuracy = {k: json.loads((METRICS / f"{k}.json").read_text())
                for k in ("quantization", "tracking") if (METRICS / f"{k}.json").exists()}
    params = OmegaConf.to_container(cfg, resolve=True)
    preset = OmegaConf.to_container(OmegaConf.load(PAPER_PRESET), resolve=True) if PAPER_PRESET.exists() else None
    write_text(REPORTS / "results.md", render_results(metrics, params, experiments, figures, accuracy, preset))
    log.info("wrote %s (sets %s)", REPORTS / "results.md", sorted(metrics))


if __name__ == "__main__":
    main(run)
