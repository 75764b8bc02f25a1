"""Tuning: each arm's gains and contact-aware settings found with Optuna, robust over sensor
noise and payload, resumable, on one machine or many.

::

    from hybrid_impedance.experiments import tune

    file = tune.load_tuning_file("studies/tune_wall.toml", ["base.robot=ur5", "trials=40"])
    outcome = tune.tune(file, "out/tune-ur5", workers=2)    # continues if run again
    outcome.chosen                                          # the trial written as best.toml

* :mod:`~hybrid_impedance.experiments.tune.tuning_file`: the tuning file (TOML) and ``--set``;
* :mod:`~hybrid_impedance.experiments.tune.scenario_file`: scenario files (``best.toml``, the
  base), a catalogue call and dotted settings;
* :mod:`~hybrid_impedance.experiments.tune.space`: the searched parameters, bounds and scale;
* :mod:`~hybrid_impedance.experiments.tune.objectives`: objectives (figures of
  ``metrics.summary``) and constraints;
* :mod:`~hybrid_impedance.experiments.tune.trial`: the robust trial over seeds and payloads,
  pruned at the first divergence, with the robot models built once per process;
* :mod:`~hybrid_impedance.experiments.tune.tuner`: the ask-and-tell runner, storage, resuming,
  local processes or Dask;
* :mod:`~hybrid_impedance.experiments.tune.outputs`: the selection rule, ``best.toml``, the
  plots and ``trials.csv``.

Needs Optuna (``pip install -e ".[tune]"``); only :func:`tune` imports it.
"""

from .objectives import Constraints, Objective
from .outputs import RULE, choose_trial, pareto_front
from .scenario_file import ScenarioSpec, load_scenario_file, write_scenario_file
from .space import Parameter, SearchSpace
from .trial import TrialJob, evaluate_trial
from .tuner import STORAGE, TuneOutcome, TuneProgress, tune
from .tuning_file import Robust, RunSpec, TuningFile, load_tuning_file, override

__all__ = ["Constraints", "Objective", "Parameter", "RULE", "Robust", "RunSpec", "STORAGE",
           "ScenarioSpec", "SearchSpace", "TrialJob", "TuneOutcome", "TuneProgress",
           "TuningFile", "choose_trial", "evaluate_trial", "load_scenario_file",
           "load_tuning_file", "override", "pareto_front", "tune", "write_scenario_file"]
