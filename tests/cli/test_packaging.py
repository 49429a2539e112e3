"""Packaging metadata agrees with itself and reads as FreeCAD's Addon Manager reads it.

``_read_metadata`` mirrors the Addon Manager's reader (FreeCAD/AddonManager,
``addonmanager_metadata.MetadataReader``): the namespace is whatever precedes
``package`` in the root tag; text, version, contact, licence, url and
dependency elements; content items parsed like the package. The icon is
resolved as ``get_icon_from_metadata`` does (the package's own, relative to the
repository root, else the first content item's, prefixed with its
subdirectory), and each content item's as FreeCAD's start-up does (relative to
its subdirectory). Both package.xml files (the repository's for the Addon
Manager, the workbench's for a local install) must name existing files and
carry pyproject.toml's dependencies with their bounds, the extras optional.
"""

from __future__ import annotations

import re
import sys
import tomllib
import xml.etree.ElementTree as ElementTree
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from packaging.requirements import Requirement
from packaging.version import Version

import kernel
from kernel.core.optional import EXTRAS

ROOT = Path(__file__).resolve().parents[2]
WORKBENCH_DIR = ROOT / "freecad_workbench"
NAMESPACE = "{https://wiki.freecad.org/Package_Metadata}"
"""The namespace the Addon Manager writes and FreeCAD's own reader expects."""
PACKAGE_FILES = {"addon": ROOT / "package.xml", "workbench": WORKBENCH_DIR / "package.xml"}
REPOSITORY = "https://github.com/fabkernel/fabkernel"
BRANCH = "main"
GITHUB_RAW = "{url}/raw/{branch}/{filename}"
"""The Addon Manager's raw-file layout for GitHub (addonmanager_utilities.GITHUB): where it expects the readme."""
URL_TYPES = ("bugtracker", "discussion", "documentation", "readme", "repository", "website")
"""addonmanager_metadata.UrlType; any other type is read as "website"."""
DEPENDENCY_TYPES = ("automatic", "internal", "addon", "python")
VERSION_ATTRIBUTES = {"<": "version_lt", "<=": "version_lte", "==": "version_eq", ">=": "version_gte", ">": "version_gt"}
"""pip's comparison operators as package.xml's <depend> attributes (the Addon Manager's Dependency fields)."""
CONTENT_TYPES = ("workbench", "macro", "preferencepack", "bundle", "other")
"""Content items the Addon Manager recognises; others are dropped."""
REQUIRED_ELEMENTS = ("name", "description", "version", "maintainer", "license", "content")
"""The wiki's required top-level elements of format 1."""
FREECAD_1_1_BUILD123D = "0.11.1"
"""The build123d FreeCAD 1.1's Addon Manager installs (FreeCAD/Addons Data/Python/3.11/constraints.txt)."""

sys.path.insert(0, str(WORKBENCH_DIR))
from fabkernel_freecad import capabilities  # noqa: E402  (App side, free of FreeCAD)


@dataclass
class Dependency:
    package: str
    bounds: dict[str, str]
    optional: bool
    dependency_type: str


@dataclass
class Metadata:
    """The parts of addonmanager_metadata.Metadata these tests check."""

    elements: set[str] = field(default_factory=set)
    text: dict[str, str] = field(default_factory=dict)
    versions: dict[str, list] = field(default_factory=dict)
    maintainers: list[tuple[str, str]] = field(default_factory=list)
    licenses: list[tuple[str, str]] = field(default_factory=list)
    urls: list[tuple[str, str, str]] = field(default_factory=list)
    depends: list[Dependency] = field(default_factory=list)
    tags: list[str] = field(default_factory=list)
    content: dict[str, list[Metadata]] = field(default_factory=dict)


