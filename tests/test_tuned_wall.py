"""Contact-aware defaults of the wall scenario, and the tuned settings a user of an arm gets
(``run wall --robot ARM --tuned``, ``experiments.tuned``)."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid_impedance import ParameterError
from hybrid_impedance.analysis import metrics
from hybrid_impedance.experiments import scenarios, tuned
from hybrid_impedance.experiments.scenarios import CONTACT_AWARE_ETA
from hybrid_impedance.model.errors import TuningError
from hybrid_impedance.present.cli import main

RUN = "hybrid-impedance run: error: "


def _last_error(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) >= 1
    return err[-1]


def test_the_contact_aware_wall_re_stiffens_its_contact_axes_within_a_centimetre():
    aware = scenarios.wall("cool_arm_3dof", contact_aware=True).controller.variable_c2
    literal = scenarios.wall("cool_arm_3dof").controller.variable_c2
    contact = np.asarray(aware.selection) == 0
    assert contact.sum() == 2 and CONTACT_AWARE_ETA == 1e4            # 1/√η = 1 cm
    assert np.all(np.asarray(aware.eta)[contact] == CONTACT_AWARE_ETA)
    assert np.all(np.asarray(aware.eta)[~contact] == np.asarray(literal.eta)[~contact])
    assert sorted(literal.eta) == [1.0, 100.0, 100.0]         # the literal schedule unchanged


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_the_contact_aware_default_tracks_as_the_constant_law_and_hits_softer(arm):
    constant = metrics.summary(scenarios.wall(arm, variable_c2=False).run(engine="auto"))
    aware = metrics.summary(scenarios.wall(arm, contact_aware=True).run(engine="auto"))
    # free tracking on x was 2.5x (Panda 0.32 against 0.13 mm) and 2.6x (UR5) the constant's
    assert aware.tracking_rms_free[0] <= 1.1 * constant.tracking_rms_free[0]
    assert aware.peak_impact_force_z < constant.peak_impact_force_z
    assert aware.contact_force is not None
    for entry in aware.contact_force.values():   # and presses as its target asks
        assert entry.mean is not None and entry.target_mean is not None
        assert entry.mean <= 1.1 * entry.target_mean


def test_every_shipped_tuned_file_is_read_by_the_strict_reader():
    assert tuned.tuned_arms(), "the package ships tuned settings"
    for arm in tuned.tuned_arms():
        scenario = tuned.tuned_wall(arm, duration=0.01, seed=3, payload=0.25)
        assert scenario.robot == arm and scenario.controller.approach is not None
        assert (scenario.simulation.seed, scenario.payload_mass) == (3, 0.25)
        assert scenario.simulation.duration == 0.01


def test_an_arm_without_tuned_settings_is_one_line_naming_those_with_them(capsys, tmp_path):
    with pytest.raises(ParameterError) as err:
        tuned.tuned_file("cool_arm_3dof")
    message = str(err.value)
    assert "\n" not in message and message.startswith("no tuned settings for 'cool_arm_3dof': "
                                                      "the arms with them are ")
    assert ", ".join(tuned.tuned_arms()) in message
    with pytest.raises(ParameterError, match="no tuned settings for '../../x'"):
        tuned.tuned_file("../../x")                        # a name, never a path
    out = tmp_path / "out"
    assert main(["run", "wall", "--robot", "cool_arm_3dof", "--tuned", "--out", str(out)]) == 1
    assert _last_error(capsys).startswith(f"{RUN}no tuned settings for 'cool_arm_3dof'")
    assert not out.exists()


@pytest.mark.parametrize(("argv", "message"), [
    (["--pose"], "--pose does not apply with --tuned: the tuned settings are the "
                 "contact-aware law on the arm's default 3-D wall scenario; drop one of them"),
    (["--contact-aware"], "--contact-aware does not apply with --tuned"),
    (["--lock", "none"], "--lock does not apply with --tuned"),
])
def test_options_that_do_not_apply_with_tuned_are_refused(capsys, tmp_path, argv, message):
    arm = tuned.tuned_arms()[0]
    out = tmp_path / "out"
    assert main(["run", "wall", "--robot", arm, "--tuned", *argv, "--out", str(out)]) == 1
    assert _last_error(capsys).startswith(RUN + message)
    assert not out.exists()


def test_tuned_applies_to_run_wall_only(capsys, tmp_path):
    assert main(["run", "thesis", "--tuned", "--out", str(tmp_path / "o")]) == 1
    assert _last_error(capsys) == (f"{RUN}--tuned applies to 'run wall' only, not to 'run "
                                   "thesis' (the COOL arm); drop it")


def test_a_shipped_file_that_is_not_an_arms_tuned_wall_is_refused(monkeypatch, tmp_path):
    (tmp_path / "panda.toml").write_text('[scenario]\ncatalogue = "wall"\nrobot = "panda"\n'
                                         'contact_aware = true\n[scenario.set]\n'
                                         'payload_mass = 0.1\n')
    monkeypatch.setattr(tuned, "TUNED_DIR", tmp_path)
    with pytest.raises(TuningError) as err:
        tuned.tuned_wall("panda", duration=0.01)
    assert "\n" not in str(err.value)
    assert "payload_mass" in str(err.value)         # one place per field: the run's payload


def test_run_wall_tuned_runs_the_shipped_settings_against_the_constant_law(tmp_path, capsys):
    from hybrid_impedance import SimulationResult

    arm = tuned.tuned_arms()[0]
    out = tmp_path / "out"
    assert main(["run", "wall", "--robot", arm, "--tuned", "--duration", "0.05", "--seed", "2",
                 "--no-plots", "--no-replay", "--out", str(out)]) == 0
    printed = capsys.readouterr().out
    assert f"tuned {arm}" in printed and f"data/tuned/{arm}.toml" in printed
    ran = SimulationResult.load(out / "variable.npz").info.scenario
    assert ran["controller"] == tuned.tuned_wall(arm, duration=0.05, seed=2).to_dict()[
        "controller"]
    constant = SimulationResult.load(out / "constant.npz").info.scenario["controller"]
    assert constant["variable_c2"] is None and constant["approach"] is None
