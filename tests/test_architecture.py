"""The import rule of the package's layers, checked by parsing every module with ``ast``.

Layers, from the bottom up:

* ``model``: parameters, clock, layout, status codes, models and their
  derivations, the engine (``frontal.dynamics``);
* ``analysis``: orbits, continuation and edges, margins, search, maps,
  sweeps, predictors, design, linear theory (``frontal.analysis``);
* ``book``: studies, claims ledger, caches, reproduce, plots, regressions
  (``frontal.book``), the only layer that knows about ``data/`` and chapters;
* ``api``: ``frontal/__init__.py`` (the flat public API), ``__main__`` and the CLI.

A module may import only from its own layer or the layers below it (imports
inside functions included); the core (model + analysis) does not import
matplotlib, jupyter, myst-nb, IPython or papermill at module level (plot
helpers may import matplotlib inside the function that draws); module-level
imports between the package's modules have no cycle.

The layer of a module is that of its subpackage (``frontal.dynamics.*`` ->
model, ...); modules of the flat layout are mapped by name (:data:`FLAT`), so
the rule holds before and after the move to subpackages.
"""
from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PKG_DIR = Path(__file__).resolve().parents[1] / "frontal"
PKG = "frontal"

ORDER = {"model": 0, "analysis": 1, "book": 2, "api": 3}

SUBPACKAGES = {"dynamics": "model", "analysis": "analysis", "book": "book"}
"""Layer of every module below ``frontal.<subpackage>``."""

FLAT = {
    # model layer
    "_version": "model", "params": "model", "validation": "model", "gait": "model",
    "layout": "model", "status": "model", "engine": "model", "variational": "model",
    "derive": "model", "derive_extended": "model", "models": "model",
    # analysis layer
    "orbits": "analysis", "continuation": "analysis", "margins": "analysis", "search": "analysis",
    "simulation": "analysis", "sweeps": "analysis", "maps": "analysis", "predict": "analysis",
    "design": "analysis", "reference": "analysis", "linear": "analysis", "_linear_eom": "analysis",
    "linear_sway": "analysis",
    "derive_linear": "analysis",
    # book layer
    "studies": "book", "claims": "book", "cache": "book", "reproduce": "book", "plots": "book",
    "regression": "book", "tables": "book", "rerun": "book",
    # the public API
    "__init__": "api", "__main__": "api", "cli": "api",
}
"""Layer of the modules of the flat layout (``studies_*`` are book modules)."""

NOT_IN_CORE = ("matplotlib", "jupyter", "jupyter_core", "jupyter_client", "nbformat", "nbclient",
               "myst_nb", "IPython", "ipywidgets", "papermill")
"""Top-level packages the core (model + analysis layers) must not import at module level."""

NEVER_IN_CORE = ("jupyter", "jupyter_core", "jupyter_client", "nbformat", "nbclient", "myst_nb",
                 "IPython", "ipywidgets", "papermill")
"""... and these not even inside functions (matplotlib is allowed in a plot helper)."""


def layer_of(module: str) -> str:
    """Layer of the dotted module name ``module`` (``frontal`` itself is the API)."""
    parts = module.split(".")
    assert parts[0] == PKG, module
    if len(parts) == 1:
        return "api"
    head = parts[1]
    if head in SUBPACKAGES:
        return SUBPACKAGES[head]
    if head.startswith("studies"):
        return "book"
    if head in FLAT:
        return FLAT[head]
    raise KeyError(f"module {module} has no layer: add it to a subpackage or to FLAT")


