"""hybrid_impedance.explore: the sliders' ranges, the debounced runner, the panel driven from
code (the physics of its figures, refused values, divergence, the scenario file it saves), and
the panel served as a page by Voilà in headless Chromium (``slow``)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import threading
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

try:
    import ipywidgets  # noqa: F401
except ImportError:                         # CI installs the test extra, which has it
    if os.environ.get("CI"):
        raise
    pytest.skip("needs ipywidgets (pip install -e \".[explore]\")", allow_module_level=True)

from hybrid_impedance import ParameterError, explore  # noqa: E402
from hybrid_impedance.control.absmc_pid import ABSMCPIDParams  # noqa: E402
from hybrid_impedance.experiments import scenarios  # noqa: E402
from hybrid_impedance.experiments.tune.scenario_file import load_scenario_file  # noqa: E402
from hybrid_impedance.model.serialization import to_jsonable  # noqa: E402
from hybrid_impedance.present.explore.figures import ForceTrackingPlot, nice_ticks  # noqa: E402
from hybrid_impedance.present.explore.ranges import (  # noqa: E402
    Declaration,
    Range,
    derived_range,
    range_of,
    ranges,
)
from hybrid_impedance.present.explore.runner import LatestRunner  # noqa: E402
from hybrid_impedance.present.explore.session import Session, constant_law  # noqa: E402

THESIS = scenarios.thesis(duration=2.0)


def one_line(err: pytest.ExceptionInfo) -> str:
    message = str(err.value)
    assert "\n" not in message
    return message


# ---------------------------------------------------------------------------- ranges
def test_each_kind_of_declaration_gets_its_slider():
    found = ranges(THESIS, ["controller.c2_bar[2]", "controller.leakage", "variable_c2",
                            "controller.variable_c2.selection[1]", "seed",
                            "simulation.integrator", "obstacles[1].stiffness",
                            "controller.k_hat0"])
    assert found["controller.c2_bar[2]"] == (Range("log", 2.0, 200.0), 20.0)     # Gain > 0
    assert found["controller.leakage"] == (Range("linear", 0.0, 0.2), 0.1)       # ≥ 0
    assert found["variable_c2"] == (Range("flag"), True)
    assert found["controller.variable_c2.selection[1]"] == (Range("choice", choices=(0.0, 1.0)),
                                                            1.0)
    assert found["seed"] == (Range("integer", 0, 10), 0)
    assert found["simulation.integrator"][0].choices[:2] == ("semi-implicit-euler", "rk4")
    assert found["obstacles[1].stiffness"] == (Range("log", 200.0, 20000.0), 2000.0)
    assert found["controller.k_hat0"] == (Range("linear", 0.0, 1.0), 0.0)       # ≥ 0, at 0


@settings(max_examples=40, derandomize=True, deadline=None)
@given(name=st.sampled_from(sorted(n for n, c in ABSMCPIDParams.checks().items()
                                   if c.kind == "diagonal")),
       value=st.floats(1e-6, 1e6))
def test_a_declared_gain_gets_a_range_that_holds_its_value(name, value):
    """From the declarations: a gain > 0 is logarithmic around its value, one ≥ 0 is linear
    from 0; every range holds the value it was derived from."""
    check = ABSMCPIDParams.checks()[name]
    found = derived_range(Declaration(float, non_negative=check.allow_zero), value)
    assert found.contains(value)
    assert found.kind == ("linear" if check.allow_zero else "log")
    assert found.low == (0.0 if check.allow_zero else value / 10)


@pytest.mark.parametrize("name, given_range, words", [
    ("controller.c1", None, "a slider shows one number or a flag, and this parameter is "
                            r"\[30.0, 40.0, 20.0\]; name one entry of it"),
    ("controller.nope", None,
     "unknown parameter 'controller.nope': controller has no field 'nope'"),
    ("controller.contact_selection.dwell", None,
     "unknown parameter 'controller.contact_selection.dwell': controller.contact_selection "
     "has no field 'dwell' \\(or is None"),
    ("obstacles[7].stiffness", None, r"obstacles has 2 entries, no entry \[7\]"),
    ("controller.c1[2]", (5.0, 5.0), r"parameters\['controller.c1\[2\]'\] = \(5.0, 5.0\): give "
                                     r"finite bounds"),
    ("controller.c1[2]", "wide", "give None .*, \\(low, high\\), or a list"),
    ("controller.c1[2]", (50.0, 80.0), "the scenario's value 20.0 is outside the range "
                                       r"\[50, 80\]"),
])
def test_a_parameter_no_slider_can_show_is_refused_in_one_line(name, given_range, words):
    with pytest.raises(ParameterError, match=words) as err:
        range_of(THESIS, name, given_range)
    one_line(err)


def test_nice_ticks_cover_the_data_in_round_steps():
    ticks = nice_ticks(-47.3, 3.2)
    assert ticks[0] <= -47.3 and ticks[-1] >= 3.2
    assert np.allclose(np.diff(ticks), 20.0)              # 50.5 / 4 = 12.6, rounded up to 20


# ---------------------------------------------------------------------------- runner
def test_the_runner_serves_the_newest_request_and_drops_those_it_replaced():
    """A drag: requests 2..20 arrive while request 1 runs; only the last of them runs next."""
    started, release, served = threading.Event(), threading.Event(), []

    def job(request):
        served.append(request)
        started.set()
        release.wait(30)

    runner = LatestRunner(job, debounce=0.0)
    runner.submit(1)
    assert started.wait(30)
    for request in range(2, 21):
        runner.submit(request)
    release.set()
    assert runner.wait(30)
    runner.close()
    assert served == [1, 20] and runner.served == 2 and not runner.busy


def test_a_failing_job_is_kept_and_the_runner_goes_on():
    def job(request):
        if request == "bad":
            raise RuntimeError("boom")

    runner = LatestRunner(job, debounce=0.0)
    runner.submit("bad")
    runner.wait(30)
    assert str(runner.failure) == "boom"
    runner.submit("good")
    assert runner.wait(30) and runner.served == 2
    runner.close()


# ---------------------------------------------------------------------------- session
def test_the_constant_law_keeps_the_gains_and_drops_the_schedule():
    constant = constant_law(scenarios.thesis(contact_aware=True)).controller
    assert to_jsonable(constant) == to_jsonable(scenarios.thesis(variable_c2=False).controller)


SESSION = Session(THESIS, ["controller.c2_bar[2]", "controller.leakage", "variable_c2",
                           "controller.variable_c2.selection[1]", "seed", "payload_mass",
                           "simulation.integrator", "obstacles[0].stiffness"])


@settings(max_examples=60, derandomize=True, deadline=None)
@given(name=st.sampled_from(sorted(SESSION.ranges)),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10),
                       st.booleans(), st.none(), st.text(max_size=5),
                       st.sampled_from(["rk4", "1", "true"])))
def test_any_value_is_set_as_given_or_refused_in_one_line(name, value):
    """Whatever a slider or a caller hands the panel, the scenarios carry exactly that value
    (no coercion: "1" is no number, 1 no flag), or the change is a one-line ParameterError
    naming the parameter."""
    try:
        main, other = SESSION.scenarios({name: value})
    except ParameterError as err:
        assert "\n" not in str(err) and name.split("[")[0].split(".")[-1] in str(err)
        return
    from hybrid_impedance.experiments.sweep.parameters import get_parameter

    shown = get_parameter(main.to_dict(), name)
    assert shown == value and type(shown) is type(value) or (
        isinstance(value, int) and not isinstance(value, bool) and shown == float(value))


def test_a_change_applies_to_the_comparison_where_the_field_is_there():
    session = Session("thesis", ["controller.c1[2]", "controller.variable_c2.eta[0]"],
                      horizon=0.5)
    assert list(session.not_applied) == ["controller.variable_c2.eta[0]"]
    assert "controller.variable_c2 is None" in session.not_applied[
        "controller.variable_c2.eta[0]"]
    main, other = session.scenarios({"controller.c1[2]": 25.0,
                                     "controller.variable_c2.eta[0]": 50.0})
    assert main.controller.c1[2] == other.controller.c1[2] == 25.0
    assert main.controller.variable_c2.eta[0] == 50.0 and other.controller.variable_c2 is None
    assert main.simulation.duration == other.simulation.duration == 0.5


@pytest.mark.parametrize("options, words", [
    ({"horizon": 0.0}, "horizon must be a number of seconds > 0, got 0.0"),
    ({"horizon": "3"}, "horizon must be a number of seconds > 0, got '3'"),
    ({"horizon": float("nan")}, "horizon must be a number of seconds > 0, got nan"),
    ({"compare": 42}, "explore takes a Scenario, a ScenarioSpec, a catalogue name .* got int"),
    ({"compare": "nope"}, "unknown catalogue scenario 'nope'; known: \\['thesis', 'wall'\\]"),
    ({"parameters": []}, "parameters is empty: name at least one"),
    ({"parameters": "payload_mass"}, "parameters must be a list of dotted names or a dict"),
])
def test_a_bad_option_is_refused_in_one_line(options, words):
    arguments = {"parameters": ["payload_mass"], **options}
    with pytest.raises(ParameterError, match=words) as err:
        Session(THESIS, **arguments)
    one_line(err)


def test_a_baseline_cannot_be_compared_to_its_constant_law():
    from hybrid_impedance.control.baselines import CartesianImpedanceParams

    baseline = THESIS.replace(controller=CartesianImpedanceParams(scenarios.THESIS_IMPEDANCE))
    with pytest.raises(ParameterError, match="the constant law is ABSMC-PID's constant c_2, "
                                             "and this scenario runs CartesianImpedanceParams; "
                                             "give compare=None") as err:
        Session(baseline, ["payload_mass"])
    one_line(err)


# ---------------------------------------------------------------------------- the panel
@pytest.fixture(scope="module")
def panel():
    made = explore("thesis", {"obstacles[0].stiffness": None, "controller.c2_bar[2]": None,
                              "controller.variable_c2.selection[2]": (0.0, 1.0),
                              "controller.c1[2]": (0.5, 400.0)}, horizon=1.0)
    made.wait()
    yield made
    made.close()


def test_a_stiffer_surface_gives_a_larger_impact(panel):
    soft = panel.set("obstacles[0].stiffness", 3_000.0)
    stiff = panel.set("obstacles[0].stiffness", 30_000.0)
    panel.set("obstacles[0].stiffness", 10_000.0)
    for role in ("explored", "comparison"):
        stiffer, softer = (r.figures[role].peak_impact_force_z for r in (stiff, soft))
        assert stiffer > 1.5 * softer


def test_a_larger_c2_gives_more_damping(panel):
    """The mean B_d,z the law realised rises with c̄_2,z, and the arm bounces off the surface
    less (its lift-off time falls)."""
    low = panel.set("controller.c2_bar[2]", 10.0)
    high = panel.set("controller.c2_bar[2]", 40.0)
    panel.set("controller.c2_bar[2]", 20.0)
    assert high.figures["explored"].damping_z > 1.3 * low.figures["explored"].damping_z
    assert (high.figures["explored"].lift_off_time["surface"]
            < low.figures["explored"].lift_off_time["surface"])


def test_the_plot_redraws_and_keeps_the_run_before_the_change_faint(panel):
    panel.set("obstacles[0].stiffness", 5_000.0)
    first = panel.plot_view.value
    panel.set("obstacles[0].stiffness", 20_000.0)
    second = panel.plot_view.value
    assert first != second
    assert "class='explored-before'" in second and "class='comparison'" in second
    assert panel.previous is not None
    assert panel.previous.values["obstacles[0].stiffness"] == 5_000.0
    assert "before the change" in panel.table_view.value


def test_a_drag_runs_its_last_value_and_does_not_queue_a_run_per_value(panel):
    """Twenty values sent as a drag sends them (no wait between): the panel serves the last
    one, having run far fewer than twenty."""
    before = panel.redraws
    slider = panel.sliders["obstacles[0].stiffness"]
    values = np.linspace(5_000.0, 15_000.0, 20)
    for value in values:
        slider.value = float(value)
    last = panel.wait()
    assert last.values["obstacles[0].stiffness"] == values[-1]
    assert panel.redraws - before <= 5
    panel.set("obstacles[0].stiffness", 10_000.0)


def test_a_value_outside_the_slider_is_refused_and_the_panel_keeps_working(panel):
    before = panel.redraws
    with pytest.raises(ParameterError, match=r"controller.c2_bar\[2\] = 1000.0 is outside the "
                                             r"slider's range \[2, 200\]; give explore") as err:
        panel.set("controller.c2_bar[2]", 1000.0)
    one_line(err)
    assert "error: controller.c2_bar[2] = 1000.0 is outside" in panel.status.value
    assert panel.redraws == before
    assert panel.set("controller.c2_bar[2]", 20.0).error is None


def test_a_value_the_scenario_refuses_shows_its_one_line_message(panel):
    shown = panel.plot_view.value
    redraw = panel.set("controller.variable_c2.selection[2]", 0.5)
    assert redraw.error is not None and "\n" not in redraw.error
    assert "selection entries must be 0 or 1, got [0.0, 1.0, 0.5]" in redraw.error
    assert "controller.variable_c2.selection[2]" in redraw.error
    assert panel.plot_view.value == shown                   # the last good run stays on show
    assert "error: " in panel.status.value
    assert panel.set("controller.variable_c2.selection[2]", 0.0).error is None


def test_a_diverging_run_shows_its_message_and_the_panel_keeps_working(panel):
    redraw = panel.set("controller.c1[2]", 400.0)
    assert redraw.error is not None and "\n" not in redraw.error
    assert "simulation diverged at t = " in redraw.error
    assert panel.set("controller.c1[2]", 20.0).error is None


def test_an_unknown_slider_is_refused(panel):
    with pytest.raises(ParameterError, match="the panel has no slider 'seed'; its sliders are"):
        panel.set("seed", 1)


def test_the_saved_settings_are_a_scenario_file(panel, tmp_path):
    panel.folder = tmp_path
    panel.set("obstacles[0].stiffness", 20_000.0)
    path = panel.save("mine.toml")
    assert path == tmp_path / "mine.toml" and "wrote" in panel.status.value
    spec, scenario = load_scenario_file(path)
    assert spec.settings == {"obstacles[0].stiffness": 20_000.0}
    assert scenario.obstacles[0].stiffness == 20_000.0
    assert scenario.simulation.duration == 10.0           # the full length, not the horizon
    assert panel.save("mine.toml") is None                # nothing is overwritten
    assert f"error: {tmp_path / 'mine.toml'} exists" in panel.status.value
    panel.set("obstacles[0].stiffness", 10_000.0)


def test_the_saved_file_names_the_modules_of_the_explored_file(tmp_path):
    """A file whose law is a user's class (``modules``) saves as a file that imports it."""
    explored = tmp_path / "mine.toml"
    explored.write_text('[scenario]\ncatalogue = "thesis"\nmodules = ["user_laws"]\n'
                        'duration = 0.5\n[scenario.set]\n'
                        '"controller" = { type = "test-user-task-pd" }\n')
    session = Session(explored, ["controller.stiffness"], compare=None)
    path = session.save(tmp_path / "saved.toml", {"controller.stiffness": 300.0})
    assert 'modules = ["user_laws"]' in path.read_text()
    spec, scenario = load_scenario_file(path)
    assert spec.modules == ("user_laws",) and spec.arguments == {"duration": 0.5}
    assert scenario.controller.stiffness == 300.0


