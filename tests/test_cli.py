"""The command line: files written, metrics.json contract, clear errors."""

import json
import os
import stat
import subprocess
import sys

import numpy as np
import pytest

from hybrid_impedance import SimulationResult
from hybrid_impedance.present.cli import main

KEYS = ["peak_force", "peak_impact_force_z", "torque_norm", "torque_tv", "torque_rms",
        "sample_period", "tracking_rms_free"]


def test_run_thesis_writes_results_metrics_and_plots(tmp_path, capsys):
    assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "0.5"]) == 0
    table = capsys.readouterr().out
    assert "peak z impact force (N)" in table and "26 / 52" in table
    m = json.loads((tmp_path / "metrics.json").read_text())
    for kind in ("variable", "constant"):
        assert all(k in m[kind] for k in KEYS)
        assert m[kind]["sample_period"] == 0.001
        r = SimulationResult.load(tmp_path / f"{kind}.npz")
        assert len(r) == 500
        np.testing.assert_allclose(m[kind]["torque_rms"], np.sqrt((r.tau ** 2).mean(0)))
    assert m["impact_ratio_z"] == m["variable"]["peak_impact_force_z"] / \
        m["constant"]["peak_impact_force_z"]
    assert len(list(tmp_path.glob("*.png"))) >= 4


def test_bad_duration_is_a_clear_error(tmp_path, capsys):
    assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "-1"]) == 1
    assert capsys.readouterr().err == (
        "hybrid-impedance run: error: argument --duration: must be a finite number > 0, got -1; "
        "see 'hybrid-impedance run --help'\n")


def test_run_thesis_contact_aware_writes_the_same_files_and_keys_against_the_constant_law(
        tmp_path, capsys):
    plain, aware = tmp_path / "plain", tmp_path / "aware"
    assert main(["run", "thesis", "--out", str(plain), "--duration", "0.4"]) == 0
    assert main(["run", "thesis", "--contact-aware", "--out", str(aware), "--duration",
                 "0.4"]) == 0
    table = capsys.readouterr().out
    assert "contact-aware" in table and "impact ratio z (aware/const)" in table
    m, reference = (json.loads((d / "metrics.json").read_text()) for d in (aware, plain))
    assert set(reference) <= set(m) and {"literal_variable", "impact_ratio_z_literal"} <= set(m)
    for kind in ("variable", "constant"):
        assert set(m[kind]) == set(reference[kind])
    plain_files = {p.name for p in plain.iterdir()} - {"variable.npz", "variable.json"}
    assert plain_files | {"first_contact.png", "contact-aware.npz", "contact-aware.json"} == \
        {p.name for p in aware.iterdir()}
    assert (aware / "first_contact.png").stat().st_size > 10_000
    assert "contact-aware</div>" in (aware / "replay.html").read_text()     # the legend
    # the "variable" key of metrics.json is the contact-aware law, saved under its own name;
    # the ratio is contact-aware / constant
    controller = SimulationResult.load(aware / "contact-aware.npz").metadata["scenario"][
        "controller"]
    assert controller["contact_selection"] is not None and controller["approach"] is not None
    assert m["constant"] == reference["constant"]
    assert m["impact_ratio_z"] == m["variable"]["peak_impact_force_z"] / \
        m["constant"]["peak_impact_force_z"]
    assert m["impact_ratio_z_literal"] == pytest.approx(reference["impact_ratio_z"])
    assert m["impact_ratio_z"] < m["impact_ratio_z_literal"]


