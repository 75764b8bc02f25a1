"""The command line: files written, metrics.json contract, clear errors."""

import json

import numpy as np
import pytest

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


def test_run_thesis_contact_aware_writes_the_same_files_and_keys_against_the_constant_law(
        tmp_path, capsys):
    plain, aware = tmp_path / "plain", tmp_path / "aware"
    assert main(["run", "thesis", "--out", str(plain), "--duration", "0.4"]) == 0
    assert main(["run", "thesis", "--contact-aware", "--out", str(aware), "--duration",
                 "0.4"]) == 0
    table = capsys.readouterr().out
    assert "contact-aware" in table and "impact ratio z (aware/const)" in table
    m, reference = (json.loads((d / "metrics.json").read_text()) for d in (aware, plain))
    assert set(reference) <= set(m) and {"literal_variable", "impact_ratio_z_literal"} <= set(m)
    for kind in ("variable", "constant"):
        assert set(m[kind]) == set(reference[kind])
    assert {p.name for p in plain.iterdir()} < {p.name for p in aware.iterdir()}
    assert (aware / "first_contact.png").stat().st_size > 10_000
    # "variable" is the contact-aware law; the ratio is contact-aware / constant
    controller = SimulationResult.load(aware / "variable.npz").metadata["scenario"]["controller"]
    assert controller["contact_selection"] is not None and controller["approach"] is not None
    assert m["constant"] == reference["constant"]
    assert m["impact_ratio_z"] == m["variable"]["peak_impact_force_z"] / \
        m["constant"]["peak_impact_force_z"]
    assert m["impact_ratio_z_literal"] == pytest.approx(reference["impact_ratio_z"])
    assert m["impact_ratio_z"] < m["impact_ratio_z_literal"]


def test_run_wall_contact_aware_on_any_arm(tmp_path):
    assert main(["run", "wall", "--robot", "cool_arm_3dof", "--contact-aware", "--out",
                 str(tmp_path), "--duration", "0.8"]) == 0
    m = json.loads((tmp_path / "metrics.json").read_text())
    assert m["scenario"]["contact_aware"] is True and (tmp_path / "first_contact.png").exists()
    assert m["variable"]["impacts"]["table"]["intended_face"] == "+z"
    assert m["variable"]["first_contact_time_z"] is not None