def discover(pkg_dir: Path = PKG_DIR) -> dict[str, Path]:
    """Dotted name -> path of every module of the package."""
    out = {}
    for path in sorted(pkg_dir.rglob("*.py")):
        rel = path.relative_to(pkg_dir.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        if any(p.startswith(".") or p == "__pycache__" for p in parts):
            continue
        out[".".join(parts)] = path
    return out


def _is_package(name: str, path: Path) -> bool:
    return path.name == "__init__.py"


def imports(name: str, path: Path, modules: dict[str, Path]):
    """``(target, top_level, lineno)`` for every import in the file: ``target``
    a module of the package (resolved, relative imports included) or the
    top-level name of an outside package; ``top_level`` False for imports in a
    function body."""
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    base = name if _is_package(name, path) else name.rpartition(".")[0]
    out = []

    def visit(node, top):
        for child in ast.iter_child_nodes(node):
            in_def = isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
            if isinstance(child, ast.Import):
                for a in child.names:
                    out.append((_resolve_abs(a.name, modules), top, child.lineno))
            elif isinstance(child, ast.ImportFrom):
                if child.level:
                    pkg = base.split(".")
                    pkg = pkg[: len(pkg) - (child.level - 1)]
                    mod = ".".join(pkg + ([child.module] if child.module else []))
                else:
                    mod = child.module
                for a in child.names:
                    sub = f"{mod}.{a.name}"
                    out.append((sub if sub in modules else _resolve_abs(mod, modules), top,
                                child.lineno))
            visit(child, top and not in_def)

    visit(tree, True)
    return out


def _resolve_abs(mod: str, modules) -> str:
    """The longest prefix of ``mod`` that is a package module, else its top-level name."""
    parts = mod.split(".")
    if parts[0] != PKG:
        return parts[0]
    for i in range(len(parts), 0, -1):
        cand = ".".join(parts[:i])
        if cand in modules:
            return cand
    return mod


def _all_imports(modules=None):
    modules = discover() if modules is None else modules
    return modules, {n: imports(n, p, modules) for n, p in modules.items()}


def layer_violations(modules=None):
    modules, imps = _all_imports(modules)
    bad = []
    for src, lst in imps.items():
        ls = layer_of(src)
        for tgt, top, line in lst:
            if tgt.split(".")[0] != PKG:
                if ls in ("model", "analysis"):
                    if tgt in NEVER_IN_CORE or (top and tgt in NOT_IN_CORE):
                        bad.append(f"{src}:{line} (core, {ls}) imports {tgt}")
                continue
            lt = layer_of(tgt)
            if ORDER[lt] > ORDER[ls]:
                bad.append(f"{src}:{line} ({ls}) imports {tgt} ({lt}, a layer above)")
    return bad


def cycles(modules=None):
    """Import cycles among module-level imports (each as a list of module names)."""
    modules, imps = _all_imports(modules)
    graph = {n: sorted({t for t, top, _ in lst if top and t in modules and t != n})
             for n, lst in imps.items()}
    index, low, stack, on, out = {}, {}, [], set(), []

    def strong(v):  # Tarjan
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                strong(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in graph:
        if v not in index:
            strong(v)
    return out


def test_every_module_has_a_layer():
    unmapped = []
    for name in discover():
        try:
            layer_of(name)
        except KeyError as exc:
            unmapped.append(str(exc))
    assert not unmapped, "\n".join(unmapped)


def test_layers_import_only_downwards():
    bad = layer_violations()
    assert not bad, "layer violations:\n" + "\n".join(bad)


def test_no_import_cycles():
    found = cycles()
    assert not found, "import cycles (module level):\n" + "\n".join(" <-> ".join(c) for c in found)


def test_core_imports_without_plotting_or_notebook_stack():
    """Importing the public API and every core module loads no matplotlib / jupyter / myst-nb."""
    core = [n for n in discover() if layer_of(n) in ("model", "analysis")]
    code = ("import sys, importlib\nimport frontal\n"
            f"for n in {core!r}:\n    importlib.import_module(n)\n"
            f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {NOT_IN_CORE!r})\n"
            "print(','.join(bad))\n")
    env_path = str(PKG_DIR.parent)
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         cwd=env_path, env={**__import__("os").environ, "PYTHONPATH": env_path},
                         timeout=600)
    assert res.returncode == 0, res.stderr[-2000:]
    assert res.stdout.strip() == "", f"the core loaded: {res.stdout.strip()}"


# --- the checker itself finds what it should ----------------------------------------------


@pytest.fixture
def toy(tmp_path):
    """A small package ``frontal`` in the flat layout with a planted violation and cycle."""
    pkg = tmp_path / "frontal"
    (pkg / "models").mkdir(parents=True)
    files = {
        "__init__.py": "from .orbits import periodic_orbit\n",
        "params.py": "from . import validation\n",
        "validation.py": "def f():\n    from .params import ModelParams\n",
        "models/__init__.py": "from .base import Model\n",
        "models/base.py": "def g():\n    from ..orbits import newton\n",  # model -> analysis
        "orbits.py": "import numpy as np\nfrom .models import get_model\nfrom . import search\n",
        "search.py": "from .orbits import periodic_orbit\nimport matplotlib.pyplot as plt\n",
        "plots.py": "import matplotlib.pyplot as plt\nfrom .orbits import newton\n",
        "cache.py": "def h():\n    from . import __version__\n",  # book -> api
    }
    for rel, src in files.items():
        (pkg / rel).write_text(src)
    return discover(pkg)


def test_checker_finds_planted_violations(toy):
    bad = layer_violations(toy)
    assert any(b.startswith("frontal.models.base:2") and "frontal.orbits" in b for b in bad), bad
    assert any(b.startswith("frontal.cache:2") and "(api" in b for b in bad), bad
    assert any(b.startswith("frontal.search:2") and "matplotlib" in b for b in bad), bad
    assert not any(b.startswith(("frontal.plots", "frontal.params", "frontal.validation"))
                   for b in bad), bad
    assert cycles(toy) == [["frontal.orbits", "frontal.search"]]


def test_layer_map_covers_the_subpackage_layout():
    assert layer_of("frontal.dynamics.models.extended") == "model"
    assert layer_of("frontal.analysis.orbits") == "analysis"
    assert layer_of("frontal.book.studies_why") == "book"
    assert layer_of("frontal.cli") == "api"
    assert layer_of("frontal.orbits") == "analysis"
    with pytest.raises(KeyError):
        layer_of("frontal.newthing")


def _imports_anywhere(path):
    """Modules a file imports, at any level (inside functions too), relative names resolved."""
    import ast

    tree = ast.parse(Path(path).read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            mod = node.module or ""
            out.add(("." * node.level) + mod)
            out.update(("." * node.level) + (mod + "." if mod else "") + a.name for a in node.names)
        elif isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
    return out


def test_params_and_validation_import_one_way():
    """validation -> params -> checks: params never imports validation, not even in a function."""
    dyn = PKG_DIR / "dynamics"
    params = _imports_anywhere(dyn / "params.py")
    assert not any("validation" in m for m in params), sorted(params)
    checks = _imports_anywhere(dyn / "checks.py")
    assert not any(("params" in m or "validation" in m) for m in checks), sorted(checks)