def _version(text: str) -> list:
    """addonmanager_metadata.Version: from the first digit, up to three dot-separated numbers and a suffix."""
    digits = re.search(r"\d.*", text or "")
    if digits is None:
        raise ValueError(f"version {text!r}: has no digit")
    numbers = [0, 0, 0, ""]
    for index, component in enumerate(digits.group().split(".", 2)):
        number, suffix = re.fullmatch(r"(\d*)(.*)", component).groups()
        if not number:
            raise ValueError(f"version {text!r}: component {component!r} does not start with a number")
        numbers[index] = int(number)
        numbers[3] = suffix or numbers[3]
    return numbers


def _node(namespace: str, element: ElementTree.Element) -> Metadata:
    """addonmanager_metadata.MetadataReader._create_node."""
    metadata = Metadata()
    for child in element:
        tag = child.tag[len(namespace):]
        metadata.elements.add(tag)
        if tag in ("name", "date", "description", "type", "icon", "classname", "subdirectory"):
            metadata.text[tag] = child.text
        elif tag in ("version", "freecadmin", "freecadmax", "pythonmin"):
            metadata.versions[tag] = _version(child.text)
        elif tag == "tag" and child.text:
            metadata.tags.append(child.text)
        elif tag == "maintainer":
            metadata.maintainers.append((child.text, child.get("email", "")))
        elif tag == "license":
            metadata.licenses.append((child.text, child.get("file", "")))
        elif tag == "url":
            url_type = child.get("type") if child.get("type") in URL_TYPES else "website"
            metadata.urls.append((url_type, child.text, child.get("branch", "") if url_type == "repository" else ""))
        elif tag == "depend":
            bounds = {key: value for key, value in child.attrib.items() if key in VERSION_ATTRIBUTES.values()}
            kind = child.get("type") if child.get("type") in DEPENDENCY_TYPES else "automatic"
            metadata.depends.append(Dependency(child.text, bounds, child.get("optional", "").lower() == "true", kind))
        elif tag == "content":
            for item in child:
                kind = item.tag[len(namespace):]
                if kind in CONTENT_TYPES:
                    metadata.content.setdefault(kind, []).append(_node(namespace, item))
    return metadata


def _read_metadata(path: Path) -> tuple[str, ElementTree.Element, Metadata]:
    """The namespace, root element and metadata of ``path``, as the Addon Manager reads them."""
    root = ElementTree.parse(path).getroot()
    if not root.tag.endswith("package"):
        raise RuntimeError(f"{path}: no 'package' element found in metadata file")
    namespace = root.tag[: -len("package")]
    return namespace, root, _node(namespace, root)


def _icon_from_metadata(metadata: Metadata) -> str | None:
    """addonmanager_metadata.get_icon_from_metadata: the icon path relative to the repository root."""
    if metadata.text.get("icon"):
        subdirectory = metadata.text.get("subdirectory")
        if subdirectory and subdirectory not in (".", "./"):
            return subdirectory.rstrip("/") + "/" + metadata.text["icon"]
        return metadata.text["icon"]
    for items in metadata.content.values():
        for item in items:
            icon = _icon_from_metadata(item)
            if icon:
                return icon
    return None


def _subdirectory(package_file: Path, item: Metadata) -> Path:
    """FreeCAD's start-up: ``Subdirectory or Name``, split on slashes, under the package's folder."""
    subdirectory = item.text.get("subdirectory") or item.text["name"]
    return package_file.parent.joinpath(*re.split(r"[/\\]+", subdirectory))


def _pyproject() -> dict:
    return tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]


def _bounds(requirement: Requirement) -> dict[str, str]:
    """A requirement's specifiers as package.xml attributes, e.g. ``{"version_gte": "0.12"}``."""
    return {VERSION_ATTRIBUTES[spec.operator]: spec.version for spec in requirement.specifier}


def _requirements() -> dict[str, tuple[Requirement, bool]]:
    """Each Python dependency package.xml must list, by name, and whether it is optional.

    The default install, required; the extras the kernel imports lazily
    (:data:`kernel.core.optional.EXTRAS`), optional.
    """
    project = _pyproject()
    listed = [(text, False) for text in project["dependencies"]]
    listed += [(text, True) for extra in EXTRAS for text in project["optional-dependencies"][extra]]
    return {Requirement(text).name: (Requirement(text), optional) for text, optional in listed}


