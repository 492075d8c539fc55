"""Generalized plants: mixed sensitivity (incl. improper W3), partition, lower LFT."""

import control
import numpy as np
import pytest

from lmi.plant import GeneralizedPlant, lft_lower, mixsyn_plant, partition, scale_frequency

from .lmi_helpers import freqresp

W = np.logspace(-2, 3, 25)


def _siso(sys, w):
    return freqresp(sys, w)[0, 0]


def _parts():
    s = control.tf("s")
    G = 1 / ((s + 1) * (0.1 * s + 1))
    W1 = (0.5 * s + 2) / (s + 0.02)
    W2 = control.tf([0.1], [1])
    W3 = (s + 1) / (0.01 * s + 1) * 0.2
    return s, G, W1, W2, W3


@pytest.mark.filterwarnings("ignore::FutureWarning")
def test_matches_augw_for_proper_weights():
    s, G, W1, W2, W3 = _parts()
    gp = mixsyn_plant(G, W1, W2, W3)
    ref = control.augw(G, W1, W2, W3)
    np.testing.assert_allclose(freqresp(gp.P, W), freqresp(ref, W), rtol=1e-9, atol=1e-12)
    assert gp.nmeas == 1 and gp.ncon == 1
    assert gp.known_states == (2,)  # the single state of W1 (driven by e = y)


def test_improper_w3_realised_on_g_states():
    s = control.tf("s")
    G = 1 / (s**2 + 0.3 * s + 2)
    W3 = (s / 5 + 1) ** 2 / 0.7          # improper, degree 2 = relative degree of G
    W1 = (s + 3) / (s + 0.01)
    gp = mixsyn_plant(G, W1, 0.01, W3)
    assert gp.P.nstates == 2 + 1          # no states for the polynomial W3
    z3u = control.ss(gp.P.A, gp.P.B[:, 1:], gp.P.C[2:3], gp.P.D[2:3, 1:])
    w = np.logspace(-2, 2, 15)
    expected = np.array([np.polyval([1 / 25, 2 / 5, 1], 1j * x) / 0.7 / ((1j * x) ** 2 + 0.3j * x
                                                                         + 2) for x in w])
    np.testing.assert_allclose(_siso(z3u, w), expected, rtol=1e-10)


def test_w3_with_denominator_remainder():
    s = control.tf("s")
    G = 1 / (s * (s + 1) + 1)
    W3 = (s + 2) ** 2 / (s + 10)          # improper by one, with a strictly proper remainder
    gp = mixsyn_plant(G, 1.0, 0.1, W3)
    z3u = control.ss(gp.P.A, gp.P.B[:, 1:], gp.P.C[2:3], gp.P.D[2:3, 1:])
    w = np.logspace(-1, 2, 11)
    np.testing.assert_allclose(_siso(z3u, w), _siso(W3 * G, w), rtol=1e-9)


def test_closed_loop_is_mixed_sensitivity_stack():
    s, G, W1, W2, W3 = _parts()
    gp = mixsyn_plant(G, W1, W2, W3)
    K = control.tf([5.0, 2.0], [1.0, 0.0]) * control.tf([1], [0.01, 1])
    cl = lft_lower(gp.P, control.ss(K), 1, 1)
    S = 1 / (1 + G * K)
    T = G * K * S
    want = np.stack([_siso(W1 * S, W), _siso(W2 * K * S, W), _siso(W3 * T, W)])
    np.testing.assert_allclose(freqresp(cl, W)[:, 0, :], want, rtol=1e-8)


def test_lft_with_d22_matches_python_control():
    rng = np.random.default_rng(3)
    n, nw, nz = 3, 2, 2
    A = rng.normal(size=(n, n)) - 3 * np.eye(n)
    B = rng.normal(size=(n, nw + 1))
    C = rng.normal(size=(nz + 1, n))
    D = rng.normal(size=(nz + 1, nw + 1)) * 0.3
    P = control.ss(A, B, C, D)
    K = control.ss([[-2.0]], [[1.0]], [[0.5]], [[0.2]])
    ours = lft_lower(P, K, 1, 1)
    ref = P.lft(K, 1, 1)
    np.testing.assert_allclose(freqresp(ours, W), freqresp(ref, W), rtol=1e-9, atol=1e-12)


def test_partition_blocks():
    s, G, W1, W2, W3 = _parts()
    gp = mixsyn_plant(G, W1, W2, W3)
    blk = partition(gp.P, 1, 1)
    assert blk.D21.shape == (1, 1) and blk.D21[0, 0] == 1.0
    assert blk.B1.shape == (gp.P.nstates, 1) and blk.C1.shape == (3, gp.P.nstates)
    assert gp.blocks().D12.shape == (3, 1)


def test_scale_frequency_is_exact_scaling():
    s, G, *_ = _parts()
    Gs = scale_frequency(G, 8.0)
    w = np.logspace(-2, 1, 9)
    np.testing.assert_allclose(_siso(Gs, w), _siso(G, 8.0 * w), rtol=1e-12)


@pytest.mark.parametrize("kwargs, exc, match", [
    (dict(W3=control.tf([1, 0, 0, 0], [1])), ValueError, "W3"),
    (dict(G=control.tf([1, 0, 0], [1, 1])), ValueError, "G"),
    (dict(W1="x"), TypeError, "W1"),
    (dict(W2=control.tf([[[1]], [[1]]], [[[1, 1]], [[1, 2]]])), ValueError, "W2"),
])
def test_bad_inputs(kwargs, exc, match):
    s = control.tf("s")
    args = dict(G=1 / (s**2 + s + 1), W1=1.0, W2=0.1, W3=None)
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        mixsyn_plant(args["G"], args["W1"], args["W2"], args["W3"])


def test_partition_checks_sizes():
    P = control.ss(-1.0, [[1.0, 1.0]], [[1.0], [1.0]], [[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ValueError, match="nmeas"):
        partition(P, 2, 1)
    with pytest.raises(TypeError, match="ncon"):
        partition(P, 1, 1.0)
    with pytest.raises(ValueError, match="known_states"):
        GeneralizedPlant(P, 1, 1, known_states=(3,))
