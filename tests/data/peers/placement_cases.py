"""Pole-placement cases transcribed from the peers' own test suites (data only).

Each case is state feedback as the peers state it: a gain ``K`` with ``eig(A - B K) = P``
for one input column ``B``. arso places observer poles, ``eig(A - L C) = P``; by duality it
is run as ``L = place_observer(A.T, B.T, P).gain`` and ``K = L.T``. Keys:

* ``source``: repository, file and test the data comes from;
* ``A``, ``B``, ``poles`` (``domain``: "continuous" or "discrete");
* ``expected_gain``: the peer's published gain, when it has one;
* ``rtol``, ``atol``: the peer's own tolerance on the placed poles;
* ``refuse``: a regular expression for the error arso must raise instead (a case outside
  its single-output contract);
* ``known_bug``: arso fails the case today for this reason (the test is a strict xfail).
"""

import numpy as np

PC_STATEFBK = "python-control/python-control: control/tests/statefbk_test.py"
SCIPY_LTISYS = "scipy/scipy: scipy/signal/tests/test_ltisys.py"
SLICOT = "SLICOT/SLICOT-Reference: examples/data/SB01MD.dat, examples/results/SB01MD.res"

# scipy's place_poles example 1 (python-control borrows it for testPlace).
SCIPY_A = np.array([1.380, -0.2077, 6.715, -5.676, -0.5814, -4.290, 0,
                    0.6750, 1.067, 4.273, -6.654, 5.893, 0.0480, 4.273,
                    1.343, -2.104]).reshape(4, 4)
SCIPY_B2 = np.array([0, 5.679, 1.136, 1.136, 0, 0, -3.146, 0]).reshape(4, 2)
# scipy's test_complex / test_errors system (Jaulin's linearised car).
JAULIN_A = np.array([0, 7, 0, 0, 0, 0, 0, 7 / 3., 0, 0, 0, 0, 0, 0, 0, 0]).reshape(4, 4)
JAULIN_B = np.array([0, 0, 0, 0, 1, 0, 0, 1]).reshape(4, 2)
SCIPY_B4 = np.array([0, 5.679, 1.136, 1.136, 0, 0, -3.146, 0, 1, 2, 3, 4,
                     5, 6, 7, 8]).reshape(4, 4)

# np.testing.assert_array_almost_equal's default: 6 decimals (python-control checkPlaced).
PC_TOL = dict(rtol=0.0, atol=1.5e-6)
# scipy _assert_poles_close: 1e-8 relative or 1e-8 absolute.
SCIPY_TOL = dict(rtol=1e-8, atol=1e-8)

