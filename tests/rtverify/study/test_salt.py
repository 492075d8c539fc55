"""The cache salt covers every source a row depends on, lmi included."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from rtverify.study._spec import _SALT_ENTRIES, source_files

ROOT = Path(__file__).resolve().parents[3]

# loads only the spec module (not the study package), so that the check stays fast
_KEYS = """
import importlib.util, sys
spec = importlib.util.spec_from_file_location("spec_only", "rtverify/study/_spec.py")
m = importlib.util.module_from_spec(spec)
sys.modules["spec_only"] = m
spec.loader.exec_module(m)
print(m.ScenarioSpec("hinf", 400.0, 1 / 400).key(), m.source_digest(("rtverify.refute._run",)))
"""


def _keys(tree: Path) -> tuple[str, str]:
    env = dict(os.environ, PYTHONPATH=str(tree))
    out = subprocess.run([sys.executable, "-c", _KEYS], cwd=tree, env=env, check=True,
                         capture_output=True, text=True, timeout=300).stdout.split()
    return out[0], out[1]


def test_salt_sources_follow_function_level_imports():
    rel = {f.relative_to(ROOT).as_posix() for f in source_files(_SALT_ENTRIES)}
    # the design layer is imported inside a function of the evaluation module, and the
    # design imports lmi (Riccati test, bisection); both must be in the salt
    assert {"rtverify/design/_riccati.py", "lmi/riccati.py", "lmi/bisection.py",
            "rtverify/controller.py", "rtverify/simulate/_simulate.py"} <= rel
    # presentation code is not imported by a row computation
    assert not any(r.startswith(("rtverify/report/", "rtverify/pipeline/", "rtverify/cli"))
                   for r in rel)


def test_changing_an_lmi_source_invalidates_rows(tmp_path):
    for name in ("rtverify", "lmi"):
        shutil.copytree(ROOT / name, tmp_path / name, ignore=shutil.ignore_patterns("__pycache__"))
    before = _keys(tmp_path)
    assert _keys(tmp_path) == before                           # deterministic
    latex = tmp_path / "rtverify" / "report" / "_latex.py"
    latex.write_text(latex.read_text() + "\n# presentation only\n")
    assert _keys(tmp_path) == before                           # not a row dependency
    ric = tmp_path / "lmi" / "riccati.py"
    ric.write_text(ric.read_text() + "\n# a change in lmi\n")
    after = _keys(tmp_path)
    assert after[0] != before[0]                               # study rows: new key, a miss
    assert after[1] != before[1]                               # refutation rows too
    # the refutation salt also covers the certificates
    cert = tmp_path / "rtverify" / "certify" / "_margin.py"
    cert.write_text(cert.read_text() + "\n# a change in certify\n")
    assert _keys(tmp_path)[1] != after[1]


def test_salt_is_thread_safe():
    """reproduce computes salts in threads; ast.parse must not run concurrently (CPython 3.11)."""
    from concurrent.futures import ThreadPoolExecutor

    from rtverify.study import _spec

    _spec._source_files.cache_clear()
    entries = [("rtverify.refute._run",), ("rtverify.certify", "rtverify.study._study"),
               _SALT_ENTRIES] * 4
    with ThreadPoolExecutor(max_workers=6) as ex:
        out = list(ex.map(_spec.source_digest, entries))
    assert out == [_spec.source_digest(e) for e in entries]
