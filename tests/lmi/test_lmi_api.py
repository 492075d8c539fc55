"""API contract: names other modules code against, and documented parameters."""

import inspect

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


@pytest.mark.parametrize("name, fn", list(_public_functions()), ids=lambda x: x if isinstance(x, str) else "")
def test_every_parameter_is_documented(name, fn):
    doc = inspect.getdoc(fn) or ""
    assert "Returns" in doc, f"{name}: no Returns section"
    for p in inspect.signature(fn).parameters:
        assert p in doc, f"{name}: parameter `{p}` not documented"


def test_result_fields():
    fields = {f for f in synthesis.SynthesisResult.__dataclass_fields__}
    assert {"controller", "gamma_lmi", "gamma_closed_loop", "status", "certificate",
            "cond_XY"} <= fields
    assert {"h2_lmi", "h2_closed_loop"} <= set(synthesis.H2SynthesisResult.__dataclass_fields__)
    assert {"value", "status", "method", "certificate"} <= set(norms.NormResult.__dataclass_fields__)
    assert {"value", "synthesis", "log"} <= set(synthesis.ParameterSearchResult.__dataclass_fields__)
