"""No silent coercion: strings, flags and floats where a field asks for something else are
errors, grid counts are never truncated, a swept field the engine does not read is refused,
the posture is validated, MuJoCo contacts MuJoCo cannot integrate are refused, and a blend
longer than the run is refused."""

from __future__ import annotations

import copy

import pytest
from sweep_helpers import CountingExecutor

from hybrid_impedance import ParameterError, Scenario
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, load_study, run_study
from hybrid_impedance.experiments.sweep.parameters import set_parameters
from hybrid_impedance.plant.mujoco import MujocoSettings
from hybrid_impedance.plant.mujoco.settings import solref_problem
from hybrid_impedance.present.cli import main

BASE = scenarios.thesis(duration=0.05).to_dict()


def _changed(path: tuple, value) -> dict:
    data = copy.deepcopy(BASE)
    node = data
    for key in path[:-1]:
        node = node[key]
    node[path[-1]] = value
    return data


COERCIONS = {
    'a flag among gains': (('controller', 'c1', 0), True,
        'scenario.controller.c1 must be a number or numbers, got True in '
        '[True, 40.0, 20.0]'),
    'a string among gains': (('controller', 'c2_bar', 1), '40',
        "scenario.controller.c2_bar must be a number or numbers, got '40' in "
        "[20.0, '40', 20.0]"),
    'a string inertia': (('controller', 'inertia_estimate', 0, 0), '2.5',
        'scenario.controller.inertia_estimate must be a number or numbers, got '
        "'2.5' in [['2.5', 0.0, 0.0], [0.0, 2.5, 0.0], [0.0, 0.0, 10.0]]"),
    'a flag in the schedule': (('controller', 'variable_c2', 'eta', 0), False,
        'scenario.controller.variable_c2.eta must be a number or numbers, got '
        'False in [False, 1.0, 1.0]'),
    'a string reference': (('reference', 'offset', 0), '0.5',
        "scenario.reference.offset[0] must be a number, got '0.5'"),
    'a flag in q0': (('q0',), [True, 0.9, -1.2],
        'scenario.q0[0] must be a number, got True'),
    'a string in an obstacle': (('obstacles', 0, 'center', 2), '0.3',
        "scenario.obstacles[0].center[2] must be a number, got '0.3'"),
    'a flag in solref': (('mujoco', 'solref', 0), True,
        'scenario.mujoco.solref[0] must be a number, got True'),
    'a string duration': (('simulation', 'duration'), '10',
        "scenario.simulation.duration must be a number, got '10'"),
    'a float seed': (('simulation', 'seed'), 1.5,
        'scenario.simulation.seed must be a whole number, got 1.5'),
    'an integral float seed': (('simulation', 'seed'), 2.0,
        'scenario.simulation.seed must be a whole number, got 2.0'),
    'a flag seed': (('simulation', 'seed'), True,
        'scenario.simulation.seed must be a whole number, got True'),
    'a number as a flag': (('torque_limits',), 1,
        'scenario.torque_limits must be true or false, got 1'),
    'a string noise': (('sensors', 'force_noise'), '0',
        "scenario.sensors.force_noise must be a number, got '0'"),
    'a string posture': (('controller', 'posture'), ['a', 'b', 'c'],
        "scenario.controller.posture[0] must be a number, got 'a'"),
    'a NaN posture': (('controller', 'posture'), [0.0, float("nan"), 0.0],
        'scenario.controller.posture[1] must be a finite number, got nan'),
    'a posture as a table': (('controller', 'posture'), [[0.0, 1.0]],
        'scenario.controller.posture[0] must be a number, got [0.0, 1.0]'),
}


@pytest.mark.parametrize("case", COERCIONS)
def test_a_value_of_the_wrong_kind_is_an_error_not_converted(case):
    path, value, message = COERCIONS[case]
    with pytest.raises(ParameterError) as caught:
        Scenario.from_dict(_changed(path, value))
    assert str(caught.value) == message


def test_a_posture_of_another_arm_is_refused_when_the_controller_is_built():
    scenario = scenarios.thesis(duration=0.05)
    wrong = scenario.replace(controller=scenario.controller.__class__(
        **{**vars(scenario.controller), "posture": (0.0,) * 7}))
    with pytest.raises(ParameterError) as caught:
        wrong.build()
    assert str(caught.value) == "posture has 7 entries; cool_arm_3dof has 3 joint positions"


# ---------------------------------------------------------------------- grids and sweeps
def _study_text(tmp_path, grid: str, extra: str = "") -> str:
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "a"\n'
                    f"{extra}[sweep.grid]\n{grid}\n")
    return str(path)


