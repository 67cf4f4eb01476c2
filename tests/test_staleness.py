"""Cache fingerprints and ``python -m frontal reproduce --check``."""
from __future__ import annotations

import importlib
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pandas as pd
import pytest

from frontal.book import cache as C
from frontal.book import reproduce

ROOT = Path(__file__).resolve().parent.parent

STUDY = '''
import pandas as pd
from frontal.book.cache import cached


def helper(n):
    return pd.DataFrame({{"x": list(range(n))}})


def toy_study(recompute=False, quick=False, n=3):
    return cached("toy", {{"n": n}}, lambda: helper(n), recompute=recompute, quick=quick)
'''


@pytest.fixture
def toy(tmp_path, monkeypatch):
    """A study module on disk whose source the test can change."""
    pkg = tmp_path / "mods"
    pkg.mkdir()
    mod = pkg / "toy_study_mod.py"
    mod.write_text(STUDY.format())
    monkeypatch.syspath_prepend(str(pkg))
    monkeypatch.setenv("FRONTAL_DATA", str(tmp_path / "data"))
    sys.modules.pop("toy_study_mod", None)
    m = importlib.import_module("toy_study_mod")
    yield m, mod
    sys.modules.pop("toy_study_mod", None)


def test_core_hash_is_path_independent_and_content_sensitive(tmp_path):
    pkg = C.PKG_DIR
    copy = tmp_path / "elsewhere" / "frontal"
    shutil.copytree(pkg, copy, ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    assert C.core_hash(copy) == C.core_hash()
    names = [p.relative_to(pkg).as_posix() for p in C.core_files()]
    assert "analysis/orbits.py" in names and "dynamics/models/fixed_hip.py" in names and "book/cache.py" not in names
    (copy / "dynamics" / "models" / "fixed_hip.py").write_text((pkg / "dynamics" / "models" / "fixed_hip.py").read_text()
                                                 + "\n# changed\n")
    assert C.core_hash(copy) != C.core_hash()


def test_fingerprint_covers_the_study_and_its_helpers(toy):
    m, path = toy
    e = m.toy_study()
    fp = e.meta["fingerprint"]
    assert fp["study"] == "toy_study_mod.toy_study" and fp["core"] == C.core_hash()
    # changing a helper the study calls makes the cache stale
    path.write_text(STUDY.format().replace('{"x": list(range(n))}', '{"x": list(range(n)), "y": 1}'))
    importlib.reload(m)
    entry, state = C.Cache("toy").inspect({"n": 3}, C.fingerprint(lambda: None))
    recs, _ = _report(m)
    assert [r["state"] for r in recs] == ["stale: study code changed"]


def _report(m):
    old = reproduce.STUDIES
    reproduce.STUDIES = [("toy_study_mod", "toy_study", {})]
    try:
        return reproduce.cache_report()
    finally:
        reproduce.STUDIES = old


def test_stale_cache_is_used_with_one_line(toy, capsys):
    m, path = toy
    m.toy_study()
    path.write_text(STUDY.format().replace("range(n)", "range(n + 0)"))
    importlib.reload(m)
    capsys.readouterr()
    e = m.toy_study()
    err = capsys.readouterr().err
    assert e.hit and len(err.strip().splitlines()) == 1 and "stale" in err and "--recompute" in err
    assert not m.toy_study(recompute=True).hit  # an explicit recompute refreshes it
    assert "stale" not in capsys.readouterr().err + str(_report(m)[0][0]["state"])


def test_check_lists_every_cache_that_is_not_current(toy, tmp_path, monkeypatch):
    m, path = toy
    out = []

    def check():
        old = reproduce.STUDIES
        reproduce.STUDIES = [("toy_study_mod", "toy_study", {})]
        try:
            import io

            buf = io.StringIO()
            code = reproduce.check(out=buf)
            out.append(buf.getvalue())
            return code
        finally:
            reproduce.STUDIES = old

    assert check() == 1 and "toy: absent" in out[-1]
    m.toy_study()
    assert check() == 0 and out[-1].strip() == "all 1 caches current"
    # the study would now ask for other parameters
    path.write_text(STUDY.format().replace("n=3", "n=4"))
    importlib.reload(m)
    assert check() == 1 and "toy: parameters differ" in out[-1]
    m.toy_study(recompute=True)
    assert check() == 0
    # a record that no study reads, and a damaged one
    (tmp_path / "data" / "leftover.json").write_text("{}")
    assert check() == 1 and "leftover: no study reads this cache" in out[-1]
    (tmp_path / "data" / "leftover.json").unlink()
    (tmp_path / "data" / "toy.json").write_text("null")
    assert check() == 1 and "toy: damaged" in out[-1]


def test_check_recomputes_nothing(toy, monkeypatch):
    m, _ = toy
    calls = []
    monkeypatch.setattr(m, "helper", lambda n: calls.append(n) or pd.DataFrame({"x": [0]}))
    _report(m)
    assert calls == []


@pytest.mark.cache_check
def test_committed_caches_are_current():
    """Every committed cache matches the current code (fails until data/ is recomputed
    with 'python -m frontal reproduce --recompute' after a change to the code)."""
    r = subprocess.run([sys.executable, "-m", "frontal", "reproduce", "--check"], cwd=ROOT,
                       capture_output=True, text=True, timeout=600,
                       env={**__import__("os").environ, "FRONTAL_DATA": str(C.DATA_DIR)})
    assert r.returncode == 0, r.stdout + r.stderr
    assert r.stdout.strip().startswith("all ") and r.stdout.strip().endswith("caches current")


def test_fingerprints_are_the_same_in_every_process():
    """What --check computes must equal what a recompute in another process recorded."""
    code = ("import json; from frontal.book import reproduce; recs, _ = reproduce.cache_report(); "
            "print(json.dumps({r['key']: r['fingerprint'] for r in recs}, sort_keys=True))")
    outs = []
    for seed in ("1", "2"):
        env = {**__import__("os").environ, "PYTHONHASHSEED": seed, "PYTHONPATH": str(ROOT)}
        r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                           text=True, timeout=300, env=env)
        assert r.returncode == 0, r.stderr
        outs.append(r.stdout)
    assert outs[0] == outs[1] and len(outs[0]) > 100


def _package_imports(path: Path) -> set:
    """Package-relative module paths (``analysis/margins``) that a source file imports."""
    import ast

    pkg = C.PKG_DIR
    here = path.relative_to(pkg).with_suffix("").parts[:-1]
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = list(here[:len(here) - (node.level - 1)])
                mod = base + (node.module.split(".") if node.module else [])
            elif node.module and node.module.startswith("frontal."):
                mod = node.module.split(".")[1:]
            else:
                continue
            name = "/".join(mod)
            for cand in [name] + [f"{name}/{a.name}".strip("/") for a in node.names]:
                if (pkg / f"{cand}.py").exists():
                    out.add(cand)
        elif isinstance(node, ast.Import):
            out.update("/".join(a.name.split(".")[1:]) for a in node.names
                       if a.name.startswith("frontal."))
    return out


def test_the_core_fingerprint_covers_everything_the_core_imports():
    """A module the core imports decides what the core computes: if it were left out of the
    fingerprint, changing it would leave the caches marked current."""
    core = {p.relative_to(C.PKG_DIR).with_suffix("").as_posix() for p in C.core_files()}
    missing = {}
    for m in sorted(core):
        for d in _package_imports(C.PKG_DIR / f"{m}.py"):
            if d not in core:
                missing.setdefault(d, m)
    assert missing == {}, f"imported by the core but not hashed: {missing}"
