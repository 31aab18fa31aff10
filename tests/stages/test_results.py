"""The README's results table and docs/results.md are what `python -m stages.results` generates from the
recorded experiments of docs/results.json."""
from __future__ import annotations

from stages import results
from tests.conftest import ROOT


def test_readme_and_results_doc_are_generated_from_the_records(monkeypatch, capsys):
    monkeypatch.chdir(ROOT)
    assert results.main(["--check"]) == 0, capsys.readouterr().err


def test_check_fails_on_a_hand_edited_table(tmp_path, monkeypatch):
    for f in ("README.md", "docs/results.md", "docs/results.json"):
        (tmp_path / f).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / f).write_text((ROOT / f).read_text())
    readme = tmp_path / "README.md"
    readme.write_text(readme.read_text().replace("| set | method |", "| set | typed |", 1))
    monkeypatch.chdir(tmp_path)
    assert results.main(["--check"]) == 1
