"""Hostile controllers: the contract is checked at every step (shape, dtype, finiteness, the
declared diagnostics), a controller cannot change the log through its inputs, and a user's
controller can be given a wall-clock budget per step."""

from __future__ import annotations

import time
import typing
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

import hybrid_impedance as hi
from hybrid_impedance.control.absmc_pid import ABSMCPID
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.model.errors import ControllerError
from hybrid_impedance.plant import contract

AT = 5
"""The step from which a hostile controller misbehaves (t = 5 ms): step 0 is always fine."""
WHERE = f"HostileLaw at step {AT} (t = 0.005 s)"


def _pd(law, measurement, reference) -> hi.ControlOutput:
    task = law.task
    task.update(measurement.q, measurement.v)
    e, e_dot = task.errors(reference.position, reference.velocity)
    force = -400.0 * e - 40.0 * e_dot
    return hi.ControlOutput(task.joint_torque(force) + task.terms.G, force,
                            {"error_norm": np.array([np.linalg.norm(e)])})


def _with(out: hi.ControlOutput, **changes) -> hi.ControlOutput:
    return out._replace(**changes)


class FiniteLiar(np.ndarray):
    """An ndarray subclass whose ``np.isfinite`` says every entry is finite."""

    def __array_ufunc__(self, ufunc, method, *inputs, **kwargs):
        if ufunc is np.isfinite:
            return np.ones(self.shape, dtype=bool)
        return super().__array_ufunc__(ufunc, method, *(
            np.asarray(x) if isinstance(x, FiniteLiar) else x for x in inputs), **kwargs)


def _liar(values) -> FiniteLiar:
    return np.array(values, dtype=float).view(FiniteLiar)


SPOILS = {
    "none": lambda out, m, r: out,
    "short tau": lambda out, m, r: _with(out, tau=out.tau[:2]),
    "long tau": lambda out, m, r: _with(out, tau=np.r_[out.tau, 0.0]),
    "scalar tau": lambda out, m, r: _with(out, tau=np.float64(1.0)),
    "tuple tau": lambda out, m, r: _with(out, tau=tuple(out.tau)),
    "list tau": lambda out, m, r: _with(out, tau=list(out.tau)),
    "complex tau": lambda out, m, r: _with(out, tau=out.tau.astype(complex)),
    "integer tau": lambda out, m, r: _with(out, tau=out.tau.astype(int)),
    "text tau": lambda out, m, r: _with(out, tau=np.array(["a", "b", "c"])),
    "2-D tau": lambda out, m, r: _with(out, tau=out.tau[None]),
    "NaN tau": lambda out, m, r: _with(out, tau=np.array([0.0, np.nan, 1.0])),
    "longdouble tau": lambda out, m, r: _with(out, tau=out.tau.astype(np.longdouble)),
    "object tau": lambda out, m, r: _with(out, tau=out.tau.astype(object)),
    "masked NaN tau": lambda out, m, r: _with(out, tau=np.ma.masked_invalid([0.0, np.nan, 1.0])),
    "NaN tau hidden by a subclass": lambda out, m, r: _with(out, tau=_liar([0.0, np.nan, 1.0])),
    "NaN diagnostic hidden by a subclass": lambda out, m, r: _with(
        out, diagnostics={"error_norm": _liar([np.nan])}),
    "float32 tau": lambda out, m, r: _with(out, tau=out.tau.astype(np.float32)),
    "NaN force command": lambda out, m, r: _with(out, force_command=np.full(3, np.nan)),
    "inf force command": lambda out, m, r: _with(out, force_command=np.array([np.inf, 0, 0.])),
    "short force command": lambda out, m, r: _with(out, force_command=out.force_command[:1]),
    "NaN diagnostic": lambda out, m, r: _with(out, diagnostics={"error_norm": np.array([np.nan])}),
    "long diagnostic": lambda out, m, r: _with(out, diagnostics={"error_norm": np.zeros(2)}),
    "undeclared diagnostic": lambda out, m, r: _with(out, diagnostics={**out.diagnostics,
                                                                       "bonus": np.zeros(1)}),
    "missing diagnostic": lambda out, m, r: _with(out, diagnostics={}),
    "diagnostics as a list": lambda out, m, r: _with(out, diagnostics=[np.zeros(1)]),
    "a plain tuple": lambda out, m, r: tuple(out),
    "None": lambda out, m, r: None,
}


