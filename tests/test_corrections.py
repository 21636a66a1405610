"""The paper's corrections exist once (analysis/corrections.py) and agree everywhere.

docs/theory.md §C has one section per correction, with the module's id and title and the
numbers of its consequence; the report's table lists the same ids; every citation of a
correction or of a section of docs/theory.md in the repository names one that exists;
nothing points outside the repository.
"""
from __future__ import annotations

import json
import re
from pathlib import Path
from types import SimpleNamespace

import pytest

from analysis import report
from analysis.corrections import CORRECTIONS, THEORY_DOC, cite, get
from analysis.results import summary_from_dict

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / THEORY_DOC
HEADING = re.compile(r"^### §(C\d+) (.+)$", re.M)
ANCHOR = re.compile(r'<a id="([A-Z]\d*)"></a>')


def _doc() -> str:
    return DOC.read_text(encoding="utf-8")


def _corrections_part(text: str) -> str:
    """docs/theory.md from "## §C" to the next level-2 heading."""
    start = text.index("\n## §C ")
    end = text.index("\n## §", start + 1)
    return text[start:end]


def _doc_sections(text: str) -> dict[str, str]:
    """{id: body} of the §C subsections."""
    part = _corrections_part(text)
    marks = list(HEADING.finditer(part))
    return {m.group(1): part[m.end():(marks[i + 1].start() if i + 1 < len(marks) else len(part))]
            for i, m in enumerate(marks)}


def test_ids_are_consecutive_and_unique():
    ids = [c.id for c in CORRECTIONS]
    assert ids == [f"C{i}" for i in range(1, len(ids) + 1)]
    for c in CORRECTIONS:
        assert c.title and c.paper and c.printed and c.corrected and c.consequence and c.code
        assert c.section == f"docs/theory.md §{c.id}"
        assert get(c.id) is c and cite(c.id) == f"correction {c.id}, docs/theory.md §{c.id}"
    with pytest.raises(KeyError, match="known are C1"):
        get("C99")


def test_theory_doc_has_the_same_list():
    text = _doc()
    headings = HEADING.findall(_corrections_part(text))
    assert headings == [(c.id, c.title) for c in CORRECTIONS]
    anchors = set(ANCHOR.findall(text))
    assert {c.id for c in CORRECTIONS} <= anchors
    # nothing outside §C claims to be a correction heading
    assert len(HEADING.findall(text)) == len(CORRECTIONS)


def test_consequence_numbers_are_the_documented_ones():
    """Every decimal number the module computes for a consequence is quoted in its section."""
    sections = _doc_sections(_doc())
    for c in CORRECTIONS:
        for number in re.findall(r"\d+\.\d+", c.consequence):
            assert number in sections[c.id], (c.id, number)


def test_report_lists_the_same_corrections(tmp_path):
    preset = SimpleNamespace(name="test", source="test.toml", note="")
    page = report.write_report(tmp_path / "report", preset, {}, {}, wall_seconds=0.0)
    data = json.loads((tmp_path / "report" / "report.json").read_text())
    assert [c["id"] for c in data["corrections"]] == [c.id for c in CORRECTIONS]
    for row, c in zip(data["corrections"], CORRECTIONS):
        assert row["consequence"] == c.consequence and row["paper"] == c.paper
        assert row["section"] == c.section
    html = page.read_text()
    assert re.findall(r'<td id="(C\d+)">', html) == [c.id for c in CORRECTIONS]
    # the report carries the theory document and links to it
    assert (tmp_path / "report" / "theory.md").read_text(encoding="utf-8") == _doc()
    assert 'href="theory.md"' in html


def _repository_texts():
    for pattern in ("*.md", "docs/*.md", "analysis/*.py", "workflow/*.py", "tests/*.py",
                    "bench/*.py", "examples/*", "presets/*.toml", "src_fix/*", "Makefile"):
        for path in sorted(ROOT.glob(pattern)):
            if path.is_file():
                yield path, path.read_text(encoding="utf-8", errors="replace")


def test_citations_name_existing_corrections_and_sections():
    ids = {c.id for c in CORRECTIONS}
    anchors = set(ANCHOR.findall(_doc()))
    for path, text in _repository_texts():
        for cid in re.findall(r"\bcorrections? (C\d+)\b", text):
            assert cid in ids, (path.name, cid)
        for line in text.splitlines():
            if "theory.md" in line:
                for sec in re.findall(r"§([A-Z]\d*)\b", line):
                    assert sec in anchors, (path.name, sec, line)
    # the document's own links
    for target in re.findall(r"\]\(#([A-Z]\d*)\)", _doc()):
        assert target in anchors, target


def test_nothing_points_outside_the_repository():
    outside = ("../" + "shared", "/" + "work/", "NOT" + "ES.md")  # split: not matched here
    for path, text in _repository_texts():
        if path.suffix not in (".py", ".md", ".html"):
            continue
        for word in outside:
            assert word not in text, (path.relative_to(ROOT), word)


def test_report_shows_the_warnings_of_its_runs(tmp_path):
    """A run whose summary carries warnings (e.g. beyond close packing) is named at the top."""
    preset = SimpleNamespace(name="test", source="test.toml", note="")
    run = SimpleNamespace(label=lambda: "dsmc-vibrated N=30000", seed=1)
    summary = summary_from_dict({"kind": "vibrated", "params": {}, "provenance": {}, "warnings": [
        "dsmc-vibrated: 6999 disks in one cell of 8.84 x 9.02 sigma^2"]})
    page = report.write_report(tmp_path / "report", preset,
                               {"extra": [(run, tmp_path / "r", summary)]}, {}, wall_seconds=0.0)
    html = page.read_text()
    assert "Warnings of the runs" in html
    assert "extra, dsmc-vibrated N=30000: dsmc-vibrated: 6999 disks in one cell" in html
    clean = report.write_report(tmp_path / "clean", preset, {}, {}, wall_seconds=0.0)
    assert "Warnings of the runs" not in clean.read_text()
