"""Hostile files: links and FIFOs planted in an output folder, a full disk, the umask, tampered
checkpoint records, a sweep resumed on another engine, SIGTERM and a bad scheduler address."""

from __future__ import annotations

import errno
import io
import json
import os
import signal
import socket
import stat
import subprocess
import sys
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from sweep_helpers import CountingExecutor

from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import run_study
from hybrid_impedance.experiments.sweep.lock import LOCK, hold_folder
from hybrid_impedance.experiments.sweep.records import REJECTED, load_checkpoint, write_table
from hybrid_impedance.experiments.sweep.runner import CHECKPOINT, CheckpointWarning
from hybrid_impedance.model import files
from hybrid_impedance.model.errors import FolderInUseError, UnsafeFileError
from hybrid_impedance.model.files import atomic_write
from hybrid_impedance.present.cli import _common as cli_common
from hybrid_impedance.present.cli import main

SRC = Path(__file__).resolve().parents[1] / "src"


def _study_file(tmp_path: Path) -> Path:
    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "s"\n'
                    "[sweep.grid]\nseed = [0]\n")
    return path


def _leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


# ---------------------------------------------------------------------- links and FIFOs
@pytest.mark.parametrize("name, what", [(LOCK, "the sweep's lock"),
                                        (CHECKPOINT, "the sweep's checkpoint")])
