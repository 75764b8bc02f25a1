"""Engines: the ways to run one :class:`~hybrid_impedance.experiments.scenario.Scenario`.

``"python"`` is the readable reference (the :class:`~hybrid_impedance.plant.simulation.
Simulator` loop); other engines register here
(:func:`register_engine`) and say, for each scenario, whether they can run it. ``"auto"`` takes
the fastest registered engine that can and falls back to Python otherwise; the engine that ran
is written into ``result.metadata["engine"]`` (read as ``result.info.engine``), with
``"engine_note"`` saying why when ``"auto"`` fell back; each engine writes them when it builds
the run, never into a result afterwards.

``"compiled"`` (:mod:`~hybrid_impedance.experiments.compiled`, the optional extension built from
the repository's ``engine/``, ``pip install ./engine``) runs every shipped controller in C++, on
every task it runs on in Python, and a user's controller (or a subclass of a shipped one) in
Python on its C++ loop (``result.info.engine_path`` says which), so ``"auto"`` picks it for
those too.
``"mujoco"`` (:mod:`~hybrid_impedance.experiments.mujoco_engine`, with ``pip install -e
".[mujoco]"``) runs the same sensors and controller (any controller: it calls the Python one) on
MuJoCo, set up by ``Scenario.mujoco``; it is another plant, not a faster one, so ``"auto"``
never picks it.

:meth:`Scenario.run <hybrid_impedance.experiments.scenario.Scenario.run>` is :func:`run`: the
scenario module imports this one inside that method (this module imports the scenario's type),
the one import inside the layer that closes a cycle, which ``tests/test_architecture.py`` names.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Protocol

from ..model.errors import Argument, ParameterError, UnsupportedError
from ..plant.result import SimulationResult
from ..plant.simulation import ProgressCallback, Viewer
from .scenario import Scenario

__all__ = ["Engine", "PythonEngine", "choose", "engine_names", "execute", "register_engine", "run"]


class Engine(Protocol):
    """What an engine offers.

    Attributes
    ----------
    name : the engine's name (``engine=`` on every run).

    An engine may also have ``ignored``: the dotted scenario parameters (or their prefixes)
    it does not read, so that a sweep of one of them on it is refused
    (:func:`~hybrid_impedance.experiments.sweep.runner.run_study`).
    """

    name: str

    def unsupported(self, scenario: Scenario) -> str | None:
        """None if the engine can run ``scenario``, else one line saying why not."""
        ...

    def run(self, scenario: Scenario, progress: ProgressCallback | None,
            viewer: Viewer | None, memory_limit: int | str | None,
            note: str | None = None) -> SimulationResult:
        """Run ``scenario`` from rest at its q0; the result's metadata names this engine and
        ``note`` (why "auto" chose it), as ``scenario.build(self.name, note)`` writes them."""
        ...


class PythonEngine:
    """The reference engine: the scenario's :class:`Simulator`."""

    name = "python"
    ignored = ("mujoco",)
    """The MuJoCo plant's settings: read by the ``"mujoco"`` engine only."""

    def unsupported(self, scenario: Scenario) -> str | None:
        return None

    def run(self, scenario: Scenario, progress: ProgressCallback | None,
            viewer: Viewer | None, memory_limit: int | str | None,
            note: str | None = None) -> SimulationResult:
        simulator, q0 = scenario.build(self.name, note)
        return simulator.run(q0, progress=progress, viewer=viewer, memory_limit=memory_limit)


_ENGINES: dict[str, Engine] = {"python": PythonEngine()}
_LOADERS: dict[str, tuple[Callable[[], Engine], str]] = {}
_RANKS: dict[str, int] = {"python": 0}


