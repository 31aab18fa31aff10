"""dvc.yaml: every stage depends on all the project code it can run (its module and, transitively,
every fqhma/ or stages/ module it imports, at module level or inside a function), so that editing that
code reruns the stage."""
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


def test_closure_follows_imports_inside_functions():
    # fqhma/qnt.py imports fqhma.kinematics only inside build_qnts: it still counts
    assert "fqhma/kinematics.py" in closure("fqhma.qnt")
    assert "fqhma/qnt.py" not in closure("fqhma.circle")