def test_a_scenario_object_cannot_be_saved_as_a_file(tmp_path):
    session = Session(THESIS, ["payload_mass"], compare=None)
    with pytest.raises(ParameterError, match="a scenario file is a catalogue call with "
                                             "settings: explore a catalogue name") as err:
        session.save(tmp_path / "x.toml", {"payload_mass": 0.5})
    one_line(err)
    assert not (tmp_path / "x.toml").exists()


def test_the_plot_draws_nothing_it_was_not_given():
    svg = ForceTrackingPlot().svg({"explored": None}, {"explored": "x"})
    assert "<polyline" not in svg and svg.startswith("<svg")


@pytest.mark.slow
def test_the_saved_file_runs_on_the_command_line(panel, tmp_path):
    panel.folder = tmp_path
    panel.set("obstacles[0].stiffness", 20_000.0)
    path = panel.save("explored.toml")
    panel.set("obstacles[0].stiffness", 10_000.0)
    run = subprocess.run([sys.executable, "-m", "hybrid_impedance", "run", str(path),
                          "--duration", "0.3", "--no-plots", "--no-replay", "--engine", "auto",
                          "--out", str(tmp_path / "out")], capture_output=True, text=True,
                         timeout=600)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "out" / "variable.npz").is_file()
    assert "explored.toml" in run.stdout


