"""Every code block of README.md and docs/ runs as the page shows it.

* A ``python`` block is a script: it is written to a file and run with ``python FILE`` in a
  fresh folder that holds the repository's ``studies/``, ``urdf/`` and ``notebooks/`` (what a
  reader standing in a clone has), so a block that needs a main guard, an import or a file it
  does not name fails here as it would for the reader.
* A ``bash`` block runs line by line (``&&`` parts, ``\\`` continuations and comments as bash
  reads them) in such a folder, except the commands :data:`NOT_RUN` names, each with the reason.
* A ``text`` block is a picture or a program's output (a layer diagram, a progress line): not
  code, not run.
* A ``toml`` block is read by the reader of its kind, in a fresh interpreter in such a
  folder (on ``PYTHONPATH``): a tuning file (it has ``[base]``) by ``tune.load_tuning_file``,
  a scenario file (``[scenario]``) by ``load_scenario_file``.
* A ``python`` block the page introduces with a line of its file's name alone
  (`` `my_laws.py`: ``) is that module: it is saved under that name in the folder of every
  block of its page, as the reader saves it, so that a later block imports it or a TOML block
  names it in ``modules``.

Blocks that simulate are ``slow`` (each runs seconds to a minute); the TOML blocks, the
extraction itself and the rules below run in the default suite. Where a block would run
for many minutes as written (a 200-trial study), :data:`SHORTER` names the one text the test
replaces, and the test fails if that text is no longer in the block.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]
FENCE = re.compile(r"^```(\w*)\n(.*?)^```", re.M | re.S)
MODULE = re.compile(r"`(\w+\.py)`:\n\n\Z")
"""The end of a page's text before a block that is a module: its file's name alone."""

NOT_RUN = {
    "python3 -m venv": "makes the environment the suite runs in",
    "source": "activates that environment",
    "pip install": "the install .ci/run performs in a fresh virtual environment",
    "pytest": "the test suite itself",
    ".ci/run": "CI itself, which runs this suite",
    "engine/asan.sh": "the engine's AddressSanitizer build, a separate half-hour job",
    "jupyter lab": "an interactive server (the notebooks run in test_notebooks.py)",
    "jupyter nbconvert": "executes a notebook, as test_notebooks.py does for every notebook",
    "optuna-dashboard": "a separate web server, not a dependency of the toolkit",
    "voila": "a web server (tests/test_explore.py serves notebook 07 with it, in Chromium)",
}
"""Commands of the ``bash`` blocks this test does not run, by their first words."""

SHORTER = {
    ("docs/how-to/tuning.md", '"trials=40"'): '"trials=1"',
    ("docs/how-to/tuning.md", "--out out/tune-panda\n"): "--out out/tune-panda --trials 1\n",
    ("docs/how-to/tuning.md", "--set base.robot=ur5\n"): "--set base.robot=ur5 --trials 1\n",
}
"""(page, text) → what replaces it: a study of 40 or 200 trials run as one of a single trial
(the same code path; the trial count is the only change)."""


@dataclass(frozen=True)
class Block:
    """A fenced code block: its page (relative to the repository), its number on the page
    (from 1), its language, its text and, for a module, its file's name."""

    page: str
    number: int
    language: str
    text: str
    file: str | None = None

    @property
    def id(self) -> str:
        return f"{self.page}#{self.number}-{self.language}"


def blocks() -> list[Block]:
    """Every fenced block of README.md and docs/, in page order."""
    found = []
    for page in PAGES:
        name = str(page.relative_to(ROOT))
        text = page.read_text()
        for number, match in enumerate(FENCE.finditer(text), 1):
            module = MODULE.search(text, 0, match.start())
            found.append(Block(name, number, match.group(1), match.group(2),
                               module.group(1) if module and match.group(1) == "python"
                               else None))
    return found


BLOCKS = blocks()


def _shortened(block: Block) -> str:
    text = block.text
    for (page, old), new in SHORTER.items():
        if page == block.page and old in block.text:
            text = text.replace(old, new)
    return text


def _reader_folder(tmp_path: Path, page: str) -> Path:
    """A folder like a clone's root for the files the examples name, with the modules of
    ``page`` saved in it."""
    for name in ("studies", "urdf", "notebooks"):
        (tmp_path / name).symlink_to(ROOT / name)
    for block in BLOCKS:
        if block.page == page and block.file is not None:
            (tmp_path / block.file).write_text(block.text)
    return tmp_path


def _environment() -> dict[str, str]:
    env = dict(os.environ)
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["MPLBACKEND"] = "Agg"
    return env