def _expected_dependencies() -> dict[str, tuple[dict[str, str], bool]]:
    """:func:`_requirements` as package.xml attributes: bounds and the optional flag, by name."""
    return {name: (_bounds(requirement), optional) for name, (requirement, optional) in _requirements().items()}


@pytest.fixture(params=sorted(PACKAGE_FILES))
def package(request):
    path = PACKAGE_FILES[request.param]
    namespace, root, metadata = _read_metadata(path)
    return path, namespace, root, metadata


def test_namespace_format_and_required_elements(package):
    path, namespace, root, metadata = package
    assert namespace == NAMESPACE
    assert root.get("format") == "1"
    assert set(REQUIRED_ELEMENTS) <= metadata.elements
    assert all(metadata.text[name].strip() for name in ("name", "description"))
    name, email = metadata.maintainers[0]
    assert name.strip() and "@" in email


def test_version_licence_and_python_match_pyproject(package):
    path, _, _, metadata = package
    project = _pyproject()
    assert metadata.versions["version"] == _version(project["version"]) == _version(kernel.__version__)
    ((licence, licence_file),) = metadata.licenses
    assert licence == project["license"]
    assert licence_file and (path.parent / licence_file).resolve() == (ROOT / "LICENSE").resolve()
    assert (path.parent / licence_file).is_file()
    assert metadata.versions["pythonmin"] == _version(project["requires-python"])


def test_urls_name_the_repository_on_main_its_readme_and_issues(package):
    _, _, _, metadata = package
    urls = {url_type: (location, branch) for url_type, location, branch in metadata.urls}
    assert len(urls) == len(metadata.urls), "one url per type"
    assert urls["repository"] == (REPOSITORY, BRANCH)  # without a branch the Addon Manager assumes "master"
    assert urls["readme"][0] == GITHUB_RAW.format(url=REPOSITORY, branch=BRANCH, filename="README.md")
    assert (ROOT / "README.md").is_file()
    assert urls["bugtracker"][0] == f"{REPOSITORY}/issues"
    assert _pyproject()["urls"]["Repository"] == REPOSITORY


def test_python_dependencies_carry_pyprojects_bounds_and_the_extras_are_optional(package):
    _, _, _, metadata = package
    listed = {depend.package: (depend.bounds, depend.optional) for depend in metadata.depends if depend.dependency_type == "python"}
    assert len(listed) == len([depend for depend in metadata.depends if depend.dependency_type == "python"]), "listed twice"
    assert all(depend.dependency_type == "python" for depend in metadata.depends)
    assert listed == _expected_dependencies()


def test_the_workbench_folder_icons_and_class_exist(package):
    path, _, _, metadata = package
    (workbench,) = metadata.content["workbench"]
    assert set(metadata.content) == {"workbench"}
    folder = _subdirectory(path, workbench)
    assert folder.resolve() == WORKBENCH_DIR.resolve()
    assert (folder / "Init.py").is_file() and (folder / "InitGui.py").is_file()
    assert f"class {workbench.text['classname']}(" in (folder / "InitGui.py").read_text()
    assert workbench.text["icon"] and (folder / workbench.text["icon"]).is_file()  # FreeCAD: relative to the subdirectory
    assert (path.parent / metadata.text["icon"]).is_file()  # the package's own: relative to package.xml
    resolved = path.parent / _icon_from_metadata(metadata)  # what the Addon Manager shows
    assert resolved.is_file()
    assert resolved.resolve() == (folder / workbench.text["icon"]).resolve()


def test_both_files_say_the_same_apart_from_their_paths():
    (_, _, addon), (_, _, workbench) = (_read_metadata(PACKAGE_FILES[name]) for name in ("addon", "workbench"))
    for metadata in (addon, workbench):
        metadata.text.pop("icon")
        metadata.licenses = [name for name, _ in metadata.licenses]
        for item in metadata.content["workbench"]:
            item.text.pop("icon"), item.text.pop("subdirectory")
    assert addon == workbench


