"""A sweep that survives anything: torn and invalid checkpoint lines, two sweeps on one folder,
SIGKILL and Ctrl-C of the main process, absurd point counts, a bad base file."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import pytest
from sweep_helpers import CountingExecutor

from hybrid_impedance import ParameterError
from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, load_study, run_study
from hybrid_impedance.experiments.sweep import study_file as study_module
from hybrid_impedance.experiments.sweep.lock import LOCK
from hybrid_impedance.experiments.sweep.records import REJECTED, load_checkpoint, record_problem
from hybrid_impedance.experiments.sweep.runner import CHECKPOINT, CheckpointWarning
from hybrid_impedance.experiments.sweep.workers import WATCH_PERIOD
from hybrid_impedance.model.errors import FolderInUseError
from hybrid_impedance.present.cli import main

SRC = Path(__file__).resolve().parents[1] / "src"
# SIGINT as a terminal leaves it: a process started in the background by a script (`cmd &`)
# inherits it ignored, and the CLI, rightly, keeps it so
CLI = [sys.executable, "-c", "import signal; "
       "signal.signal(signal.SIGINT, signal.default_int_handler); "
       "from hybrid_impedance.present.cli import main; raise SystemExit(main())", "sweep"]
LONG = 60.0
"""Simulated seconds of a point that is still running when the test stops the sweep."""

needs_proc = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")


def _lines(path: Path) -> list[bytes]:
    return path.read_bytes().splitlines(keepends=True)


def _assert_clean(path: Path, lines: int) -> None:
    """``path`` has ``lines`` complete lines, each a valid record."""
    raw = _lines(path)
    assert len(raw) == lines and all(line.endswith(b"\n") for line in raw)
    assert [record_problem(json.loads(line)) for line in raw] == [None] * lines


# ---------------------------------------------------------------------- checkpoint lines
def test_a_torn_last_line_is_reported_cut_off_and_its_point_run_again(study, tmp_path):
    with CountingExecutor() as pool:
        run_study(study, tmp_path, executor=pool)
    checkpoint = tmp_path / CHECKPOINT
    first, second = _lines(checkpoint)
    checkpoint.write_bytes(first + second[:len(second) // 2])       # a crash mid-write
    with CountingExecutor() as pool, pytest.warns(CheckpointWarning, match="line 2: cut short"):
        out = run_study(study, tmp_path, executor=pool)
    assert [r.line for r in out.rejected] == [2]
    assert pool.submitted == 1 and (out.executed, out.reused) == (1, 1)
    assert (out.table["status"] == "ok").all()
    _assert_clean(checkpoint, 2)
    assert _lines(checkpoint)[0] == first


def test_lines_that_are_not_records_are_reported_by_number_and_run_again(study, tmp_path):
    with CountingExecutor() as pool:
        first = run_study(study, tmp_path, executor=pool)
    checkpoint = tmp_path / CHECKPOINT
    kept, _ = _lines(checkpoint)
    hash_only = json.dumps({"scenario_hash": first.table["scenario_hash"][1], "status": "ok"})
    checkpoint.write_bytes(kept + b'["not", "a", "record"]\n' + hash_only.encode() + b"\n")
    with CountingExecutor() as pool, pytest.warns(CheckpointWarning) as caught:
        out = run_study(study, tmp_path, executor=pool)
    assert [(r.line, r.reason.split(":")[0]) for r in out.rejected] == \
        [(2, "not a record but a JSON list"), (3, "not a record")]
    assert "scenario, error, wall_time" in out.rejected[1].reason
    assert "line 2" in str(caught[0].message) and "line 3" in str(caught[0].message)
    assert pool.submitted == 1 and (out.executed, out.reused) == (1, 1)
    assert out.table["torque_rms_j1"].map(math.isfinite).all()       # no NaN figures trusted
    assert load_checkpoint(checkpoint).runs.keys() == {(key, "python")
                                                       for key in out.table["scenario_hash"]}
    rejected = _lines(tmp_path / REJECTED)                      # kept aside, reported once:
    assert rejected == [b'["not", "a", "record"]\n', hash_only.encode() + b"\n"]
    with CountingExecutor() as pool, warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointWarning)
        again = run_study(study, tmp_path, executor=pool)
    assert pool.submitted == 0 and again.rejected == () and again.reused == 2


@pytest.mark.parametrize("line, reason", [
    (b"\xff\xfe not utf-8\n", "not JSON (UnicodeDecodeError)"),
    (b" \n", "an empty line"),
    (b'{"scenario_hash": "ab{"scenario_hash": "cd"}\n',           # glued to a torn line
     "not JSON (Expecting ',' delimiter, character 23)"),
    (b"[" * 100_000 + b"\n", "not JSON (RecursionError)"),
    (b'"text"\n', "not a record but a JSON str"),
    ({"status": "done"}, "status must be one of ok, diverged, error, got 'done'"),
    ({"scenario_hash": "abc"}, "scenario_hash must be 64 hex digits"),
    ({"scenario_hash": "0" * 64}, "scenario_hash is not the hash of its scenario"),
    ({"peak_force_z": None}, "status 'ok' without the figure(s) peak_force_z"),
    ({"wall_time": True}, "wall_time must be a number"),
])
def test_every_kind_of_bad_line_is_named(checkpoint_lines, tmp_path, line, reason):
    checkpoint = tmp_path / CHECKPOINT
    if isinstance(line, dict):                      # a real record with one field spoiled
        line = (json.dumps({**json.loads(checkpoint_lines[1]), **line}) + "\n").encode()
    checkpoint.write_bytes(checkpoint_lines[0] + line + checkpoint_lines[1])
    loaded = load_checkpoint(checkpoint)
    assert [(r.line, r.reason[:len(reason)]) for r in loaded.rejected] == [(2, reason)]
    assert len(loaded.runs) == 2


# ---------------------------------------------------------------------- the folder's lock
def _study_file(tmp_path: Path, durations: list[float]) -> Path:
    """A study of the thesis scenario, one point per duration (s)."""
    path = tmp_path / "study.toml"
    path.write_text('name = "hardening"\n[base]\nscenario = "thesis"\n'
                    f'duration = 0.05\n[[sweep]]\nname = "d"\n[sweep.grid]\n'
                    f"duration = {json.dumps(durations)}\n")
    return path


def _start(study_file: Path, out: Path, workers: int, log: Path) -> subprocess.Popen:
    """``hybrid-impedance sweep`` in a process group of its own, stderr into ``log``."""
    with log.open("w") as stream:
        return subprocess.Popen([*CLI, str(study_file), "--out", str(out), "--workers",
                                 str(workers)], stdout=subprocess.DEVNULL, stderr=stream,
                                env={**os.environ, "PYTHONPATH": str(SRC)},
                                start_new_session=True)


def _wait_for_runs(process: subprocess.Popen, checkpoint: Path, runs: int = 1,
                   timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while not (checkpoint.is_file() and checkpoint.read_bytes().count(b"\n") >= runs):
        assert process.poll() is None, f"the sweep exited with {process.returncode}"
        assert time.monotonic() < deadline, f"no run recorded in {timeout} s"
        time.sleep(0.02)


def _stat(pid: int) -> list[str] | None:
    """Fields of /proc/PID/stat after the command name (state first), None if gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except (OSError, IndexError):
        return None