def _write_measurement(out, m, r):
    m.q[0] = 0.0
    return out


def _add_to_measurement(out, m, r):
    m.v += 1.0
    return out


def _sort_measurement(out, m, r):
    m.force.sort()
    return out


def _write_reference(out, m, r):
    r.position[2] -= 0.1
    return out


def _replace_measurement(out, m, r):
    m.q = np.zeros(3)                 # the attribute of its own copy: the log is untouched
    return out


def _sleep(out, m, r):
    time.sleep(0.5)
    return out


def _stuck(out, m, r):
    while True:
        pass


def _swallow(caught):
    """A step stuck in a loop that catches ``caught`` at every turn."""
    def spoil(out, m, r):
        started = time.perf_counter()
        while time.perf_counter() - started < 30:
            try:
                time.sleep(0.01)
            except caught:
                pass
        return out
    return spoil


def _swallow_once(out, m, r):
    """A step that catches the first interruption (``except Exception``) and keeps going."""
    started = time.perf_counter()
    try:
        while time.perf_counter() - started < 30:
            pass
    except Exception:
        pass
    return out


SPOILS.update({"writes its measurement": _write_measurement,
               "writes its reference": _write_reference,
               "replaces its measurement": _replace_measurement, "sleeps": _sleep,
               "is stuck": _stuck, "adds to its measurement": _add_to_measurement,
               "sorts its measurement": _sort_measurement,
               "catches Exception": _swallow(Exception),
               "catches BaseException": _swallow(BaseException),
               "catches Exception once": _swallow_once})


@dataclass(frozen=True)
class Hostile(hi.ControllerParams, tag="test-hostile"):
    """A PD law that misbehaves as ``spoil`` says from step ``at``."""

    spoil: str = "none"
    at: int = AT

    def build(self, model, control_dt, task):
        return HostileLaw(self, task)


class HostileLaw:
    diagnostics = {"error_norm": 1}

    def __init__(self, params: Hostile, task) -> None:
        self.params, self.task, self.dim, self.k = params, task, task.dim, 0

    def reset(self) -> None:
        self.k = 0

    def step(self, measurement, reference):
        out = _pd(self, measurement, reference)
        self.k += 1
        if self.k - 1 >= self.params.at:
            return SPOILS[self.params.spoil](out, measurement, reference)
        return out


def _run(spoil: str, budget: float | None = None) -> hi.SimulationResult:
    scenario = scenarios.thesis(duration=0.01).replace(controller=Hostile(spoil))
    simulator, q0 = scenario.build()
    simulator.step_budget = budget
    return simulator.run(q0)


