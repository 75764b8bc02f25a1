"""The compiled engine (``engine/``, ``pip install ./engine``) against the Python reference: the
same closed loop to rounding for every kind of scenario it supports, the same figures with
noise, the same divergence, progress and viewer calls, and a clear refusal (or, for "auto", a
fallback it records) for everything else."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from engine_helpers import on_joints, require_engine, turning_orientation

import hybrid_impedance as hi
from hybrid_impedance import ContactSelection, IntegralManagement
from hybrid_impedance.analysis import metrics
from hybrid_impedance.control.baselines import CartesianImpedanceParams, OperationalSpaceParams
from hybrid_impedance.experiments import compare, compiled, scenarios
from hybrid_impedance.experiments.run_service import run_scenarios
from hybrid_impedance.model import engine_support
from hybrid_impedance.model.errors import ParameterError, ResourceLimitError
from hybrid_impedance.plant.sensors import SensorParams
from hybrid_impedance.plant.simulation import _bytes_per_step

hybrid_impedance_engine = require_engine()

QUIET = SensorParams(position_noise=0.0, velocity_time_constant=0.005)


def _both(scenario: hi.Scenario) -> tuple[hi.SimulationResult, hi.SimulationResult]:
    fast, reference = scenario.run(engine="compiled"), scenario.run(engine="python")
    assert fast.metadata["engine"] == "compiled" and reference.metadata["engine"] == "python"
    return fast, reference


def _assert_same_run(fast: hi.SimulationResult, reference: hi.SimulationResult) -> None:
    """The same samples: q within 1e-9 rad and F_e within 1e-7 N at every sample, the other
    series to match, the same contact faces and the same metadata but the timing."""
    assert len(fast) == len(reference)
    np.testing.assert_allclose(fast.q, reference.q, rtol=0, atol=1e-9)
    np.testing.assert_allclose(fast.force, reference.force, rtol=0, atol=1e-7)
    for name in ("v", "q_measured", "v_measured", "x", "task_position", "task_error"):
        np.testing.assert_allclose(getattr(fast, name), getattr(reference, name), rtol=0,
                                   atol=1e-7, err_msg=name)
    for name in ("tau", "tau_applied", "force_command"):
        np.testing.assert_allclose(getattr(fast, name), getattr(reference, name), rtol=1e-7,
                                   atol=1e-6, err_msg=name)
    assert np.array_equal(fast.t, reference.t)
    assert np.array_equal(fast.task_reference, reference.task_reference)
    assert np.array_equal(fast.contact_face, reference.contact_face)
    assert fast.diagnostics.keys() == reference.diagnostics.keys()
    for name, series in reference.diagnostics.items():
        np.testing.assert_allclose(fast.diagnostics[name], series, rtol=1e-7, atol=1e-6,
                                   err_msg=name)
    timing = {"wall_time_s", "engine", "engine_path"}
    assert {k: v for k, v in fast.metadata.items() if k not in timing} == \
        {k: v for k, v in reference.metadata.items() if k not in timing}


NOISE_FREE = {
    "thesis-variable": lambda: scenarios.thesis(True, duration=1.0),
    "thesis-constant": lambda: scenarios.thesis(False, duration=1.0),
    "thesis-variable-blended": lambda: scenarios.thesis(True, blend=1.0, duration=1.0),
    "thesis-constant-blended": lambda: scenarios.thesis(False, blend=1.0, duration=1.0),
    "ur5-pose (p = 6)": lambda: scenarios.wall("ur5", pose=True, duration=1.0),
    "ur5-pose, orientation turning about a moving axis (ω_d = J_l ṙ_d)":
        lambda: turning_orientation(scenarios.wall("ur5", pose=True, duration=1.0)),
    "panda-wall (n = 7)": lambda: scenarios.wall("panda", duration=1.0),
    "ur5-wall (n = 6, p = 3)": lambda: scenarios.wall("ur5", duration=1.0),
    "kinova-wall (n = 6, p = 3, continuous)": lambda: scenarios.wall("kinova", duration=1.0),
}


@pytest.mark.parametrize("name", NOISE_FREE)
def test_without_noise_both_engines_run_the_same_loop(name):
    fast, reference = _both(NOISE_FREE[name]().replace(sensors=QUIET))
    _assert_same_run(fast, reference)
    assert np.abs(reference.force).max() > 1.0              # the run did press on something


def _thesis_with(blend: float | None = None, **options) -> hi.Scenario:
    """The 1 s thesis scenario (variable c_2; blended start if ``blend``) with the given
    contact-aware options."""
    start = {} if blend is None else {"blend": blend}
    return scenarios.thesis(True, duration=1.0, **start).replace(
        controller=scenarios.thesis_controller(True, **options))


_APPROACH = scenarios.contact_aware_options(scenarios.thesis_obstacles())["approach"]

CONTACT_AWARE = {
    "thesis contact-aware": lambda: scenarios.thesis(contact_aware=True, duration=1.0),
    "panda-wall contact-aware (n = 7)":
        lambda: scenarios.wall("panda", contact_aware=True, duration=1.0),
    "ur5-wall contact-aware (n = 6, p = 3)":
        lambda: scenarios.wall("ur5", contact_aware=True, duration=1.0),
    "ur5-pose contact-aware (p = 6)":
        lambda: scenarios.wall("ur5", pose=True, contact_aware=True, duration=1.0),
    "selection alone": lambda: _thesis_with(contact_selection=ContactSelection()),
    "integral alone": lambda: _thesis_with(integral=IntegralManagement(0.5)),
    "approach alone (blended: it diverges from the literal start)":
        lambda: _thesis_with(1.0, approach=_APPROACH),
    "selection + integral reset": lambda: _thesis_with(
        contact_selection=ContactSelection(), integral=IntegralManagement(None, "reset")),
    "integral + approach (blended)": lambda: _thesis_with(
        1.0, integral=IntegralManagement(0.5), approach=_APPROACH),
    **{f"all three, at_touch = {mode}": lambda mode=mode: _thesis_with(
        contact_selection=ContactSelection(), integral=IntegralManagement(0.5, mode),
        approach=_APPROACH) for mode in ("keep", "reset", "sliding")},
}


@pytest.mark.parametrize("name", CONTACT_AWARE)
def test_without_noise_the_contact_aware_options_run_the_same_loop(name):
    """Each option and each combination, with their diagnostics (Σ(t), z_1, where the
    governor held the reference back), on both engines; and each option did act in the run."""
    scenario = CONTACT_AWARE[name]().replace(sensors=QUIET)
    fast, reference = _both(scenario)
    _assert_same_run(fast, reference)
    params, sigma = scenario.controller, reference.diagnostics["sigma"]
    if params.contact_selection is not None:                  # a touch switched Σ to 0
        assert sigma.min() == 0.0
    if params.approach is not None:                           # the governor held x_g back
        assert reference.diagnostics["approach_bound"].max() == 1.0
    integral = params.integral
    if integral is not None and integral.windup_limit is not None:     # z_1 was held
        axes = np.asarray(params.variable_c2.selection) == 0
        assert (np.abs(reference.diagnostics["s"][:, axes]) > integral.windup_limit).any()
    if integral is not None and integral.at_touch != "keep":  # z_1 = 0 at the first touch
        k, axis = np.argwhere(np.diff(sigma, axis=0) < 0)[0]
        assert reference.diagnostics["z1"][k + 1, axis] == 0.0


_LAWS = {"cartesian-impedance": CartesianImpedanceParams,
         "operational-space": OperationalSpaceParams}


def _with(scenario: hi.Scenario, law: str) -> hi.Scenario:
    """``scenario`` under an impedance baseline with its ABSMC-PID's impedance (3.65):
    B_d = M_d (c_1 + c̄_2), K_d = M_d c_1 c̄_2."""
    law_params = scenario.controller
    m, c1, c2 = (np.asarray(a, dtype=float) for a in (
        law_params.impedance_inertia, law_params.c1, law_params.c2_bar))
    return scenario.replace(controller=_LAWS[law](hi.Impedance(m, m * (c1 + c2), m * c1 * c2)))


BASELINES = {
    f"{law} on {label}": lambda law=law, make=make: _with(make(), law)
    for law in ("cartesian-impedance", "operational-space")
    for label, make in (
        ("the thesis arm", lambda: scenarios.thesis(True, duration=1.0)),
        ("the Panda wall (n = 7)", lambda: scenarios.wall("panda", duration=1.0)),
        ("the UR5 pose task (p = 6)", lambda: scenarios.wall("ur5", pose=True, duration=1.0)),
        ("the Kinova wall (continuous joints)", lambda: scenarios.wall("kinova", duration=1.0)))}


@pytest.mark.filterwarnings("ignore::hybrid_impedance.model.errors.JointLimitWarning")
@pytest.mark.parametrize("name", BASELINES)
def test_without_noise_the_impedance_baselines_run_the_same_loop(name):
    fast, reference = _both(BASELINES[name]().replace(sensors=QUIET))
    _assert_same_run(fast, reference)
    assert set(reference.diagnostics) == {"damping_d", "stiffness_d"}
    assert np.abs(reference.force).max() > 1.0              # the run did press on something


def test_every_option_of_the_law_and_the_plant_with_noise_on_both_sensors():
    """M̂_T from the model, the exact ċ_2 term, k̂(0), a given posture on a redundant arm,
    semi-implicit Euler in two physics steps per control period, saturated torques, and noise
    on the positions and the force (drawn in the Python sensors' order)."""
    base = scenarios.wall("panda", duration=0.5)
    controller = dataclasses.replace(base.controller, exact_c2_rate=True, k_hat0=0.5,
                                     posture=base.q0, posture_stiffness=16.0)
    noisy = SensorParams(position_noise=2e-4, velocity_time_constant=0.004, force_noise=0.3)
    _assert_same_run(*_both(base.replace(controller=controller, sensors=noisy)))
    euler = dataclasses.replace(scenarios.thesis().simulation, duration=1.0, physics_dt=0.0005,
                                integrator="semi-implicit-euler")
    thesis = scenarios.thesis(True, blend=1.0).replace(
        controller=scenarios.thesis_controller(True, inertia_estimate=None, exact_c2_rate=True),
        sensors=SensorParams(force_noise=0.5), torque_limits=True, simulation=euler)
    _assert_same_run(*_both(thesis))
    fast, reference = _both(scenarios.thesis(False, duration=1.0).replace(torque_limits=True))
    assert np.mean(reference.tau_applied != reference.tau) > 0.1         # saturated
    _assert_same_run(fast, reference)


def test_continuous_joints_take_noise_and_differences_on_their_manifold():
    scenario = scenarios.wall("kinova", duration=0.5)              # nq = 9, n = 6
    fast, reference = _both(scenario)
    assert fast.q.shape == (500, 9)
    _assert_same_run(fast, reference)


def _figures(summary: dict, prefix: str = "") -> dict[str, object]:
    """Every figure of a metrics summary (nested tables too), one entry per number."""
    flat: dict[str, object] = {}
    for key, value in summary.items():
        if isinstance(value, dict):
            flat.update(_figures(value, f"{prefix}{key}."))
        elif isinstance(value, (list, tuple, np.ndarray)):
            flat.update({f"{prefix}{key}[{i}]": v for i, v in enumerate(np.ravel(value))})
        else:
            flat[prefix + key] = value
    return flat


def test_with_noise_the_thesis_pair_and_the_contact_aware_run_give_the_same_figures():
    runs = [scenarios.thesis(variable, duration=10.0, contact_aware=aware)
            for variable, aware in ((True, False), (False, False), (True, True))]
    _assert_same_figures(runs)


def test_with_noise_the_impedance_baselines_give_the_same_figures():
    study = compare.contact_study(duration=10.0)
    _assert_same_figures([study["cartesian-impedance"], study["operational-space"]])


def _assert_same_figures(runs: list[hi.Scenario]) -> None:
    """Every figure of each run's metrics summary within 1e-6 relative on both engines."""
    for scenario in runs:
        fast, reference = _both(scenario)
        got, want = (_figures(metrics.summary(r, params=scenario.controller).to_dict())
                     for r in (fast, reference))
        assert got.keys() == want.keys()
        for key, value in want.items():
            if isinstance(value, (float, np.floating)) and not isinstance(value, bool):
                assert got[key] == pytest.approx(value, rel=1e-6, abs=1e-12), key
            else:
                assert got[key] == value, key


def test_a_divergence_is_the_same_error_with_the_same_partial_result():
    """A too stiff surface, and the approach governor alone from the thesis's literal start
    (the weak reaching law leaves the arm far behind x_g at the start)."""
    stiff = scenarios.thesis(False, duration=0.6)
    stiff = stiff.replace(obstacles=(dataclasses.replace(stiff.obstacles[0], stiffness=1e5),
                                     *stiff.obstacles[1:]))
    governed = _thesis_with(approach=_APPROACH).replace(sensors=QUIET)
    for scenario in (stiff, governed):
        fast, reference = _diverge_on_both(scenario)
        assert fast.result.metadata["engine"] == "compiled"


def _diverge_on_both(scenario: hi.Scenario) -> tuple[hi.SimulationDiverged,
                                                     hi.SimulationDiverged]:
    """``scenario``'s divergence on the compiled and the Python engine, checked to be the same
    error (time, reason) with the same partial result."""
    errors = []
    for engine in ("compiled", "python"):
        with pytest.raises(hi.SimulationDiverged) as caught:
            scenario.run(engine=engine)
        errors.append(caught.value)
    fast, reference = errors
    assert (fast.time, fast.reason) == (reference.time, reference.reason)
    _assert_same_run(fast.result, reference.result)
    return fast, reference


class _Recorder:
    """A viewer that keeps what it was shown."""

    def __init__(self) -> None:
        self.frames: list[tuple[float, np.ndarray]] = []

    def update(self, t, q, x, force) -> None:
        self.frames.append((t, np.array(q)))


def test_progress_and_viewer_see_what_they_see_on_python():
    scenario = scenarios.thesis(duration=0.2)
    calls: dict[str, list] = {}
    viewers: dict[str, _Recorder] = {}
    for engine in ("compiled", "python"):
        calls[engine], viewers[engine] = [], _Recorder()
        scenario.run(progress=lambda t, d, c=calls[engine]: c.append((t, d)),
                     viewer=viewers[engine], engine=engine)
    assert calls["compiled"] == calls["python"] and len(calls["python"]) == 100
    fast, reference = viewers["compiled"].frames, viewers["python"].frames
    assert [t for t, _ in fast] == [t for t, _ in reference] and len(fast) == 200
    np.testing.assert_allclose(np.array([q for _, q in fast]),
                               np.array([q for _, q in reference]), atol=1e-12)


def test_the_memory_budget_counts_the_noise_too():
    scenario = scenarios.thesis(duration=1.0)
    steps = scenario.simulation.steps
    limit = steps * (_bytes_per_step(3, 3, 3, 18, 2) + 12)   # the log, not its 24 B/step of noise
    scenario.run(memory_limit=limit)
    with pytest.raises(ResourceLimitError, match="the log of a 1 s run"):
        scenario.run(engine="compiled", memory_limit=limit)


# ---------------------------------------------------------------------- the joint task
JOINT_LAWS = ("absmc-pid", "computed-torque", "yang", "iadsc")

JOINT_ARMS = {
    "the 2-DoF arm of the joint-space study":
        lambda law: compare.joint_space_study(duration=1.0)[law],
    "the thesis arm": lambda law: on_joints(scenarios.thesis(duration=1.0), law),
    "the Panda (n = 7)": lambda law: on_joints(scenarios.wall("panda", duration=1.0), law),
}


@pytest.mark.parametrize("law", JOINT_LAWS)
@pytest.mark.parametrize("arm", JOINT_ARMS)
def test_without_noise_the_joint_space_laws_run_the_same_loop(arm, law):
    """Each law on the joint task (ABSMC-PID with J = I, computed torque, Yang et al.'s and
    IADSC) on both engines, 1 s from rest 0.2 rad off the reference (0.1 rad on the 2-DoF
    arm), with its diagnostics; and the arm did move."""
    fast, reference = _both(JOINT_ARMS[arm](law).replace(sensors=QUIET))
    _assert_same_run(fast, reference)
    assert np.abs(reference.q - reference.q[0]).max() > 0.05         # rad


def test_with_noise_the_joint_space_study_gives_the_same_figures():
    study = compare.joint_space_study(duration=10.0)
    _assert_same_figures([study[law] for law in JOINT_LAWS])


DIVERGING = {"computed-torque": {"proportional_gain": 3e4}, "yang": {"feedback_gain": 3e3},
             "iadsc": {"reaching_gain": 1e3}, "absmc-pid": {"reaching_gain": 3e3}}
"""A gain of each joint-space law far above the joint-space study's, which makes its loop
unstable at the 1 ms control period within 0.1 s."""


@pytest.mark.parametrize("law", JOINT_LAWS)
def test_a_joint_space_divergence_is_the_same_error_with_the_same_partial_result(law):
    scenario = compare.joint_space_study(duration=1.0)[law]
    scenario = scenario.replace(controller=dataclasses.replace(scenario.controller,
                                                               **DIVERGING[law]))
    _, reference = _diverge_on_both(scenario)
    assert 0.01 < reference.time < 0.1                                # s


def test_an_arm_with_continuous_joints_is_refused_the_joint_task_as_on_python():
    """The Kinova (nq = 9, n = 6): the same error on both engines."""
    scenario = scenarios.wall("kinova", duration=0.05)
    errors = []
    for engine in ("compiled", "python"):
        with pytest.raises(hi.UnsupportedError) as caught:
            scenario.replace(controller=hi.ComputedTorqueParams(), task=hi.JointPositions(),
                             reference=hi.CosineTrajectory(offset=(0.0,) * 6,
                                                           amplitude=(0.1,) * 6,
                                                           space="joints")).run(engine=engine)
        errors.append(str(caught.value))
    assert errors[0] == errors[1] and "continuous joints" in errors[0]


def test_the_joint_space_comparison_runs_compiled_without_falling_back():
    """What ``hybrid-impedance compare joint-space --engine compiled`` runs: every law of the
    study on the compiled engine, and ``auto`` picks it for each."""
    study = compare.joint_space_study(duration=0.05)
    for engine in ("compiled", "auto"):
        outcomes = run_scenarios(study, engine=engine)
        assert set(outcomes) == set(JOINT_LAWS)
        for outcome in outcomes.values():
            assert outcome.result.metadata["engine"] == "compiled"
            assert "engine_note" not in outcome.result.metadata


# ---------------------------------------------------------------------- what it refuses
@dataclasses.dataclass(frozen=True)
class _MyABSMCPID(hi.ABSMCPIDParams, tag="test-my-absmc-pid"):
    """A user's variant of the law: the compiled loop steps its Python law."""


@dataclasses.dataclass(frozen=True)
class _MyComputedTorque(hi.ComputedTorqueParams, tag="test-my-computed-torque"):
    """A user's variant of a joint-space baseline."""


def _mine(scenario: hi.Scenario) -> hi.Scenario:
    """``scenario`` under the user's copy of its ABSMC-PID."""
    return scenario.replace(controller=_MyABSMCPID(**{
        f.name: getattr(scenario.controller, f.name)
        for f in dataclasses.fields(scenario.controller)}))


def test_a_users_controller_class_runs_its_python_law_on_the_compiled_loop():
    joints = compare.joint_space_study(duration=0.05)["computed-torque"]
    for scenario in (_mine(scenarios.thesis(duration=0.05)),
                     joints.replace(controller=_MyComputedTorque(100.0, 20.0))):
        for engine in ("compiled", "auto"):
            result = scenario.run(engine=engine)
            assert result.metadata["engine"] == "compiled" and "engine_note" not in \
                result.metadata
            assert result.info.engine_path == "python law"
    for supported in (scenarios.thesis(duration=0.05), joints):
        result = supported.run(engine="auto")
        assert result.metadata["engine"] == "compiled" and "engine_note" not in result.metadata
        assert result.info.engine_path == "compiled law"


def test_an_option_the_engine_does_not_run_is_refused(monkeypatch):
    base = scenarios.thesis(duration=0.05)
    engine = compiled.load()
    assert engine.unsupported(_mine(base)) is None
    assert engine.unsupported(base) is None
    # k_hat0 as if it had been added after the engine was written: no COMPILED declaration
    declared = engine_support._declared
    monkeypatch.setattr(engine_support, "_declared", lambda cls: {
        name: runs for name, runs in declared(cls).items()
        if cls is not hi.ABSMCPIDParams or name != "k_hat0"})
    assert engine.unsupported(base) is None                # at its default 0 it runs
    changed = base.replace(controller=dataclasses.replace(base.controller, k_hat0=0.5))
    reason = engine.unsupported(changed) or ""
    assert reason.startswith("scenario.controller.k_hat0 = 0.5: the compiled engine runs this "
                             "field at its default only (0.0)")
    assert changed.run(engine="auto").metadata["engine"] == "python"


def test_the_floor_times_the_pinocchio_calls_of_a_step():
    simulator, q0 = scenarios.thesis().build()
    plant, model = simulator.plant, simulator.controller.model
    floor = hybrid_impedance_engine.pinocchio_floor(
        plant.model.saveToString(), model.model.saveToString(), model.ee_id, 3, q0 + 0.3,
        np.full(3, 0.5), np.ones(3), 1, 100, 2)
    assert 0.1 < floor < 1000.0                              # µs per step


# ---------------------------------------------------------------- the parameters, generically
def _tree_leaves(tree: dict, path: str = "") -> dict[str, object]:
    out: dict[str, object] = {}
    for name, value in tree.items():
        items = (value if isinstance(value, list) else [value])
        for i, item in enumerate(items):
            at = f"{path}{name}" + (f"[{i}]" if isinstance(value, list) else "")
            if isinstance(item, dict):
                out.update(_tree_leaves(item, at + "."))
            else:
                out[at] = item
    return out


@pytest.mark.parametrize("scenario", [
    lambda: scenarios.thesis(contact_aware=True, duration=0.05),
    lambda: compare.contact_study(duration=0.05)["operational-space"],
    *(lambda law=law: compare.joint_space_study(duration=0.05)[law]
      for law in ("yang", "iadsc", "computed-torque")),
], ids=["absmc-pid contact-aware", "operational-space", "yang", "iadsc", "computed-torque"])
def test_the_parameters_sent_are_every_compiled_field_as_the_object_holds_it(scenario):
    """compiled.parameters walks the declarations: each section holds exactly the fields its
    class declares COMPILED (nested classes, tuples of them as lists), each value as the
    validated object holds it (a scalar gain stays a float), and the extension's LoopConfig
    holds the same tree."""
    params = scenario().controller

    def same(tree: dict, obj: object) -> None:
        assert tuple(tree) == engine_support.fields_run_by(type(obj), "compiled")
        for name, sent in tree.items():
            value = getattr(obj, name)
            if isinstance(sent, dict):
                same(sent, value)
            elif isinstance(sent, list):
                assert len(sent) == len(value)
                for item, part in zip(sent, value, strict=True):
                    same(item, part)
            elif isinstance(sent, np.ndarray):
                assert sent.dtype == float and np.array_equal(sent, np.asarray(value))
            else:
                assert type(sent) in (float, bool, str, type(None)) and sent == value

    tree = compiled.parameters(params)
    same(tree, params)
    config = compiled.loop_config(hybrid_impedance_engine, parameters=tree)
    back, sent = _tree_leaves(config.parameters), _tree_leaves(tree)
    assert back.keys() == sent.keys()
    for name, value in sent.items():
        assert np.array_equal(back[name], value) if isinstance(value, np.ndarray) else \
            back[name] == value and type(back[name]) is type(value), name


def _vectors(params, size: int, names: tuple[str, ...]):
    """``params`` with the scalar gains ``names`` given as vectors of ``size`` equal entries."""
    changed = {name: np.full(size, getattr(params, name)) for name in names}
    assert all(isinstance(getattr(params, name), float) for name in names)
    return dataclasses.replace(params, **changed)


@pytest.mark.parametrize("case", ["thesis", "panda posture", "yang"])
def test_a_scalar_gain_and_its_vector_give_the_same_run_bit_for_bit(case):
    """The extension broadcasts a scalar gain (a diagonal to p entries, a posture gain to n):
    the run is the one of the same gain given entry by entry, to the last bit."""
    if case == "thesis":
        base = scenarios.thesis(duration=0.3)
        names, size = ("adaptation_gain", "leakage", "reaching_gain", "force_gain"), 3
    elif case == "panda posture":
        base = scenarios.wall("panda", duration=0.2)
        names, size = ("posture_stiffness", "posture_damping"), 7
    else:
        base = compare.joint_space_study(duration=0.2)["yang"]
        names, size = ("surface_gain", "adaptation_gain", "leakage"), 2
    vectors = base.replace(controller=_vectors(base.controller, size, names))
    assert all(isinstance(compiled.parameters(vectors.controller)[name], np.ndarray)
               for name in names)
    scalar, vector = base.run(engine="compiled"), vectors.run(engine="compiled")
    for f in dataclasses.fields(scalar):
        value = getattr(scalar, f.name)
        if isinstance(value, np.ndarray):
            assert np.array_equal(value, getattr(vector, f.name)), f.name
    for name, series in scalar.diagnostics.items():
        assert np.array_equal(series, vector.diagnostics[name]), name


def test_a_parameter_the_engine_does_not_read_stops_the_run_naming_it(monkeypatch):
    """A field declared COMPILED that the C++ law does not read (here one more name in the
    tree) is refused by name when the loop is built, never run without."""
    sent = compiled.parameters

    def more(params, path="controller"):
        tree = sent(params, path)
        return {**tree, "new_option": 1.0} if path == "controller" else tree

    monkeypatch.setattr(compiled, "parameters", more)
    with pytest.raises(ParameterError, match="^parameter 'new_option' is not one controller "
                                             "'absmc-pid' reads$"):
        scenarios.thesis(duration=0.02).run(engine="compiled")


def test_a_value_the_tree_cannot_hold_is_a_parameter_error_naming_the_field():
    assert compiled._parameter(np.array(2.0), "controller.x") == 2.0
    for value in (object(), np.zeros((1, 1, 1))):
        with pytest.raises(ParameterError, match=r"^controller\.x = .* is none of what the "
                                                 "compiled engine takes"):
            compiled._parameter(value, "controller.x")
