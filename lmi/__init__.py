"""lmi: H-infinity / H2 synthesis, norms and robust stability as verified LMIs (cvxpy + Clarabel)."""