def test_a_symlink_in_the_output_folder_is_refused_and_its_target_untouched(
        study, tmp_path, capsys, name, what):
    target = tmp_path / "precious.txt"
    target.write_text("keep me\n")
    out = tmp_path / "out"
    out.mkdir()
    (out / name).symlink_to(target)
    with CountingExecutor() as pool, pytest.raises(UnsafeFileError) as caught:
        run_study(study, out, executor=pool)
    assert str(caught.value) == (f"{out / name} ({what}) is a symbolic link; remove it (the "
                                 "toolkit creates this file itself and never follows a link "
                                 "here)")
    assert pool.submitted == 0 and target.read_text() == "keep me\n"
    assert main(["sweep", str(_study_file(tmp_path)), "--out", str(out)]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == f"hybrid-impedance sweep: error: {caught.value}"
    assert target.read_text() == "keep me\n"


def test_a_fifo_or_a_folder_as_the_lock_is_refused_without_blocking(tmp_path):
    fifo, folder = tmp_path / "fifo", tmp_path / "folder"
    fifo.mkdir()
    os.mkfifo(fifo / LOCK)
    with pytest.raises(UnsafeFileError, match=r"\.lock \(the sweep's lock\) is not a regular "
                                              r"file; remove it"):
        with hold_folder(fifo):
            pass
    (folder / LOCK).mkdir(parents=True)
    with pytest.raises(UnsafeFileError, match=r"\.lock \(the sweep's lock\) is a folder, not a "
                                              "file; remove or rename it"):
        with hold_folder(folder):
            pass


def test_the_report_is_written_while_the_folder_is_still_locked(study, tmp_path):
    held = []

    def report(table):
        with pytest.raises(FolderInUseError):      # flock: another open file of this process
            with hold_folder(tmp_path):
                pass
        held.append(len(table))
        path = tmp_path / "summary.csv"
        path.write_text("ok\n")
        return [path]

    with CountingExecutor() as pool:
        outcome = run_study(study, tmp_path, executor=pool, report=report)
    assert held == [2] and outcome.files[-1] == tmp_path / "summary.csv"
    assert (tmp_path / LOCK).read_text() == ""                          # released after


# ---------------------------------------------------------------------- umask
@pytest.mark.parametrize("umask, mode", [(0o022, 0o644), (0o077, 0o600), (0o002, 0o664)])
def test_files_are_created_with_the_users_umask(tmp_path, umask, mode):
    old = os.umask(umask)
    try:
        with atomic_write(tmp_path / "a.bin") as handle:
            handle.write(b"x")
        table = __import__("pandas").DataFrame({"a": [1.0]})
        csv, parquet = write_table(table, tmp_path)
        with hold_folder(tmp_path):
            pass
    finally:
        os.umask(old)
    for path in (tmp_path / "a.bin", csv, parquet, tmp_path / LOCK):
        assert stat.S_IMODE(path.stat().st_mode) == mode, path.name


# ---------------------------------------------------------------------- a full disk
class _FullDisk(io.FileIO):
    """A file on a disk with ``room`` bytes left: a write beyond them fails with ENOSPC."""

    room = 10

    def write(self, data) -> int:
        if len(data) > self.room:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        _FullDisk.room -= len(data)
        return super().write(data)


def _full_disk(monkeypatch, room: int = 10) -> None:
    _FullDisk.room = room
    monkeypatch.setattr(files.os, "fdopen", lambda fd, mode: _FullDisk(fd, "wb"))


def _result():
    simulator, q0 = scenarios.thesis(duration=0.02).build()
    return simulator.run(q0)


@pytest.mark.parametrize("writer", ["npz", "csv", "summary"])
def test_a_full_disk_leaves_no_part_file_and_the_old_file_intact(study, tmp_path, monkeypatch,
                                                                 writer):
    from hybrid_impedance.present.sweep_report import write_report

    result = _result()
    table = __import__("pandas").DataFrame({"sweep": ["s"], "point": [0], "seed": [0],
                                            "status": ["ok"], "peak_impact_force_z": [1.0]})
    target = {"npz": tmp_path / "run.npz", "csv": tmp_path / "results.csv",
              "summary": tmp_path / "summary.csv"}[writer]
    target.write_bytes(b"the old file\n")
    _full_disk(monkeypatch)
    with pytest.raises(OSError) as caught:
        if writer == "npz":
            result.save(target)
        elif writer == "csv":
            write_table(table, tmp_path)
        else:
            write_report(study, table, tmp_path)
    assert caught.value.errno == errno.ENOSPC
    assert _leftovers(tmp_path) == [] and target.read_bytes() == b"the old file\n"


@pytest.mark.parametrize("failing", ["fsync", "replace", "interrupt"])
def test_every_failure_after_the_write_removes_the_part_file(tmp_path, monkeypatch, failing):
    target = tmp_path / "out.bin"
    target.write_bytes(b"old")

    def fail(*args):
        raise OSError(errno.ENOSPC, "No space left on device")

    if failing != "interrupt":
        monkeypatch.setattr(files.os, failing, fail)
    with pytest.raises(KeyboardInterrupt if failing == "interrupt" else OSError):
        with atomic_write(target) as handle:
            handle.write(b"new")
            if failing == "interrupt":
                raise KeyboardInterrupt
    assert _leftovers(tmp_path) == [] and target.read_bytes() == b"old"


# ---------------------------------------------------------------------- tampered records
@pytest.mark.parametrize("change, reason", [
    ({"peak_force_z": float("nan")}, "status 'ok' with peak_force_z = nan; it must be finite "
                                     "and >= 0"),
    ({"peak_impact_force_z": -3.0}, "status 'ok' with peak_impact_force_z = -3.0; it must be "
                                    "finite and >= 0"),
    ({"torque_rms_j1": float("inf")}, "status 'ok' with torque_rms_j1 = inf; it must be finite "
                                      "and >= 0"),
    ({"final_q_j1": float("-inf")}, "status 'ok' with final_q_j1 = -inf; it must be finite"),
    ({"duration": 1e9}, "status 'ok' with duration = 1000000000.0 s, not in (0, 0.05] s, its "
                        "scenario's simulation.duration"),
    ({"duration": 0.0}, "status 'ok' with duration = 0.0 s, not in (0, 0.05] s, its "
                        "scenario's simulation.duration"),
    ({"status": "diverged", "diverged_at": float("nan")},
     "status 'diverged' with diverged_at = nan; it must be finite and >= 0"),
    ({"engine": None}, "engine must be an engine name, got None"),
    ({"engine": "py thon"}, "engine must be an engine name, got 'py thon'"),
    ({"engine_path": "c++ law"}, "engine_path must be null, 'compiled law' or 'python law', "
                                 "got 'c++ law'"),
    ({"engine_path": 1}, "engine_path must be null, 'compiled law' or 'python law', got 1"),
])
def test_a_hash_matching_record_with_bad_figures_is_refused_said_and_run_again(
        study, checkpoint_lines, tmp_path, change, reason):
    tampered = (json.dumps({**json.loads(checkpoint_lines[1]), **change}) + "\n").encode()
    (tmp_path / CHECKPOINT).write_bytes(checkpoint_lines[0] + tampered)
    with CountingExecutor() as pool, pytest.warns(CheckpointWarning) as caught:
        out = run_study(study, tmp_path, executor=pool)
    assert [(r.line, r.reason) for r in out.rejected] == [(2, reason)]
    assert f"line 2: {reason}" in str(caught[0].message)
    assert pool.submitted == 1 and (out.executed, out.reused) == (1, 1)
    assert np.isfinite(out.table["peak_force_z"]).all() and (out.table["status"] == "ok").all()
    assert (tmp_path / REJECTED).read_bytes() == tampered


@pytest.mark.parametrize("field", ["engine", "engine_path"])
def test_a_record_without_an_engine_or_its_path_is_not_trusted(checkpoint_lines, tmp_path,
                                                               field):
    old = json.loads(checkpoint_lines[0])
    del old[field]
    (tmp_path / CHECKPOINT).write_text(json.dumps(old) + "\n")
    loaded = load_checkpoint(tmp_path / CHECKPOINT)
    assert [r.reason for r in loaded.rejected] == [f"not a record: no {field}"]
    assert loaded.runs == {} and (tmp_path / CHECKPOINT).read_bytes() == b""


# ---------------------------------------------------------------------- engines
def test_every_record_names_its_engine_and_a_resume_on_another_engine_runs_again(study,
                                                                                 tmp_path):
    pytest.importorskip("mujoco")
    with CountingExecutor() as pool:
        first = run_study(study, tmp_path, executor=pool)
    assert list(first.table["engine"]) == ["python", "python"]
    with CountingExecutor() as pool, pytest.warns(CheckpointWarning) as caught:
        other = run_study(study, tmp_path, executor=pool, engine="mujoco")
    assert str(caught[0].message) == (f"{tmp_path}: 2 point(s) finished on the python engine; "
                                      "this sweep runs them again on mujoco (a run is reused "
                                      "only on the engine that made it)")
    assert pool.submitted == 2 and (other.executed, other.reused) == (2, 0)
    assert list(other.table["engine"]) == ["mujoco", "mujoco"]
    with CountingExecutor() as pool, warnings.catch_warnings():
        warnings.simplefilter("error", CheckpointWarning)
        again = run_study(study, tmp_path, executor=pool)         # python's runs are still there
    assert pool.submitted == 0 and again.reused == 2
    assert list(again.table["engine"]) == ["python", "python"]
    assert set(load_checkpoint(tmp_path / CHECKPOINT).runs) == {
        (key, name) for key in first.table["scenario_hash"] for name in ("python", "mujoco")}


# ---------------------------------------------------------------------- the command line
def test_a_scheduler_that_is_not_an_address_is_one_line(tmp_path, capsys):
    pytest.importorskip("dask.distributed")
    assert main(["sweep", str(_study_file(tmp_path)), "--out", str(tmp_path / "out"),
                 "--scheduler", "not an address"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1] == ("hybrid-impedance sweep: error: --scheduler 'not an address': no Dask "
                       "scheduler reached (missing port number in address 'not an address'); "
                       "give its address as tcp://HOST:PORT and check that it is running")


def test_a_scheduler_nobody_listens_on_is_one_line(tmp_path, capsys, monkeypatch):
    pytest.importorskip("dask.distributed")
    monkeypatch.setattr(cli_common, "SCHEDULER_TIMEOUT", 0.5)
    assert main(["sweep", str(_study_file(tmp_path)), "--out", str(tmp_path / "out"),
                 "--scheduler", "tcp://127.0.0.1:1"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[-1].startswith("hybrid-impedance sweep: error: --scheduler 'tcp://127.0.0.1:1': "
                              "no Dask scheduler reached (Timed out trying to connect")


@pytest.mark.corpus
@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="needs /proc")
def test_sigterm_stops_a_sweep_with_a_message_and_no_process_left(tmp_path):
    from test_sweep_hardening import _children, _kill, _survivors, _wait_for_runs

    path = tmp_path / "study.toml"
    path.write_text('[base]\nscenario = "thesis"\nduration = 0.05\n[[sweep]]\nname = "d"\n'
                    "[sweep.grid]\nduration = [0.05, 60.0]\n")
    log = tmp_path / "sweep.log"
    with log.open("w") as stream:
        sweep = subprocess.Popen([sys.executable, "-m", "hybrid_impedance", "sweep", str(path),
                                  "--out", str(tmp_path / "out"), "--workers", "1"],
                                 stdout=subprocess.DEVNULL, stderr=stream,
                                 env={**os.environ, "PYTHONPATH": str(SRC)},
                                 start_new_session=True)
    children: list[int] = []
    try:
        _wait_for_runs(sweep, tmp_path / "out" / CHECKPOINT)
        children = _children(sweep.pid)
        os.killpg(sweep.pid, signal.SIGTERM)              # the whole group, as systemd does
        assert sweep.wait(timeout=60) == 143
        assert _survivors(children, timeout=30.0)[0] == []
    finally:
        sweep.kill()
        _kill(children)
    err = log.read_text()
    assert "terminated (SIGTERM): the finished runs are in" in err and "Traceback" not in err
    assert len((tmp_path / "out" / CHECKPOINT).read_bytes().splitlines()) == 1


# ---------------------------------------------------------------------- the one opener of inputs
def _inputs(tmp_path: Path) -> dict[str, Path]:
    """A FIFO, a folder, a link to /dev/zero and a link to a FIFO, each named as a TOML file."""
    fifo, folder = tmp_path / "fifo.toml", tmp_path / "folder.toml"
    os.mkfifo(fifo)
    folder.mkdir()
    (tmp_path / "zero.toml").symlink_to("/dev/zero")
    (tmp_path / "to-fifo.toml").symlink_to(fifo)
    sock = tmp_path / "socket.toml"
    with socket.socket(socket.AF_UNIX) as server:
        server.bind(str(sock))
    return {"fifo": fifo, "folder": folder, "zero": tmp_path / "zero.toml",
            "to-fifo": tmp_path / "to-fifo.toml", "socket": sock}


_NOT_REGULAR = {"fifo": "is a FIFO (named pipe)", "folder": "is a folder",
                "zero": "(a link to /dev/zero) is a character device",
                "to-fifo": "is a FIFO (named pipe)", "socket": "is a socket"}


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("name", sorted(_NOT_REGULAR))
def test_the_opener_refuses_what_is_not_a_regular_file_without_blocking(tmp_path, name):
    path = _inputs(tmp_path)[name]
    with pytest.raises(UnsafeFileError) as caught:
        files.read_input(path, files.TOML)
    message = str(caught.value)
    link = f" (a link to {tmp_path / 'fifo.toml'})" if name == "to-fifo" else ""
    assert message.startswith(f"{path}{link} {_NOT_REGULAR[name]}") and "\n" not in message
    assert message.endswith("not a regular file; give the path of a TOML file (scenario, "
                            "tuning or study)")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
@pytest.mark.parametrize("command", ["run", "sweep", "tune", "replay"])
@pytest.mark.parametrize("name", ["fifo", "zero"])
def test_every_command_refuses_a_fifo_or_dev_zero_in_one_line(tmp_path, capsys, command, name):
    path = _inputs(tmp_path)[name]
    out = [] if command == "replay" else ["--out", str(tmp_path / "out")]
    status = main([command, str(path), *out])
    err = capsys.readouterr().err
    assert status == 1 and len(err.strip().splitlines()) == 1, err
    assert f"error: {path}" in err and "not a regular file; give the path of " in err
    assert not (tmp_path / "out").exists()


def test_a_link_to_a_regular_file_is_followed(tmp_path):
    target = tmp_path / "real.toml"
    target.write_text('a = 1\n')
    (tmp_path / "link.toml").symlink_to(target)
    assert files.read_toml(tmp_path / "link.toml") == {"a": 1}


@pytest.mark.parametrize("kind", [files.TOML, files.JSON])
def test_a_file_above_its_kinds_limit_is_refused_before_it_is_read(tmp_path, monkeypatch, kind):
    path = tmp_path / "big"
    with open(path, "wb") as handle:            # sparse: the size without the bytes
        handle.truncate(kind.limit + 1)
    monkeypatch.setattr(os, "read", lambda *a: pytest.fail("read before the size check"))
    with pytest.raises(files.ResourceLimitError,
                       match=rf"^{path} is {(kind.limit + 1) / files.MiB:.1f} MiB; "
                             rf"{kind.what.replace('(', '.').replace(')', '.')} is read up to "
                             rf"{kind.limit // files.MiB} MiB: "):
        files.read_input(path, kind)


@pytest.mark.skipif(not Path("/proc/self/status").exists(), reason="needs /proc")
def test_a_file_that_holds_more_than_its_size_says_is_refused():
    """A /proc file says it has 0 bytes and holds more: the read stops at the limit."""
    kind = files.Kind("a status file", 16, "give a small one")
    with pytest.raises(files.ResourceLimitError, match=r"^/proc/self/status holds more; a "
                                                       r"status file is read up to "):
        files.read_input("/proc/self/status", kind)


def test_a_toml_file_nested_thousands_deep_is_one_line(tmp_path, capsys):
    path = tmp_path / "deep.toml"
    path.write_text('[scenario]\ncatalogue = "thesis"\nx = ' + "{a = " * 5000 + "1"
                    + " }" * 5000 + "\n")
    assert main(["run", str(path), "--out", str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert err == (f"hybrid-impedance run: error: {path} nests tables or lists too deeply "
                   "for the TOML parser; a scenario, tuning or study file nests a few "
                   "levels\n")


def test_a_result_that_unpacks_beyond_the_limit_is_refused_before_unpacking(tmp_path,
                                                                              monkeypatch):
    path = tmp_path / "r.npz"
    np.savez_compressed(path, big=np.zeros(100_000))
    small = files.Kind(files.RESULT.what, 10_000, files.RESULT.fix)
    from hybrid_impedance.plant import result as result_module
    monkeypatch.setattr(result_module, "RESULT", small)
    with pytest.raises(files.ResourceLimitError, match=r"unpacks to 0\.8 MiB; a saved result "
                                                       r"\(\.npz\) is read up to "):
        result_module.SimulationResult.load(path)


_READ_METHODS = {"open", "read_text", "read_bytes"}
"""Methods that read a file whatever they are called on (``Path.open`` and ``open``)."""

_READ_CALLS = {"np.load", "numpy.load", "ET.parse", "tomllib.load", "json.load",
               "pd.read_csv", "pd.read_parquet", "pd.read_json", "np.fromfile", "np.loadtxt",
               "np.genfromtxt", "URDF.load", "pin.buildModelFromUrdf", "pin.buildGeomFromUrdf",
               "MjModel.from_xml_path", "MjModel.from_binary_path", "MjSpec.from_file",
               "trimesh.load", "trimesh.load_mesh", "pickle.load", "zipfile.ZipFile"}
"""Functions that read the file they are given by name."""

_ALLOWED = {
    ("model/files.py", "open"),                # the opener itself
    ("__init__.py", "open"),                   # the package's own source: its public names
    ("model/resources.py", "open"),            # /proc/meminfo, the kernel's, not a user's file
    ("experiments/tune/storage.py", "open"),   # /proc/PID/stat, the kernel's: a tuner's start
    ("present/viz/_offline.py", "read_text"),  # the package's own viewer script
    ("plant/result.py", "np.load"),            # of the handle open_input opened
    ("model/urdf_check.py", "URDF.load"),      # after _parse read the file through the opener
    ("model/robot.py", "pin.buildModelFromUrdf"),   # after check_urdf, or a package's URDF
    # the URDF and meshes Robot.load's check_urdf read through the opener, their triangles
    # counted by check_triangles (reports, replay, live) before they are converted
    ("present/viz/scene.py", "pin.buildGeomFromUrdf"),
}


def _reads(tree: Any) -> list[tuple[str, int]]:
    """(call, line) of every call in ``tree`` that reads a file, writes excluded
    (``open(..., "w")``, ``path.open("a")``)."""
    import ast

    found = []
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call):
            continue
        name = ast.unparse(node.func)
        short = name.rsplit(".", 1)[-1]
        qualified = ".".join(name.split(".")[-2:])
        if short not in _READ_METHODS and qualified not in _READ_CALLS:
            continue
        modes = [a.value for a in [*node.args, *(k.value for k in node.keywords)]
                 if isinstance(a, ast.Constant) and isinstance(a.value, str)]
        if short == "open" and any(set(m) & set("wax") for m in modes):
            continue
        found.append((short if short in _READ_METHODS else qualified, node.lineno))
    return found


def test_no_module_reads_a_file_but_through_the_opener():
    """A direct read (``open``, ``read_text``, ``np.load(path)``, ``ET.parse``) of a user's
    file bypasses the checks of ``model/files.py``; every one is listed and refused here."""
    import ast

    package = SRC / "hybrid_impedance"
    direct = []
    for module in sorted(package.rglob("*.py")):
        where = module.relative_to(package).as_posix()
        for name, line in _reads(ast.parse(module.read_text(), str(module))):
            if (where, name) not in _ALLOWED:
                direct.append(f"{where}:{line} {name}()")
    assert direct == [], ("read these files with model.files.open_input / read_input / "
                          f"read_toml instead: {direct}")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_a_urdf_that_is_a_fifo_or_a_folder_is_refused_by_the_opener(tmp_path):
    from hybrid_impedance import Robot

    fifo = tmp_path / "arm.urdf"
    os.mkfifo(fifo)
    for path, what in ((fifo, "a FIFO (named pipe)"), (tmp_path, "a folder")):
        with pytest.raises(UnsafeFileError) as caught:
            Robot.from_urdf(path)
        assert str(caught.value) == (f"{path} is {what}, not a regular file; give the path of "
                                     "a URDF file")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs and UNIX sockets")
def test_a_write_onto_a_special_file_is_refused_and_leaves_it_as_it_was(tmp_path):
    """atomic_write moved its file onto the name: a device (as root, /dev/null became a
    regular file), a FIFO or a socket was replaced."""
    fifo = tmp_path / "page.html"
    os.mkfifo(fifo)
    listener = socket.socket(socket.AF_UNIX)
    listener.bind(str(tmp_path / "sock"))
    try:
        for path, what in ((fifo, "a FIFO (named pipe)"), (tmp_path / "sock", "a socket")):
            with pytest.raises(UnsafeFileError) as caught, atomic_write(path) as handle:
                handle.write(b"x")
            assert str(caught.value) == (f"{path} is {what}, not a regular file; write to "
                                         "another name (the toolkit replaces the file it "
                                         "writes)")
    finally:
        listener.close()
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode) and stat.S_ISSOCK(
        os.lstat(tmp_path / "sock").st_mode)
    assert _leftovers(tmp_path) == []


@pytest.fixture(scope="module")
def saved_run(tmp_path_factory) -> Path:
    simulator, q0 = scenarios.thesis(duration=0.02).build()
    return simulator.run(q0).save(tmp_path_factory.mktemp("saved") / "run.npz")


@pytest.mark.skipif(not hasattr(os, "mkfifo"), reason="needs FIFOs")
def test_replay_html_onto_a_fifo_is_one_line_and_leaves_it(saved_run, tmp_path, capsys):
    fifo = tmp_path / "page.html"
    os.mkfifo(fifo)
    assert main(["replay", str(saved_run), "--html", str(fifo)]) == 1
    assert capsys.readouterr().err == (f"hybrid-impedance replay: error: {fifo} is a FIFO "
                                       "(named pipe), not a regular file; write to another "
                                       "name (the toolkit replaces the file it writes)\n")
    assert stat.S_ISFIFO(os.lstat(fifo).st_mode)


def test_replay_html_onto_a_run_it_replays_is_refused(saved_run, tmp_path, capsys):
    """--html RUN.npz replaced the saved run with the page."""
    before = saved_run.read_bytes()
    other = tmp_path / "other.npz"
    other.write_bytes(before)
    assert main(["replay", str(other), str(saved_run), "--html", str(saved_run)]) == 1
    assert capsys.readouterr().err == (
        f"hybrid-impedance replay: error: --html {saved_run} is a run to replay: the page "
        f"would replace it; give another name, e.g. {saved_run.with_suffix('.html')}\n")
    assert saved_run.read_bytes() == before
