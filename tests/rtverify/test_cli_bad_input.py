"""Bad command-line input ends with exit status 2 and one line naming the argument."""

import subprocess
import sys

import pytest


def _run(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "rtverify.cli", *args], capture_output=True,
                          text=True, timeout=300, cwd=cwd)


@pytest.mark.parametrize("args, word", [
    (["simulate", "--controller", "pd", "--omega0", "1e300", "--tau-m", "0.0025"], "--omega0"),
    (["simulate", "--controller", "pd", "--omega0", "1e-300", "--tau-m", "0.0025"], "--omega0"),
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "1e-12"], "--tau-m"),
    (["simulate", "--controller", "pd", "--omega0", "400", "--tau-m", "0.0025", "--t-end",
      "1e9"], "--t-end"),
    (["design", "--controller", "pd", "--omega0", "400", "--delta", "inf"], "--delta"),
    (["certify", "--controller", "hinf", "--omega0", "400", "--delta", "1e6"], "--delta"),
    (["limit", "--controller", "h2", "--tau-m", "0.0025", "--delta", "1e6"], "--delta"),
    (["refute", "--jobs", "0"], "--jobs"),
    (["reproduce", "--out", ""], "--out"),
])
def test_bad_input_exits_2_with_one_line(args, word):
    r = _run(*args)
    assert r.returncode == 2, r.stderr
    assert word in r.stderr and r.stderr.count("\n") == 1 and "Traceback" not in r.stderr


def test_out_that_is_a_file_or_uncreatable(tmp_path):
    f = tmp_path / "file.txt"
    f.write_text("x")
    for out in (str(f), str(f / "sub")):
        r = _run("reproduce", "--out", out)
        assert r.returncode == 2 and "--out" in r.stderr and r.stderr.count("\n") == 1