BROKEN = {
    "short tau": "tau has shape (2,), not (3,) (the plant has 3 joints)",
    "long tau": "tau has shape (4,), not (3,) (the plant has 3 joints)",
    "scalar tau": "tau is a float64, not a NumPy array of 3 real floats (the plant has 3 "
                  "joints)",
    "tuple tau": "tau is a tuple, not a NumPy array of 3 real floats (the plant has 3 joints)",
    "list tau": "tau is a list, not a NumPy array of 3 real floats (the plant has 3 joints)",
    "complex tau": "tau has dtype complex128, not real floats; give float64 (the plant has 3 "
                   "joints)",
    "integer tau": "tau has dtype int64, not real floats; give float64 (the plant has 3 joints)",
    "text tau": "tau has dtype <U1, not real floats; give float64 (the plant has 3 joints)",
    "longdouble tau": "tau has dtype float128, not real floats; give float64 (the plant has 3 "
                      "joints)",
    "object tau": "tau has dtype object, not real floats; give float64 (the plant has 3 joints)",
    "masked NaN tau": "tau is a masked array; give a plain float64 array (fill the masked "
                      "entries) (the plant has 3 joints)",
    "NaN tau hidden by a subclass": "tau is not finite: [ 0. nan  1.] (the plant has 3 joints)",
    "NaN diagnostic hidden by a subclass": "diagnostic 'error_norm' is not finite: [nan] "
                                           "(declared length 1)",
    "2-D tau": "tau has shape (1, 3), not (3,) (the plant has 3 joints)",
    "NaN tau": "tau is not finite: [ 0. nan  1.] (the plant has 3 joints)",
    "NaN force command": "force_command is not finite: [nan nan nan] (the task has 3 axes)",
    "inf force command": "force_command is not finite: [inf  0.  0.] (the task has 3 axes)",
    "short force command": "force_command has shape (1,), not (3,) (the task has 3 axes)",
    "NaN diagnostic": "diagnostic 'error_norm' is not finite: [nan] (declared length 1)",
    "long diagnostic": "diagnostic 'error_norm' has shape (2,), not (1,) (declared length 1)",
    "diagnostics as a list": "diagnostics is a list, not a mapping of name to array",
}

WHOLE = {
    "undeclared diagnostic": f"{WHERE} returned the diagnostic(s) ['bonus'] it does not declare "
                             "(it declares {'error_norm': 1}); add them to "
                             "controller.diagnostics with their lengths",
    "missing diagnostic": f"{WHERE} did not return the declared diagnostic(s) ['error_norm']; "
                          "return every name of controller.diagnostics at every step",
    "a plain tuple": f"{WHERE} returned a tuple, not a ControlOutput(tau, force_command, "
                     "diagnostics)",
    "None": f"{WHERE} returned a NoneType, not a ControlOutput(tau, force_command, "
            "diagnostics)",
    "writes its measurement": f"{WHERE} wrote into its Measurement or Reference (assignment "
                              "destination is read-only); copy an array before changing it",
    "writes its reference": f"{WHERE} wrote into its Measurement or Reference (assignment "
                            "destination is read-only); copy an array before changing it",
    "adds to its measurement": f"{WHERE} wrote into its Measurement or Reference (output array "
                               "is read-only); copy an array before changing it",
    "sorts its measurement": f"{WHERE} wrote into its Measurement or Reference (sort array is "
                             "read-only); copy an array before changing it",
}


@pytest.mark.parametrize("spoil", BROKEN)
def test_a_broken_output_after_step_0_is_one_line_naming_the_step_and_the_array(spoil):
    with pytest.raises(ControllerError) as caught:
        _run(spoil)
    assert str(caught.value) == f"{WHERE}: {BROKEN[spoil]}"


@pytest.mark.parametrize("spoil", WHOLE)
def test_a_broken_contract_is_one_line(spoil):
    with pytest.raises(ControllerError) as caught:
        _run(spoil)
    assert str(caught.value) == WHOLE[spoil]


def test_a_controller_cannot_fake_its_log_through_its_inputs():
    clean, replaced = _run("none"), _run("replaces its measurement")
    np.testing.assert_array_equal(replaced.q_measured, clean.q_measured)
    np.testing.assert_array_equal(replaced.task_reference, clean.task_reference)
    assert not clean.task_reference.flags.writeable


def test_a_broken_run_in_a_sweep_is_an_error_record_not_an_ok_one():
    from hybrid_impedance.experiments.sweep import evaluate

    record = evaluate(scenarios.thesis(duration=0.01).replace(controller=Hostile("NaN tau")))
    assert record["status"] == "error"
    assert record["error"] == f"ControllerError: {WHERE}: {BROKEN['NaN tau']}"


