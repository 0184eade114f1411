"""Discretisation cases transcribed from the peers' own test suites (data only).

State-space cases: ``A, B, C, D`` (continuous), ``dt``, ``method`` (arso's name),
``expected``: the peer's published discrete matrices (any of ``A, B, C, D``), ``decimal``:
the peer's tolerance as in ``np.testing.assert_array_almost_equal`` (or ``rtol``/``atol``).
Transfer-function cases (``num``, ``den``) go through ``scipy.signal.tf2ss`` and back.
``refuse``: the error arso must raise instead (a method it does not offer).
"""

import numpy as np

SCIPY_C2D = "scipy/scipy: scipy/signal/tests/test_cont2discrete.py"
PC_DISCRETE = "python-control/python-control: control/tests/discrete_test.py"

# scipy's TestC2D system.
AC = np.eye(2)
BC = np.full((2, 1), 0.5)
CC = np.array([[0.75, 1.0], [1.0, 1.0], [1.0, 0.25]])
DC = np.array([[0.0], [0.0], [-0.33]])

STATE_SPACE = [
    dict(name="scipy-zoh", source=SCIPY_C2D + "::TestC2D::test_zoh", A=AC, B=BC, C=CC, D=DC, dt=0.5,
         method="zoh", decimal=6,
         expected=dict(A=1.648721270700128 * np.eye(2), B=np.full((2, 1), 0.324360635350064), C=CC, D=DC)),
    # "True values are verified with Matlab" (scipy's comment).
    dict(name="scipy-foh", source=SCIPY_C2D + "::TestC2D::test_foh", A=AC, B=BC, C=CC, D=DC, dt=0.5,
         method="foh", decimal=6,
         expected=dict(A=1.648721270700128 * np.eye(2), B=np.full((2, 1), 0.420839287058789), C=CC,
                       D=np.array([[0.260262223725224], [0.297442541400256], [-0.144098411624840]]))),
    dict(name="scipy-bilinear-0.5", source=SCIPY_C2D + "::TestC2D::test_bilinear", A=AC, B=BC, C=CC, D=DC,
         dt=0.5, method="bilinear", decimal=6,
         expected=dict(A=(5.0 / 3.0) * np.eye(2), B=np.full((2, 1), 1.0 / 3.0),
                       C=np.array([[1.0, 4.0 / 3.0], [4.0 / 3.0, 4.0 / 3.0], [4.0 / 3.0, 1.0 / 3.0]]),
                       D=np.array([[0.291666666666667], [1.0 / 3.0], [-0.121666666666667]]))),
    dict(name="scipy-bilinear-1/3", source=SCIPY_C2D + "::TestC2D::test_bilinear", A=AC, B=BC, C=CC, D=DC,
         dt=1.0 / 3.0, method="tustin", decimal=6,
         expected=dict(A=1.4 * np.eye(2), B=np.full((2, 1), 0.2),
                       C=np.array([[0.9, 1.2], [1.2, 1.2], [1.2, 0.3]]),
                       D=np.array([[0.175], [0.2], [-0.205]]))),
    dict(name="scipy-c2d_ss", source=SCIPY_C2D + "::TestC2dLti::test_c2d_ss",
         A=np.array([[-0.3, 0.1], [0.2, -0.7]]), B=np.array([[0], [1]]), C=np.array([[1, 0]]),
         D=np.array([[0]]), dt=0.05, method="zoh", rtol=1e-7, atol=0.0,  # xp_assert_close's default
         expected=dict(A=np.array([[0.985136404135682, 0.004876671474795],
                                   [0.009753342949590, 0.965629718236502]]),
                       B=np.array([[0.000122937599964], [0.049135527547844]]), C=np.array([[1.0, 0.0]]),
                       D=np.zeros((1, 1)))),
]
# python-control test_sample_ss: double integrators two ways, Ad = I + h A, Bd = h B + h^2/2 A B.
for _form, (_A, _B, _C) in enumerate([([[0., 1.], [0., 0.]], [[0.], [1.]], [[1., 0.]]),
                                      ([[0., 0.], [1., 0.]], [[1.], [0.]], [[0., 1.]])]):
    for _h in (0.1, 0.5, 1, 2):
        _a, _b = np.array(_A), np.array(_B)
        STATE_SPACE.append(dict(
            name=f"pc-sample_ss-double-integrator-{_form}-h{_h}", source=PC_DISCRETE + "::test_sample_ss",
            A=_a, B=_b, C=np.array(_C), D=np.zeros((1, 1)), dt=_h, method="zoh", decimal=6,
            expected=dict(A=np.eye(2) + _h * _a, B=_h * _b + 0.5 * _h**2 * _a @ _b, C=np.array(_C),
                          D=np.zeros((1, 1)))))

