"""The command line: files written, metrics.json contract, clear errors."""

import json

import numpy as np

from hybrid_impedance import SimulationResult
from hybrid_impedance.present.cli import main

KEYS = ["peak_force", "peak_impact_force_z", "torque_norm", "torque_tv", "torque_rms",
        "sample_period", "tracking_rms_free"]


def test_run_thesis_writes_results_metrics_and_plots(tmp_path, capsys):
    assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "0.5"]) == 0
    table = capsys.readouterr().out
    assert "peak z impact force (N)" in table and "26 / 52" in table
    m = json.loads((tmp_path / "metrics.json").read_text())
    for kind in ("variable", "constant"):
        assert all(k in m[kind] for k in KEYS)
        assert m[kind]["sample_period"] == 0.001
        r = SimulationResult.load(tmp_path / f"{kind}.npz")
        assert len(r) == 500
        np.testing.assert_allclose(m[kind]["torque_rms"], np.sqrt((r.tau ** 2).mean(0)))
    assert m["impact_ratio_z"] == m["variable"]["peak_impact_force_z"] / \
        m["constant"]["peak_impact_force_z"]
    assert len(list(tmp_path.glob("*.png"))) >= 4


def test_bad_duration_is_a_clear_error(tmp_path, capsys):
    assert main(["run", "thesis", "--out", str(tmp_path), "--duration", "-1"]) == 1
    assert "duration must be a finite number > 0" in capsys.readouterr().err
