"""The explore panel: sliders that re-run a scenario as they move (ipywidgets).

:func:`explore` builds a :class:`Panel` for a notebook (it displays itself) or a Voilà page.
A change of a slider submits the panel's values to a :class:`~hybrid_impedance.present.
explore.runner.LatestRunner`, which runs the explored scenario and its comparison over the
horizon, in parallel, on the fastest engine that can (``"auto"``: the compiled one where it is
installed and runs the scenario), then redraws the plot (the runs before the change faint), the
figures table and, with ``viewer=True``, the replay of the explored run in a local Meshcat
viewer. A refused value or a run that diverges shows its one-line message in the panel's
status line and leaves the last good run on show; the panel keeps working.

:meth:`Panel.set` sets a value from code and waits for the redraw (tests, notebooks driven by
code, the benchmark) and returns its :class:`Redraw`, whose ``timings`` tell where its
time went.
"""

from __future__ import annotations

import html
import math
import threading
import time
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

try:
    import ipywidgets as widgets
except ImportError as err:                  # an optional extra
    raise ImportError(f"hybrid_impedance.explore needs ipywidgets ({err}): pip install -e "
                      '".[explore]"') from None

from ...experiments import engines
from ...experiments.scenario import Scenario
from ...experiments.sweep.records import scenario_hash
from ...model.errors import HybridImpedanceError, ParameterError
from ...model.robot import cached_loads
from ...plant.result import SimulationResult
from ...plant.simulation import SimulationDiverged
from .figures import Figures, ForceTrackingPlot, figures, table_html
from .ranges import Range
from .runner import LatestRunner
from .session import Explored, Session

__all__ = ["RECENT", "Panel", "Redraw", "explore"]

RECENT = 8
"""Finished runs a panel keeps, each by its scenario, to show again without running (a 3 s
thesis run holds about 1 MB)."""


@dataclass
class Redraw:
    """What the last served change showed.

    Attributes
    ----------
    values : the panel's values it ran with.
    figures : the table's figures by role (``"explored"``, ``"comparison"``).
    engines : the engine that ran each role.
    error : the one-line message of a refused value or a diverged run, else None (the plot
        and table then still show the last good run).
    timings : seconds spent in each stage: ``build`` (setting the parameters), ``run`` (both
        runs, in parallel), ``metrics``, ``plot`` (the SVG and the table), ``viewer``.
    duration : the simulated time of the runs, s.
    reused : the roles whose run was not made again: the same scenario ran in one of the last
        :data:`RECENT` changes (a change that does not apply to the comparison, a slider
        dragged back).
    shown : when the plot and the table were on show (``time.perf_counter()``, s), or None for
        a refused change (nothing redrawn).
    """

    values: dict[str, Any]
    figures: dict[str, Figures] = field(default_factory=dict)
    engines: dict[str, str] = field(default_factory=dict)
    error: str | None = None
    timings: dict[str, float] = field(default_factory=dict)
    duration: float = 0.0
    shown: float | None = None
    reused: list[str] = field(default_factory=list)


@dataclass
class _Ran:
    """A run the panel made, with the table's figures once computed (a run shown again from
    :attr:`Panel._recent` is not measured again)."""

    result: SimulationResult
    figures: Figures | None = None


def _run_cached(scenario: Scenario, engine: str) -> SimulationResult:
    """``scenario`` run on ``engine``, its robot built once per process
    (:func:`~hybrid_impedance.model.robot.cached_loads`: parsing and checking the URDF, twice
    per run, took about 20 ms of each compiled thesis run and 60 ms of each Panda run)."""
    with cached_loads():
        return engines.run(scenario, engine)


def _slider(name: str, found: Range, value: Any) -> widgets.ValueWidget:
    """The widget of one parameter."""
    common: dict[str, Any] = {"description": name, "style": {"description_width": "190px"},
                              "layout": widgets.Layout(width="470px"),
                              "description_allow_html": False}
    if found.kind == "flag":
        return widgets.Checkbox(value=value, indent=True, **common)
    if found.kind == "choice":
        return widgets.Dropdown(options=[(repr(c) if not isinstance(c, str) else c, c)
                                         for c in found.choices], value=value, **common)
    if found.kind == "integer":
        return widgets.IntSlider(value=value, min=int(found.low), max=int(found.high),
                                 continuous_update=True, **common)
    if found.kind == "log":
        return widgets.FloatLogSlider(value=value, base=10.0, min=math.log10(found.low),
                                      max=math.log10(found.high), step=0.005,
                                      readout_format=".4g", continuous_update=True, **common)
    return widgets.FloatSlider(value=value, min=found.low, max=found.high,
                               step=(found.high - found.low) / 400, readout_format=".4g",
                               continuous_update=True, **common)


