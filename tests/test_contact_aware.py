"""The contact-aware options of ABSMC-PID: each changes what it claims to, on a short scenario,
and the seed's law is untouched when they are off."""

import dataclasses

import matplotlib.pyplot as plt
import numpy as np
import pytest

from hybrid_impedance import (
    ABSMCPID,
    ApproachShaping,
    ApproachSurface,
    ContactSelection,
    IntegralManagement,
    JointPositions,
    Measurement,
    ParameterError,
    Reference,
    Robot,
    Scenario,
    UnsupportedError,
    VariableC2,
    theorem6_margins,
)
from hybrid_impedance.analysis import metrics
from hybrid_impedance.control.contact_aware import ApproachGovernor, ForceSelection
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.present import plots

C1 = np.array([30.0, 40.0, 20.0])
C2_BAR = np.array([20.0, 40.0, 20.0])
DT = 0.001


def _thesis(duration: float = 2.0, blend: float = 1.0, **options) -> Scenario:
    """The blended thesis scenario (first surface contact near 0.72 s), with ABSMC-PID options."""
    base = scenarios.thesis(True, blend=blend, duration=duration)
    return base.replace(controller=dataclasses.replace(base.controller, **options))


# ---------------------------------------------------------------------- force-sensed Σ(t)
def test_selection_softens_at_the_touch_holds_through_a_bounce_and_stiffens_after_release():
    params = ContactSelection(force_on=1.0, force_off=0.1, dwell=0.2, stiffen_from=0.05,
                              stiffen_rate=0.5)
    selection = ForceSelection(params, np.array([True, False, True]), C1, DT)
    force = np.zeros((900, 3))
    force[100:200, 2] = -5.0                       # touch at step 100
    force[250:300, 2] = -5.0                       # a 50 ms gap (< dwell): a bounce
    force[100:900, 1] = 50.0                       # y is a free axis of the schedule
    sigma, touched = [], []
    for f in force:
        touched.append(selection.update(f)[2])
        sigma.append(selection.sigma.copy())
    sigma = np.array(sigma)
    assert np.all(sigma[:100, 2] == 1.0) and sigma[100, 2] == 0.0    # soft at the touch step
    assert np.flatnonzero(touched).tolist() == [100]                 # the bounce is no touch
    release = 300 + 200 - 1                        # quiet from step 300: 200 quiet periods
    assert np.all(sigma[100:release, 2] == 0.0)    # held soft through the bounce and the dwell
    assert np.all(sigma[:, 1] == 1.0)              # Σ_y = 1 whatever the force
    assert sigma[release - 1, 2] == 0.0 and sigma[release, 2] > 0.0
    # then Σ grows as Σ̇ = ρ c_1 Σ from 0.05: back to 1 after ln(20) / (0.5 · 20) = 0.30 s
    growth = sigma[release + 1:release + 100, 2] / sigma[release:release + 99, 2]
    np.testing.assert_allclose(growth, np.exp(0.5 * 20.0 * DT))
    back = release + int(np.ceil(np.log(20.0) / (0.5 * 20.0) / DT))
    assert sigma[back - 2, 2] < 1.0 and sigma[back + 1, 2] == 1.0


def test_stiffening_keeps_the_theorem6_margin_positive_except_at_the_jump():
    schedule = VariableC2(selection=(0, 1, 0), eta=(100, 1, 1))
    selection = ForceSelection(ContactSelection(dwell=0.0), np.array([True, False, True]), C1,
                               DT)
    z2 = np.array([0.02, 0.0, 0.3])                 # constant: only Σ moves c_2
    selection.update(np.array([-5.0, 0.0, -5.0]))   # touch
    margins = []
    for _ in range(600):                            # release at once, then stiffen
        selection.update(np.zeros(3))
        c2, rate = schedule.c2_switched(C2_BAR, z2, np.zeros(3), selection.sigma,
                                        selection.rate)
        margins.append(theorem6_margins(C1, c2, rate, 0.2)[1])
    margins = np.array(margins)
    assert np.all(margins[0, [0, 2]] < 0)            # the jump to stiffen_from
    assert np.all(margins[1:] > 0)
    # a linear ramp of the same length would hold (ii) negative for about 1/c_1
    sigma = np.clip(np.arange(600) * DT / 0.3, 0, 1)[:, None] * np.ones(3)
    c2, rate = schedule.c2_switched(C2_BAR, z2, np.zeros(3), sigma, np.full(3, 1 / 0.3))
    assert np.sum(theorem6_margins(C1, c2, rate, 0.2)[1][:, 2] < 0) * DT > 0.02


