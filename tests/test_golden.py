"""The headline figures the README states, pinned: the thesis pair from the literal start
(seed 0) and the contact-aware law on the same scenario. A change of the method, the plant or
the metrics that moves them fails here and must be published with its before/after table."""

from __future__ import annotations

import pytest

from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios


@pytest.fixture(scope="module")
def impacts() -> dict[str, float]:
    runs = {"variable": scenarios.thesis(True), "constant": scenarios.thesis(False),
            "contact-aware": scenarios.thesis(True, contact_aware=True)}
    return {law: metrics.summary(s.run(engine="python")).peak_impact_force_z
            for law, s in runs.items()}


def test_the_thesis_pair_gives_the_readmes_impacts(impacts):
    """35.6 N against 49.7 N (ratio 0.72; the seed reports 26 / 52 N)."""
    assert round(impacts["variable"], 1) == 35.6
    assert round(impacts["constant"], 1) == 49.7
    assert round(impacts["variable"] / impacts["constant"], 2) == 0.72


def test_the_contact_aware_law_gives_the_readmes_headline(impacts):
    """6.8 N, 0.14 of the constant law's first impact, from the literal start."""
    assert round(impacts["contact-aware"], 1) == 6.8
    assert round(impacts["contact-aware"] / impacts["constant"], 2) == 0.14
