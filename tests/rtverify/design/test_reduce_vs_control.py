"""The design's Hankel singular values against python-control's ``hsvd`` (slycot ab13ad), a
second implementation: the hand-written balanced truncation stays (it truncates by a relative
threshold on the realisation the design then uses), so it is checked against the library."""

import control
import numpy as np
import pytest

from rtverify.design import design_controller, hankel_singular_values, minimal_realization


@pytest.mark.parametrize("kind", ["hinf", "h2"])
@pytest.mark.parametrize("omega0", [200.0, 800.0])
def test_hankel_singular_values_equal_python_control(kind, omega0):
    K = design_controller(kind, omega0).controller
    ours = hankel_singular_values(K)
    theirs = np.sort(np.asarray(control.hsvd(K), float))[::-1]
    assert ours.shape == theirs.shape
    np.testing.assert_allclose(ours, theirs, rtol=1e-6)


def test_minimal_realization_keeps_the_transfer_function():
    K = design_controller("hinf", 400.0).controller
    # a non-minimal copy: K in parallel with an unobservable extra state
    A = np.block([[K.A, np.zeros((K.nstates, 1))], [np.zeros((1, K.nstates)), -5.0 * np.ones((1, 1))]])
    B = np.vstack([K.B, [[1.0]]])
    C = np.hstack([K.C, [[0.0]]])
    Kbig = control.ss(A, B, C, K.D)
    Kmin, hsv = minimal_realization(Kbig)
    assert Kmin.nstates == K.nstates
    w = np.logspace(0, 7, 50)
    np.testing.assert_allclose(np.abs(Kmin(1j * w)).ravel(), np.abs(K(1j * w)).ravel(), rtol=1e-6)