def test_c2_rate_with_a_moving_selection_is_the_derivative_of_c2():
    schedule = VariableC2(selection=(0, 1, 0), eta=(100, 1, 1))
    z2 = lambda t: np.array([0.1 * np.sin(3 * t), 0.2 * t, 0.5 * np.cos(t)])  # noqa: E731
    z2dot = lambda t: np.array([0.3 * np.cos(3 * t), 0.2, -0.5 * np.sin(t)])  # noqa: E731
    sigma = lambda t: np.array([0.5 + 0.4 * np.sin(t), 1.0, t ** 2])  # noqa: E731
    sigma_dot = lambda t: np.array([0.4 * np.cos(t), 0.0, 2 * t])  # noqa: E731
    t, h = 0.4, 1e-6
    c2 = [schedule.c2_switched(C2_BAR, z2(s), z2dot(s), sigma(s), sigma_dot(s))[0]
          for s in (t - h, t + h)]
    rate = schedule.c2_switched(C2_BAR, z2(t), z2dot(t), sigma(t), sigma_dot(t))[1]
    np.testing.assert_allclose(rate, (c2[1] - c2[0]) / (2 * h), rtol=1e-6, atol=1e-8)


@pytest.fixture(scope="module")
def blended():
    """2 s of the blended thesis scenario: the literal law, and with each option."""
    return {"literal": _thesis().run(),
            "selection": _thesis(contact_selection=ContactSelection()).run(),
            "windup": _thesis(integral=IntegralManagement(0.5)).run(),
            "reset": _thesis(contact_selection=ContactSelection(),
                             integral=IntegralManagement(None, "reset")).run(),
            "sliding": _thesis(contact_selection=ContactSelection(),
                               integral=IntegralManagement(None, "sliding")).run(),
            "approach": _thesis(approach=ApproachShaping(
                (ApproachSurface("+z", 0.33), ApproachSurface("+x", 0.15)))).run()}


def _touch(result) -> int:
    """The first sample with |F_z| ≥ 1 N (where the default selection switches)."""
    return int(np.flatnonzero(np.abs(result.force[:, 2]) >= 1.0)[0])


def test_sensed_selection_is_stiff_in_free_motion_and_soft_from_the_touch(blended):
    r, literal = blended["selection"], blended["literal"]
    k = _touch(r)
    c2, sigma = r.diagnostics["c2"], r.diagnostics["sigma"]
    np.testing.assert_array_equal(c2[:k, 2], 20.0)          # free: c̄_2,z
    assert np.all(sigma[:k, 2] == 1.0) and np.all(sigma[k:, 2] == 0.0)
    assert c2[k, 2] < 0.5 * 20.0                             # (3.77) with Σ_z = 0 at the touch
    assert np.all(literal.diagnostics["c2"][:k, 2] < 20.0)   # the seed's fixed Σ_z = 0: soft
    assert "sigma" not in literal.diagnostics                # off: the seed's diagnostics only
    # free motion on x before the wall: stiff as the constant law, softer with the seed's Σ
    free = r.t > 0.3
    np.testing.assert_array_equal(c2[free, 0], 20.0)
    assert literal.diagnostics["c2"][free, 0].min() < 0.5 * 20.0