def _alive(pid: int) -> bool:
    fields = _stat(pid)
    return fields is not None and fields[0] not in ("Z", "X")      # a zombie has exited


def _children(pid: int) -> list[int]:
    return [int(d) for d in os.listdir("/proc") if d.isdigit()
            and (fields := _stat(int(d))) is not None and int(fields[1]) == pid]


def _group(pgid: int) -> list[int]:
    return [int(d) for d in os.listdir("/proc") if d.isdigit() and int(d) != pgid
            and (fields := _stat(int(d))) is not None and int(fields[2]) == pgid
            and _alive(int(d))]


def _survivors(pids: list[int], timeout: float) -> tuple[list[int], float]:
    """The ``pids`` still alive after at most ``timeout`` s, and the time waited."""
    started = time.monotonic()
    while any(map(_alive, pids)) and time.monotonic() - started < timeout:
        time.sleep(0.01)
    return [p for p in pids if _alive(p)], time.monotonic() - started


def _kill(pids: list[int]) -> None:
    """Clean up after a failed test: SIGKILL the processes it started that survived."""
    for pid in filter(_alive, pids):
        os.kill(pid, signal.SIGKILL)


@pytest.mark.corpus
def test_a_second_sweep_on_the_folder_fails_at_once_naming_the_holder(tmp_path, capsys):
    study_file, out = _study_file(tmp_path, [0.05, LONG]), tmp_path / "out"
    first = _start(study_file, out, 1, tmp_path / "first.log")
    try:
        _wait_for_runs(first, out / CHECKPOINT)
        assert main(["sweep", str(study_file), "--out", str(out), "--workers", "1"]) == 1
        assert first.poll() is None                    # refused while the first still runs
        err = capsys.readouterr().err
        assert f"in use by another sweep (process {first.pid} holds" in err
        assert "wait for it to finish or stop it, or give another output folder" in err
        assert len(_lines(out / CHECKPOINT)) == 1
        with CountingExecutor() as pool, \
                pytest.raises(FolderInUseError, match=f"process {first.pid}"):
            run_study(load_study(study_file), out, executor=pool)
        assert pool.submitted == 0
    finally:
        first.kill()
        first.wait()
    assert (out / LOCK).read_text() == f"{first.pid}\n"     # left behind by the SIGKILL ...
    with CountingExecutor() as pool:                         # ... yet the kernel freed the lock
        again = run_study(Study(scenarios.thesis(duration=0.05),
                                (Sweep("d", grid={"duration": [0.05]}),)), out, executor=pool)
    assert (again.executed, again.reused) == (0, 1) and (out / LOCK).read_text() == ""


