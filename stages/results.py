"""``docs/results.md`` and the README's results table, generated from recorded experiments (not a DVC stage).

Usage (from the repository root):

- ``python -m stages.results --collect``: add every experiment of ``dvc exp show --json -A`` that has
  metrics, and the workspace's run, to ``docs/results.json``, then write the documents;
- ``python -m stages.results --add DIR [DIR ...]``: add the run in each DIR (another clone or copy of the
  project where ``dvc repro`` ran: its ``params.yaml`` and ``metrics/*.json``), then write;
- ``python -m stages.results --ablation FILE [FILE ...]``: add each ``benchmarks/ablation.py --json``
  output to ``docs/ablation.json`` (one per dataset and tracker seed; a newer one replaces it), then write;
- ``python -m stages.results``: write ``docs/results.md`` and the README's table from ``docs/results.json``;
- ``python -m stages.results --check``: exit 1 when either differs from what ``docs/results.json`` gives.

A record is kept once per (dataset, silhouettes' source, configuration, tracker seed); a newer one replaces it.
"""
from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
from pathlib import Path

from omegaconf import OmegaConf

from stages._common import log

RECORDS, DOC, README = Path("docs/results.json"), Path("docs/results.md"), Path("README.md")
ABLATION = Path("docs/ablation.json")


def machine() -> str:
    """This machine, as a timing's provenance: CPU model and core count."""
    model = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


def _run_in(folder: Path) -> dict:
    """The record of the run in ``folder`` (its params.yaml and metrics/*.json)."""
    params = folder / "params.yaml"
    if not params.is_file():
        raise FileNotFoundError(f"{params}: no params.yaml (not a run of this project)")
    metrics = {}
    for f in sorted((folder / "metrics").glob("*.json")):
        try:
            metrics[f.stem] = json.loads(f.read_text())
        except json.JSONDecodeError as e:
            raise ValueError(f"{f}: not JSON ({e})") from None
    if not metrics:
        raise FileNotFoundError(f"{folder / 'metrics'}: no metrics; run `dvc repro` there first")
    rev = subprocess.run(["git", "-C", str(folder), "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
    return {"name": str(folder), "rev": rev.stdout.strip() if rev.returncode == 0 else None,
            "params": OmegaConf.to_container(OmegaConf.load(params)), "metrics": metrics, "machine": machine()}


def _experiments() -> list[dict]:
    from fqhma.evaluation.report import parse_experiments

    p = subprocess.run([sys.executable, "-m", "dvc", "exp", "show", "--json", "-A"], capture_output=True, text=True)
    if p.returncode != 0:
        raise ValueError(f"`dvc exp show --json` failed: {p.stderr.strip()[-500:]}")
    found = [r for r in parse_experiments(json.loads(p.stdout)) if r["metrics"]]
    return [{**r, "machine": machine()} for r in found]


def _identity(r: dict) -> str:
    """What makes two records runs of one configuration: the dataset, the silhouettes' source, the
    tracking, circle, QNT and evaluation keys (worker counts and the ROC's score aside:
    fqhma.evaluation.summary.incidental). The other extraction keys are left out, so that a run after
    a change of the extraction's defaults replaces the run before it."""
    from fqhma.evaluation.summary import incidental

    p = r.get("params") or {}
    keep = {g: p.get(g) for g in ("dataset", "tracking", "circle", "qnt", "eval")}
    keep["source"] = (p.get("extract") or {}).get("source")
    for g in ("tracking", "eval"):
        if isinstance(keep.get(g), dict):
            keep[g] = {k: v for k, v in keep[g].items() if not incidental((g, k))}
    return json.dumps(keep, sort_keys=True)


def merged(old: list, new: list) -> list:
    """``old`` with ``new`` added; a record of the same run configuration replaces the old one."""
    out = {_identity(r): r for r in old}
    for r in new:
        out[_identity(r)] = r
    return list(out.values())


def presets(records) -> dict:
    """Per dataset name of the records: the composed default (``ours``) and ``experiment=paper``."""
    from stages._common import composed

    names = sorted({(r.get("params") or {}).get("dataset", {}).get("name") for r in records} - {None})
    return {n: {"ours": composed([f"dataset={n}"]), "paper": composed([f"dataset={n}", "experiment=paper"])}
            for n in names}


def merged_ablation(old: list, files) -> list:
    """``old`` with each ablation file's entry added; one entry per (dataset, seed), the newer kept."""
    out = {(e["dataset"], e["seed"]): e for e in old}
    for f in files:
        try:
            e = json.loads(Path(f).read_text())
        except (OSError, json.JSONDecodeError) as err:
            raise ValueError(f"{f}: not an ablation file ({err})") from None
        if not isinstance(e, dict) or not {"dataset", "seed", "rows"} <= set(e):
            raise ValueError(f"{f}: not an ablation file (needs dataset, seed, rows: benchmarks/ablation.py --json)")
        out[(e["dataset"], e["seed"])] = e
    return [out[k] for k in sorted(out, key=lambda k: (str(k[0]), k[1]))]


def render_all(records, ablation=()) -> str:
    """``docs/results.md`` of ``records``, each judged against its own dataset's presets."""
    from fqhma.evaluation.summary import method_of, render

    by_name = presets(records)

    def method(r):
        p = r.get("params") or {}
        name = (p.get("dataset") or {}).get("name")
        return method_of(p, by_name[name]) if name in by_name else None

    return render(records, method, ablation)


def _files_after(args, flag):
    """The arguments after ``flag`` up to the next option."""
    if flag not in args:
        return []
    out = []
    for a in args[args.index(flag) + 1:]:
        if a.startswith("--"):
            break
        out.append(a)
    return out


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    from fqhma.evaluation.summary import cut, splice
    from fqhma.io import write_text

    records = json.loads(RECORDS.read_text()) if RECORDS.exists() else []
    if "--collect" in args:
        new = _experiments()
        if Path("metrics").is_dir():
            new.append(_run_in(Path(".")))
        records = merged(records, new)
    ablation = json.loads(ABLATION.read_text()) if ABLATION.exists() else []
    if "--ablation" in args:
        files = _files_after(args, "--ablation")
        if not files:
            print("--ablation needs one or more files (benchmarks/ablation.py --json)", file=sys.stderr)
            return 2
        ablation = merged_ablation(ablation, files)
        write_text(ABLATION, json.dumps(ablation, indent=1, sort_keys=True) + "\n")
    if "--add" in args:
        folders = [Path(a) for a in _files_after(args, "--add")]
        if not folders:
            print("--add needs one or more folders", file=sys.stderr)
            return 2
        records = merged(records, [_run_in(f) for f in folders])
    doc = render_all(records, ablation)
    readme = README.read_text()
    table = splice(readme, cut(doc))
    if "--check" in args:
        stale = [str(p) for p, want in ((DOC, doc), (README, table)) if not p.exists() or p.read_text() != want]
        if stale:
            print(f"{', '.join(stale)}: not what docs/results.json gives; run `python -m stages.results`",
                  file=sys.stderr)
            return 1
        return 0
    if "--collect" in args or "--add" in args:
        write_text(RECORDS, json.dumps(records, indent=1, sort_keys=True) + "\n")
    write_text(DOC, doc)
    write_text(README, table)
    log.info("wrote %s and the README's table from %d records", DOC, len(records))
    return 0


if __name__ == "__main__":
    sys.exit(main())
