"""params.yaml is the composition of conf/: a test fails when someone edits one without the other."""
from __future__ import annotations

from omegaconf import OmegaConf

from stages import compose
from tests.conftest import ROOT


def test_committed_params_equal_composition_of_conf():
    committed = OmegaConf.to_container(OmegaConf.load(ROOT / "params.yaml"))
    assert committed == compose.composed(), (
        "params.yaml differs from conf/: run `python -m stages.compose` and commit params.yaml")


def test_check_mode_detects_drift(tmp_path, monkeypatch):
    target = tmp_path / "params.yaml"
    monkeypatch.setattr(compose, "ROOT", tmp_path)
    # compose reads conf/ from the real project but compares against the temporary params.yaml
    monkeypatch.setattr(compose, "composed", lambda o=(), config_dir=None, _c=compose.composed:
                        _c(o, config_dir or ROOT / "conf"))
    target.write_text(compose.render(compose.composed()))
    assert compose.main(["--check"]) == 0
    target.write_text(compose.render(compose.composed(["circle.r=8"])))
    assert compose.main(["--check"]) == 1


def test_overrides_select_groups_and_values():
    cfg = compose.composed(["circle.r=8", "synthetic=tiny"])
    assert cfg["circle"]["r"] == 8
    assert cfg["synthetic"] == OmegaConf.to_container(OmegaConf.load(ROOT / "conf/synthetic/tiny.yaml"))


def _declared_params():
    """Every params key that a stage of dvc.yaml declares (foreach items expanded by hand for sets)."""
    import yaml

    stages = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    keys = set()
    for st in stages.values():
        body = st.get("do", st)
        for p in body.get("params", []):
            if isinstance(p, str) and "${" not in p:
                keys.add(p)
    return keys


def test_every_dataset_config_has_the_keys_the_stages_declare():
    """DVC refuses to run a stage whose declared param is missing: every dataset group must have them."""
    for f in sorted((ROOT / "conf" / "dataset").glob("*.yaml")):
        cfg = OmegaConf.create(compose.composed([f"dataset={f.stem}"]))
        missing = [k for k in _declared_params() if OmegaConf.select(cfg, k, default="<none>") == "<none>"]
        assert not missing, f"dataset={f.stem} lacks {missing}"


def test_every_choice_of_ours_has_its_entry_in_the_decisions():
    """Each key whose default differs from the paper's method (conf/experiment/paper.yaml) is named in
    docs/decisions.md."""
    from omegaconf import OmegaConf

    def leaves(d, prefix=""):
        out = {}
        for k, v in d.items():
            out.update(leaves(v, f"{prefix}{k}.") if isinstance(v, dict) and v else {f"{prefix}{k}": v})
        return out

    default = leaves(OmegaConf.to_container(OmegaConf.load(ROOT / "params.yaml")))
    paper = leaves(OmegaConf.to_container(OmegaConf.load(ROOT / "conf" / "experiment" / "paper.yaml")))
    assert set(paper) <= set(default), sorted(set(paper) - set(default))
    doc = (ROOT / "docs" / "decisions.md").read_text()
    ours = [k for k, v in paper.items() if default[k] != v]
    assert len(ours) > 20
    assert not [k for k in ours if f"`{k}" not in doc]
