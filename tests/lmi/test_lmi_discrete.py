"""lmi.discrete: ball enclosures of the exact ZOH discretisation and Schur certificates.

Checked against closed forms (scalar system, double integrator), 50-digit mpmath
exponentials and eigenvalues (a random family: zero false certificates, zero false
witnesses), and parameter boxes whose members are checked at sample points."""

import math

import mpmath
import numpy as np
import pytest

flint = pytest.importorskip("flint")

from lmi.discrete import (ball_cholesky_positive, ball_matrix, interval_ball,  # noqa: E402
                          schur_certificate, schur_certificate_taylor, unstable_eigenvalue,
                          working_precision, zoh_enclosure, zoh_enclosure_with_derivatives)


def _contains(ball, value):
    """The ball contains the 50-digit value (parsed at 256 bits, far below the ball radius)."""
    with working_precision(256):
        return ball.contains(flint.arb(mpmath.nstr(value, 50)))


def _mp_zoh(A, B, T, dps=50):
    """Φ, Γ at dps digits from the augmented exponential (mpmath)."""
    with mpmath.workdps(dps):
        n, m = len(A), len(B[0])
        aug = mpmath.zeros(n + m, n + m)
        for i in range(n):
            for j in range(n):
                aug[i, j] = mpmath.mpf(A[i][j]) * mpmath.mpf(T)
            for j in range(m):
                aug[i, n + j] = mpmath.mpf(B[i][j]) * mpmath.mpf(T)
        E = mpmath.expm(aug)
        return E[:n, :n], E[:n, n:]


def test_scalar_closed_form():
    a, b, T = -3.0, 2.0, 0.05
    with working_precision(128):
        Phi, Gam = zoh_enclosure([[a]], [[b]], T)
        with mpmath.workdps(50):
            phi = mpmath.exp(mpmath.mpf(a) * T)
            gam = mpmath.mpf(b) * (phi - 1) / a
            assert _contains(Phi[0, 0], phi)
            assert _contains(Gam[0, 0], gam)
        assert float(Phi[0, 0].rad()) < 1e-30


def test_double_integrator_closed_form():
    T = 0.125
    with working_precision(128):
        Phi, Gam = zoh_enclosure([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], T)
        for (i, j), v in {(0, 0): 1, (0, 1): T, (1, 0): 0, (1, 1): 1}.items():
            assert Phi[i, j].contains(flint.arb(v))
        assert Gam[0, 0].contains(flint.arb(T * T / 2)) and Gam[1, 0].contains(flint.arb(T))


def test_ball_exponential_encloses_every_member():
    # a in [-2.2, -1.8]: the enclosure contains e^{aT} and its ZOH Γ at points of the interval
    T = 0.1
    with working_precision(128):
        A = ball_matrix([[interval_ball(-2.2, -1.8)]])
        Phi, Gam = zoh_enclosure(A, [[1.0]], T)
        for a in np.linspace(-2.2, -1.8, 9):
            with mpmath.workdps(50):
                phi = mpmath.exp(mpmath.mpf(a) * T)
                assert _contains(Phi[0, 0], phi)
                assert _contains(Gam[0, 0], (phi - 1) / mpmath.mpf(a))


def test_derivative_enclosure_scalar():
    # d/da e^{aT} = T e^{aT}, d/da Γ = d/da (e^{aT} - 1)/a, over a in [-1.1, -0.9]
    T = 0.2
    with working_precision(128):
        A = ball_matrix([[interval_ball(-1.1, -0.9)]])
        _, _, dPhi, dGam = zoh_enclosure_with_derivatives(A, [[1.0]], T, [[[1.0]]], [[[0.0]]])
        for a in np.linspace(-1.1, -0.9, 5):
            with mpmath.workdps(50):
                a_ = mpmath.mpf(a)
                assert _contains(dPhi[0][0, 0], T * mpmath.exp(a_ * T))
                g = mpmath.diff(lambda x: (mpmath.exp(x * T) - 1) / x, a_)
                assert _contains(dGam[0][0, 0], g)


def test_ball_cholesky():
    with working_precision(128):
        assert ball_cholesky_positive(ball_matrix([[2.0, 1.0], [1.0, 2.0]]))[0]
        assert not ball_cholesky_positive(ball_matrix([[1.0, 2.0], [2.0, 1.0]]))[0]
        # a ball containing a singular member is not positive
        assert not ball_cholesky_positive(ball_matrix([[interval_ball(0.9, 4.1), 2.0],
                                                       [2.0, 1.0]]))[0]


