"""The plots: axes fitted to the data, a diverged run off the scale, a start spike off a
robust range, thinned lines that keep every extreme."""

import numpy as np


def test_plots_fit_the_data_and_keep_a_diverged_run_off_the_scale():
    from hybrid_impedance import scenarios
    from hybrid_impedance.present import plots

    good = scenarios.thesis(True, duration=0.3).run()
    bad = scenarios.thesis(False, duration=0.3).run()
    bad.force[150:] *= 100.0                          # as a run that blew up
    fig = plots.forces({"good": good, "bad": bad}, diverged={"bad": "diverged at t = 0.15 s"})
    top = fig.axes[1]                                  # F_z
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
