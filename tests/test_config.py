"""One source per parameter: every group's dataclass has conf/'s keys and defaults, refuses unknown keys
and bad values with one line, and the whole configuration is checked before any work (issue 28, item 1)."""
from __future__ import annotations

import re

import pytest
from omegaconf import OmegaConf

from fqhma.checks import GROUPS, check_config
from fqhma.config import ConfigError, defaults
from stages.compose import composed
from tests.conftest import ROOT

#: the group file config.yaml's defaults list picks
DEFAULT_FILE = {g: ("synthetic" if g == "dataset" else "default") for g in GROUPS}


@pytest.mark.parametrize("group", sorted(GROUPS))
def test_dataclass_defaults_are_the_config_defaults(group):
    conf = OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / group / f"{DEFAULT_FILE[group]}.yaml"))
    conf.pop("defaults", None)
    from dataclasses import fields

    # a mapping of named entries (synthetic.environments.<name>) is the file's data: each entry is checked
    # against its dataclass when the file composes (below), not against a default
    named = {f.name for f in fields(GROUPS[group]) if f.metadata.get("each") is not None}
    want = {k: v for k, v in defaults(GROUPS[group]).items() if k not in named}
    assert want == {k: v for k, v in conf.items() if k in want}, f"conf/{group} and {GROUPS[group].__name__} differ"
    # and a key without a default is one whose value belongs to the file (a dataset's sets)
    assert set(conf) - set(want) <= {"sets"} | named


@pytest.mark.parametrize("path", sorted((ROOT / "conf").glob("*/*.yaml")), ids=lambda p: f"{p.parent.name}/{p.stem}")
def test_every_config_file_composes_into_its_dataclass(path):
    group = path.parent.name
    over = [f"{group}={path.stem}"]
    if path.stem == "masks":  # (official masks: a dataset that has them)
        over.append("dataset=weizmann")
    out = check_config(composed(over))
    assert set(out) == set(GROUPS) and all(type(out[g]) is GROUPS[g] for g in GROUPS)


@pytest.mark.parametrize("key", ["dataset.on_eror", "synthetic.seeed", "extract.lowz", "tracking.particlez",
                                 "tracking.noise.angel", "circle.rr", "qnt.mm", "eval.permutationz",
                                 "eval.hmm.states", "synthetic.environments.A.nois"])
def test_unknown_keys_are_refused_in_every_group(key):
    cfg = composed()
    OmegaConf.update(cfg := OmegaConf.create(cfg), key, 1, force_add=True)
    with pytest.raises(ConfigError) as e:
        check_config(cfg)
    msg = str(e.value)
    group, name = key.rsplit(".", 1)
    assert "\n" not in msg and f"'{key}' is unknown" in msg
    allowed = re.search(r"the keys of (\S+) are (.*)$", msg)
    assert allowed.group(1) == group and name not in allowed.group(2).split(", ")


@pytest.mark.parametrize("key,value,allowed", [
    ("tracking.particles", -5, "an integer >= 1"), ("tracking.particles", "abc", "an integer >= 1"),
    ("circle.r", 0, "an integer >= 2"), ("circle.orientation_offset", 1.0, "a number in [0, 1)"),
    ("qnt.angular_velocity_mode", "max", "frame | mean"), ("dataset.on_error", "skpi", "fail | skip"),
    ("extract.illumination_window", 4, "0 (off) or an odd integer >= 3"), ("synthetic.subjects", 0, "[1, 99]"),
    ("eval.hmm.n_states", 1, "an integer >= 2"), ("tracking.noise.angle", -1.0, "a number >= 0"),
    ("dataset.sets.s1.activities", ["walk"], "at least 2"), ("dataset.whole_clips", "yes", "true | false"),
])
def test_bad_values_are_refused_with_key_value_and_allowed(key, value, allowed):
    cfg = OmegaConf.create(composed())
    OmegaConf.update(cfg, key, value)
    with pytest.raises(ConfigError, match=re.escape(f"config key '{key}' = {value!r} is invalid: allowed")) as e:
        check_config(cfg)
    assert allowed in str(e.value) and "\n" not in str(e.value)


def test_official_masks_only_where_a_dataset_has_them():
    check_config(composed(["extract=masks"]))  # the synthetic set's true silhouettes
    for over, why in ((["synthetic.masks=false"], "synthetic.masks is false"),
                      (["dataset=kth"], "dataset 'kth' has no official masks")):
        with pytest.raises(ConfigError, match=re.escape("config key 'extract.source' = 'masks' is invalid")) as e:
            check_config(composed(["extract=masks", *over]))
        assert why in str(e.value) and "\n" not in str(e.value)


def test_missing_keys_are_named():
    cfg = OmegaConf.create(composed())
    del cfg.qnt["trunk_weight"]
    with pytest.raises(ConfigError, match="'qnt.trunk_weight' is missing"):
        check_config(cfg)


def test_every_pointer_to_docs_decisions_has_its_entry():
    """conf/ comments and the library point at docs/decisions.md#<id>: each id is an anchor there."""
    import re

    from tests.conftest import ROOT

    anchors = set(re.findall(r'<a id="([\w-]+)">', (ROOT / "docs" / "decisions.md").read_text()))
    files = list((ROOT / "conf").rglob("*.yaml")) + list((ROOT / "fqhma").rglob("*.py"))
    missing = {(f.relative_to(ROOT).as_posix(), i) for f in files
               for i in re.findall(r"decisions\.md#([\w-]+)", f.read_text()) if i not in anchors}
    assert not missing, f"pointers without an entry: {sorted(missing)}"