# ---------------------------------------------------------------------- stopping the sweep
@pytest.mark.corpus
@needs_proc
def test_sigkill_of_the_main_process_leaves_no_worker_behind(tmp_path):
    study_file, out = _study_file(tmp_path, [0.05, LONG, LONG + 1]), tmp_path / "out"
    sweep = _start(study_file, out, 2, tmp_path / "sweep.log")
    children: list[int] = []
    try:
        _wait_for_runs(sweep, out / CHECKPOINT)
        children = _children(sweep.pid)
        commands = [Path(f"/proc/{p}/cmdline").read_bytes() for p in children]
        assert sum(b"spawn_main" in c for c in commands) == 2         # both workers busy
        assert sum(b"resource_tracker" in c for c in commands) == 1
        sweep.send_signal(signal.SIGKILL)
        sweep.wait()
        left, waited = _survivors(children, timeout=30.0)      # a deadline, on a loaded machine
        assert left == [], f"still running {waited:.2f} s after SIGKILL: {left}"
        assert _group(sweep.pid) == []
    finally:
        sweep.kill()
        _kill(children)


@pytest.mark.corpus
@needs_proc
def test_the_watchdog_alone_ends_a_worker_whose_parent_died(tmp_path):
    """Where there is no parent-death signal (not Linux), the watchdog thread does it."""
    ready = tmp_path / "ready"
    worker = ("import os, time; from hybrid_impedance.experiments.sweep import workers; "
              "workers._die_with_parent = lambda: None; "
              f"workers._bind_to_parent(os.getppid()); open({str(ready)!r}, 'w').close(); "
              "time.sleep(60)")
    parent = subprocess.Popen([sys.executable, "-c", "import subprocess, sys, time; "
                               f"subprocess.Popen([sys.executable, '-c', {worker!r}]); "
                               "time.sleep(60)"], env={**os.environ, "PYTHONPATH": str(SRC)},
                              start_new_session=True)
    children: list[int] = []
    try:
        deadline = time.monotonic() + 60
        while not ready.exists():
            assert time.monotonic() < deadline and parent.poll() is None
            time.sleep(0.02)
        children = _children(parent.pid)
        assert len(children) == 1
        parent.kill()
        parent.wait()
        assert _survivors(children, timeout=20 * WATCH_PERIOD)[0] == []   # loaded machine
    finally:
        parent.kill()
        _kill(children)