TRANSFER_FUNCTIONS = [
    dict(name="scipy-transferfunction-zoh", source=SCIPY_C2D + "::TestC2D::test_transferfunction",
         num=[0.25, 0.25, 0.5], den=[0.75, 0.75, 1.0], dt=0.5, method="zoh", decimal=6,
         expected_num=[1.0 / 3.0, -0.427419169438754, 0.221654141101125],
         expected_den=[1.0, -1.351394049721225, 0.606530659712634]),
    # "Matlab results", "Somehow a lot of numerical errors" (scipy's comments; its tolerance).
    dict(name="scipy-c2d_tf-zoh", source=SCIPY_C2D + "::TestC2dLti::test_c2d_tf",
         num=[0.5, 0.3], den=[1.0, 0.4], dt=0.005, method="zoh", atol=0.02,
         expected_num=[0.5, -0.485149004980066], expected_den=[1.0, -0.980198673306755]),
] + [
    # python-control test_sample_tf: 1/s^2 by zoh gives h^2/2 (z + 1) / (z - 1)^2.
    dict(name=f"pc-sample_tf-double-integrator-h{h}", source=PC_DISCRETE + "::test_sample_tf",
         num=[1.0], den=[1.0, 0.0, 0.0], dt=h, method="zoh", decimal=6,
         expected_num=[0.0, 0.5 * h**2, 0.5 * h**2], expected_den=[1.0, -2.0, 1.0])
    for h in (0.1, 0.5, 1, 2)
]

# scipy's test_zerospolesgain: zeros and poles of the zoh discretisation.
ZPK = [
    dict(name="scipy-zerospolesgain-zoh", source=SCIPY_C2D + "::TestC2D::test_zerospolesgain",
         zeros=[0.5, -0.5], poles=[1j / np.sqrt(2), -1j / np.sqrt(2)], gain=1.0, dt=0.5, decimal=6,
         expected_zeros=[1.23371727305860, 0.735356894461267],
         expected_poles=[0.938148335039729 + 0.346233593780536j, 0.938148335039729 - 0.346233593780536j],
         expected_gain=1.0),
]

# python-control test_c2d_matched: DC gain kept (cmath.isclose, rel 1e-9); poles at exp(s dt)
# for zoh and matched; zeros at exp(z dt) for matched.
MATCHED = [
    dict(name=f"pc-c2d_matched-{method}-{num}-{den}-dt{dt}", source=PC_DISCRETE + "::test_c2d_matched",
         num=num, den=den, dt=dt, method=method)
    for num, den in [([1], [1, 1]), ([1, 2], [1, 3]), ([1, 2], [3, 4, 5])]
    for dt in (0.1, 2)
    for method in ("zoh", "bilinear", "matched")
]

# python-control test_sample_system_prewarp: siso_tf1c = (s + 1) / (s^2 + 0.2 s + 1); the
# discrete response at exp(j w dt) equals the continuous one at j w (6 decimals).
PREWARP = [
    dict(name=f"pc-prewarp-w{w}-Ts{ts}", source=PC_DISCRETE + "::test_sample_system_prewarp",
         num=[1, 1], den=[1, 0.2, 1], dt=ts, prewarp=w, decimal=6)
    for w in (0.1, 1, 3) for ts in (0.1, 1)
]

# Methods the peers offer and arso does not: refused, naming the argument.
REFUSED = [
    dict(name=f"scipy-{m}", source=SCIPY_C2D + f"::TestC2D::test_{m}", method=m, refuse="method must be")
    for m in ("euler", "backward_diff", "impulse", "gbt")
]

# scipy's TestC2dInvariants: the zoh model's step response and the foh model's ramp response
# sample the continuous ones (xp_assert_close's default rtol 1e-7).
INVARIANTS = [
    dict(name=f"scipy-invariants-{i}", source=SCIPY_C2D + "::TestC2dInvariants", num=num, den=den, dt=dt,
         samples=n, rtol=1e-7)
    for i, (num, den, dt, n) in enumerate([([1, 1], [1, 1.5, 1], 0.25, 10), ([1, 2], [1, 1.5, 3, 1], 0.5, 10),
                                           ([0.1], [1, 1, 2, 1], 0.5, 10)])
]

CASES = STATE_SPACE