def test_run_wall_contact_aware_on_any_arm(tmp_path):
    assert main(["run", "wall", "--robot", "cool_arm_3dof", "--contact-aware", "--out",
                 str(tmp_path), "--duration", "0.8"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["scenario"]["contact_aware"] is True and (tmp_path / "first_contact.png").exists()
    assert m["variable"]["impacts"]["table"]["intended_face"] == "+z"
    assert m["variable"]["first_contact_time_z"] is not None


# ---------------------------------------------------------------------- at the boundary
HEAVY = ("numpy", "pinocchio", "matplotlib", "meshcat", "pandas", "trimesh", "scipy")


def _cli(*argv: str) -> subprocess.CompletedProcess:
    """The command line in a fresh interpreter, reporting which heavy modules it loaded."""
    code = ("import sys\nfrom hybrid_impedance.present.cli import main\nrc = main(sys.argv[1:])\n"
            f"print('loaded:', sorted(m for m in {HEAVY!r} if m in sys.modules))\n"
            "sys.exit(rc)")
    return subprocess.run([sys.executable, "-c", code, *argv], capture_output=True, text=True,
                          timeout=120)


@pytest.mark.parametrize(("argv", "message"), [
    (["run", "thesis", "--robot", "ur5", "--pose", "--ee-frame", "foo"],
     "hybrid-impedance run: error: --robot, --ee-frame, --pose apply to 'run wall' only, not to "
     "'run thesis' (the COOL arm); drop them"),
    (["run", "wall", "--blend", "1"],
     "hybrid-impedance run: error: --blend applies to 'run thesis' only, not to 'run wall' (it "
     "always blends in over 1 s); drop it"),
    (["compare", "engines", "--engine", "compiled", "--out", "x"],
     "hybrid-impedance compare: error: --engine applies to 'compare joint-space' and 'compare "
     "contact' only, not to 'compare engines' (it runs each plant on its own engine); drop it"),
    (["compare", "joint-space", "--blend", "1", "--out", "x"],
     "hybrid-impedance compare: error: --blend applies to 'compare contact' and 'compare "
     "engines' only, not to 'compare joint-space'; drop it"),
    (["run", "wall", "--robot", "pamda"],
     "hybrid-impedance run: error: --robot pamda: no such URDF file, bundled arm or fixed-base "
     "example-robot-data arm; did you mean panda? 'hybrid-impedance robots' lists the arms the "
     "wall scenario fits"),
    (["run", "thesis", "--tpyo"],
     "hybrid-impedance: error: unrecognized arguments: --tpyo; see 'hybrid-impedance --help'"),
    (["run", "thesis", "--payload", "-1"],
     "hybrid-impedance run: error: argument --payload: must be a finite number >= 0, got -1; "
     "see 'hybrid-impedance run --help'"),
])
def test_bad_arguments_are_one_line_with_status_1_before_any_heavy_import(argv, message):
    run = _cli(*argv)
    assert run.returncode == 1
    assert run.stderr == message + "\n"
    assert run.stdout == "loaded: []\n"


def test_help_states_the_defaults_without_markup_and_loads_nothing_heavy():
    for argv in (["--help"], ["run", "--help"], ["compare", "--help"], ["sweep", "--help"]):
        run = _cli(*argv)
        assert run.returncode == 0 and run.stdout.endswith("loaded: []\n"), run.stderr
        assert ":func:" not in run.stdout and "``" not in run.stdout
    text = " ".join(_cli("run", "--help").stdout.split())
    assert "(default: panda;" in text and "(default: ./out)" in text
    assert ("(default: 10 for thesis, 5 for wall, the file's for FILE.toml, which this "
            "overrides)") in text


def test_the_sweep_help_states_the_studys_default_bound():
    from hybrid_impedance.experiments.sweep.study_file import MAX_POINTS
    from hybrid_impedance.present.cli import sweep

    assert sweep.MAX_POINTS == MAX_POINTS


def test_messages_speak_flags_at_the_command_line():
    """The command words each keyword argument an error names as its own flag, where it has
    that option; the library's message says the keyword."""
    import argparse

    from hybrid_impedance.model.errors import Argument, ResourceLimitError, UnsupportedError
    from hybrid_impedance.model.resources import check_memory
    from hybrid_impedance.plant.simulation import DURATION
    from hybrid_impedance.present.cli._common import flag_words

    refused = UnsupportedError("the compiled engine cannot run 'x': y; use ",
                               Argument("engine", "python"), " (or ",
                               Argument("engine", "auto", "'auto'"),
                               ", which falls back to it)", field="engine", value="compiled")
    words = flag_words(argparse.Namespace(engine="compiled", memory_limit=None, duration=None))
    assert str(refused) == ("the compiled engine cannot run 'x': y; use engine='python' (or "
                            "'auto', which falls back to it)")
    assert refused.worded(words) == (
        "the compiled engine cannot run 'x': y; use --engine python (or --engine auto, which "
        "falls back to it)")
    assert (refused.field, refused.value) == ("engine", "compiled")
    with pytest.raises(ResourceLimitError) as caught:
        check_memory("a run of 9 s", 3e9, ("shorten ", DURATION, " or raise control_dt"), 1e9)
    assert caught.value.worded(words) == (
        "a run of 9 s needs about 2.79 GiB, above the limit of 954 MiB (the given limit); shorten "
        "--duration or raise control_dt, or raise the limit with HI_MEMORY_LIMIT (e.g. "
        "HI_MEMORY_LIMIT=8G) or --memory-limit")
    assert str(caught.value).endswith("; shorten the duration or raise control_dt, or raise "
                                      "the limit with HI_MEMORY_LIMIT (e.g. HI_MEMORY_LIMIT=8G) "
                                      "or memory_limit")
    assert caught.value.worded(flag_words(argparse.Namespace())) == str(caught.value)


def test_robots_lists_the_arms_the_wall_scenario_fits(capsys):
    assert main(["robots", "--why"]) == 0
    out = capsys.readouterr().out
    rows = {line.split()[0]: line.split()[1:] for line in out.split("\n\n")[0].splitlines()[2:]}
    assert rows["panda"] == ["yes", "yes"] and rows["tiago_pro"] == ["yes", "yes"]
    assert "  panda_collision (run wall --pose): with the default gains and the variable c_2 the " \
           "run diverges: simulation diverged at t = 2.3220 s" in out
    assert "double_pendulum" not in rows and "talos" not in rows     # 2 joints; free-floating
    assert not {"bravo7_gripper", "baxter", "talos_arm"} & set(rows)   # payload, saturation
    assert ("  bravo7_gripper: bravo7_gripper+0.5kg: with the 0.5 kg payload the gravity torque "
            "at the start pose is 1.23x the effort limit of joint joint2") in out
    assert main(["robots", "--pose"]) == 0
    listed = capsys.readouterr().out
    assert "\nur5 " in listed and "\ntalos_arm " not in listed


def test_a_refused_run_leaves_no_folder_behind(tmp_path, capsys):
    out = tmp_path / "new"
    assert main(["run", "thesis", "--engine", "warp", "--out", str(out)]) == 1
    assert "there is no engine 'warp'" in capsys.readouterr().err
    assert not out.exists()


def test_a_diverged_run_writes_what_it_has_and_says_so(tmp_path, capsys, monkeypatch):
    import dataclasses
    import functools

    from hybrid_impedance.experiments import scenarios

    thesis = scenarios.thesis

    @functools.wraps(thesis)                # its defaults are the catalogue's
    def fragile(variable_c2: bool = True, **options):
        """The thesis scenario with a joint-speed bound its variable run exceeds at once."""
        scenario = thesis(variable_c2, **options)
        if not variable_c2:
            return scenario
        return scenario.replace(simulation=dataclasses.replace(scenario.simulation,
                                                               max_joint_speed=0.5))

    monkeypatch.setattr(scenarios, "thesis", fragile)
    out = tmp_path / "fragile"
    assert main(["run", "thesis", "--duration", "0.3", "--out", str(out), "--no-plots"]) == 1
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("hybrid-impedance run: error:"))
    assert line.startswith("hybrid-impedance run: error: the variable run diverged at t = ")
    assert f"are in {out} (open {out / 'index.html'})" in line
    assert "\nhybrid-impedance run: error:" in "\n" + err.split("\r")[-1]   # progress ended
    figures = json.loads((out / "metrics.json").read_text())
    assert list(figures["diverged"]) == ["variable"]
    partial = SimulationResult.load(out / "variable.npz")
    assert 0 < len(partial) < 300 and np.isfinite(partial.q).all()
    assert len(SimulationResult.load(out / "constant.npz")) == 300
    assert "diverged at t = " in (out / "replay.html").read_text()
    assert 'iframe src="replay.html"' in (out / "index.html").read_text()


def test_a_contact_aware_pairs_diverged_literal_run_is_named_so(tmp_path, capsys, monkeypatch):
    import dataclasses
    import functools

    from hybrid_impedance.experiments import scenarios

    thesis = scenarios.thesis

    @functools.wraps(thesis)
    def fragile(variable_c2: bool = True, **options):
        """The thesis scenario whose literal variable run (not contact-aware) diverges."""
        scenario = thesis(variable_c2, **options)
        if not variable_c2 or options.get("contact_aware"):
            return scenario
        return scenario.replace(simulation=dataclasses.replace(scenario.simulation,
                                                               max_joint_speed=0.5))

    monkeypatch.setattr(scenarios, "thesis", fragile)
    out = tmp_path / "fragile"
    assert main(["run", "thesis", "--contact-aware", "--duration", "0.3", "--out", str(out),
                 "--no-plots", "--no-replay"]) == 1
    err = capsys.readouterr().err
    line = next(x for x in err.splitlines() if x.startswith("hybrid-impedance run: error:"))
    assert line.startswith("hybrid-impedance run: error: the literal variable run diverged at "
                           "t = ")
    assert list(json.loads((out / "metrics.json").read_text())["diverged"]) == ["literal_variable"]
    assert "the literal variable run diverged at t = " in (out / "index.html").read_text()


def test_outputs_follow_the_umask_and_the_index_ties_them_together(tmp_path, capsys):
    old = os.umask(0o022)
    try:
        assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "0.2"]) == 0
    finally:
        os.umask(old)
    for name in ("variable.npz", "variable.json", "metrics.json", "replay.html", "index.html",
                 "forces.png"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o644, name
    page = (tmp_path / "index.html").read_text()
    assert all(f'src="{p.name}"' in page for p in tmp_path.glob("*.png"))
    assert "peak z impact force (N)" in page and 'iframe src="replay.html"' in page


def test_no_plots_and_no_replay_skip_those_files(tmp_path, capsys):
    assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "0.1", "--no-plots",
                 "--no-replay"]) == 0
    assert {p.name for p in tmp_path.iterdir()} == {
        "variable.npz", "variable.json", "constant.npz", "constant.json", "metrics.json",
        "index.html"}


