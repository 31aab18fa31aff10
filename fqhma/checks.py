"""The whole configuration checked at once, before any work: every group, every key.

:data:`GROUPS` names the parameter dataclass of each top-level group; :func:`check_config` reads every
group through :func:`fqhma.config.from_config` (type, range, allowed values, unknown and missing keys),
then the checks that span groups: each protocol set of ``dataset.sets`` and the silhouette source the
dataset allows. ``python -m stages.compose`` and the DVC stage ``check`` call it.
"""
from __future__ import annotations

from fqhma.compute import Compute
from fqhma.config import ConfigError, build, from_config, invalid, plain
from fqhma.data.datasets import DatasetParams, check_source, part_sources
from fqhma.data.silhouettes import ExtractParams
from fqhma.data.synthetic import SyntheticParams
from fqhma.evaluation.protocol import EvalParams, SetParams
from fqhma.fuzzy.circle import UnitCircle
from fqhma.recognition.qnt import QNTParams
from fqhma.tracking.filter import TrackingConfig

#: Top-level group -> its parameter dataclass.
GROUPS = {"dataset": DatasetParams, "synthetic": SyntheticParams, "extract": ExtractParams,
          "tracking": TrackingConfig, "circle": UnitCircle, "qnt": QNTParams, "eval": EvalParams,
          "compute": Compute}


def check_config(cfg) -> dict:
    """Every group of ``cfg`` (a composed configuration) as its checked dataclass; ConfigError on the
    first bad key, one line naming the key, the value and what is allowed."""
    d = plain(cfg)
    if not isinstance(d, dict):
        raise ConfigError(f"the configuration must be a mapping of the groups {', '.join(GROUPS)}")
    unknown = sorted(set(d) - set(GROUPS), key=str)
    if unknown:
        raise ConfigError(f"config group {unknown[0]!r} is unknown: the groups are {', '.join(GROUPS)}")
    out = {g: from_config(cls, d, g) for g, cls in GROUPS.items()}
    for name, st in out["dataset"].sets.items():
        build(SetParams, st, f"dataset.sets.{name}")
    check_source(out["dataset"], out["extract"])
    _check_truth(out["dataset"], out["extract"], out["synthetic"])
    return out


def _check_truth(ds: DatasetParams, extract: ExtractParams, synthetic: SyntheticParams) -> None:
    """The synthetic set's true silhouettes as the source only when the synthesize stage writes them."""
    if extract.source != "masks" or synthetic.masks:
        return
    if part_sources({"name": ds.name, "parts": ds.parts}, extract.source).get("synthetic") == "masks":
        raise invalid("extract.source", extract.source,
                      "video (synthetic.masks is false: the synthetic set's true silhouettes are not written)")
