"""Packaging metadata agrees with itself: pyproject, the workbench's package.xml
(local install) and the repository's package.xml (Addon Manager)."""

from __future__ import annotations

import re
import tomllib
import xml.etree.ElementTree as ElementTree
from pathlib import Path

import pytest

import kernel

ROOT = Path(__file__).resolve().parents[1]
NAMESPACE = {"p": "https://wiki.freecad.org/Package_Metadata"}
PACKAGE_FILES = {"workbench": ROOT / "freecad_workbench" / "package.xml", "addon": ROOT / "package.xml"}


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


@pytest.mark.parametrize("which", PACKAGE_FILES)
def test_package_xml_matches_pyproject(which):
    package = ElementTree.parse(PACKAGE_FILES[which]).getroot()
    project = _pyproject()
    assert package.findtext("p:version", namespaces=NAMESPACE) == project["version"] == kernel.__version__
    assert package.findtext("p:license", namespaces=NAMESPACE) == project["license"]
    python_dependencies = {element.text for element in package.findall("p:depend[@type='python']", NAMESPACE)}
    assert python_dependencies == {re.split(r"[<>=!~ ]", requirement)[0] for requirement in project["dependencies"]}
    workbench = package.find("p:content/p:workbench", NAMESPACE)
    subdirectory = workbench.findtext("p:subdirectory", namespaces=NAMESPACE)
    folder = (PACKAGE_FILES[which].parent / subdirectory).resolve()
    assert (folder / "Init.py").is_file() and (folder / "InitGui.py").is_file()
    for icon in package.iter(f"{{{NAMESPACE['p']}}}icon"):
        assert (PACKAGE_FILES[which].parent / icon.text).is_file(), icon.text
    classname = workbench.findtext("p:classname", namespaces=NAMESPACE)
    assert f"class {classname}(" in (folder / "InitGui.py").read_text()