def test_the_first_sweep_estimate_waits_for_a_pace(capsys, monkeypatch):
    from hybrid_impedance.present import text
    from hybrid_impedance.present.cli.sweep import _Progress

    monkeypatch.setattr(sys.stderr, "isatty", lambda: True)   # drawn in place, as on a terminal
    monkeypatch.setattr(text._Line, "open", False)     # restored after: the line is left open
    progress = _Progress(width=10)
    progress(1, 4, {"status": "ok"})
    assert capsys.readouterr().err.endswith("1/4 runs  0 not ok  estimating the time left ")
    progress(2, 4, {"status": "error"})
    assert "2/4 runs  1 not ok  0m00s left" in capsys.readouterr().err



def test_progress_in_a_log_is_lines_at_most_every_ten_seconds(monkeypatch):
    """Written to a file or a pipe, progress is whole lines (no carriage returns): the first of
    each progress at once, then at most one per LOG_EVERY seconds, and the last always."""
    import io
    import math

    from hybrid_impedance.present import text

    clock = [1000.0]
    monkeypatch.setattr(text.time, "monotonic", lambda: clock[0])
    monkeypatch.setattr(text._Line, "logged", -math.inf)
    log = io.StringIO()
    for second, percent in ((0, 0), (4, 40), (11, 60), (12, 80), (13, 100)):
        clock[0] = 1000.0 + second
        text.progress_line(f"  run {percent:3d} %", percent == 100, log)
    text.progress_line("  next   0 %", False, log)           # a new progress: shown at once
    assert text.LOG_EVERY == 10.0
    assert log.getvalue() == "run   0 %\nrun  60 %\nrun 100 %\nnext   0 %\n"
