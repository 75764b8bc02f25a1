"""What the explore panel runs: the explored scenario, its comparison, and the scenario file of
the current settings, without any widget.

The explored scenario is given as a :class:`~hybrid_impedance.Scenario`, a
:class:`~hybrid_impedance.experiments.tune.scenario_file.ScenarioSpec` (a catalogue call and
dotted settings), a catalogue name (``"thesis"``, ``"wall"``) or the path of a scenario file.
Every change is a dotted parameter set by :func:`~hybrid_impedance.experiments.sweep.
parameters.set_parameters`, so it is validated as the scenario validates it.

The comparison is by default the constant law: the explored ABSMC-PID controller without its
variable-c_2 schedule and contact-aware options (constant c_2 = c̄_2, the same gains), on the
same scenario; or any scenario given (a baseline). The panel's changes are applied to it where
they apply: a parameter applies when the comparison has the field and accepts the explored
scenario's value of it (``controller.c1[2]`` applies to the constant law, the schedule's
``controller.variable_c2.eta[0]`` does not); :attr:`Session.not_applied` says, for each one
that does not, why.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from ...control.absmc_pid import ABSMCPIDParams
from ...experiments.scenario import Scenario
from ...experiments.sweep.parameters import set_parameters
from ...experiments.tune.scenario_file import ScenarioSpec, load_scenario_file, write_scenario_file
from ...model.errors import HybridImpedanceError, ParameterError
from .ranges import Range, ranges

__all__ = ["Session", "constant_law", "explored"]

Explored = Scenario | ScenarioSpec | str | Path
"""What :func:`explored` reads: a scenario, a spec, a catalogue name or a scenario file."""


def explored(scenario: Explored) -> tuple[Scenario, ScenarioSpec | None]:
    """The scenario to explore and its spec (None for a :class:`Scenario` given as such).

    Raises
    ------
    ParameterError
        For anything else; TuningError for a refused spec or scenario file.
    """
    if isinstance(scenario, Scenario):
        return scenario, None
    if isinstance(scenario, ScenarioSpec):
        return scenario.scenario(), scenario
    if isinstance(scenario, Path) or (isinstance(scenario, str) and scenario.endswith(".toml")):
        spec, built = load_scenario_file(scenario)
        return built, spec
    if isinstance(scenario, str):
        spec = ScenarioSpec(scenario)
        return spec.scenario(), spec
    raise ParameterError(f"explore takes a Scenario, a ScenarioSpec, a catalogue name ('thesis', "
                         f"'wall') or a scenario file FILE.toml, got {type(scenario).__name__}")


def constant_law(scenario: Scenario) -> Scenario:
    """``scenario`` with the constant c_2: its ABSMC-PID controller without the variable-c_2
    schedule and the contact-aware options (the same gains, c_2 = c̄_2).

    Raises
    ------
    ParameterError
        For a controller that is not ABSMC-PID (give the comparison scenario itself).
    """
    controller = scenario.controller
    if not isinstance(controller, ABSMCPIDParams):
        raise ParameterError(f"the constant law is ABSMC-PID's constant c_2, and this scenario "
                             f"runs {type(controller).__name__}; give compare=None or a "
                             "comparison scenario")
    constant = dataclasses.replace(controller, variable_c2=None, contact_selection=None,
                                   integral=None, approach=None)
    return scenario.replace(name=f"{scenario.name} (constant c_2)", controller=constant)


class Session:
    """The scenarios of an exploration.

    Parameters
    ----------
    scenario : what to explore (see :func:`explored`).
    parameters : dotted names, or name → range (``(low, high)``, a list of choices, or None
        for the range derived from the field, :mod:`~hybrid_impedance.present.explore.ranges`).
    compare : ``"constant"`` (the constant law), a comparison scenario (or spec, catalogue name,
        scenario file), or None for none.
    horizon : the simulated time of a run after a change, s (at most the scenario's duration;
        the full length runs on request).

    Raises
    ------
    ParameterError
        For an unknown parameter, a bad range, a bad horizon or comparison.
    """

    def __init__(self, scenario: Explored, parameters: Sequence[str] | Mapping[str, Any],
                 compare: Explored | None = "constant", horizon: float = 3.0) -> None:
        self.base, self.spec = explored(scenario)
        self.ranges: dict[str, tuple[Range, Any]] = ranges(self.base, parameters)
        if isinstance(horizon, bool) or not isinstance(horizon, (int, float)) \
                or not 0 < horizon < float("inf"):
            raise ParameterError(f"horizon must be a number of seconds > 0, got {horizon!r}")
        self.horizon = min(float(horizon), self.base.simulation.duration)
        self.comparison: Scenario | None = None
        if isinstance(compare, str) and compare == "constant":
            self.comparison = constant_law(self.base)
        elif compare is not None:
            self.comparison = explored(compare)[0]
        self.initial = {name: value for name, (_, value) in self.ranges.items()}
        self.not_applied: dict[str, str] = {}
        """Parameter → why it does not apply to the comparison (one line)."""
        if self.comparison is not None:
            for name, value in self.initial.items():
                try:
                    set_parameters(self.comparison, {name: value})
                except HybridImpedanceError as err:
                    self.not_applied[name] = str(err)

    def changes(self, values: Mapping[str, Any]) -> dict[str, Any]:
        """The values that differ from the explored scenario's, by name: in value or in type
        (``True`` is not the selection's 1.0: it is set, and refused)."""
        return {name: value for name, value in values.items()
                if type(value) is not type(self.initial[name]) or value != self.initial[name]}

    def scenarios(self, values: Mapping[str, Any], full: bool = False
                  ) -> tuple[Scenario, Scenario | None]:
        """The explored scenario and its comparison with ``values`` set (name → value), each
        over the horizon, or their whole duration with ``full``.

        Raises
        ------
        ParameterError
            Naming the parameter, for a value a scenario refuses.
        """
        unknown = sorted(set(values) - set(self.ranges))
        if unknown:
            raise ParameterError(f"not a parameter of this panel: {unknown}; its parameters "
                                 f"are {sorted(self.ranges)}")
        changes = self.changes(values)
        main = set_parameters(self.base, changes) if changes else self.base
        other = None
        if self.comparison is not None:
            applied = {k: v for k, v in changes.items() if k not in self.not_applied}
            try:
                other = set_parameters(self.comparison, applied) if applied else self.comparison
            except ParameterError as err:
                raise ParameterError(f"comparison: {err}") from None
        if not full:
            main = main.with_duration(min(self.horizon, main.simulation.duration))
            other = None if other is None else other.with_duration(
                min(self.horizon, other.simulation.duration))
        return main, other

    def save(self, path: str | Path, values: Mapping[str, Any]) -> Path:
        """Write the explored scenario with ``values`` as a scenario file that ``hybrid-impedance
        run FILE.toml`` runs (its full length: the horizon is the panel's), and read it back.

        Raises
        ------
        ParameterError
            For a scenario given as a :class:`Scenario` (a scenario file is a catalogue call and
            settings), or a file its reader refuses (then nothing is left at ``path``).
        """
        if self.spec is None:
            raise ParameterError("a scenario file is a catalogue call with settings: explore a "
                                 "catalogue name, a ScenarioSpec or a scenario file to save one")
        path = Path(path)
        if path.suffix != ".toml":
            raise ParameterError(f"a scenario file ends in .toml, got {str(path)!r}")
        if path.exists():
            raise ParameterError(f"{path} exists; give another name (nothing is overwritten)")
        spec = dataclasses.replace(self.spec, settings={**self.spec.settings,
                                                        **self.changes(values)})
        write_scenario_file(path, spec, "written by hybrid_impedance.explore; run it with\n"
                            f"hybrid-impedance run {path.name}")
        try:
            load_scenario_file(path)
        except HybridImpedanceError:
            path.unlink()
            raise
        return path
