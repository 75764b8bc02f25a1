"""The plots: axes fitted to the data, a diverged run off the scale, a start spike off a
robust range, thinned lines that keep every extreme; every run in full (each force axis with
contact, each task axis with its unit, each run on its own task's axes) or a note saying what
it lacks."""

import dataclasses

import numpy as np
import pytest


def test_plots_fit_the_data_and_keep_a_diverged_run_off_the_scale():
    from hybrid_impedance.experiments import scenarios
    from hybrid_impedance.present import plots

    good = scenarios.thesis(True, duration=0.3).run()
    bad = scenarios.thesis(False, duration=0.3).run()
    bad.force[150:] *= 100.0                          # as a run that blew up
    fig = plots.forces({"good": good, "bad": bad}, diverged={"bad": "diverged at t = 0.15 s"})
    assert [ax.get_ylabel() for ax in fig.axes] == ["F_z (N)"]     # the one contact axis
    top = fig.axes[0]
    low, high = top.get_ylim()
    assert low <= good.force[:, 2].min() and high >= good.force[:, 2].max()
    assert high - low < 1.2 * np.ptp(good.force[:, 2]) + 1e-6
    assert "bad (diverged at t = 0.15 s)" in [t.get_text() for t in fig.axes[0].get_legend()
                                               .get_texts()]
    xy = plots.paths({"good": good}).axes[0]
    (x0, x1), (y0, y1) = xy.get_xlim(), xy.get_ylim()
    assert x0 <= good.x[:, 0].min() and x1 >= good.x[:, 0].max() and x1 - x0 < 1.0
    assert y0 <= good.x[:, 1].min() and y1 >= good.x[:, 1].max()


def test_a_start_spike_is_drawn_off_a_robust_range_and_written_in_the_panel():
    from hybrid_impedance.present import plots

    t = np.linspace(0.0, 10.0, 10_001)
    tau = np.sin(t)[:, None].repeat(3, axis=1)
    tau[10] = 400.0
    fig = plots.series_panels({"run": _Stub(t, tau)}, "τ", lambda r: r.tau, range(1), ["τ"],
                              robust=True, unit="N·m")
    ax = fig.axes[0]
    assert ax.get_ylim()[1] < 5.0
    assert [x.get_text() for x in ax.texts] == ["off scale: 400 N·m at t = 0.01 s"]


class _Stub:
    def __init__(self, t: np.ndarray, tau: np.ndarray) -> None:
        self.t, self.tau = t, tau


def test_thin_keeps_every_extreme():
    from hybrid_impedance.present.plots import thin

    t = np.linspace(0.0, 1.0, 100_001)
    y = np.sin(40 * t)
    y[31_337] = 9.0
    tt, yy = thin(t, y, 2000)
    assert len(tt) <= 2002 and yy.max() == 9.0 and yy.min() == y.min()
    assert np.all(np.diff(tt) > 0)


# ------------------------------------------------------- every run in full, or a note
@pytest.fixture(scope="module")
def runs():
    """0.3 s of the thesis on its end-effector task (contact on z only) and on its joint task
    under computed torque (no s, k̂, c_2) and under ABSMC-PID (s, k̂ in joint units)."""
    from engine_helpers import on_joints

    from hybrid_impedance.experiments import scenarios

    base = scenarios.thesis(True, duration=0.3)
    return {"ee": base.run(), "ct": on_joints(base, "computed-torque").run(),
            "joint absmc": on_joints(base, "absmc-pid").run()}


def _labels(ax) -> list[str]:
    return [line.get_label() for line in ax.get_lines()]


def _note(fig) -> str:
    (ax,) = fig.axes
    return ax.texts[0].get_text()


def test_forces_draw_every_axis_a_run_has_contact_on(runs):
    from hybrid_impedance.present import plots

    ee = runs["ee"]
    wall = dataclasses.replace(ee, force=ee.force * np.array([0.0, 1.0, 1.0]) + [0.0, 15.5, 0])
    fig = plots.forces({"ee": ee, "wall on y": wall})
    assert [ax.get_ylabel() for ax in fig.axes] == ["F_y (N)", "F_z (N)"]
    assert _labels(fig.axes[0]) == ["ee", "wall on y"]
    assert [ax.get_ylabel() for ax in plots.forces({"ee": ee}, axes=(0, 2)).axes] == \
        ["F_x (N)", "F_z (N)"]                               # asked for: drawn


