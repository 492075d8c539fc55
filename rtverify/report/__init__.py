"""Figures, LaTeX tables and the compiled report of the study.

Public API
----------
save_figure, figure_controller_magnitudes, figure_position_error_angle,
figure_position_error_circle, figure_force_error_circle, figure_force_error_time, figure_rms_against,
figure_stability_boundary
    Matplotlib (Agg) figures of paper Figs. 5-12 and the stability boundary.
latex_table, Column
    A ``booktabs`` + ``siunitx`` table from a DataFrame.
compile_report, latexmk_available, ReportBuild
    Compile ``paper/main.tex`` with latexmk.
write_refutation, load_refutation, latex_ranking_table, latex_section
    The refutation study's CSV tables, LaTeX table and section, and figure; read back.
write_realistic, load_realistic, realistic_section
    The same for the realistic scenario (ranking per sampling period, Pareto front,
    sensitivity of the verdicts).
"""

from rtverify.report._figures import (figure_controller_magnitudes, figure_force_error_circle,
                                      figure_force_error_time, figure_position_error_angle,
                                      figure_position_error_circle,
                                      figure_rms_against, figure_stability_boundary,
                                      save_figure, style_for)
from rtverify.report._latex import Column, latex_escape, latex_table
from rtverify.report._compile import ReportBuild, compile_report, latexmk_available
from rtverify.report._realistic import load_realistic, realistic_section, write_realistic
from rtverify.report._refute import (latex_ranking_table, latex_section, load_refutation,
                                     write_refutation)

__all__ = [
    "save_figure", "style_for", "figure_controller_magnitudes", "figure_position_error_angle",
    "figure_position_error_circle",
    "figure_force_error_circle", "figure_force_error_time", "figure_rms_against",
    "figure_stability_boundary", "latex_table", "Column", "latex_escape",
    "compile_report", "latexmk_available", "ReportBuild",
    "write_realistic", "load_realistic", "realistic_section",
    "write_refutation", "load_refutation", "latex_ranking_table", "latex_section",
]