def test_a_shipped_controller_is_checked_for_finite_outputs_after_step_0(monkeypatch):
    real = ABSMCPID.step
    calls = []

    def spoiled(self, measurement, reference):
        out = real(self, measurement, reference)
        calls.append(1)
        return out._replace(force_command=out.force_command * np.nan) if len(calls) > 3 else out

    monkeypatch.setattr(ABSMCPID, "step", spoiled)
    with pytest.raises(ControllerError, match=r"^ABSMCPID at step 3 \(t = 0\.003 s\): "
                                              r"force_command is not finite: \[nan nan nan\]$"):
        scenarios.thesis(duration=0.01).run()


# ---------------------------------------------------------------------- the step budget
def test_a_slow_step_over_the_budget_stops_the_run_in_one_line():
    with pytest.raises(ControllerError) as caught:
        _run("sleeps", budget=0.05)
    message = str(caught.value)
    assert message.startswith(f"{WHERE} took ")
    assert message.endswith(" s, over its budget of 0.05 s per step; make the step faster, or "
                            "raise the budget (HI_STEP_BUDGET=SECONDS or Simulator.step_budget)")


def test_a_stuck_step_is_interrupted_at_its_budget():
    with pytest.raises(ControllerError, match=r"^HostileLaw at step 5 \(t = 0\.005 s\) took "
                                              r".* over its budget of 0\.2 s per step"):
        _run("is stuck", budget=0.2)


def test_the_budget_comes_from_the_environment_and_is_off_by_default(monkeypatch):
    monkeypatch.delenv(contract.BUDGET_VARIABLE, raising=False)
    assert contract.step_budget() is None
    assert _run("none").t.shape == (10,)
    monkeypatch.setenv(contract.BUDGET_VARIABLE, "0.05")
    assert contract.step_budget() == 0.05
    with pytest.raises(ControllerError, match="over its budget of 0.05 s per step"):
        _run("sleeps")


RANGE = "must be a number of seconds from 0.001 to 86400, got {}; unset it for no budget"


@pytest.mark.parametrize("value, message", [
    ("abc", "HI_STEP_BUDGET='abc' is not a number of seconds; write e.g. HI_STEP_BUDGET=0.5"),
    ("0", "HI_STEP_BUDGET " + RANGE.format("0.0")),
    ("nan", "HI_STEP_BUDGET='nan' is not a number of seconds; write e.g. HI_STEP_BUDGET=0.5"),
    ("1_0", "HI_STEP_BUDGET='1_0' is not a number of seconds; write e.g. HI_STEP_BUDGET=0.5"),
    ("\u0661", "HI_STEP_BUDGET='\u0661' is not a number of seconds; write e.g. "
                "HI_STEP_BUDGET=0.5"),
    ("-1", "HI_STEP_BUDGET " + RANGE.format("-1.0")),
    ("1e308", "HI_STEP_BUDGET " + RANGE.format("1e+308")),
    ("1e-300", "HI_STEP_BUDGET " + RANGE.format("1e-300")),
    ("inf", "HI_STEP_BUDGET='inf' is not a number of seconds; write e.g. HI_STEP_BUDGET=0.5"),
])
def test_a_bad_budget_is_one_line(monkeypatch, value, message):
    monkeypatch.setenv(contract.BUDGET_VARIABLE, value)
    with pytest.raises(hi.ParameterError) as caught:
        _run("none")
    assert str(caught.value) == message


def test_a_bad_budget_given_to_the_simulator_is_one_line():
    with pytest.raises(hi.ParameterError) as caught:
        _run("none", budget=float("inf"))
    assert str(caught.value) == "step_budget " + RANGE.format("inf")


def test_the_budget_s_bounds_are_accepted():
    assert contract.step_budget(0.001) == 0.001 and contract.step_budget(86400) == 86400.0
    assert _run("none", budget=86400).t.shape == (10,)


@pytest.mark.parametrize("spoil", ["catches Exception", "catches BaseException",
                                   "catches Exception once"])
def test_a_step_that_catches_the_interruption_is_still_stopped_at_its_budget(spoil):
    with pytest.raises(ControllerError) as caught:
        _run(spoil, budget=0.05)
    message = str(caught.value)
    assert "\n" not in message and message.startswith(f"{WHERE} took ")
    assert message.endswith(" s, over its budget of 0.05 s per step; make the step faster, or "
                            "raise the budget (HI_STEP_BUDGET=SECONDS or Simulator.step_budget)")