def commands(text: str) -> list[str]:
    """The commands of a bash block: continuations joined, comments dropped, ``&&`` split."""
    joined = re.sub(r"\\\n\s*", " ", text)
    found = []
    for line in joined.splitlines():
        words = shlex.split(line, comments=True)
        if not words:
            continue
        part: list[str] = []
        for word in [*words, "&&"]:
            if word == "&&":
                found.append(shlex.join(part))
                part = []
            else:
                part.append(word)
    return found


def not_run(command: str) -> str | None:
    """Why ``command`` is not run (its first words after any ``NAME=value``), or None."""
    bare = re.sub(r"^(\w+=\S*\s+)*", "", command)
    return next((why for start, why in NOT_RUN.items() if bare.startswith(start)), None)


def _ran(args: list[str], cwd: Path, what: str) -> None:
    run = subprocess.run(args, cwd=cwd, env=_environment(), capture_output=True, text=True,
                         timeout=900, stdin=subprocess.DEVNULL)
    assert run.returncode == 0, (f"{what} failed ({run.returncode}):\n{run.stdout[-2000:]}\n"
                                 f"{run.stderr[-3000:]}")


def test_every_block_is_of_a_kind_this_test_runs():
    """A block of another language (``sh``, ``console``, none) would be skipped silently."""
    kinds = ("python", "bash", "toml", "text")
    assert {b.language for b in BLOCKS} <= set(kinds), sorted(
        b.id for b in BLOCKS if b.language not in kinds)
    assert sum(b.language == "python" for b in BLOCKS) >= 5


def test_every_shortening_still_matches_its_block():
    for page, old in SHORTER:
        assert any(b.page == page and old in b.text for b in BLOCKS), (page, old)


def test_every_command_of_the_bash_blocks_is_run_or_says_why_not():
    """The split itself, on a line of the README, and that ``hybrid-impedance`` is run."""
    assert commands("pip install -e . && hybrid-impedance run thesis --out out  # x\n") == [
        "pip install -e .", "hybrid-impedance run thesis --out out"]
    every = [c for b in BLOCKS if b.language == "bash" for c in commands(b.text)]
    run = [c for c in every if not_run(c) is None]
    assert run and all(c.startswith("hybrid-impedance ") for c in run), run


@pytest.mark.slow
@pytest.mark.parametrize("block", [b for b in BLOCKS if b.language == "python"],
                         ids=lambda b: b.id)
def test_python_block_runs_as_a_script(block: Block, tmp_path: Path):
    folder = _reader_folder(tmp_path, block.page)
    script = folder / "example.py"
    script.write_text(_shortened(block))
    _ran([sys.executable, str(script)], folder, block.id)


@pytest.mark.slow
@pytest.mark.parametrize("block", [b for b in BLOCKS if b.language == "bash" and any(
    not_run(c) is None for c in commands(b.text))], ids=lambda b: b.id)
def test_bash_block_runs(block: Block, tmp_path: Path):
    folder = _reader_folder(tmp_path, block.page)
    for command in commands(_shortened(block)):
        if not_run(command) is None:
            _ran(["bash", "-c", command], folder, f"{block.id}: {command}")


@pytest.mark.parametrize("block", [b for b in BLOCKS if b.language == "toml"],
                         ids=lambda b: b.id)
def test_toml_block_is_read_by_its_reader(block: Block, tmp_path: Path):
    folder = _reader_folder(tmp_path, block.page)
    (folder / "example.toml").write_text(block.text)
    if re.search(r"^\[base\]", block.text, re.M):
        check = ("from hybrid_impedance.experiments import tune\n"
                 "assert tune.load_tuning_file('example.toml').space.names\n")
    else:
        assert re.search(r"^\[scenario\]", block.text, re.M), block.id
        check = ("from hybrid_impedance.experiments.tune import load_scenario_file\n"
                 "spec, scenario = load_scenario_file('example.toml')\n"
                 "assert scenario.simulation.duration > 0\n")
    env = _environment()
    env["PYTHONPATH"] = os.pathsep.join([str(folder), *filter(None, [env.get("PYTHONPATH")])])
    run = subprocess.run([sys.executable, "-c", check], cwd=folder, env=env,
                         capture_output=True, text=True, timeout=300, stdin=subprocess.DEVNULL)
    assert run.returncode == 0, f"{block.id}:\n{run.stderr[-3000:]}"


def test_a_module_block_is_found_and_named():
    """The how-to's law is a module its script and its tuning file use."""
    modules = [b for b in BLOCKS if b.file is not None]
    assert [(b.page, b.file) for b in modules] == [("docs/how-to/your-controller.md",
                                                    "my_laws.py")]
    assert "class TaskPD(" in modules[0].text