@pytest.mark.corpus
@needs_proc
@pytest.mark.parametrize("target", ["process", "group"])
def test_sigint_stops_at_once_keeps_the_finished_runs_and_resumes(tmp_path, target):
    """SIGINT to the main process (``kill -INT``) or to its group (Ctrl-C in a terminal)."""
    study_file, out = _study_file(tmp_path, [0.05, LONG]), tmp_path / "out"
    log = tmp_path / "sweep.log"
    sweep = _start(study_file, out, 1, log)
    children: list[int] = []
    try:
        _wait_for_runs(sweep, out / CHECKPOINT)
        children = _children(sweep.pid)
        assert len(children) == 2                                     # a worker, the tracker
        (os.killpg if target == "group" else os.kill)(sweep.pid, signal.SIGINT)
        assert sweep.wait(timeout=30) == 130
        assert _survivors(children, timeout=10.0)[0] == []
        # the LONG point was stopped, not waited for: the checkpoint holds the first run only
    finally:
        sweep.kill()
        _kill(children)
    err = log.read_text()
    assert "interrupted: the finished runs are in" in err and "Traceback" not in err
    _assert_clean(out / CHECKPOINT, 1)
    assert (out / LOCK).read_text() == ""                       # released on the way out
    shorter = load_study(_study_file(tmp_path, [0.05, 0.1]))   # resume, the long point shorter
    with CountingExecutor() as pool, warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointWarning)
        resumed = run_study(shorter, out, executor=pool)
    assert pool.submitted == 1 and (resumed.executed, resumed.reused) == (1, 1)
    _assert_clean(out / CHECKPOINT, 2)


# ---------------------------------------------------------------------- absurd sizes
def _never(*args):
    pytest.fail("built before the count was checked")


def test_a_ten_million_point_grid_is_refused_before_it_is_built(tmp_path, capsys, monkeypatch):
    big = Sweep("big", grid={"seed": range(10_000), "obstacles[0].stiffness": range(1, 1001)})
    study = Study(scenarios.thesis(duration=0.05), (big,))
    monkeypatch.setattr(Sweep, "combinations", _never)
    with pytest.raises(ParameterError, match=r"has 10,000,000 points \('big' 10,000,000\), "
                                             r"more than max_points = 100,000"):
        study.points()
    path = tmp_path / "big.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\n[sweep.grid]\n'
                    'seed = { range = [0, 10] }\n' + "".join(
                        f'"{name}" = {{ linspace = [1, 2, 10] }}\n' for name in (
                            "duration", "payload_mass", "obstacles[0].stiffness",
                            "obstacles[1].stiffness", "controller.adaptation_gain",
                            "controller.leakage")))
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "has 10,000,000 points" in err and "--max-points N" in err
    assert not (tmp_path / "out").exists()


def test_grid_generators_refuse_an_absurd_count_before_allocating(tmp_path, monkeypatch):
    for kind, (counter, _) in list(study_module._SPACES.items()):
        monkeypatch.setitem(study_module._SPACES, kind, (counter, _never))
    path = tmp_path / "study.toml"
    for spec, count in (("linspace = [0.0, 1.0, 1000000000000]", "1,000,000,000,000"),
                        ("geomspace = [1.0, 10.0, 1000000000000]", "1,000,000,000,000"),
                        ("range = [0, 1000000000000]", "1,000,000,000,000")):
        path.write_text('[base]\nscenario = "thesis"\n[[sweep]]\nname = "a"\n[sweep.grid]\n'
                        f"seed = {{ {spec} }}\n")
        with pytest.raises(ParameterError, match=f"sweep 'a' grid 'seed': .* gives {count} "
                                                 "values, more than max_points = 100,000"):
            load_study(path)