def test_the_full_length_button_runs_the_whole_scenario():
    made = explore(scenarios.thesis(duration=1.5), ["payload_mass"], compare=None, horizon=0.5)
    try:
        assert math.isclose(made.wait().duration, 0.5)
        assert math.isclose(made.run_full_length().duration, 1.5)
    finally:
        made.close()


def test_a_run_of_a_scenario_seen_recently_is_shown_again_without_running():
    """η along x does not apply to the constant law: its run is the one before; dragging c̄_2
    back to a value it had shows both runs of then."""
    made = explore("thesis", ["controller.variable_c2.eta[0]", "controller.c2_bar[2]"],
                   horizon=0.5)
    try:
        assert made.wait().reused == []
        eta = made.set("controller.variable_c2.eta[0]", 50.0)
        assert eta.reused == ["comparison"]
        assert made.set("controller.c2_bar[2]", 30.0).reused == []
        back = made.set("controller.c2_bar[2]", 20.0)
        assert back.reused == ["explored", "comparison"] and back.figures == eta.figures
        assert back.figures["explored"] is eta.figures["explored"]         # not measured again
    finally:
        made.close()


def test_explore_is_a_package_name():
    import hybrid_impedance

    assert hybrid_impedance.explore is explore and "explore" in hybrid_impedance.__all__