def register_engine(name: str, load: Callable[[], Engine], install: str,
                    speed_rank: int) -> None:
    """Make engine ``name`` available; ``load()`` imports and returns it when first asked for
    (raising ImportError if its optional dependency is missing, in which case ``install``
    says how to get it). ``speed_rank``: higher is faster; ``"auto"`` tries the engines ranked
    above the Python engine (0), fastest first, without importing the others. An engine ranked
    below it simulates another plant (MuJoCo) and runs only when asked for by name."""
    _LOADERS[name] = (load, install)
    _RANKS[name] = speed_rank


def _engine(name: str) -> Engine | str:
    """The engine, or why it cannot be had."""
    if name in _ENGINES:
        return _ENGINES[name]
    if name not in _LOADERS:
        return f"there is no engine {name!r}; engines: {', '.join(engine_names())}, auto"
    load, install = _LOADERS[name]
    try:
        _ENGINES[name] = engine = load()
    except ImportError as err:
        return f"the {name} engine is not installed ({err}); {install}"
    return engine


def engine_names() -> list[str]:
    """Every engine name ``engine=`` accepts (besides "auto")."""
    return sorted({*_ENGINES, *_LOADERS})


def choose(scenario: Scenario, engine: str = "python") -> tuple[Engine, str | None]:
    """The engine that runs ``scenario`` for the name ``engine`` ("python", a registered engine,
    or "auto"), and for "auto" falling back to Python, the note saying why (else None).

    Raises
    ------
    ParameterError
        For an engine that does not exist or is not installed.
    UnsupportedError
        If the named engine cannot run this scenario (the message says why; "auto" never
        raises it, it falls back to Python).
    """
    if not isinstance(engine, str):
        raise ParameterError(f"engine must be a name, got {engine!r}", field="engine",
                             value=engine)
    if engine == "auto":
        reasons = []
        for name in sorted((n for n in _LOADERS if _RANKS[n] > _RANKS["python"]),
                           key=lambda n: -_RANKS[n]):
            candidate = _engine(name)
            reason = candidate if isinstance(candidate, str) else candidate.unsupported(scenario)
            if reason is None and not isinstance(candidate, str):
                return candidate, None
            reasons.append(f"{name}: {reason}")
        return _ENGINES["python"], ("auto ran python: " + "; ".join(reasons)) if reasons else None
    found = _engine(engine)
    if isinstance(found, str):
        raise ParameterError(found, field="engine", value=engine)
    reason = found.unsupported(scenario)
    if reason is not None:
        raise UnsupportedError(f"the {engine} engine cannot run {scenario.name!r}: {reason}; "
                               "use ", Argument("engine", "python"), " (or ",
                               Argument("engine", "auto", "'auto'"), ", which falls back to it)",
                               field="engine", value=engine)
    return found, None


def run(scenario: Scenario, engine: str = "python",
             progress: ProgressCallback | None = None, viewer: Viewer | None = None,
             memory_limit: int | str | None = None) -> SimulationResult:
    """Run ``scenario`` on ``engine`` ("python", a registered engine, or "auto").

    Raises
    ------
    ParameterError, UnsupportedError
        As :func:`choose`.
    SimulationDiverged
        From the run; its partial result's metadata names the engine too.
    """
    return execute(scenario, *choose(scenario, engine), progress, viewer, memory_limit)


def execute(scenario: Scenario, chosen: Engine, note: str | None,
            progress: ProgressCallback | None = None, viewer: Viewer | None = None,
            memory_limit: int | str | None = None) -> SimulationResult:
    """Run ``scenario`` on the engine :func:`choose` gave (with its note), without checking
    it again; the result's metadata (and a divergence's partial result's) names the engine."""
    return chosen.run(scenario, progress, viewer, memory_limit, note)


def _compiled() -> Engine:
    from .compiled import load

    return load()


register_engine("compiled", _compiled, "pip install ./engine (from the repository's root)",
                speed_rank=10)


def _load_mujoco() -> Engine:
    from .mujoco_engine import MujocoEngine

    return MujocoEngine()


register_engine("mujoco", _load_mujoco, 'pip install -e ".[mujoco]"', speed_rank=-1)