GRIDS = {
    "a float count": ('seed = { linspace = [0, 10, 2.5] }',
                      "sweep 'a' grid 'seed': linspace = [0, 10, 2.5]: the number of values must "
                      "be an integer, got 2.5"),
    "an integral float count": ('duration = { geomspace = [0.01, 0.1, 3.0] }',
                                "sweep 'a' grid 'duration': geomspace = [0.01, 0.1, 3.0]: the "
                                "number of values must be an integer, got 3.0"),
    "a flag count": ('duration = { linspace = [0.01, 0.1, true] }',
                     "sweep 'a' grid 'duration': linspace = [0.01, 0.1, True]: the number of "
                     "values must be an integer, got True"),
    "a string bound": ('duration = { linspace = ["0", 0.1, 3] }',
                       "sweep 'a' grid 'duration': linspace = ['0', 0.1, 3]: the bounds must be "
                       "finite numbers, got '0'"),
    "float seeds": ("seed = [1.0, 2.0]", "sweep 'a': parameter 'seed' must be an integer, got "
                                         "1.0"),
    # a flag start ran seeds 1 and 2; a float or string stop, a zero step and a count beyond
    # C's ssize_t were Python's own words ("'float' object cannot be interpreted as an
    # integer", "Python int too large to convert to C ssize_t")
    "a flag range start": ("seed = { range = [true, 3] }",
                           "sweep 'a' grid 'seed': range = [True, 3]: start, stop and step "
                           "must be integers, got True"),
    "a float range stop": ("seed = { range = [0, 2.0] }",
                           "sweep 'a' grid 'seed': range = [0, 2.0]: start, stop and step must "
                           "be integers, got 2.0"),
    "a zero range step": ("seed = { range = [0, 3, 0] }",
                          "sweep 'a' grid 'seed': range = [0, 3, 0]: the step must not be 0"),
    "four range values": ("seed = { range = [0, 3, 1, 1] }",
                          "sweep 'a' grid 'seed': range = [0, 3, 1, 1]: give [start, stop] or "
                          "[start, stop, step], got 4 values"),
    "a range beyond ssize_t": ("seed = { range = [0, 100000000000000000000] }",
                               "sweep 'a' grid 'seed': range = [0, 100000000000000000000] gives "
                               "100,000,000,000,000,000,000 values, more than max_points = "
                               "100,000: use fewer, or raise the limit (Study(max_points=...), "
                               "max_points = N in the study file, --max-points N on the "
                               "command line)"),
}


@pytest.mark.parametrize("case", GRIDS)
def test_a_grid_is_never_truncated_or_coerced(tmp_path, case):
    grid, message = GRIDS[case]
    with pytest.raises(ParameterError) as caught:
        load_study(_study_text(tmp_path, grid)).points()
    assert str(caught.value) == message


@pytest.mark.parametrize("extra, message", [
    ("samples = true\n[sweep.random]\nseed = { integers = [0, 5] }\n",
     "sweep 'a': samples must be an integer >= 0, got True"),
    ('samples = 2\nrandom_seed = "x"\n[sweep.random]\nseed = { integers = [0, 5] }\n',
     "sweep 'a': random_seed must be an integer >= 0, got 'x'"),
    ("samples = 2\n[sweep.random]\nseed = { integers = [0.5, 5] }\n",
     "sweep 'a' random 'seed': integers = [0.5, 5]: integers needs integer bounds [low, high), "
     "got [0.5, 5]"),
    ('samples = 2\n[sweep.random]\nduration = { uniform = ["0.01", 0.1] }\n',
     "sweep 'a' random 'duration': uniform = ['0.01', 0.1]: uniform needs numbers [low, high], "
     "got ['0.01', 0.1]"),
])
def test_random_sweeps_refuse_coerced_values(tmp_path, extra, message):
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "a"\n'
                    + extra)
    with pytest.raises(ParameterError) as caught:
        load_study(path)
    assert str(caught.value) == message


@pytest.mark.parametrize("engine, parameter", [("python", "mujoco.friction"),
                                               ("python", "mujoco.solref[0]")])
def test_a_swept_field_the_engine_does_not_read_is_refused(engine, parameter):
    values = {"mujoco.friction": [0.5, 1.0], "mujoco.solref[0]": [0.01, 0.02]}[parameter]
    study = Study(scenarios.thesis(duration=0.05), (Sweep("s", grid={parameter: values}),))
    with CountingExecutor() as pool, pytest.raises(ParameterError) as caught:
        run_study(study, executor=pool, engine=engine)
    assert str(caught.value) == (f"sweep 's' varies {parameter!r}, which the {engine} engine "
                                 "does not read: every point would run the same; sweep it on "
                                 "an engine that reads it or remove it from the study")
    assert pool.submitted == 0


