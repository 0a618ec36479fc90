"""The layers of the engine, checked on the source: imports point only down, models use only the
bottom layers, the library neither prints nor names command-line flags, every package is installed."""
import ast
import re
import tomllib
from pathlib import Path

import numpy as np
import pytest

from samara_nlp.models import REGISTRY

ROOT = Path(__file__).resolve().parents[1]
PKG = ROOT / "samara_nlp"

# bottom up; a module may import its own layer and any lower one
LAYERS = {"numerics": 0, "core": 1, "registry": 1, "aero": 2, "mechanics": 2, "drops": 2, "solve": 3,
          "continuation": 4, "simulate": 4, "studies": 5, "interface": 6, "models": 2}
MODEL_ALLOWED = {"core", "aero", "mechanics", "models", "registry"}
# models/__init__.py is the registry: a name -> model folder table that core's case loader reads
REGISTRY_NAMES = {"REGISTRY", "DATA", "get_model", "model_names"}


def _modules():
    for path in sorted(PKG.rglob("*.py")):
        rel = path.relative_to(PKG).parts
        yield path, ("samara_nlp",) + rel[:-1] + (() if rel[-1] == "__init__.py" else (rel[-1][:-3],))
    for path in sorted((ROOT / "models").rglob("*.py")):
        rel = path.relative_to(ROOT / "models").parts
        yield path, ("samara_nlp", "models") + rel[:-1] + (() if rel[-1] == "__init__.py" else (rel[-1][:-3],))