def test_conditional_integration_keeps_z1_from_winding_up_on_the_way_down(blended):
    k = _touch(blended["windup"])
    z1 = blended["windup"].diagnostics["z1"]
    s = blended["windup"].diagnostics["s"]
    held = np.abs(s[:k - 1, 2]) > 0.5
    assert held.sum() > 100                                  # the approach is a reaching phase
    np.testing.assert_array_equal(np.diff(z1[:k, 2])[held], 0.0)    # z_1 held there
    plain = np.cumsum(blended["literal"].task_error[:, 2]) * DT       # what the seed integrates
    assert abs(z1[k, 2]) < 0.25 * abs(plain[k])
    assert blended["windup"].force[k, 2] != 0.0


def test_reset_at_the_touch_starts_both_integrals_afresh(blended):
    r = blended["reset"]
    k = _touch(r)
    z1, s = r.diagnostics["z1"], r.diagnostics["s"]
    assert abs(z1[k - 1, 2]) > 1e-3 and z1[k, 2] == 0.0     # wound up, then released
    assert abs(s[k, 2]) < 0.25 * abs(s[k - 1, 2])           # c_1 c_2 z_1 left s with it
    # ∫F_e too, which an earlier contact left behind (z_1 balanced it): one step of the law
    law = _thesis(contact_selection=ContactSelection(),
                  integral=IntegralManagement(None, "reset")).build()[0].controller
    law.z1[:] = [0.01, 0.02, 0.03]
    law.force_integral[:] = [-1.0, 0.0, -2.0]
    q = np.array([0.8, 0.9, -1.2])
    zero = np.zeros(3)
    law.step(Measurement(0.0, q, zero, np.array([0.0, 0.0, -5.0])),
             Reference(np.array([0.2, 0.2, 0.3]), zero, zero))
    np.testing.assert_allclose(law.z1, [0.01, 0.02, 0.0], atol=1e-3)   # z only, then + Δt e
    np.testing.assert_allclose(law.force_integral, [-1.0, 0.0, -0.005])  # reset, then + Δt F


def test_sliding_reset_puts_the_arm_on_the_sliding_surface_at_the_touch(blended):
    k = _touch(blended["sliding"])
    s = blended["sliding"].diagnostics["s"][:, 2]
    assert abs(s[k - 1]) > 1.0 and abs(s[k]) < 1e-12


def test_approach_shaping_slows_the_arm_before_the_surface(blended):
    speeds = {name: metrics.summary(blended[name]).impact_speed_z
              for name in ("literal", "approach")}
    assert speeds["approach"] < 0.75 * speeds["literal"]
    held = blended["approach"].diagnostics["approach_bound"][:, 2]
    assert held.any() and not blended["approach"].diagnostics["approach_bound"][:, 1].any()


def test_governed_reference_meets_the_face_at_the_contact_speed_and_follows_x_d_away():
    params = ApproachShaping((ApproachSurface("+z", 0.33),), contact_speed=0.05,
                             time_constant=0.2)
    governor = ApproachGovernor(params, 3, DT)
    x_d = np.array([0.2, 0.2, 0.30])                         # 3 cm into the surface
    zero = np.zeros(3)
    path = []
    for _ in range(3000):                                    # from 13 cm above the face
        ref = governor.govern(np.array([0.1, 0.1, 0.46]), Reference(x_d, zero, zero))
        path.append((ref.position[2], ref.velocity[2], ref.position[0]))
    z, v, x = np.array(path).T
    bound = 0.05 + np.maximum(z - 0.33, 0.0) / 0.2
    assert np.all(-v <= bound + 1e-12)                      # never faster than the damper
    at_face = np.flatnonzero(z <= 0.33)[0]
    assert -v[at_face] == pytest.approx(0.05, rel=0.02)     # meets the face at v_c
    assert z[-1] == pytest.approx(0.30, abs=1e-3)           # then presses into it at v_c
    np.testing.assert_array_equal(x, 0.2)                   # other axes: x_d itself
    # moving away from the face, the governed reference is the reference
    up = governor.govern(zero, Reference(np.array([0.2, 0.2, 0.5]), np.array([0, 0, 0.1]),
                                         zero))
    assert up.velocity[2] > 0.1 and not governor.bounded[2]


