"""Packaging: every package is installed, the licence file matches the metadata, dask is an extra."""
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


def _installed_dirs():
    """Source directory of every package pyproject.toml installs."""
    st = PYPROJECT["tool"]["setuptools"]
    dirs = {k: v for k, v in st["package-dir"].items()}
    out = {}
    for pkg in st["packages"]:
        base = max((k for k in dirs if pkg == k or pkg.startswith(k + ".")), key=len)
        rel = pkg[len(base):].lstrip(".").replace(".", "/")
        out[pkg] = (ROOT / dirs[base] / rel).resolve()
    return out


def test_every_package_directory_is_installed():
    installed = set(_installed_dirs().values())
    for top in ("samara_nlp", "models"):
        for init in (ROOT / top).rglob("__init__.py"):
            assert init.parent.resolve() in installed, f"{init.parent.relative_to(ROOT)} is not in pyproject's packages"
    for pkg, path in _installed_dirs().items():
        assert path.is_dir(), f"{pkg}: {path} does not exist"


def test_data_files_are_package_data():
    """Every data file beside the models is shipped (models/data is a data-only package)."""
    dirs = _installed_dirs()
    data = PYPROJECT["tool"]["setuptools"]["package-data"]
    for pkg, globs in data.items():
        for g in globs:
            assert list(dirs[pkg].glob(g)), f"{pkg}: {g} matches nothing"
    for f in (ROOT / "models" / "data").iterdir():
        assert any(f.match(g) for g in data["samara_nlp.models.data"]), f"{f.name} would not be installed"


def test_licence_file_matches_metadata():
    assert PYPROJECT["project"]["license"] == "MIT"
    text = (ROOT / "LICENSE").read_text()
    assert text.startswith("MIT License") and "WITHOUT WARRANTY" in text
    assert "LICENSE" in PYPROJECT["project"]["license-files"]


def test_dask_is_an_extra_with_a_clear_error(monkeypatch):
    deps = PYPROJECT["project"]["dependencies"]
    assert not any(d.startswith("dask") for d in deps)
    assert any(d.startswith("dask[distributed]") for d in PYPROJECT["project"]["optional-dependencies"]["dask"])
    from samara_nlp.core.errors import CaseError
    from samara_nlp.studies.sweep.executors import Dask

    monkeypatch.setitem(sys.modules, "dask.distributed", None)   # as if the extra were not installed
    with pytest.raises(CaseError, match=r"samara_nlp\[dask\]"):
        Dask("local:1")
