"""Fixtures shared by the sweep tests: a two-point study of the thesis scenario and the lines
of its checkpoint, each made once per module."""

from __future__ import annotations

import pytest
from sweep_helpers import CountingExecutor

from hybrid_impedance.experiments import scenarios
from hybrid_impedance.experiments.sweep import Study, Sweep, run_study
from hybrid_impedance.experiments.sweep.runner import CHECKPOINT


@pytest.fixture(scope="module")
def study() -> Study:
    """The thesis scenario for 0.05 s at two noise seeds."""
    return Study(scenarios.thesis(duration=0.05), (Sweep("s", grid={"seed": [0, 1]}),))


@pytest.fixture(scope="module")
def checkpoint_lines(study: Study, tmp_path_factory: pytest.TempPathFactory) -> list[bytes]:
    """The two lines of the study's checkpoint, as written (with their newlines)."""
    out = tmp_path_factory.mktemp("good")
    with CountingExecutor() as pool:
        run_study(study, out, executor=pool)
    return (out / CHECKPOINT).read_bytes().splitlines(keepends=True)