def test_the_command_line_refuses_a_sweep_the_engine_ignores_in_one_line(tmp_path, capsys):
    path = _study_text(tmp_path, "\"mujoco.friction\" = [0.5, 1.0]")
    assert main(["sweep", path, "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        "hybrid-impedance sweep: error: sweep 'a' varies 'mujoco.friction', which the python "
        "engine does not read: every point would run the same; sweep it on an engine that reads "
        "it or remove it from the study")


# ---------------------------------------------------------------------- MuJoCo and blends
@pytest.mark.parametrize("solref, dt, message", [
    ((1e-6, 1.0), 5e-5, "mujoco.solref time constant 1e-06 s is shorter than two MuJoCo steps "
                        "(2 x simulation.physics_dt = 0.0001 s), which MuJoCo would silently "
                        "use instead; give at least that, or lower simulation.physics_dt"),
    ((-1e300, -1.0), 5e-5, "mujoco.solref (-stiffness, -damping) = [-1e+300, -1.0] is stiffer "
                           "than MuJoCo can integrate at simulation.physics_dt = 5e-05 s (at "
                           "most stiffness 1e+08, damping 2e+04); give a softer contact or "
                           "lower simulation.physics_dt"),
    ((-1e4, -1e9), 5e-5, "mujoco.solref (-stiffness, -damping) = [-10000.0, -1000000000.0] is "
                         "stiffer than MuJoCo"),
])
def test_a_contact_mujoco_cannot_integrate_is_refused(solref, dt, message):
    reason = solref_problem(MujocoSettings(solref=solref).solref, dt)
    assert reason is not None and reason.startswith(message)
    assert solref_problem((2 * dt, 1.0), dt) is None                  # two steps: fine


def test_a_blend_longer_than_the_run_is_refused_in_one_line(tmp_path, capsys):
    assert main(["run", "thesis", "--duration", "0.05", "--blend", "1e300", "--out",
                 str(tmp_path)]) == 1
    assert capsys.readouterr().err == (
        "hybrid-impedance run: error: --blend 1e+300 s is longer than the run (0.05 s): the "
        "reference would still be blending in when it ends; give a blend of at most "
        "--duration, or 0 for none\n")
    assert not any(tmp_path.iterdir())


def test_set_parameters_refuses_the_same_kinds_by_dotted_name():
    base = scenarios.thesis(duration=0.05)
    for name, value, message in (("seed", 1.0, "parameter 'seed' must be an integer, got 1.0"),
                                 ("duration", "1", "parameter 'duration' must be a number, got "
                                                   "'1'"),
                                 ("controller.c1[0]", True, "parameter 'controller.c1[0]' must "
                                                            "be a number or a list, got True")):
        with pytest.raises(ParameterError) as caught:
            set_parameters(base, {name: value})
        assert str(caught.value) == message


# ---------------------------------------------------------------------- files and flags
def _scenario_file(tmp_path, arguments: str, settings: str = "") -> str:
    path = tmp_path / "scenario.toml"
    path.write_text(f'[scenario]\ncatalogue = "thesis"\nduration = 0.02\n{arguments}\n'
                    f"[scenario.set]\n{settings}\n")
    return str(path)


@pytest.mark.parametrize("argument, message", [
    ('contact_aware = "false"', "[scenario].contact_aware must be true or false, got 'false'"),
    ("contact_aware = 0", "[scenario].contact_aware must be true or false, got 0"),
    ('blend = "x"', "[scenario].blend must be a number, got 'x'"),
    ("seed = 1.0", "[scenario].seed must be a whole number, got 1.0"),
    ("radius = nan", "[scenario] has no argument(s) ['radius']; known: ['variable_c2', "
                     "'blend', 'duration', 'seed', 'contact_aware']"),
    ("blend = inf", "[scenario].blend must be a finite number, got inf"),
    ("speed = 2", "[scenario] has no argument(s) ['speed']; known: ['variable_c2', 'blend', "
                  "'duration', 'seed', 'contact_aware']"),
])
def test_a_catalogue_argument_in_a_scenario_file_is_read_by_its_type(tmp_path, capsys,
                                                                     argument, message):
    path = _scenario_file(tmp_path, argument)
    assert main(["run", path, "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == f"hybrid-impedance run: error: {path} {message}\n"
    assert not (tmp_path / "out").exists()


def test_a_catalogue_argument_in_a_study_file_is_read_by_its_type(tmp_path):
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\ncontact_aware = "false"\n[[sweep]]\n'
                    'name = "a"\n[sweep.grid]\nseed = [0]\n')
    with pytest.raises(ParameterError) as caught:
        load_study(path)
    assert str(caught.value) == "[base].contact_aware must be true or false, got 'false'"


def test_run_file_takes_duration_and_seed_as_overrides_of_the_file(tmp_path, capsys):
    from hybrid_impedance.plant.result import SimulationResult

    path = _scenario_file(tmp_path, "", "seed = 3")
    out = tmp_path / "out"
    assert main(["run", path, "--duration", "0.01", "--seed", "7", "--no-plots",
                 "--no-replay", "--out", str(out)]) == 0
    for run in ("variable", "constant"):
        simulation = SimulationResult.load(out / f"{run}.npz").info.scenario["simulation"]
        assert (simulation["duration"], simulation["seed"]) == (0.01, 7)


@pytest.mark.parametrize("arguments, settings, words", [
    # the [scenario.set] value won silently (seed 1 and seed 2: the run used 2)
    ("seed = 1", '"simulation.seed" = 2',
     'scenario.seed and scenario.set."simulation.seed" both set simulation.seed'),
    ("", '"simulation.duration" = 0.05',
     'scenario.duration and scenario.set."simulation.duration" both set simulation.duration'),
    ("", "simulation = { duration = 0.05 }",
     "scenario.duration and scenario.set.simulation both set simulation.duration"),
    ("variable_c2 = false", '"controller.variable_c2" = { selection = [0, 1, 0] }',
     'scenario.variable_c2 and scenario.set."controller.variable_c2" both set '
     "controller.variable_c2"),
])
def test_run_file_refuses_a_field_set_by_an_argument_and_by_set(tmp_path, capsys, arguments,
                                                                 settings, words):
    path = _scenario_file(tmp_path, arguments, settings)
    assert main(["run", path, "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == (f"hybrid-impedance run: error: {path}: {words}: a "
                                       "parameter is set in one place only; remove one\n")
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("flag, message", [
    (["--contact-aware"], "--contact-aware does not apply to 'run FILE.toml': write "
                          "contact_aware = true in the file's [scenario] table, or drop the "
                          "flag"),
    (["--blend", "1"], "--blend applies to 'run thesis' and 'run wall' only, not to 'run "
                       "FILE.toml' (the file's [scenario] table says the scenario); drop it"),
])
def test_run_file_refuses_a_flag_the_file_says(tmp_path, capsys, flag, message):
    path = _scenario_file(tmp_path, "")
    assert main(["run", path, *flag, "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == f"hybrid-impedance run: error: {message}\n"


@pytest.mark.parametrize("flag, text, message", [
    ("--seed", "1_0", "not a whole number: '1_0'"),
    ("--seed", "-1", "must be >= 0, got -1"),
    ("--seed", "٣", "not a whole number: '٣'"),
    ("--duration", "inf", "not a number: 'inf' (write it in decimal, e.g. 0.5 or 2e-3)"),
    ("--duration", "1_0", "not a number: '1_0' (write it in decimal, e.g. 0.5 or 2e-3)"),
    ("--lock", "a,,b", "'a,,b' has an empty joint name; give names separated by commas, auto "
                       "or none"),
])
def test_a_flag_value_is_not_coerced(tmp_path, capsys, flag, text, message):
    scenario = "wall" if flag == "--lock" else "thesis"
    assert main(["run", scenario, flag, text, "--out", str(tmp_path / "out")]) == 1
    assert capsys.readouterr().err == (f"hybrid-impedance run: error: argument {flag}: "
                                       f"{message}; see 'hybrid-impedance run --help'\n")


@pytest.mark.parametrize("call, message", [
    (lambda: scenarios.thesis(contact_aware="false"),
     "thesis().contact_aware must be true or false, got 'false'"),
    (lambda: scenarios.thesis(0.0), "thesis().variable_c2 must be true or false, got 0.0"),
    (lambda: scenarios.thesis(duration="1"), "thesis().duration must be a number, got '1'"),
    (lambda: scenarios.wall(locked_joints=5),
     "wall().locked_joints must be a list of strings or a string, got 5"),
    (lambda: scenarios.wall(impedance={"inertia": 1.0}),
     "wall().impedance has no damping, stiffness; give every field without a default "
     "(inertia, damping, stiffness)"),
])
def test_the_catalogue_reads_its_arguments_by_their_annotations(call, message):
    with pytest.raises(ParameterError) as caught:
        call()
    assert str(caught.value) == message


@pytest.mark.parametrize("value", [10**400, [1.0, -(10**309), 1.0]])
def test_a_whole_number_beyond_float64_is_one_line_from_the_python_api(value):
    """``dataclasses.replace(params, c1=10**400)`` was NumPy's raw OverflowError; the file
    path names it too (``scenario.controller.c1 must be a finite number``)."""
    import dataclasses

    with pytest.raises(ParameterError, match=r"^c1 must be finite numbers, got a whole number "
                                             r"beyond float64's range \(about 1\.8e308\)$"):
        dataclasses.replace(scenarios.thesis().controller, c1=value)