def test_the_limit_is_an_option_of_the_study_and_of_the_command_line(tmp_path, capsys):
    path = tmp_path / "study.toml"
    path.write_text('max_points = 3\n[base]\nscenario = "thesis"\nduration = 0.05\n'
                    '[[sweep]]\nname = "a"\n[sweep.grid]\nseed = { range = [0, 2] }\n'
                    "variable_c2 = [true, false]\n")
    assert load_study(path).max_points == 3
    with pytest.raises(ParameterError, match="has 4 points"):
        load_study(path).points()
    assert len(load_study(path, max_points=4).points()) == 4
    with pytest.raises(ParameterError, match="range = \\[0, 2\\] gives 2 values"):
        load_study(path, max_points=1)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out"), "--max-points", "2"]) == 1
    assert "has 4 points ('a' 4), more than max_points = 2" in capsys.readouterr().err
    path.write_text(path.read_text().replace("max_points = 3", "max_points = 0"))
    with pytest.raises(ParameterError, match="max_points must be an integer >= 1, got 0"):
        load_study(path)


# ---------------------------------------------------------------------- the base file
@pytest.mark.parametrize("text, problem", [
    ("{not json", "is not JSON (Expecting property name enclosed in double quotes at line 1"),
    ('{"foo": 1}', "is not a scenario: scenario has no parameter(s) ['foo']"),
    ("[1, 2]", "is not a scenario: scenario must be given as a table of its fields"),
])
def test_a_base_file_that_is_not_a_scenario_is_one_line_naming_it(tmp_path, capsys, text,
                                                                   problem):
    (tmp_path / "base.json").write_text(text)
    path = tmp_path / "study.toml"
    path.write_text('[base]\nfile = "base.json"\n[[sweep]]\n[sweep.grid]\nseed = [0]\n')
    with pytest.raises(ParameterError, match="base.json"):
        load_study(path)
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert f"[base] file {tmp_path / 'base.json'} {problem}" in err


# ---------------------------------------------------------------------- exit status
def _grid_study(tmp_path: Path, grid: str) -> Path:
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.01\n[[sweep]]\nname = "s"\n'
                    f"[sweep.grid]\n{grid}\n")
    return path


@pytest.mark.parametrize("grid, status, failed", [
    ('seed = [0, 1]', 0, 0),
    ('"simulation.max_joint_speed" = [1e-6, 50.0]', 0, 0),        # diverged is a result
    ('"simulation.physics_dt" = [1e-10, 1e-3]', 1, 1),
    ('"simulation.physics_dt" = [1e-10, 2e-10]', 1, 2),
])
def test_a_sweep_exits_1_when_a_point_failed_and_0_when_it_diverged(tmp_path, capsys, grid,
                                                                    status, failed):
    out = tmp_path / "out"
    assert main(["sweep", str(_grid_study(tmp_path, grid)), "--out", str(out), "--workers",
                 "1", "--no-plots"]) == status
    err = capsys.readouterr().err.splitlines()
    assert (out / "results.csv").is_file()
    if failed:
        assert err[-1] == (f"hybrid-impedance sweep: error: {failed} of 2 points failed (status "
                           f"error, in {out / 'results.csv'}); fix the cause and run the same "
                           "command again to run them again")
    else:
        assert not [line for line in err if "error:" in line]


def test_an_out_that_is_a_file_is_refused_before_a_point_is_built(tmp_path, capsys,
                                                                  monkeypatch):
    built = []
    monkeypatch.setattr(study_module.Study, "points",
                        lambda self, progress=None: built.append(1) or [])
    afile = tmp_path / "afile"
    afile.write_text("x")
    assert main(["sweep", str(_grid_study(tmp_path, "seed = [0]")), "--out", str(afile)]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"hybrid-impedance sweep: error: --out {afile} is a file, not a folder; give a folder")
    with pytest.raises(ParameterError, match=r"^out='.*' is a file, not a folder; give a folder$"):
        run_study(Study(scenarios.thesis(duration=0.01), (Sweep("s", grid={"seed": [0]}),)),
                  afile, executor=CountingExecutor())
    assert built == []


