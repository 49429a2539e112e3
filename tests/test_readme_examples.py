"""The README's Python examples, run as written: each ```python block in a fresh
interpreter, in an empty folder, so an example that drifts from the façades fails here."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```$", re.M | re.S)


def _examples() -> list[str]:
    """The README's ```python blocks, in order."""
    return PYTHON_BLOCK.findall(README.read_text(encoding="utf-8"))


def test_the_readme_has_an_example_for_each_facade():
    text = "\n".join(_examples())
    for facade in ("kernel.joints", "kernel.mold_box", "kernel.shell_ribs"):
        assert f"from {facade} import" in text, facade


@pytest.mark.parametrize("example", _examples(), ids=lambda code: code.splitlines()[0][:60])
def test_a_readme_example_runs_and_writes_what_it_says(example, tmp_path):
    run = subprocess.run([sys.executable, "-c", example], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert run.returncode == 0, run.stderr
    for written in re.findall(r'"([\w./-]+\.(?:step|stl|3mf|json|png|obj))"', example):
        assert (tmp_path / written).is_file() and (tmp_path / written).stat().st_size > 0, written
