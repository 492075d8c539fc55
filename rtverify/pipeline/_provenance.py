"""Where a result came from: the command, the code's git commit, package versions, the date."""

from __future__ import annotations

import datetime as _dt
import platform
import shlex
import subprocess
from importlib import metadata
from pathlib import Path

__all__ = ["provenance", "command_line", "PACKAGES"]

#: Packages whose versions are recorded (those that compute or render results).
PACKAGES = ("rtverify", "numpy", "scipy", "pandas", "numba", "cvxpy", "clarabel", "mpmath",
            "sympy", "matplotlib", "dask")

_ROOT = Path(__file__).resolve().parents[2]


def _git(*args: str) -> str | None:
    try:
        proc = subprocess.run(["git", "-C", str(_ROOT), *args], capture_output=True, text=True,
                              timeout=10, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return None
    return proc.stdout.strip() if proc.returncode == 0 else None


def command_line(name: str, options: dict) -> str:
    """The ``rtverify`` command equivalent to a call, e.g. ``rtverify reproduce --out out``.

    Parameters
    ----------
    name : str
        Sub-command.
    options : dict
        Option name (without ``--``) → value; ``None`` and ``False`` are left out, ``True``
        gives a bare flag.
    """
    parts = ["rtverify", name]
    for k, v in options.items():
        if v is None or v is False:
            continue
        parts.append(f"--{k}")
        if v is not True:
            parts.append(str(v))
    return shlex.join(parts)


def provenance(command: str) -> dict:
    """Provenance record of a run.

    Parameters
    ----------
    command : str
        The command that produced the result.

    Returns
    -------
    dict
        ``command``; ``commit`` (git commit of the code, ``None`` outside a git checkout);
        ``dirty`` (tracked files differ from that commit; ``None`` if unknown);
        ``date_utc`` (ISO 8601, seconds); ``python``; ``packages`` (name → version of the
        installed ones among :data:`PACKAGES`).
    """
    commit = _git("rev-parse", "HEAD") if (_ROOT / ".git").exists() else None
    dirty = None
    if commit is not None:
        status = _git("status", "--porcelain", "--untracked-files=no")
        dirty = None if status is None else bool(status)
    packages = {}
    for name in PACKAGES:
        try:
            packages[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            continue
    now = _dt.datetime.now(_dt.timezone.utc).replace(microsecond=0)
    return {"command": command, "commit": commit, "dirty": dirty,
            "date_utc": now.isoformat().replace("+00:00", "Z"),
            "python": platform.python_version(), "packages": packages}
