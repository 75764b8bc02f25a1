"""Impedance ↔ gains (3.65), the variable c_2 law (3.77) and Theorem 6."""

import numpy as np
import pytest

from hybrid_impedance import (
    BacksteppingGains,
    Impedance,
    ParameterError,
    VariableC2,
    theorem6_margins,
)
from hybrid_impedance.experiments.scenarios import THESIS_IMPEDANCE


def test_thesis_impedance_gives_the_thesis_gains():
    gains = THESIS_IMPEDANCE.gains()
    np.testing.assert_allclose(gains.c1, [30, 40, 20])
    np.testing.assert_allclose(gains.c2, [20, 40, 20])


def test_thesis_gains_give_the_thesis_impedance():
    imp = BacksteppingGains((30, 40, 20), (20, 40, 20)).impedance(0.2)
    np.testing.assert_allclose(imp.damping, [10, 16, 8])
    np.testing.assert_allclose(imp.stiffness, [120, 320, 80])


def test_root_choice_swaps_c1_and_c2():
    gains = THESIS_IMPEDANCE.gains("smaller")
    np.testing.assert_allclose(gains.c1, [20, 40, 20])
    np.testing.assert_allclose(gains.c2, [30, 40, 20])


def test_underdamped_impedance_is_refused():
    with pytest.raises(ParameterError, match=r"axes \[0\] is underdamped"):
        Impedance(1.0, 1.0, 10.0).gains()


@pytest.mark.parametrize("bad", [0.0, -1.0, [1.0, -2.0, 3.0], np.nan, [[1, 2], [3, 4]]])
def test_bad_impedance_values_are_named(bad):
    with pytest.raises(ParameterError, match="impedance stiffness"):
        Impedance(0.2, 10.0, bad)


SCHEDULE = VariableC2(selection=(0, 1, 0), eta=(100, 1, 1))
C2_BAR = np.array([20.0, 40.0, 20.0])


def test_variable_c2_limits():
    np.testing.assert_allclose(SCHEDULE.c2(C2_BAR, np.zeros(3))[0], [0, 40, 0])
    np.testing.assert_allclose(SCHEDULE.c2(C2_BAR, np.full(3, 10.0))[0], C2_BAR, atol=1e-12)


def test_c2_rate_is_the_derivative_of_c2():
    z2 = lambda t: np.array([0.1 * np.sin(3 * t), 0.2 * t, 0.5 * np.cos(t)])  # noqa: E731
    z2dot = lambda t: np.array([0.3 * np.cos(3 * t), 0.2, -0.5 * np.sin(t)])  # noqa: E731
    t, h = 0.4, 1e-6
    fd = (SCHEDULE.c2(C2_BAR, z2(t + h))[0] - SCHEDULE.c2(C2_BAR, z2(t - h))[0]) / (2 * h)
    np.testing.assert_allclose(SCHEDULE.c2(C2_BAR, z2(t), z2dot(t))[1], fd, rtol=1e-6,
                               atol=1e-9)


def test_theorem6_constant_c2_is_stable():
    m_i, m_ii = theorem6_margins([30, 40, 20], C2_BAR, np.zeros(3), 0.2)
    np.testing.assert_allclose(m_i, 0.2 * C2_BAR)                 # B_d − c_1 M_d
    np.testing.assert_allclose(m_ii, 0.2 * np.array([30, 40, 20]) ** 2 * C2_BAR)
    assert np.all(m_i > 0) and np.all(m_ii > 0)


def test_theorem6_on_the_sliding_surface_holds_and_off_it_can_fail():
    c1 = np.array([30.0, 40.0, 20.0])
    z2 = np.array([0.05, 0.05, 0.4])
    c2 = SCHEDULE.c2(C2_BAR, z2)[0]
    # on the surface ż_2 = −c_2 z_2: ċ_2 ≤ 0, so (ii) holds (3.91–3.93)
    on = SCHEDULE.c2(C2_BAR, z2, -c2 * z2)[1]
    assert np.all(theorem6_margins(c1, c2, on, 0.2)[1] > 0)
    # z_2 growing fast on a contact axis: (ii) fails, as (3.90) predicts
    off = SCHEDULE.c2(C2_BAR, z2, np.array([5.0, 0.0, 50.0]))[1]
    m_ii = theorem6_margins(c1, c2, off, 0.2)[1]
    assert m_ii[0] < 0 and m_ii[2] < 0 and m_ii[1] > 0


def test_theorem6_margin_ii_has_the_sign_of_inequality_3_90():
    rng = np.random.default_rng(0)
    c1, eta = 20.0, 1.0
    for z2, z2dot in rng.normal(0, 1, (200, 2)):
        e = np.exp(-eta * z2 * z2)
        lhs, rhs = c1 * (1 - e), 2 * eta * z2 * z2dot * e
        c2 = 20 * (1 - e)
        c2dot = 20 * 2 * eta * z2 * z2dot * e
        margin = theorem6_margins(c1, c2, c2dot, 0.2)[1]
        assert np.sign(margin) == np.sign(lhs - rhs)