CASES = [
    dict(name="pc-testPlace-two-inputs", source=PC_STATEFBK + "::testPlace",
         A=SCIPY_A, B=SCIPY_B2, poles=[-0.5 + 1j, -0.5 - 1j, -5.0566, -8.6659], **PC_TOL,
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    dict(name="pc-testPlace-repeated-two-inputs", source=PC_STATEFBK + "::testPlace",
         A=SCIPY_A, B=SCIPY_B2, poles=[-0.5, -0.5, -0.5, -8.6659], **PC_TOL,
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    dict(name="pc-place_varga-continuous-repeated", source=PC_STATEFBK + "::testPlace_varga_continuous",
         A=np.array([[1., -2.], [3., -4.]]), B=np.array([[5.], [7.]]), poles=[-2., -2.], **PC_TOL),
    dict(name="pc-place_varga-bug-177", source=PC_STATEFBK + "::testPlace_varga_continuous",
         A=np.array([[0, 1], [100, 0]]), B=np.array([[0], [1]]), poles=[-20 + 10j, -20 - 10j], **PC_TOL),
    dict(name="pc-place_varga-discrete-repeated", source=PC_STATEFBK + "::testPlace_varga_discrete",
         A=np.array([[1., 0], [0, 0.5]]), B=np.array([[5.], [7.]]), poles=[0.5, 0.5], domain="discrete",
         **PC_TOL),
    dict(name="scipy-real-two-inputs", source=SCIPY_LTISYS + "::TestPlacePoles::test_real",
         A=SCIPY_A, B=SCIPY_B2, poles=[-0.2, -0.5, -5.0566, -8.6659], **SCIPY_TOL,
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    dict(name="scipy-tricky-B-square", source=SCIPY_LTISYS + "::TestPlacePoles::test_tricky_B",
         A=SCIPY_A, B=SCIPY_B4, poles=[-0.2, -0.5, -5.0566, -8.6659], **SCIPY_TOL,
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    # The single-column B of test_tricky_B: a real pole with the real part of the complex pair.
    dict(name="scipy-tricky-B-one-column", source=SCIPY_LTISYS + "::TestPlacePoles::test_tricky_B",
         A=SCIPY_A, B=SCIPY_B4[:, 0].reshape(4, 1), poles=[-2 + 1j, -2 - 1j, -3, -2], **SCIPY_TOL),
    dict(name="scipy-complex-two-inputs", source=SCIPY_LTISYS + "::TestPlacePoles::test_complex",
         A=np.array([[0, 7, 0, 0], [0, 0, 0, 7 / 3.], [0, 0, 0, 0], [0, 0, 0, 0]]),
         B=np.array([[0, 0], [0, 0], [1, 0], [0, 1]]), poles=[-3, -1, -2 - 1j, -2 + 1j], **SCIPY_TOL,
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    # SB01MD example: A - B G with all four poles at -1 (WR = -1, WI = 0); G printed to 4 decimals.
    dict(name="slicot-SB01MD", source=SLICOT,
         A=np.array([[-1.0, 0.0, 2.0, -3.0], [1.0, -4.0, 3.0, -1.0], [0.0, 2.0, 4.0, -5.0],
                     [0.0, 0.0, -1.0, -2.0]]),
         B=np.array([[1.0], [0.0], [0.0], [0.0]]), poles=[-1.0, -1.0, -1.0, -1.0],
         expected_gain=np.array([[1.0, 29.0, 93.0, -76.0]]), gain_atol=5e-5, rtol=0.0, atol=1e-4),
    # Input errors: python-control testPlace's dimension checks, scipy test_errors (with the
    # first column of B, as arso is single-output; the checks fire before observability).
    dict(name="pc-testPlace-A-not-square", source=PC_STATEFBK + "::testPlace",
         A=SCIPY_A[1:, :], B=SCIPY_B2[:, :1], poles=[-0.5 + 1j, -0.5 - 1j, -5.0566, -8.6659],
         refuse=r"A must be square"),
    dict(name="pc-testPlace-B-rows", source=PC_STATEFBK + "::testPlace",
         A=SCIPY_A, B=SCIPY_B2[1:, :1], poles=[-0.5 + 1j, -0.5 - 1j, -5.0566, -8.6659],
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    dict(name="scipy-errors-A-3d", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A[:, :, np.newaxis], B=JAULIN_B[:, :1], poles=[-2.1, -2.2, -2.3, -2.4],
         refuse=r"A must be square"),
    dict(name="scipy-errors-too-many-poles", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A, B=JAULIN_B[:, :1], poles=[-2.1, -2.2, -2.3, -2.4, -3], refuse=r"poles must have 4 entries"),
    dict(name="scipy-errors-too-few-poles", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A, B=JAULIN_B[:, :1], poles=[-2.1, -2.2, -2.3], refuse=r"poles must have 4 entries"),
    dict(name="scipy-errors-missing-conjugate", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A, B=JAULIN_B[:, :1], poles=[-2 + 1j, -2 - 1j, -2 + 3j, -2], refuse=r"no conjugate"),
    dict(name="scipy-errors-A-not-square", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A[:, :3], B=JAULIN_B[:, :1], poles=[-2, -3, -4, -5], refuse=r"A must be square"),
    dict(name="scipy-errors-B-rows", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=JAULIN_A, B=JAULIN_B[:3, :1], poles=[-2, -3, -4, -5],
         refuse=r"C must be a single output row of shape \(1, 4\)"),
    dict(name="scipy-errors-uncontrollable", source=SCIPY_LTISYS + "::TestPlacePoles::test_errors",
         A=np.ones((4, 4)), B=np.ones((4, 1)), poles=[1, 2, 3, 4], domain=None, refuse=r"unobservable"),
]

