"""Parameter sweeps (a public alias of :mod:`hybrid_impedance.experiments.sweep`, with the
reports of :mod:`hybrid_impedance.present.sweep_report`)."""

from .experiments.sweep import (
    ALIASES,
    CheckpointWarning,
    Choice,
    FailedPointsWarning,
    Integers,
    LogUniform,
    Study,
    Sweep,
    SweepOutcome,
    Uniform,
    evaluate,
    get_parameter,
    load_study,
    process_pool,
    run_study,
    scenario_hash,
    set_parameters,
)
from .present.sweep_report import format_summary, summary, write_report

__all__ = [
    "ALIASES", "CheckpointWarning", "Choice", "FailedPointsWarning", "Integers", "LogUniform",
    "Study", "Sweep", "SweepOutcome", "Uniform", "evaluate", "format_summary", "get_parameter",
    "load_study", "process_pool", "run_study", "scenario_hash", "set_parameters", "summary",
    "write_report",
]