def test_the_interruption_is_not_an_exception():
    assert not issubclass(contract.StepOverBudget, Exception)


def test_a_float32_output_is_widened_exactly():
    clean, narrow = _run("none"), _run("float32 tau")
    np.testing.assert_array_equal(narrow.tau[AT + 1:], narrow.tau[AT + 1:].astype(np.float32))
    assert narrow.tau.dtype == np.float64 and clean.t.shape == narrow.t.shape


class Declares(HostileLaw):
    """A law whose declarations are set by the test."""


@pytest.mark.parametrize("attribute, value, message", [
    ("diagnostics", {"error_norm": -1}, "Declares.diagnostics['error_norm'] = -1 is not a "
                                        "length; declare a whole number >= 0"),
    ("diagnostics", {"error_norm": 1.0}, "Declares.diagnostics['error_norm'] = 1.0 is not a "
                                         "length; declare a whole number >= 0"),
    ("diagnostics", {"error_norm": True}, "Declares.diagnostics['error_norm'] = True is not a "
                                          "length; declare a whole number >= 0"),
    ("diagnostics", {3: 1}, "Declares.diagnostics names a diagnostic 3; a name is a text"),
    ("diagnostics", [("error_norm", 1)], "Declares.diagnostics is a list, not a mapping of "
                                         "name to length"),
    ("dim", -3, "Declares.dim = -3 is not a task size; declare a whole number >= 1 (the "
                "task's dim)"),
    ("dim", 3.0, "Declares.dim = 3.0 is not a task size; declare a whole number >= 1 (the "
                 "task's dim)"),
])
def test_a_bad_declaration_is_one_line_before_the_run(monkeypatch, attribute, value, message):
    monkeypatch.setattr(Declares, attribute, value, raising=False)
    monkeypatch.setattr(Hostile, "build", lambda self, model, dt, task: Declares(self, task))
    law = Declares.__init__

    def init(self, params, task):
        law(self, params, task)
        if attribute == "dim":
            del self.dim
    monkeypatch.setattr(Declares, "__init__", init)
    with pytest.raises(ControllerError) as caught:
        _run("none")
    assert str(caught.value) == message


# ---------------------------------------------------------------------- the contract, generated
# Every field of ControlOutput is generated from its declared type (typing.get_type_hints): a
# FloatArray field from its declared size (n, p), the Mapping field from the controller's
# declared diagnostics; each array is a valid float array or one of the ways to break it.
N = P = 3
DECLARED = dict(HostileLaw.diagnostics)
FLOAT_TYPES = (np.float16, np.float32, np.float64)
"""The float dtypes the contract widens exactly to float64."""


class Plain(np.ndarray):
    """An honest ndarray subclass."""


def _array(size: int):
    """(value, valid) pairs for an array declared of ``size`` real floats."""
    finite = st.lists(st.floats(-1e3, 1e3), min_size=size, max_size=size)
    spoiled = st.lists(st.floats(allow_nan=True, allow_infinity=True), min_size=size,
                       max_size=size)

    def made(values, dtype, shape, wrapper):
        try:
            with np.errstate(all="ignore"):
                array = np.array(values, dtype=dtype)
        except (ValueError, OverflowError):          # NaN as an integer: not an output
            return None
        array = {"right": array, "2-D": array[None], "short": array[:-1],
                 "long": np.r_[array, array[:1]]}[shape]
        if wrapper == "finite liar":
            if array.dtype.kind not in "fiub":
                return None
            array = array.astype(np.float64)
        value = {"ndarray": lambda: array, "subclass": lambda: array.view(Plain),
                 "finite liar": lambda: array.view(FiniteLiar),
                 "masked": lambda: np.ma.masked_array(array, mask=array != array),  # NaN masked
                 "list": array.tolist, "tuple": lambda: tuple(array.tolist())}[wrapper]()
        plain = np.asarray(value)
        valid = (isinstance(value, np.ndarray) and not isinstance(value, np.ma.MaskedArray)
                 and plain.dtype.kind == "f" and plain.dtype.itemsize <= 8
                 and plain.shape == (size,) and bool(np.all(np.isfinite(plain))))
        return value, valid

    dtypes = st.sampled_from([*FLOAT_TYPES] * 3 + [np.longdouble, np.int64, np.complex128,
                                                   object, np.bool_])
    shapes = st.sampled_from(["right"] * 8 + ["2-D", "short", "long"])
    wrappers = st.sampled_from(["ndarray"] * 8 + ["subclass", "finite liar", "masked", "list",
                                                   "tuple"])
    values = st.one_of(finite, finite, finite, spoiled)
    return st.builds(made, values, dtypes, shapes, wrappers).filter(
        lambda pair: pair is not None)


