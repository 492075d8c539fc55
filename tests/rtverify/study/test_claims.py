"""Claims check on synthetic tables: verdicts follow the evidence (and can go both ways)."""

import math

import pandas as pd

from rtverify.study._claims import check_claims


def rows(sweep, variant, kind, pts, **extra):
    out = []
    for w, tau, status, p, f in pts:
        out.append(dict(sweep=sweep, variant=variant, label=variant, controller=kind,
                        omega0_rad_s=w, tau_m_s=tau, theta2_kg_m=10.0, status=status,
                        contact_lost=False,
                        rms_position_m=p if status == "stable" else math.nan,
                        rms_force_N=f if status == "stable" else math.nan, **extra))
    return out


def omega_sweep(limit_pd=800, h2_factor=3.0):
    r = []
    for v, kind, fac in (("pd", "pd", 1.0), ("hinf", "hinf", 1.1), ("h2", "h2", h2_factor)):
        pts = []
        for w in (200.0, 400.0, 800.0, 850.0):
            lim = limit_pd if kind == "pd" else 800
            st = "stable" if w <= lim else "diverged"
            pts.append((w, 1 / 400, st, 5e-6 * fac * 400 / w, 3.0 * fac * 400 / w))
        r += rows("omega0", v, kind, pts)
    return r


def tau_sweep(monotone=True):
    r = []
    for v, kind in (("pd", "pd"), ("hinf", "hinf"), ("h2", "h2")):
        ys = [1.0, 2.0, 3.0] if monotone else [1.0, 3.0, 2.0]
        r += rows("tau", v, kind, [(400.0, t, "stable", 1e-6 * y, y)
                                   for t, y in zip((1 / 800, 1 / 400, 1 / 200), ys)])
    return r


DESIGNS = pd.DataFrame([dict(controller="pd", label="PD", order=1, dimension=2),
                        dict(controller="hinf", label="H-inf", order=3, dimension=6),
                        dict(controller="h2", label="H2", order=4, dimension=8)])


def certified(pd_limit=846.0):
    return pd.DataFrame([dict(variant=v, omega0_limit_analytic_rad_s=a) for v, a in
                         (("pd", pd_limit), ("hinf", 864.0), ("h2", 810.0))])


def verdicts(results, designs=DESIGNS, cert=None):
    c = check_claims(pd.DataFrame(results), designs, certified() if cert is None else cert)
    return dict(zip(c["claim_id"], c["verdict"]))


def test_all_reproduced():
    v = verdicts(omega_sweep() + tau_sweep())
    assert v["magnitudes"] == "reproduced"
    assert v["ranking"] == "reproduced"
    assert v["limit800"].startswith("reproduced (certified limits)")
    assert v["monotone_tau"] == "reproduced"
    assert v["dimensions"] == "reproduced"


def test_contradictions_are_detected():
    v = verdicts(omega_sweep(limit_pd=850, h2_factor=1.0) + tau_sweep(monotone=False),
                 DESIGNS.assign(dimension=[2, 6, 10]), certified(pd_limit=950.0))
    assert v["ranking"].startswith("partly")           # H2 no longer worst
    assert v["limit800"].startswith("partly")          # PD certified up to 950
    assert "simulation still works above 800 rad/s for pd" in v["limit800"]
    assert v["monotone_tau"] == "contradicted"
    assert v["dimensions"] == "contradicted for h2"


def test_missing_controllers_not_checked():
    r = [x for x in omega_sweep() + tau_sweep() if x["controller"] == "pd"]
    v = verdicts(r, DESIGNS.iloc[:1])
    assert v["ranking"] == "not checked"
    assert v["monotone_tau"].startswith("not checked")
    assert v["dimensions"].startswith("not checked")


def _sensitivity(k_loop_pct, rms_pct):
    """Synthetic ε/W2 results: every non-default row changes |K| near ω0 by ``k_loop_pct``
    and the RMS force error by ``rms_pct``."""
    bands = [[1e-5, 1e-2], [1e-2, 1e-1], [1e-1, 1e1], [1e1, 1e2], [1e2, 1e5]]
    rows = []
    for param in ("eps_rel", "w2_rel"):
        for v in (1e-5, 1e-4, 1e-3, 1e-2):
            default = v == 1e-4
            change = 0.0 if default else (10.0 if v == 1e-2 else 1.0)
            rows.append({"kind": "hinf", "varied": param, "value_rel": v, "is_default": default,
                         "design_ok": True, "rho_change_pct": 0.0,
                         "bands": [{"band_rel": b, "magnitude_pct": change * (
                             k_loop_pct if b[0] == 1e-1 else 500.0), "phase_deg": 1.0}
                             for b in bands],
                         "theta2_5": {"status": "stable", "rms_force_change_pct": change * rms_pct},
                         "theta2_10": {"status": "stable",
                                       "rms_force_change_pct": -change * rms_pct}})
    return {"defaults": {"eps_rel": 1e-4, "w2_rel": 1e-4}, "bands_rel": bands,
            "theta2s_kg_m": [5.0, 10.0], "rows": rows}


def test_eps_w2_claim_follows_the_evidence():
    res = pd.DataFrame(omega_sweep() + tau_sweep())
    c = check_claims(res, DESIGNS, certified(), _sensitivity(0.3, 0.4))
    row = c.set_index("claim_id").loc["eps_w2"]
    assert row["verdict"] == "reproduced"          # only the 10⁻² rows (not ×10) change a lot
    assert "±0.3 %" in row["evidence"] and "±0.4 %" in row["evidence"]
    c = check_claims(res, DESIGNS, certified(), _sensitivity(0.3, 1.3))
    assert c.set_index("claim_id").loc["eps_w2", "verdict"] == "partly: perceptible for ε, W2"
    c = check_claims(res, DESIGNS, certified())
    assert c.set_index("claim_id").loc["eps_w2", "verdict"] == "not checked"


def test_ranking_leaves_out_contact_lost_runs():
    """H2 "stable" only where it loses contact (huge bounded errors): those runs are no
    evidence of H2 being stable, so the ranking is decided on the other ω0 values only."""
    r = omega_sweep(h2_factor=0.5)                 # H2 best wherever it keeps contact ...
    for x in r:
        if x["controller"] == "h2" and x["omega0_rad_s"] >= 800.0:
            # ... and bounded but bouncing (contact lost) at the high ω0
            x.update(status="contact_lost", contact_lost=True, rms_force_N=400.0,
                     rms_position_m=1e-3)
    c = check_claims(pd.DataFrame(r + tau_sweep()), DESIGNS, certified())
    row = c.set_index("claim_id").loc["ranking"]
    assert "Over the 2 ω0 values" in row["evidence"]     # 200 and 400 only
    assert row["verdict"].startswith("partly")          # H2 is not worst where it works
    # counted as stable, the same runs would add ω0 = 800 (850: PD and H∞ diverged)
    for x in r:
        if x["status"] == "contact_lost":
            x.update(status="stable", contact_lost=False)
    again = check_claims(pd.DataFrame(r + tau_sweep()), DESIGNS, certified())
    assert "Over the 3 ω0 values" in again.set_index("claim_id").loc["ranking", "evidence"]