class Panel:
    """Sliders, buttons, the plot, the figures table and the status line of an exploration.

    Build it with :func:`explore`. ``panel.widget`` is the ipywidgets box; a notebook displays
    the panel itself.
    """

    def __init__(self, session: Session, engine: str = "auto", debounce: float = 0.05,
                 viewer: bool = False, folder: str | Path = ".") -> None:
        self.session, self.engine, self.folder = session, engine, Path(folder)
        self.sliders = {name: _slider(name, found, value)
                        for name, (found, value) in session.ranges.items()}
        self.plot = ForceTrackingPlot()
        self.plot_view = widgets.HTML(layout=widgets.Layout(min_height="400px"))
        self.table_view = widgets.HTML()
        self.status = widgets.HTML()
        self.saved_as = widgets.Text(value="explored.toml", description="scenario file",
                                     layout=widgets.Layout(width="300px"))
        self.save_button = widgets.Button(description="save settings",
                                          tooltip="write them as a scenario file for "
                                                  "'hybrid-impedance run FILE.toml'")
        self.full_button = widgets.Button(description="run full length",
                                          tooltip=f"{session.base.simulation.duration:g} s")
        if session.spec is None:
            self.save_button.disabled = True
            self.save_button.tooltip = ("a scenario given as a Scenario has no catalogue call "
                                        "to save; explore a catalogue name or scenario file")
        self.save_button.on_click(lambda _: self.save(self.saved_as.value))
        self.full_button.on_click(lambda _: self._submit(full=True))
        self.labels = {"explored": session.base.name}
        if session.comparison is not None:
            self.labels["comparison"] = session.comparison.name
        self._viewer: Any = None
        self.viewer_view = widgets.HTML()
        if viewer:
            self._start_viewer()
        self._results: dict[str, SimulationResult] = {}
        """The runs of the last good redraw (drawn faintly after the next change)."""
        self._recent: dict[str, _Ran] = {}
        """The last :data:`RECENT` finished runs, by their scenario
        (:func:`~hybrid_impedance.experiments.sweep.records.scenario_hash`)."""
        self._good: Redraw | None = None
        self._lock = threading.Lock()
        self.redraws = 0
        """Number of redraws made (each served change, good or refused, makes one)."""
        self.last: Redraw | None = None
        """What the last served change showed."""
        self.previous: Redraw | None = None
        """The good redraw before the last good one (its runs are the faint lines)."""
        self._pool = ThreadPoolExecutor(2, thread_name_prefix="explore-run")
        self.runner = LatestRunner(self._serve, debounce)
        for slider in self.sliders.values():
            slider.observe(lambda _change: self._submit(), names="value")
        self.widget = widgets.HBox([
            widgets.VBox([*self.sliders.values(), self._notes(),
                          widgets.HBox([self.full_button]),
                          widgets.HBox([self.saved_as, self.save_button]), self.status,
                          self.table_view], layout=widgets.Layout(width="490px")),
            widgets.VBox([self.plot_view, self.viewer_view])])
        self._submit()

    # ------------------------------------------------------------------ driving
    def values(self) -> dict[str, Any]:
        """The sliders' values, by parameter name."""
        return {name: slider.value for name, slider in self.sliders.items()}

    def set(self, name: str, value: Any, timeout: float = 120.0) -> Redraw:
        """Set parameter ``name`` to ``value`` as a slider would and wait for the redraw.

        Raises
        ------
        ParameterError
            For a name the panel has no slider for, or a value outside the slider's range (a
            slider would not show it; the message says the range and how to widen it).
        TimeoutError
            If the redraw takes longer than ``timeout`` seconds.
        """
        if name not in self.sliders:
            raise ParameterError(f"the panel has no slider {name!r}; its sliders are "
                                 f"{sorted(self.sliders)}")
        found = self.session.ranges[name][0]
        if not found.contains(value):
            message = (f"{name} = {value!r} is outside the slider's range {found.describe()}; "
                       f"give explore(..., parameters={{{name!r}: (low, high)}}) to widen it")
            self._show_error(message)
            raise ParameterError(message)
        if self.sliders[name].value == value:
            self._submit()
        else:
            self.sliders[name].value = value
        return self.wait(timeout)

    def run_full_length(self, timeout: float = 600.0) -> Redraw:
        """Run the scenarios over their whole duration and wait for the redraw."""
        self._submit(full=True)
        return self.wait(timeout)

    def wait(self, timeout: float = 120.0) -> Redraw:
        """Wait until every change made so far is drawn; returns what was drawn."""
        if not self.runner.wait(timeout):
            raise TimeoutError(f"the panel did not redraw within {timeout:g} s")
        if self.runner.failure is not None:
            failure, self.runner.failure = self.runner.failure, None
            raise failure
        assert self.last is not None
        return self.last

    @property
    def results(self) -> dict[str, SimulationResult]:
        """The runs of the last good redraw, by their labels (for a replay or a report)."""
        return {self.labels[role]: r for role, r in self._results.items()}

    def _submit(self, full: bool = False) -> None:
        self.runner.submit((self.values(), full))

    # ------------------------------------------------------------------ serving a change
    def _serve(self, request: tuple[dict[str, Any], bool]) -> None:
        """Serve one request (in the runner's thread). An unexpected exception (a bug, not a
        refused value) is shown in the status line in one line too, and kept for
        :meth:`wait` to raise."""
        try:
            self._serve_one(request)
        except Exception as err:
            self._show_error(" ".join(f"{type(err).__name__}: {err}".split()))
            raise

    def _serve_one(self, request: tuple[dict[str, Any], bool]) -> None:
        """Run, measure and redraw for one request."""
        values, full = request
        redraw = Redraw(values)
        start = time.perf_counter()
        runs: dict[str, _Ran] = {}
        try:
            main, other = self.session.scenarios(values, full)
            redraw.timings["build"] = time.perf_counter() - start
            redraw.duration = main.simulation.duration
            scenarios = {role: scenario for role, scenario in (("explored", main),
                         ("comparison", other)) if scenario is not None}
            runs = self._run(scenarios, redraw)
        except HybridImpedanceError as err:
            redraw.error = str(err)
        if redraw.error is not None and not runs:
            self._publish(redraw, None)
            return
        mark = time.perf_counter()
        for role, ran in runs.items():
            if ran.figures is None:
                ran.figures = figures(ran.result, scenarios[role].controller)
            redraw.figures[role] = ran.figures
        redraw.timings["metrics"] = time.perf_counter() - mark
        results = {role: ran.result for role, ran in runs.items()}
        mark = time.perf_counter()
        if redraw.error is None and self._good is not None:
            self.previous = self._good
        svg = self.plot.svg({"explored before": self._results.get("explored"),
                             "comparison before": self._results.get("comparison"), **results},
                            self.labels)
        self._publish(redraw, svg)
        redraw.timings["plot"] = time.perf_counter() - mark
        if redraw.error is None:
            self._results, self._good = results, redraw
        if self._viewer is not None and "explored" in results:
            mark = time.perf_counter()
            self._show_motion(results)
            redraw.timings["viewer"] = time.perf_counter() - mark

    def _run(self, scenarios: Mapping[str, Scenario], redraw: Redraw) -> dict[str, _Ran]:
        """Run the scenarios in parallel (the compiled engine releases the GIL), those run in
        the last :data:`RECENT` changes taken as they were; a diverged run's samples up to then
        are kept and its message is the redraw's error."""
        mark = time.perf_counter()
        keys = {role: scenario_hash(s) for role, s in scenarios.items()}
        futures = {role: self._pool.submit(_run_cached, scenarios[role], self.engine)
                   for role, key in keys.items() if key not in self._recent}
        runs: dict[str, _Ran] = {}
        for role, key in keys.items():
            if role not in futures:
                runs[role] = self._recent[key]
                redraw.reused.append(role)
                continue
            try:
                runs[role] = self._recent[key] = _Ran(futures[role].result())
                while len(self._recent) > RECENT:
                    self._recent.pop(next(iter(self._recent)))
            except SimulationDiverged as err:
                runs[role] = _Ran(err.result)
                redraw.error = f"{self.labels[role]}: {err}"
            except HybridImpedanceError as err:
                redraw.error = f"{self.labels[role]}: {err}"
        redraw.timings["run"] = time.perf_counter() - mark
        redraw.engines = {role: str(ran.result.info.engine) for role, ran in runs.items()}
        return runs

    def _publish(self, redraw: Redraw, svg: str | None) -> None:
        """Show ``redraw``: the plot and table (unless refused), the status line."""
        if svg is not None:
            self.plot_view.value = svg
            columns: dict[str, Figures | None] = {self.labels["explored"]:
                                                  redraw.figures.get("explored")}
            if self.previous is not None and redraw.error is None:
                columns["before the change"] = self.previous.figures.get("explored")
            if "comparison" in self.labels:
                columns[self.labels["comparison"]] = redraw.figures.get("comparison")
            self.table_view.value = table_html(columns)
            redraw.shown = time.perf_counter()
        if redraw.error is not None:
            self._show_error(redraw.error)
        else:
            engines = ", ".join(sorted(set(redraw.engines.values())))
            self.status.value = (f"<span style='color:#555'>ran {redraw.duration:g} s on "
                                 f"{engines} in {1e3 * redraw.timings.get('run', 0):.0f} ms"
                                 "</span>")
        with self._lock:
            self.last = redraw
            self.redraws += 1

    def _show_error(self, message: str) -> None:
        self.status.value = f"<span style='color:#b00'>error: {html.escape(message)}</span>"

    def _notes(self) -> widgets.HTML:
        """Which parameters do not act on the comparison, and why."""
        notes = [f"{html.escape(name)}: not applied to the comparison ({html.escape(why)})"
                 for name, why in self.session.not_applied.items()]
        return widgets.HTML("<br>".join(f"<small>{n}</small>" for n in notes))

    # ------------------------------------------------------------------ buttons
    def save(self, path: str | Path) -> Path | None:
        """Write the current settings as a scenario file (relative to the panel's folder);
        returns its path, or None with the one-line reason in the status line."""
        target = self.folder / Path(path)
        try:
            written = self.session.save(target, self.values())
        except HybridImpedanceError as err:
            self._show_error(str(err))
            return None
        self.status.value = (f"<span style='color:#060'>wrote {html.escape(str(written))}: "
                             f"hybrid-impedance run {html.escape(written.name)}</span>")
        return written

    # ------------------------------------------------------------------ viewer
    def _start_viewer(self) -> None:
        from ..viz import MeshcatServer

        self._viewer = MeshcatServer()
        self.viewer_view.value = (f"<iframe src='{self._viewer.url}' style='width:640px;"
                                  "height:360px;border:none'></iframe>")

    def _show_motion(self, results: Mapping[str, SimulationResult]) -> None:
        """The replay of the runs in the viewer."""
        from ..viz import Replay

        runs = {self.labels[role]: r for role, r in results.items()}
        with cached_loads():
            Replay(runs, fps=20.0).draw(self._viewer.visualizer)

    # ------------------------------------------------------------------ display, close
    def _repr_mimebundle_(self, **kwargs: Any) -> Any:
        return self.widget._repr_mimebundle_(**kwargs)

    def close(self) -> None:
        """Stop the runner, the runs' threads and the viewer."""
        self.runner.close()
        self._pool.shutdown(wait=True)
        if self._viewer is not None:
            self._viewer.close()