# ---------------------------------------------------------------------- options off, validation
def test_options_off_log_the_seeds_diagnostics_only():
    law = scenarios.thesis().build()[0].controller
    assert isinstance(law, ABSMCPID) and set(law.diagnostics) == set(ABSMCPID.DIAGNOSTICS)


def test_contact_aware_scenario_round_trips_and_reruns_bit_for_bit():
    scenario = scenarios.thesis(blend=1.0, duration=0.3, contact_aware=True)
    data = scenario.to_dict()
    assert data["controller"]["approach"]["surfaces"][0] == {"face": "+z", "position": 0.33}
    again = Scenario.from_dict(data)
    assert again.to_dict() == data and again.controller.approach == scenario.controller.approach
    a, b = scenario.run(), again.run()
    np.testing.assert_array_equal(a.tau, b.tau)


@pytest.mark.parametrize("options, message", [
    ({"variable_c2": None, "contact_selection": ContactSelection()}, "give variable_c2"),
    ({"integral": IntegralManagement(0.5, "reset")}, "give contact_selection"),
    ({"contact_selection": {"force_on": 1.0}}, "must be a ContactSelection"),
])
def test_inconsistent_options_are_refused(options, message):
    with pytest.raises(ParameterError, match=message):
        dataclasses.replace(scenarios.thesis_controller(True), **options)


@pytest.mark.parametrize("make, message", [
    (lambda: ContactSelection(force_on=1.0, force_off=2.0), "force_off"),
    (lambda: ContactSelection(stiffen_rate=1.0), "stiffen_rate"),
    (lambda: IntegralManagement(at_touch="freeze"), "at_touch"),
    (lambda: ApproachSurface("z", 0.3), "face must be"),
    (lambda: ApproachSurface("+z", "0.3"), "position must be"),
    (lambda: ApproachShaping((ApproachSurface("+z", 0.3), ApproachSurface("-z", 0.5))),
     "one surface per axis"),
])
def test_bad_option_values_are_named(make, message):
    with pytest.raises(ParameterError, match=message):
        make()


def test_approach_shaping_needs_an_end_effector_task():
    params = dataclasses.replace(scenarios.thesis_controller(False), approach=ApproachShaping(
        (ApproachSurface("+z", 0.3),)))
    robot = Robot.load("cool_arm_3dof")
    with pytest.raises(UnsupportedError, match="end-effector task"):
        params.build(robot, DT, JointPositions().build(robot))


def test_first_contact_figure_aligns_the_runs_on_their_touch(blended):
    literal = blended["literal"]
    runs = {"literal": literal, "approach": blended["approach"],
            "free": dataclasses.replace(literal, force=np.zeros_like(literal.force),
                                        contact_face=np.full_like(literal.contact_face, -1))}
    fig = plots.first_contact(runs, before=0.1, after=0.4)
    force_panel, _, _, stiffness_panel = fig.axes
    lines = [line for line in force_panel.get_lines() if line.get_linestyle() != ":"]
    assert len(lines) == 3 and "(no contact)" in lines[2].get_label()
    for line, name in zip(lines[:2], ("literal", "approach"), strict=True):
        t, f = line.get_data()
        assert t[0] == pytest.approx(-0.1, abs=1e-3) and t[-1] == pytest.approx(0.4, abs=1e-3)
        assert np.all(f[t < 0] == 0.0) and f[np.argmin(np.abs(t))] != 0.0    # touch at t = 0
        assert name in line.get_label() and "peak" in line.get_label()
    assert len(stiffness_panel.get_lines()) == 3          # two runs and the t = 0 marker
    plt.close(fig)