# ---------------------------------------------------------------------------- the page
@pytest.mark.slow
def test_the_panel_as_a_page_redraws_when_its_slider_is_dragged(tmp_path):
    """Voilà serves notebook 07 on 127.0.0.1; headless Chromium drags the first slider; the
    plot's line in the DOM and the pixels of the plot's region change, the slider's readout
    moves, and every request the page made went to that server."""
    import shutil

    if shutil.which("chromium") is None:
        if os.environ.get("CI"):
            pytest.fail("CI must have chromium (.ci/run installs it)", pytrace=False)
        pytest.skip("no chromium")
    import voila  # noqa: F401  (the test extra has voila and websocket-client)
    import websocket  # noqa: F401
    from explore_page import drive

    shot = os.environ.get("HI_EXPLORE_SCREENSHOT")
    report = drive(tmp_path, Path(shot) if shot else tmp_path / "page.png")
    before, after = report["points"]
    assert before and after and before != after
    assert report["readout"][0] != report["readout"][1]
    assert report["changed_pixels"] > 500, report["changed_pixels"]
    local = (report["url"].rstrip("/"), report["url"].replace("http", "ws", 1).rstrip("/"),
             "data:", "blob:", "about:")
    assert report["requests"] and all(url.startswith(local) for url in report["requests"]), [
        url for url in report["requests"] if not url.startswith(local)]


@pytest.mark.slow
def test_the_viewer_replays_each_change_in_a_local_meshcat_server():
    made = explore(scenarios.thesis(duration=0.5), ["payload_mass"], horizon=0.5, viewer=True)
    try:
        redraw = made.set("payload_mass", 1.0)
        assert redraw.error is None and "viewer" in redraw.timings
        assert f"<iframe src='{made._viewer.url}'" in made.viewer_view.value
        assert made._viewer.url.startswith("http://127.0.0.1:")
    finally:
        made.close()
    assert made._viewer.process.poll() is not None          # the server is stopped


def test_the_table_has_no_damping_along_z_for_a_task_without_z():
    """On the joint task ``damping_d`` is per joint: its third column is q3's, not z's."""
    from engine_helpers import on_joints

    from hybrid_impedance.present.explore.figures import figures

    scenario = on_joints(scenarios.thesis(duration=0.05), "absmc-pid")
    result = scenario.run(engine="python")
    assert result.task_axes == ("q1", "q2", "q3") and result.diagnostics["damping_d"].shape[1] == 3
    assert figures(result, scenario.controller).damping_z is None
    wall = scenarios.thesis(duration=0.05)
    assert figures(wall.run(engine="python"), wall.controller).damping_z is not None