def test_runs_of_different_tasks_are_each_drawn_on_their_own_labelled_axes(runs):
    """An end-effector run (m) and a joint run (rad) together: one panel per task axis of
    either, with its unit, each run (and the desired line, from a run of that task) only on
    its own task's axes; every axis of a 3-axis task is shown."""
    from hybrid_impedance.present import plots

    pair = {"ee": runs["ee"], "ct": runs["ct"]}
    fig = plots.tracking(pair)
    assert [ax.get_ylabel() for ax in fig.axes] == [
        "x (m)", "y (m)", "z (m)", "q1 (rad)", "q2 (rad)", "q3 (rad)"]
    assert all(_labels(ax) == ["desired", "ee"] for ax in fig.axes[:3])
    assert all(_labels(ax) == ["desired", "ct"] for ax in fig.axes[3:])
    desired = fig.axes[3].get_lines()[0].get_ydata()
    np.testing.assert_array_equal(desired, runs["ct"].task_reference[:, 0])
    assert [ax.get_ylabel() for ax in plots.tracking(pair, axes=("q2", 0)).axes] == [
        "q2 (rad)", "x (m)"]
    errors = plots.joint_errors(pair)
    assert [ax.get_ylabel() for ax in errors.axes] == [
        "|e_x| (m)", "|e_y| (m)", "|e_z| (m)", "|e_q1| (rad)", "|e_q2| (rad)", "|e_q3| (rad)"]
    assert all(_labels(ax) == ["ct"] for ax in errors.axes[3:])
    path = plots.paths({"ct": runs["ct"], "ee": runs["ee"]}).axes[0]     # the ee run's desired
    assert _labels(path) == ["desired", "ct", "ee"]
    np.testing.assert_array_equal(path.get_lines()[0].get_xdata(), runs["ee"].task_reference[:, 0])


def test_diagnostics_carry_the_units_of_the_runs_own_axes(runs):
    from hybrid_impedance.present import plots

    assert [ax.get_ylabel() for ax in plots.sliding({"ee": runs["ee"]}).axes] == \
        ["s (m/s)", "k̂ (N)"]
    assert [ax.get_ylabel() for ax in plots.sliding({"joint": runs["joint absmc"]}).axes] == \
        ["s (rad/s)", "k̂ (N·m)"]
    both = plots.impedance({"ee": runs["ee"], "joint": runs["joint absmc"]})
    assert [ax.get_ylabel() for ax in both.axes] == [
        "c_2 (1/s)", "B_d (N·s/m, N·m·s/rad)", "K_d (N/m, N·m/rad)"]


@pytest.mark.parametrize("figure", ("sliding", "impedance", "forces"))
def test_a_figure_no_run_has_the_data_of_is_a_note_whichever_function_draws_it(
        runs, figure, tmp_path):
    """Called from a script as ``plots.sliding(runs)`` (a KeyError: 's' before) or through
    save_all, a figure without data says why instead of failing or drawing nothing."""
    from hybrid_impedance.present import plots

    ct = runs["ct"]
    lacking = {"ct": ct if figure != "forces" else dataclasses.replace(
        ct, force=np.zeros_like(ct.force))}
    reason = {"sliding": "no run has the diagnostics ['s', 'k_hat']",
              "impedance": "no run has the diagnostics ['c2', 'damping_d', 'stiffness_d']",
              "forces": "no run touched anything (F_e = 0 throughout)"}[figure]
    assert plots.lacking(lacking, figure) == reason
    assert _note(getattr(plots, figure)(lacking)) == f"skipped: {reason}"
    saved = plots.save_all(lacking, tmp_path)
    assert saved.skipped[figure] == reason
    assert not (tmp_path / f"{figure}.png").exists()


def test_a_run_that_lacks_a_figures_data_is_named_so_beside_the_runs_that_have_it(runs,
                                                                                 tmp_path):
    from hybrid_impedance.present import plots

    mixed = {"ee": runs["ee"], "ct": runs["ct"]}
    fig = plots.sliding(mixed)
    assert _labels(fig.axes[0]) == ["ee x", "ee y", "ee z", "ct: no s, k_hat"]
    assert _labels(fig.axes[1]) == ["ee x", "ee y", "ee z"]
    assert plots.lacking(mixed, "sliding") is None
    saved = plots.save_all(mixed, tmp_path)
    assert not saved.skipped and (tmp_path / "sliding.png").exists()


@pytest.mark.parametrize("call, message", [
    (lambda plots, runs: plots.tracking(runs, axes=(3,)),
     r"^axes: 3 is neither an index of the first run's task axes \(0 to 2\) nor the name of "
     r"one \(x, y, z\); give one of those$"),
    (lambda plots, runs: plots.tracking(runs, axes=("rz",)), r"^axes: 'rz' is neither"),
    (lambda plots, runs: plots.tracking(runs, axes=(True,)), r"^axes: True is neither"),
    (lambda plots, runs: plots.forces(runs, axes=(0, 3)),
     r"^axes: 3 is not a world axis; give 0, 1 or 2 \(x, y, z\)$"),
    (lambda plots, runs: plots.forces(runs, axes=("z",)), r"^axes: 'z' is not a world axis"),
], ids=("index beyond", "a name no run has", "a flag", "force axis 3", "force axis by name"))
def test_an_axis_a_figure_does_not_have_is_a_one_line_error(runs, call, message):
    from hybrid_impedance.model.errors import ParameterError
    from hybrid_impedance.present import plots

    with pytest.raises(ParameterError, match=message):
        call(plots, {"ee": runs["ee"]})