def explore(scenario: Explored, parameters: Sequence[str] | Mapping[str, Any], *,
            compare: Explored | None = "constant", horizon: float = 3.0, engine: str = "auto",
            debounce: float = 0.05, viewer: bool = False, folder: str | Path = ".") -> Panel:
    """A panel of sliders that re-run ``scenario`` as they move.

    Parameters
    ----------
    scenario : a :class:`~hybrid_impedance.Scenario`, a ``ScenarioSpec``, a catalogue name
        (``"thesis"``, ``"wall"``) or a scenario file (``FILE.toml``; a Scenario cannot be
        saved as a file).
    parameters : dotted names (``"controller.c2_bar[2]"``, ``"obstacles[0].stiffness"``,
        ``"variable_c2"``), or name → range: ``(low, high)``, a list of choices, or None for
        the range derived from the field's declaration and value.
    compare : ``"constant"`` (the constant c_2 with the same changes where they apply), a
        comparison scenario, or None.
    horizon : simulated time of a run after a change, s (the button runs the full length).
    engine : ``"auto"`` (the fastest that can run the scenario), or a named engine.
    debounce : quiet time before a change is run, s: a drag runs once it pauses, with its
        last value.
    viewer : show the runs' motion in a local Meshcat viewer (127.0.0.1) under the plot.
    folder : where the save button writes the scenario file.

    Raises
    ------
    ParameterError
        For an unknown parameter, a bad range, horizon or comparison.
    """
    return Panel(Session(scenario, parameters, compare, horizon), engine, debounce, viewer,
                 folder)
