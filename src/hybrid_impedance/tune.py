"""Tuning with Optuna (a public alias of :mod:`hybrid_impedance.experiments.tune`)."""

from .experiments.tune import (
    RULE,
    STORAGE,
    Constraints,
    Objective,
    Parameter,
    Robust,
    RunSpec,
    ScenarioSpec,
    SearchSpace,
    TrialJob,
    TuneOutcome,
    TuneProgress,
    TuningFile,
    choose_trial,
    evaluate_trial,
    load_scenario_file,
    load_tuning_file,
    override,
    pareto_front,
    tune,
    write_scenario_file,
)

__all__ = ["Constraints", "Objective", "Parameter", "RULE", "Robust", "RunSpec", "STORAGE",
           "ScenarioSpec", "SearchSpace", "TrialJob", "TuneOutcome", "TuneProgress",
           "TuningFile", "choose_trial", "evaluate_trial", "load_scenario_file",
           "load_tuning_file", "override", "pareto_front", "tune", "write_scenario_file"]
