"""dvc.yaml: every stage depends on exactly the project code it can run (its module and, transitively,
every fqhma/ or stages/ module it imports, at module level or inside a function): editing that code reruns
the stage, and editing other code does not. Stages do not import stages."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest
import yaml

from tests.conftest import ROOT

PACKAGES = ("fqhma", "stages")


def _module_path(name: str) -> Path | None:
    p = ROOT / (name.replace(".", "/") + ".py")
    if p.is_file():
        return p
    p = ROOT / name.replace(".", "/") / "__init__.py"
    return p if p.is_file() else None


def _imports(path: Path) -> set[str]:
    """Project modules named by the import statements of ``path`` (anywhere in the file)."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.split(".")[0] in PACKAGES}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module \
                and node.module.split(".")[0] in PACKAGES:
            out.add(node.module)
            out |= {f"{node.module}.{a.name}" for a in node.names if _module_path(f"{node.module}.{a.name}")}
    return out


def closure(module: str) -> set[str]:
    """Repository-relative files of ``module`` and of every project module it imports, transitively
    (with the packages' ``__init__.py`` files)."""
    seen, todo, files = set(), [module], set()
    while todo:
        m = todo.pop()
        if m in seen:
            continue
        seen.add(m)
        parts = m.split(".")
        todo += [".".join(parts[:i]) for i in range(1, len(parts))]  # parent packages run first
        p = _module_path(m)
        if p is not None:
            files.add(p.relative_to(ROOT).as_posix())
            todo += sorted(_imports(p))
    return files


def _stages():
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for name, st in spec.items():
        body = st.get("do", st)
        m = re.match(r"python -m (stages\.\w+)", body["cmd"])
        if m:
            yield name, m.group(1), [d if isinstance(d, str) else next(iter(d)) for d in body.get("deps", [])]


@pytest.mark.parametrize("stage,module,deps", list(_stages()), ids=lambda v: v if isinstance(v, str) else "")
def test_stage_depends_on_the_code_it_imports(stage, module, deps):
    def covered(f):
        return any(f == d or f.startswith(d.rstrip("/") + "/") for d in deps)

    missing = sorted(f for f in closure(module) if not covered(f) and not f.endswith("__init__.py"))
    assert not missing, f"dvc.yaml stage {stage!r} lacks deps {missing} (imported by {module})"


@pytest.mark.parametrize("stage,module,deps", list(_stages()), ids=lambda v: v if isinstance(v, str) else "")
def test_stage_depends_on_no_code_it_does_not_import(stage, module, deps):
    used = closure(module)
    code = [d for d in deps if d.split("/")[0] in PACKAGES]
    spurious = sorted(f.relative_to(ROOT).as_posix() for d in code
                      for f in ([ROOT / d] if d.endswith(".py") else sorted((ROOT / d).rglob("*.py")))
                      if f.relative_to(ROOT).as_posix() not in used and f.name != "__init__.py")
    assert not spurious, f"dvc.yaml stage {stage!r} depends on {spurious}, which {module} never imports"


def test_no_stage_imports_a_stage():
    stages = sorted(p for p in (ROOT / "stages").glob("*.py") if not p.name.startswith("_"))
    bad = {p.name: sorted(m for m in _imports(p) if m.startswith("stages.") and not m.split(".")[1].startswith("_"))
           for p in stages}
    assert not {k: v for k, v in bad.items() if v}, f"stages importing stages: {bad}"


def test_library_imports_no_stage():
    bad = sorted(p.relative_to(ROOT).as_posix() for p in (ROOT / "fqhma").rglob("*.py")
                 if any(m.split(".")[0] == "stages" for m in _imports(p)))
    assert not bad, f"library modules importing stages: {bad}"


def test_closure_follows_imports_inside_functions():
    # fqhma/recognition/qnt.py imports fqhma.fuzzy.kinematics only inside build_qnts: it still counts
    assert "fqhma/fuzzy/kinematics.py" in closure("fqhma.recognition.qnt")
    assert "fqhma/recognition/qnt.py" not in closure("fqhma.fuzzy.circle")


def test_no_stage_lists_the_compute_keys():
    """compute.* (where tasks run) never changes a result: no stage's params reach it, so changing it
    reruns nothing (tests/stages/test_pipeline.py checks ``dvc status`` too)."""
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    keys = [f"compute.{k}" for k in params["compute"]]
    assert {"compute.executor", "compute.address", "compute.n_jobs"} <= set(keys)
    spec = yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"]
    for name, st in spec.items():
        for p in st.get("do", st).get("params", []):
            for p in ([p] if isinstance(p, str) else list(p.values())[0] if isinstance(p, dict) else p):
                bad = [k for k in keys if k == p or k.startswith(p + ".") or p.startswith(k + ".")]
                assert not bad, f"stage {name!r} lists params {p!r}, which covers {bad}"


@pytest.mark.parametrize("stage,group", [("track", "tracking"), ("extract", "extract")])
def test_stage_lists_every_key_of_its_group(stage, group):
    """A key the stage reads but dvc.yaml does not list would change its output without rerunning it
    (the stage cache would hand back the old one)."""
    params = yaml.safe_load((ROOT / "params.yaml").read_text())
    listed = [p for p in yaml.safe_load((ROOT / "dvc.yaml").read_text())["stages"][stage]["params"]
              if isinstance(p, str)]
    missing = [f"{group}.{k}" for k in params[group]
               if not any(f"{group}.{k}" == p or f"{group}.{k}".startswith(p + ".") or p == group for p in listed)]
    assert not missing, f"dvc.yaml stage {stage!r} does not list {missing}"
