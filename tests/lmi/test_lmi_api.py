"""API contract: names other modules code against, and documented parameters."""

import inspect
import re

import pytest

import lmi
from lmi import certificate, norms, plant, stability, synthesis

CONTRACT = {
    plant: ["mixsyn_plant", "partition", "lft_lower", "GeneralizedPlant", "scale_frequency"],
    norms: ["hinf_norm", "hinf_norm_hamiltonian", "h2_norm", "NormResult"],
    synthesis: ["hinf_synthesis", "h2_synthesis", "hinf_feasible", "maximize_parameter",
                "SynthesisResult", "scale_frequency"],
    stability: ["lyapunov_stability", "quadratic_stability", "parameter_dependent_stability"],
    certificate: ["Certificate"],
}


@pytest.mark.parametrize("module, names", CONTRACT.items(), ids=lambda x: getattr(x, "__name__", ""))
def test_contract_names_exist(module, names):
    for name in names:
        assert hasattr(module, name), f"{module.__name__}.{name}"


def _public_functions():
    for name in lmi.__all__:
        obj = getattr(lmi, name)
        if inspect.isfunction(obj):
            yield name, obj


def _numpydoc_sections(doc: str) -> dict[str, list[str]]:
    """Section title -> its lines, for a numpydoc docstring (title line + dashes underline)."""
    lines = doc.splitlines()
    out, current = {}, None
    for i, line in enumerate(lines):
        nxt = lines[i + 1] if i + 1 < len(lines) else ""
        if line.strip() and set(nxt.strip()) == {"-"} and len(nxt.strip()) >= 3:
            current = line.strip()
            out[current] = []
        elif current is not None and not set(line.strip()) == {"-"}:
            out[current].append(line)
    return out


def _documented_parameters(doc: str) -> set[str]:
    """Names on the ``name : type`` lines (``a, b : type`` too) of the Parameters section."""
    names = set()
    for line in _numpydoc_sections(doc).get("Parameters", []):
        m = re.match(r"^(\*{0,2}\w+(?:\s*,\s*\*{0,2}\w+)*)\s*(?::|$)", line)
        if m and not line.startswith(" "):
            names.update(n.strip().lstrip("*") for n in m.group(1).split(","))
    return names


def test_parameter_parser_rejects_mentions_outside_the_section():
    doc = "Summary mentions gamma.\n\nParameters\n----------\nP : plant\n    Uses gamma.\n" \
          "a, b : float\n\nReturns\n-------\nfloat\n"
    assert _documented_parameters(doc) == {"P", "a", "b"}


@pytest.mark.parametrize("name, fn", list(_public_functions()), ids=lambda x: x if isinstance(x, str) else "")
def test_every_parameter_is_documented(name, fn):
    doc = inspect.getdoc(fn) or ""
    sections = _numpydoc_sections(doc)
    assert "Returns" in sections, f"{name}: no Returns section"
    documented = _documented_parameters(doc)
    for p in inspect.signature(fn).parameters:
        assert p in documented, f"{name}: parameter `{p}` not in the Parameters section"


def test_result_fields():
    fields = {f for f in synthesis.SynthesisResult.__dataclass_fields__}
    assert {"controller", "gamma_lmi", "gamma_closed_loop", "status", "certificate",
            "cond_XY"} <= fields
    assert {"h2_lmi", "h2_closed_loop"} <= set(synthesis.H2SynthesisResult.__dataclass_fields__)
    assert {"value", "status", "method", "certificate"} <= set(norms.NormResult.__dataclass_fields__)
    assert {"value", "synthesis", "log"} <= set(synthesis.ParameterSearchResult.__dataclass_fields__)