def _imports(path, modname, is_pkg):
    """Absolute names of every samara_nlp module imported anywhere in the file (functions included)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    base = list(modname) if is_pkg else list(modname[:-1])
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names if a.name.startswith("samara_nlp")]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                head = base[:len(base) - node.level + 1]
                name = ".".join(head + ([node.module] if node.module else []))
            else:
                name = node.module or ""
            if name.startswith("samara_nlp"):
                out.append(name)
                out += [f"{name}.{a.name}" for a in node.names]   # "from .. import solve" imports a layer
    return out, tree


def _layer(name):
    parts = name.split(".")
    if parts[1:2] == ["models"] and (len(parts) == 2 or (len(parts) == 3 and parts[2] in REGISTRY_NAMES)):
        return "registry"
    return parts[1] if len(parts) > 1 else None


ALL = list(_modules())


@pytest.mark.parametrize("path, mod", ALL, ids=[".".join(m) for _, m in ALL])
def test_imports_point_down(path, mod):
    own = _layer(".".join(mod))
    if own not in LAYERS:
        return                    # the package's own __init__ and __main__ (the API) sit above everything
    names, _ = _imports(path, mod, path.name == "__init__.py")
    for n in names:
        other = _layer(n)
        if other is None or other not in LAYERS:
            continue              # the top-level API names (build, solve, ...) are resolved lazily
        if own == "models":
            assert other in MODEL_ALLOWED, f"{path}: a model imports {n} (models use only core, aero, mechanics)"
        else:
            assert LAYERS[other] <= LAYERS[own], f"{path}: {own} imports {n} (layer {other} is above it)"


BELOW_INTERFACE = [(p, m) for p, m in ALL if _layer(".".join(m)) not in (None, "interface")]


@pytest.mark.parametrize("path, mod", BELOW_INTERFACE, ids=[".".join(m) for _, m in BELOW_INTERFACE])
def test_the_library_neither_prints_nor_names_flags(path, mod):
    names, tree = _imports(path, mod, path.name == "__init__.py")
    for node in ast.walk(tree):
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            mods = [a.name for a in node.names] if isinstance(node, ast.Import) else [node.module or ""]
            assert "argparse" not in mods, f"{path}: imports argparse"
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and node.func.id == "print":
            raise AssertionError(f"{path}:{node.lineno}: print() below the interface (use logging)")
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and re.match(r"^--[a-z]", node.value):
            raise AssertionError(f"{path}:{node.lineno}: names the flag {node.value!r} (name the argument instead)")


def test_solve_never_imports_continuation():
    for path, mod in ALL:
        if _layer(".".join(mod)) == "solve":
            names, _ = _imports(path, mod, path.name == "__init__.py")
            assert not [n for n in names if _layer(n) == "continuation"], path


def test_every_package_is_installed():
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    listed = set(conf["packages"])
    found = {"samara_nlp." + ".".join(p.parent.relative_to(PKG).parts) if p.parent != PKG else "samara_nlp"
             for p in PKG.rglob("__init__.py")}
    found |= {"samara_nlp.models" + "".join("." + s for s in p.parent.relative_to(ROOT / "models").parts)
              for p in (ROOT / "models").rglob("__init__.py")}
    assert found <= listed, f"packages not installed by pyproject.toml: {sorted(found - listed)}"


def test_the_registry_imports_no_model_and_no_layer():
    """core reads the registry (a visible import, checked above as layer 1); the registry itself names its
    model folders as data, so importing it builds no graph and reaches no layer."""
    names, tree = _imports(ROOT / "models" / "__init__.py", ("samara_nlp", "models"), True)
    assert names == [], names
    top = [n for n in tree.body if isinstance(n, (ast.Import, ast.ImportFrom))]
    assert all(not (isinstance(n, ast.ImportFrom) and n.level) for n in top)
    for name, module in REGISTRY.items():
        assert module.startswith("samara_nlp.models."), (name, module)
        path = ROOT / "models" / Path(*module.split(".")[2:])
        assert (path / "__init__.py").is_file() or path.with_suffix(".py").is_file(), (name, module)


def test_case_loading_reaches_models_only_through_the_registry():
    for path, mod in ALL:
        if _layer(".".join(mod)) in ("core", "numerics"):
            names, _ = _imports(path, mod, path.name == "__init__.py")
            assert not [n for n in names if _layer(n) == "models"], path
            src = path.read_text(encoding="utf-8")
            assert "import_module(\"samara_nlp" not in src, f"{path}: a layer imported by a string"


def test_a_source_tree_imports_its_own_models(tmp_path):
    """A clone put on sys.path (no install) imports samara_nlp.models from its own tree, even where an
    editable install of another checkout is on the path."""
    import shutil
    import subprocess
    import sys

    for d in ("samara_nlp", "models"):
        shutil.copytree(ROOT / d, tmp_path / d, ignore=shutil.ignore_patterns("__pycache__"))
    code = ("import samara_nlp.models as m, samara_nlp.models.samara_seed as s, samara_nlp.core.case as c; "
            "print(m.__file__); print(s.__file__); print(c.__file__)")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path.parent, capture_output=True, text=True,
                         env={"PYTHONPATH": str(tmp_path), "PATH": "/usr/bin:/bin"}, check=True).stdout.split()
    assert all(Path(f).resolve().is_relative_to(tmp_path.resolve()) for f in out), out


def test_every_model_folder_is_registered():
    from samara_nlp.models import REGISTRY

    folders = {p.parent.name for p in (ROOT / "models").glob("*/__init__.py")}
    modules = {m.split(".")[2] for m in REGISTRY.values()}
    assert folders <= modules, f"model folders without a registration in models/__init__.py: {folders - modules}"


def _one_case_per_model():
    import yaml

    seen = {}
    for f in sorted((ROOT / "cases").rglob("*.yaml")):
        try:
            model = yaml.safe_load(f.read_text(encoding="utf-8")).get("model")
        except Exception:
            continue
        seen.setdefault(model, f)
    return seen


@pytest.mark.parametrize("model", sorted(REGISTRY))
def test_every_models_derivatives_match_finite_differences(model):
    """Every registered model (a new one included, with no test of its own yet): dr/dx and dr/dp of its first
    shipped case, from the graph, against central differences near the model's start point (moved off it by
    1e-4 of each unknown's scale; with the model's `derivative_check` overrides, so its smoothed switches are
    wide enough for difference quotients). A wrong
    derivative is off by its own size; the bounds leave room for the differences' own error only."""
    import samara_nlp
    from samara_nlp.numerics.checks import check_jacobian

    cases = _one_case_per_model()
    assert model in cases, f"model {model!r} has no shipped case under cases/"
    spec = samara_nlp.models.get_model(model)
    system = samara_nlp.build(samara_nlp.load_case(cases[model], overrides=dict(spec.derivative_check)))
    xs, _ = system.scales()
    x = system.x0 + 1e-4 * xs * np.random.default_rng(0).standard_normal(system.nx)
    for wrt, bound in (("x", 1e-5), ("p", 1e-4)):
        err, exact, _ = check_jacobian(system, x, wrt=wrt)
        assert np.all(np.isfinite(exact)), (model, wrt)
        assert err < bound, (model, wrt, err)
