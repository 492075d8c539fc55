"""Compiling the generated report with latexmk."""

from __future__ import annotations

import os
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from rtverify._io import shipped_dir

__all__ = ["ReportBuild", "compile_report", "latexmk_available", "PAPER_DIR"]

#: The repository's ``paper/`` directory (main.tex), or its copy installed as package data.
PAPER_DIR = shipped_dir("paper")


@dataclass(frozen=True)
class ReportBuild:
    """Outcome of a report compilation.

    Attributes
    ----------
    status : {"compiled", "skipped", "failed"}
    pdf : Path or None
    message : str
        One line for humans (why skipped / the first LaTeX error).
    log_tail : str
        Last lines of latexmk's output (on failure).
    """

    status: str
    pdf: Path | None
    message: str
    log_tail: str = ""

    @property
    def ok(self) -> bool:
        return self.status == "compiled"


def latexmk_available() -> bool:
    """Whether ``latexmk`` and ``pdflatex`` are on PATH."""
    return shutil.which("latexmk") is not None and shutil.which("pdflatex") is not None


def compile_report(tex_dir: str | os.PathLike, main: str = "main.tex", *,
                   timeout_s: float = 300.0) -> ReportBuild:
    """Compile ``tex_dir/main`` to PDF with ``latexmk -pdf`` (non-interactive, halt on error).

    Parameters
    ----------
    tex_dir : path-like
        Directory holding ``main`` and the ``generated/`` tables and figures it inputs.
    main : str
    timeout_s : float

    Returns
    -------
    ReportBuild
        ``skipped`` (with the reason) when latexmk / pdflatex are not installed.
    """
    tex_dir = Path(tex_dir)
    if not latexmk_available():
        return ReportBuild("skipped", None,
                           "latexmk/pdflatex not found on PATH: install the TeX packages "
                           "(Debian: latexmk texlive-latex-base texlive-latex-recommended "
                           "texlive-latex-extra texlive-science lmodern) to compile the report")
    cmd = ["latexmk", "-pdf", "-interaction=nonstopmode", "-halt-on-error", "-file-line-error",
           main]
    env = dict(os.environ, SOURCE_DATE_EPOCH=os.environ.get("SOURCE_DATE_EPOCH", "0"))
    try:
        proc = subprocess.run(cmd, cwd=tex_dir, capture_output=True, text=True, errors="replace",
                              timeout=timeout_s, env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired as exc:
        return ReportBuild("failed", None, f"latexmk timed out after {timeout_s:g} s",
                           str(exc.stdout or "")[-3000:])
    out = (proc.stdout or "") + (proc.stderr or "")
    pdf = tex_dir / Path(main).with_suffix(".pdf")
    if proc.returncode != 0 or not pdf.is_file():
        err = next((ln for ln in out.splitlines() if ln.startswith("./") and ": " in ln
                    or ln.startswith("! ")), "see log")
        return ReportBuild("failed", None, f"latexmk failed (exit {proc.returncode}): {err}",
                           out[-4000:])
    return ReportBuild("compiled", pdf, f"compiled {pdf.name}")