def _mp_spectral_radius(M, dps=50):
    with mpmath.workdps(dps):
        ev = mpmath.eig(mpmath.matrix(M))[0]
        return max(abs(x) for x in ev)


def test_random_family_no_false_certificates():
    # discretised random continuous systems around the stability boundary; truth: 50-digit
    # exponentials and eigenvalues
    rng = np.random.default_rng(7)
    T = 0.1
    n_cert = n_unst = n_stable = n_unstable = 0
    for _ in range(40):
        n = int(rng.integers(2, 5))
        A = rng.normal(size=(n, n))
        A -= (np.max(np.linalg.eigvals(A).real) + rng.uniform(-0.5, 0.5)) * np.eye(n)
        with working_precision(128):
            Phi, _ = zoh_enclosure(A, np.zeros((n, 1)), T)
            cert = schur_certificate(Phi)
            wit = unstable_eigenvalue(Phi)
        Phi_mp, _ = _mp_zoh(A.tolist(), [[0.0]] * n, T)
        rho = _mp_spectral_radius(Phi_mp)
        truth_stable = rho < 1
        n_stable += truth_stable
        n_unstable += not truth_stable
        if cert.certified:
            assert truth_stable, "false certificate"
            n_cert += 1
        if wit is not None:
            assert not truth_stable and wit["modulus_lower"] <= rho, "false witness"
            n_unst += 1
    assert n_stable > 5 and n_unstable > 5
    assert n_cert >= 0.8 * n_stable and n_unst >= 0.8 * n_unstable


def _param_family(p, T=0.05):
    """x' = (A0 + p A1) x, loop closed by u = -k x_0, discretised."""
    A0 = np.array([[0.0, 1.0], [-4.0, -0.4]])
    A1 = np.array([[0.0, 0.0], [0.0, 1.0]])
    return A0 + p * A1


def _taylor_data(p_lo, p_hi, T=0.05):
    with working_precision(128):
        pb = interval_ball(p_lo, p_hi)
        pc = 0.5 * (p_lo + p_hi)
        A_box = ball_matrix([[0.0, 1.0], [-4.0, flint.arb(-0.4) + pb]])
        A_c = ball_matrix([[0.0, 1.0], [-4.0, -0.4 + pc]])
        Phi0, _ = zoh_enclosure(A_c, [[0.0], [0.0]], T)
        _, _, dPhi, _ = zoh_enclosure_with_derivatives(A_box, [[0.0], [0.0]], T,
                                                       [[[0, 0], [0, 1]]], [[[0], [0]]])
        w = max(pc - p_lo, p_hi - pc) * (1 + 2.0**-40)
        return Phi0, dPhi, w


@pytest.mark.parametrize("box, stable", [((-0.3, 0.3), True), ((0.0, 0.38), True),
                                         ((0.2, 0.6), False), ((0.45, 0.7), False)])
def test_taylor_certificate_on_parameter_boxes(box, stable):
    # damping 0.4 - p: Schur stable iff p < 0.4 (continuous eigenvalues cross at p = 0.4)
    Phi0, dPhi, w = _taylor_data(*box)
    with working_precision(128):
        cert = schur_certificate_taylor(Phi0, dPhi, [w])
    assert cert.certified == stable
    if cert.certified:
        for p in np.linspace(*box, 7):
            Phi_mp, _ = _mp_zoh(_param_family(p).tolist(), [[0.0], [0.0]], 0.05)
            assert _mp_spectral_radius(Phi_mp) < 1


def test_bad_inputs():
    with pytest.raises(ValueError, match="lo <= hi"):
        interval_ball(2.0, 1.0)
    with pytest.raises(ValueError, match="`T`"):
        zoh_enclosure([[1.0]], [[1.0]], 0.0)
    with pytest.raises(ValueError, match="`bits`"):
        with working_precision(10):
            pass
    with pytest.raises(ValueError, match="same length"):
        schur_certificate_taylor(ball_matrix([[0.5]]), [], [0.1])
    assert math.isfinite(unstable_eigenvalue(np.array([[2.0]]))["modulus_lower"])
