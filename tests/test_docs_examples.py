"""The documentation's code runs as written: every ```python block of README.md and the
example of the package docstring (granfluct/__init__.py, the indented block after "::"),
each as a script of its own in a fresh Python process (the interpreter of the tests, the
venv's) whose working directory is an empty temporary directory.

A README block that cannot run here (e.g. it needs a cluster) is preceded by the line
``<!-- not run: REASON -->``; such a block is reported as skipped, with its reason.
"""
from __future__ import annotations

import ast
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
PACKAGE = REPO / "granfluct" / "__init__.py"

FENCE = re.compile(r"^(\s*)```+\s*(\w*)(.*)$")
NOT_RUN = re.compile(r"^\s*<!--\s*not run:\s*(\S.*?)\s*-->\s*$")
PYTHON = {"python", "py", "python3"}


def readme_blocks(text: str) -> list[tuple[int, str, str | None]]:
    """(line of the opening fence, code, reason not to run or None) of every Python fence."""
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        start, lang = i, m.group(2).lower()
        i += 1
        body = []
        while i < len(lines) and not re.match(r"^\s*```+\s*$", lines[i]):
            body.append(lines[i])
            i += 1
        assert i < len(lines), f"README.md:{start + 1}: a code fence that is never closed"
        i += 1
        if lang not in PYTHON:
            continue
        before = next((line for line in reversed(lines[:start]) if line.strip()), "")
        skip = NOT_RUN.match(before)
        blocks.append((start + 1, textwrap.dedent("\n".join(body)) + "\n",
                       skip.group(1) if skip else None))
    return blocks


def docstring_example(source: str) -> str:
    """The indented block after the first line of the module docstring ending in "::"."""
    doc = ast.get_docstring(ast.parse(source), clean=True)
    assert doc, "granfluct/__init__.py has no docstring"
    lines = doc.splitlines()
    at = next(i for i, line in enumerate(lines) if line.rstrip().endswith("::"))
    indent = len(lines[at]) - len(lines[at].lstrip())
    body = []
    for line in lines[at + 1:]:
        if line.strip() and len(line) - len(line.lstrip()) <= indent:
            break
        body.append(line)
    code = textwrap.dedent("\n".join(body)).strip("\n")
    assert code, "the package docstring's '::' is followed by no indented block"
    return code + "\n"


def _cases():
    cases = [pytest.param(code, id=f"README.md:{line}",
                          marks=[pytest.mark.skip(reason=f"README.md:{line}: {why}")]
                          if why else [])
             for line, code, why in readme_blocks(README.read_text())]
    cases.append(pytest.param(docstring_example(PACKAGE.read_text()),
                              id="granfluct/__init__.py docstring"))
    return cases


def test_the_readme_has_python_blocks_and_few_are_not_run():
    blocks = readme_blocks(README.read_text())
    assert blocks, "no ```python block found in README.md (the parser or the README changed)"
    assert sum(why is not None for _, _, why in blocks) <= max(1, len(blocks) // 3)


def test_the_parsers():
    text = ("x\n```python\nprint(1)\n```\n\n<!-- not run: needs a cluster -->\n\n"
            "```python\nprint(2)\n```\n```sh\nls\n```\n")
    assert readme_blocks(text) == [(2, "print(1)\n", None), (8, "print(2)\n", "needs a cluster")]
    source = '"""Title.\n\nThe API::\n\n    a = 1\n      b = 2\n\nAfter.\n"""\n'
    assert docstring_example(source) == "a = 1\n  b = 2\n"


@pytest.mark.parametrize("code", _cases())
def test_the_documented_code_runs(code, tmp_path):
    script = tmp_path / "example.py"
    script.write_text(code)
    work = tmp_path / "cwd"
    work.mkdir()
    proc = subprocess.run([sys.executable, str(script)], cwd=work, capture_output=True,
                          text=True, timeout=900)
    assert proc.returncode == 0, f"{code}\n--- stderr:\n{proc.stderr[-3000:]}"
