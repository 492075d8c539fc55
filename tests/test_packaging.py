"""Installs that are not the source checkout: a wheel of rtverify finds its shipped study
configurations and report template (package data), and ``lmi`` builds and installs alone."""

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

try:
    import tomllib
except ImportError:  # Python 3.10
    import tomli as tomllib

ROOT = Path(__file__).resolve().parents[1]


def _wheel(src: Path, out: Path) -> Path:
    """Build a wheel of ``src`` offline (the build backend of this environment)."""
    proc = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps",
                           "--no-build-isolation", "-q", str(src), "-w", str(out)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]
    (whl,) = out.glob("*.whl")
    return whl


def _install(whl: Path, target: Path) -> None:
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "--no-deps", "-q",
                           "--target", str(target), str(whl)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-2000:] + proc.stderr[-2000:]


def test_package_list_covers_the_source_tree():
    """pyproject lists its packages (for the package-dir mapping of the shipped data): the
    list must hold every package of the source tree."""
    from setuptools import find_packages
    conf = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = set(find_packages(str(ROOT), include=["rtverify*", "lmi*"]))
    listed = set(conf["packages"])
    assert found <= listed, sorted(found - listed)
    assert listed - found == set(conf["package-dir"])


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """rtverify's wheel, built from a copy of the checkout, installed into a bare folder."""
    tmp = tmp_path_factory.mktemp("wheel")
    src = tmp / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", "__pycache__", "*.egg-info", "build", "out", "results", ".ci", "tests"))
    site = tmp / "site"
    _install(_wheel(src, tmp / "dist"), site)
    return site


def _run_installed(site: Path, code: str, cwd: Path):
    env = dict(os.environ, PYTHONPATH=str(site), PYTHONIOENCODING="utf-8")
    return subprocess.run([sys.executable, "-c", textwrap.dedent(code)], cwd=cwd, env=env,
                          capture_output=True, text=True, timeout=600)


def test_wheel_install_finds_configs_and_report_template(installed, tmp_path):
    """Run from outside any checkout: the paper config loads and the report template is
    there (no FileNotFoundError for 'paper')."""
    r = _run_installed(installed, f"""
        import rtverify
        from pathlib import Path
        assert Path(rtverify.__file__).resolve().is_relative_to(Path({str(installed)!r}).resolve()), rtverify.__file__
        from rtverify.study import CONFIG_DIR, load_config
        from rtverify.report._compile import PAPER_DIR
        cfg = load_config("paper")
        print(len(cfg.all_specs()), (PAPER_DIR / "main.tex").is_file(), CONFIG_DIR.name,
              (PAPER_DIR / "refute" / "refute_summary.json").is_file())
        """, tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    n, has_tex, cfg_dir, has_refute = r.stdout.split()
    assert int(n) > 0 and has_tex == has_refute == "True" and cfg_dir == "configs"


def test_lmi_wheel_alone_installs_and_its_tests_pass(tmp_path):
    """An lmi-only wheel (its own minimal project) installs, and tests/lmi pass against the
    installed copy with every rtverify import blocked."""
    src = tmp_path / "src"
    shutil.copytree(ROOT / "lmi", src / "lmi", ignore=shutil.ignore_patterns("__pycache__"))
    (src / "pyproject.toml").write_text(textwrap.dedent("""
        [build-system]
        requires = ["setuptools>=61", "wheel"]
        build-backend = "setuptools.build_meta"
        [project]
        name = "lmi"
        version = "0.1.0"
        dependencies = ["numpy", "scipy", "cvxpy", "clarabel", "sympy", "mpmath"]
        [tool.setuptools]
        packages = ["lmi"]
        """))
    site = tmp_path / "site"
    _install(_wheel(src, tmp_path / "dist"), site)
    run = tmp_path / "run"
    shutil.copytree(ROOT / "tests" / "lmi", run / "tests" / "lmi",
                    ignore=shutil.ignore_patterns("__pycache__"))
    (run / "tests" / "conftest.py").write_text(textwrap.dedent('''
        import sys

        from hypothesis import settings

        settings.register_profile("rtverify", derandomize=True, deadline=None)
        settings.load_profile("rtverify")


        class _BlockRtverify:
            def find_spec(self, name, path=None, target=None):
                if name == "rtverify" or name.startswith("rtverify."):
                    raise ImportError("rtverify is blocked: lmi must not need it")
                return None


        sys.meta_path.insert(0, _BlockRtverify())
        '''))
    env = dict(os.environ, PYTHONPATH=str(site))
    proc = subprocess.run([sys.executable, "-c",
                           "import lmi, sys; print(lmi.__file__)"], cwd=run, env=env,
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and Path(proc.stdout.strip()).resolve().is_relative_to(
        site.resolve()), proc.stdout + proc.stderr
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                           "--import-mode=importlib", "-x", "tests/lmi"],
                          cwd=run, env=env, capture_output=True, text=True, timeout=1800)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert " passed" in proc.stdout


def test_python_dash_m_runs_the_same_command_line(tmp_path):
    """``python -m rtverify`` is the ``rtverify`` script: same JSON for one design, and the
    same exit code 2 with a one-line error naming the option for a bad value."""
    import json

    from rtverify.cli import main

    env = dict(os.environ, PYTHONPATH=str(ROOT))
    args = ["design", "--controller", "pd", "--omega0", "400", "--json"]
    proc = subprocess.run([sys.executable, "-m", "rtverify", *args], capture_output=True,
                          text=True, timeout=300, env=env, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr[-2000:]
    import contextlib
    import io
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(args) == 0
    by_module, in_process = json.loads(proc.stdout), json.loads(buf.getvalue())
    for result in (by_module, in_process):
        result.pop("wall_s")            # timing, and whether the design store was warm
        result.pop("from_design_store")
    assert by_module == in_process
    bad = subprocess.run([sys.executable, "-m", "rtverify", "design", "--controller", "pd",
                          "--omega0", "-1"], capture_output=True, text=True, timeout=300,
                         env=env, cwd=tmp_path)
    assert bad.returncode == 2
    assert len(bad.stderr.strip().splitlines()) == 1 and "--omega0" in bad.stderr