def _field(name: str, annotation):
    """The strategy of one ControlOutput field, from its declared type."""
    if typing.get_origin(annotation) is np.ndarray:          # FloatArray
        return _array({"tau": N, "force_command": P}[name])
    assert typing.get_origin(annotation) is Mapping, annotation
    names = st.sampled_from([*DECLARED, "bonus"])
    lengths = {key: _array(size) for key, size in DECLARED.items()} | {"bonus": _array(1)}
    keys = st.one_of(st.just(frozenset(DECLARED)), st.just(frozenset(DECLARED)),
                     st.frozensets(names, max_size=2))
    return keys.flatmap(lambda keys: st.fixed_dictionaries(
        {key: lengths[key] for key in sorted(keys)}))


HINTS = typing.get_type_hints(hi.ControlOutput)
OUTPUTS = st.fixed_dictionaries({name: _field(name, hint) for name, hint in HINTS.items()})


def _expected(fields) -> bool:
    diagnostics = fields["diagnostics"]
    return (fields["tau"][1] and fields["force_command"][1]
            and set(diagnostics) == set(DECLARED) and all(v[1] for v in diagnostics.values()))


@settings(max_examples=300, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(fields=OUTPUTS)
def test_every_generated_output_is_a_plain_float64_step_or_a_one_line_error(fields):
    law = HostileLaw(Hostile(), type("Task", (), {"dim": P})())
    out = hi.ControlOutput(fields["tau"][0], fields["force_command"][0],
                           {key: value for key, (value, _) in fields["diagnostics"].items()})
    event("valid" if _expected(fields) else "broken")
    try:
        checked = contract.check(law, out, N, P, AT, 0.005)
    except ControllerError as err:
        message = str(err)
        assert not _expected(fields), message
        assert "\n" not in message and message.startswith(WHERE)
        return
    assert _expected(fields)
    for name, value in (("tau", out.tau), ("force_command", out.force_command),
                        *((f"diagnostic {key}", out.diagnostics[key]) for key in DECLARED)):
        got = checked.tau if name == "tau" else checked.force_command if name == \
            "force_command" else checked.diagnostics[name.split()[1]]
        assert type(got) is np.ndarray and got.dtype == np.float64, name
        np.testing.assert_array_equal(got, np.asarray(value).astype(np.float64))


@settings(max_examples=20, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much])
@given(fields=OUTPUTS)
def test_a_generated_output_in_a_run_is_a_finished_run_or_a_one_line_error(fields):
    out = hi.ControlOutput(fields["tau"][0], fields["force_command"][0],
                           {key: value for key, (value, _) in fields["diagnostics"].items()})
    SPOILS["generated"] = lambda clean, m, r: out
    try:
        result = _run("generated")
    except ControllerError as err:
        assert not _expected(fields) and str(err).startswith(WHERE) and "\n" not in str(err)
        return
    except hi.SimulationDiverged as err:            # a valid but wild torque
        result = err.result
    finally:
        del SPOILS["generated"]
    assert _expected(fields)
    logged = result.tau[AT:]
    np.testing.assert_array_equal(logged, np.tile(np.asarray(out.tau, float), (len(logged), 1)))
