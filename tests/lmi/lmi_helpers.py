"""Shared generators and reference computations for the lmi tests."""

from __future__ import annotations

import numpy as np
import control


def random_stable(rng, n, m, p, *, margin=0.1, spread=3.0, d=True):
    """Random stable system with moderately conditioned A (real Schur form + rotation)."""
    lam = -(margin + spread * rng.random(n))
    A = np.diag(lam)
    for i in range(0, n - 1, 2):
        if rng.random() < 0.5:
            w = spread * rng.random()
            A[i, i + 1], A[i + 1, i] = w, -w
    A = A + np.triu(rng.normal(scale=0.5, size=(n, n)), 1)
    Q, _ = np.linalg.qr(rng.normal(size=(n, n)))
    A = Q @ A @ Q.T
    B = rng.normal(size=(n, m))
    C = rng.normal(size=(p, n))
    D = rng.normal(scale=0.5, size=(p, m)) if d else np.zeros((p, m))
    return control.ss(A, B, C, D)


def random_unstable(rng, n, m, p):
    sys = random_stable(rng, n, m, p)
    A = np.array(sys.A)
    ev = np.linalg.eigvals(A)
    # shift so that the least stable eigenvalue lands in (0.05, 1.05): unstable
    A = A + (-ev.real.max() + 0.05 + rng.random()) * np.eye(n)
    return control.ss(A, sys.B, sys.C, sys.D)


def random_generalized_plant(rng, n=3, nw=2, nz=2, ny=1, nu=1, *, d11=True):
    """Random plant satisfying the Riccati assumptions generically (possibly unstable)."""
    A = rng.normal(size=(n, n))
    A = A - (np.max(np.linalg.eigvals(A).real) + rng.uniform(-1.0, 0.5)) * np.eye(n)
    B1 = rng.normal(size=(n, nw))
    B2 = rng.normal(size=(n, nu))
    C1 = rng.normal(size=(nz, n))
    C2 = rng.normal(size=(ny, n))
    D11 = 0.3 * rng.normal(size=(nz, nw)) if d11 else np.zeros((nz, nw))
    D12 = np.vstack([np.zeros((nz - nu, nu)), np.eye(nu)])
    D21 = np.hstack([np.zeros((ny, nw - ny)), np.eye(ny)])
    return control.ss(A, np.hstack([B1, B2]), np.vstack([C1, C2]),
                      np.block([[D11, D12], [D21, np.zeros((ny, nu))]]))


def textbook_plant():
    """python-control's mixed-sensitivity example (Skogestad & Postlethwaite ex. 2.11 shape)."""
    from lmi.plant import mixsyn_plant
    s = control.tf("s")
    G = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    W1 = (s / 2 + 1.5) / (s + 0.015) * 0.5
    return mixsyn_plant(G, W1, 0.1, None)


def textbook_plant_h2():
    from lmi.plant import mixsyn_plant
    s = control.tf("s")
    G = 200 / ((10 * s + 1) * (0.05 * s + 1) ** 2)
    W1 = 0.75 / (s + 0.015)  # strictly proper: finite H2 cost
    return mixsyn_plant(G, W1, 0.1, None)


def freqresp(sys, w):
    """Complex frequency response array (p, m, len(w))."""
    sys = control.ss(sys)
    A, B, C, D = (np.asarray(M, dtype=float) for M in (sys.A, sys.B, sys.C, sys.D))
    n = A.shape[0]
    out = np.empty((C.shape[0], B.shape[1], len(w)), dtype=complex)
    for k, wk in enumerate(w):
        out[:, :, k] = (C @ np.linalg.solve(1j * wk * np.eye(n) - A, B) + D) if n else D
    return out
