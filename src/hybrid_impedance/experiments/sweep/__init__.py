"""Parameter sweeps: grids and random samples over any scenario parameter, run on any
``concurrent.futures.Executor`` (a local process pool by default, a Dask cluster through a
``dask.distributed.Client``), results as a tidy pandas DataFrame (CSV and Parquet).

::

    import numpy as np
    from ... import scenarios
    from ...sweep import Study, Sweep, run_study

    study = Study(base=scenarios.thesis(duration=2.0), sweeps=(Sweep("stiffness", grid={
        "obstacles[0].stiffness": np.geomspace(1e3, 1e5, 5),    # K_e of the surface, N/m
        "variable_c2": [True, False], "seed": range(5)}),))
    outcome = run_study(study, out="out/stiffness")             # resumes if run again
    outcome.table                                               # one row per point

* :mod:`~hybrid_impedance.experiments.sweep.parameters`: dotted names
  (``obstacles[0].stiffness``) and
  aliases (``seed``, ``duration``, ``variable_c2``), set with validation;
* :mod:`~hybrid_impedance.experiments.sweep.study_file`: :class:`Sweep`, :class:`Study`, the TOML
  format;
* :mod:`~hybrid_impedance.experiments.sweep.runner`: :func:`run_study`, executors, resuming;
* :mod:`~hybrid_impedance.experiments.sweep.workers`: the default process pool, whose workers
  never outlive the sweep;
* :mod:`~hybrid_impedance.experiments.sweep.lock`: one sweep at a time per output folder;
* :mod:`~hybrid_impedance.experiments.sweep.records`: scenario hash, flattened metrics,
  checkpoint (validated line by line), tables;
* :mod:`~hybrid_impedance.present.sweep_report`: mean ± std summaries and plots.
"""

from .parameters import ALIASES, get_parameter, set_parameters
from .records import scenario_hash
from .runner import (
    CheckpointWarning,
    FailedPointsWarning,
    SweepOutcome,
    evaluate,
    process_pool,
    run_study,
)
from .study_file import Choice, Integers, LogUniform, Study, Sweep, Uniform, load_study

__all__ = ["ALIASES", "CheckpointWarning", "Choice", "FailedPointsWarning", "Integers",
           "LogUniform", "Study", "Sweep", "SweepOutcome", "Uniform", "evaluate", "get_parameter",
           "load_study", "process_pool", "run_study", "scenario_hash", "set_parameters"]