def test_a_refused_study_leaves_no_output_folder_behind(tmp_path):
    study = Study(scenarios.thesis(duration=0.01), (Sweep("s", grid={"seed": range(3)}),),
                  max_points=2)
    with pytest.raises(ParameterError, match="more than max_points = 2"):
        run_study(study, tmp_path / "new", executor=CountingExecutor())
    assert not (tmp_path / "new").exists()


@pytest.mark.parametrize("command", ["sweep", "run", "compare"])
def test_an_out_name_longer_than_the_file_system_allows_is_one_line(tmp_path, capsys, command):
    long = tmp_path / ("a" * 300)
    first = {"sweep": [str(_grid_study(tmp_path, "seed = [0]"))], "run": ["thesis"],
             "compare": ["contact"]}[command]
    assert main([command, *first, "--out", str(long)]) == 1
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"hybrid-impedance {command}: error: cannot write into --out {long} (File name too "
        "long); give a shorter name")


GUARDED = (Path(__file__).resolve().parents[1] / "docs" / "how-to" / "sweeps.md")


def _doc_example(duration: float, guard: bool = True) -> str:
    """The first example of docs/how-to/sweeps.md, shortened to ``duration`` s, on 2 workers;
    without its main guard (the block under it dedented) unless ``guard``."""
    text = GUARDED.read_text()
    code = text[text.index("```python\n") + 10:text.index("```\n", text.index("```python"))]
    assert "run_study(study, out=" in code and 'if __name__ == "__main__":' in code
    if not guard:
        head, body = code.split('if __name__ == "__main__":', 1)
        code = head + textwrap.dedent(body.split("\n", 1)[1])
    return (code.replace("duration=2.0", f"duration={duration}")
            .replace('out="out/stiffness")', 'out="out/stiffness", workers=2)'))


@pytest.mark.corpus
def test_the_doc_example_without_a_main_guard_is_one_clear_error(tmp_path):
    script = tmp_path / "sweep_script.py"
    script.write_text(_doc_example(0.02, guard=False))
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(SRC)})
    assert done.returncode == 1
    line = next(n for n, text in enumerate(script.read_text().splitlines(), 1)
                if "run_study(study" in text)
    assert done.stderr.splitlines()[-1] == (
        f"hybrid_impedance.model.errors.UnsupportedError: {script}, line {line}, starts a "
        "sweep's worker processes at the top level of the script: each worker imports the "
        "script again and would run it again; put the sweep under 'if __name__ == "
        "\"__main__\":' (docs/how-to/sweeps.md)")
    assert "BrokenProcessPool" not in done.stderr and "FolderInUse" not in done.stderr
    assert not (tmp_path / "out").exists()


@pytest.mark.corpus
def test_the_doc_example_under_a_main_guard_runs(tmp_path):
    script = tmp_path / "sweep_script.py"
    script.write_text(_doc_example(0.02) + '    assert outcome.failed == 0, '
                      'outcome.table["error"].tolist()\n    print(len(outcome.table))\n')
    done = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300, env={**os.environ, "PYTHONPATH": str(SRC)})
    assert (done.returncode, done.stdout) == (0, "12\n"), done.stderr


@pytest.mark.corpus
def test_a_packages_main_run_with_dash_m_needs_no_guard(tmp_path):
    """``python -m PACKAGE`` runs its ``__main__.py``, which spawn's workers never import again
    (multiprocessing skips ``*.__main__``): refusing it, as a script, stopped every
    ``python -m hybrid_impedance sweep``."""
    package = tmp_path / "userpkg"
    package.mkdir()
    (package / "__init__.py").write_text("")
    (package / "__main__.py").write_text(_doc_example(0.02, guard=False)
                                         + "print(outcome.failed, len(outcome.table))\n")
    done = subprocess.run([sys.executable, "-m", "userpkg"], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300,
                          env={**os.environ, "PYTHONPATH": f"{SRC}{os.pathsep}{tmp_path}"})
    assert (done.returncode, done.stdout) == (0, "0 12\n"), done.stderr