def test_the_capability_table_names_only_listed_packages_with_their_bounds():
    """Every module a command checks is a package.xml dependency, optional exactly when it is an extra's;
    the pip lines the workbench prints carry pyproject's bounds; every toolbar command has a capability."""
    requirements = _requirements()
    for capability in capabilities.CAPABILITIES.values():
        for module in capability.modules:
            distribution = capabilities.distribution_of(module)
            assert distribution in requirements, (module, distribution)
            assert requirements[distribution][1] == (capabilities.extra_of(module) is not None), module
    printed = {name: Requirement(text) for name, text in capabilities.python_requirements().items()}
    assert {name: requirement.specifier for name, requirement in printed.items()} == {
        name: requirement.specifier for name, (requirement, _) in requirements.items()
    }
    assert set(capabilities.COMMANDS) == set(re.findall(r'"(FabKernel_\w+)"', (WORKBENCH_DIR / "InitGui.py").read_text()))


def test_a_missing_extra_names_its_pip_line_and_extra(monkeypatch):
    """With pytetwild hidden, Make castable's message names it, the extra and pyproject's bounds."""
    monkeypatch.setitem(sys.modules, "pytetwild", None)
    message = capabilities.missing_message("FabKernel_MakeCastable")
    assert message is not None
    assert "pytetwild" in message and "fabkernel[deform]" in message
    (pytetwild,) = [text for text in _pyproject()["optional-dependencies"]["deform"] if text.startswith("pytetwild")]
    assert f"'{pytetwild.replace(' ', '')}'" in message
    assert capabilities.missing_message("FabKernel_Hinge") is None


def _versions_around(bounds: tuple[tuple[str, str], ...]) -> list[str]:
    """Versions on, just below and just above each bound (``"0.12"`` -> 0.12, 0.11.99, 0.12.1, 0.13)."""
    versions = []
    for _, bound in bounds:
        parts = [int(part) for part in bound.split(".")]
        below = [*parts[:-1], parts[-1] - 1, 99] if parts[-1] else [*parts[:-2], parts[-2] - 1, 99]
        versions += [bound, ".".join(map(str, below)), ".".join(map(str, [*parts, 1])), ".".join(map(str, [*parts[:-1], parts[-1] + 1]))]
    return versions


@pytest.mark.parametrize("distribution", sorted(_requirements()))
def test_a_version_outside_pyprojects_bounds_is_refused_and_one_inside_accepted(distribution):
    """:func:`capabilities.version_problem` agrees with pip's specifier on versions around every bound."""
    requirement, _ = _requirements()[distribution]
    for version in [*_versions_around(capabilities.python_bounds()[distribution]), FREECAD_1_1_BUILD123D]:
        problem = capabilities.version_problem(distribution, version)
        assert (problem is None) == (Version(version) in requirement.specifier), (distribution, version, problem)
        if problem is not None:
            assert version in problem and distribution in problem


def test_freecad_1_1s_build123d_disables_the_joints_naming_the_range(monkeypatch):
    """build123d 0.11.1 (the Addon Manager's pin) installed: Hinge says it needs another version, with pyproject's range."""
    monkeypatch.setattr(capabilities, "installed_version", lambda distribution: FREECAD_1_1_BUILD123D if distribution == "build123d" else None)
    message = capabilities.missing_message("FabKernel_Hinge")
    assert message is not None and "another version of build123d" in message and FREECAD_1_1_BUILD123D in message
    (build123d,) = [text for text in _pyproject()["dependencies"] if text.startswith("build123d")]
    assert f"'{build123d.replace(' ', '')}'" in message
    assert capabilities.missing_message("FabKernel_AnalyzeCastability") is None


def test_the_installed_environment_runs_every_command():
    """This environment has every package in range: no command says it can't run."""
    assert {name: capabilities.missing_message(name) for name in capabilities.COMMANDS} == dict.fromkeys(capabilities.COMMANDS)
