"""The package architecture: one-way layers (import-linter) and an ``lmi`` free of ``rtverify``."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

pytest.importorskip("importlinter")


def _lint_imports(cwd: Path, env_path: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(env_path))
    return subprocess.run([sys.executable, "-c",
                           "import sys; from importlinter.cli import lint_imports_command; "
                           "sys.exit(lint_imports_command())"],
                          cwd=cwd, env=env, capture_output=True, text=True, timeout=300)


def test_layer_contracts_hold():
    """The contracts of pyproject.toml (layers, lmi independent), function-level imports included."""
    proc = _lint_imports(ROOT, ROOT)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "2 kept, 0 broken" in proc.stdout


def test_layer_contract_fails_on_a_wrong_way_import(tmp_path):
    """A copy of the package with one function-level wrong-way import breaks the contract."""
    for name in ("rtverify", "lmi"):
        shutil.copytree(ROOT / name, tmp_path / name,
                        ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "rtverify" / "model" / "_params.py"
    target.write_text(target.read_text() + textwrap.dedent('''

        def _wrong_way():
            from rtverify.study import ScenarioSpec  # the model layer must not see the study
            return ScenarioSpec
        '''))
    lmi_target = tmp_path / "lmi" / "exact.py"
    lmi_target.write_text(lmi_target.read_text() + "\n\ndef _uses_app():\n"
                          "    import rtverify.model  # noqa: F401\n")
    proc = _lint_imports(tmp_path, tmp_path)
    assert proc.returncode != 0
    out = proc.stdout
    assert "rtverify.model is not allowed to import rtverify.study" in out, out
    assert "rtverify.model._params -> rtverify.study" in out, out
    assert "lmi.exact -> rtverify.model" in out, out
    assert "0 kept, 2 broken" in out, out


# `lmi` installed alone passes its tests with rtverify blocked: tests/test_packaging.py.
