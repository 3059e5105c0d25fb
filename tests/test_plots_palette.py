"""Figures for any policy (issue 19, item 4; issue 22, item 3): a stable colour per policy name, the run's policy
list in every figure and legend, fig9's observer switch-on, the wind window shaded, fig11 on a log scale, and a
caption on every figure. The logs are synthetic (a few samples), so no flight is needed."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.colors import to_hex

from hexa_gym.evaluation import plots
from hexa_gym.evaluation.metrics import RunLog

FAKE = "my_fancy_pd"  # a policy name nobody registered


def fake_log(error_m: float, t_end: float = 4.0, force_window: tuple[float, float] | None = None) -> RunLog:
    t = np.linspace(0.0, t_end, 41)
    n = len(t)
    x1 = np.zeros((n, 6))
    x1[:, 0] = error_m * (1 + np.sin(t))
    force = np.zeros((n, 3))
    if force_window is not None:
        force[(t >= force_window[0]) & (t <= force_window[1]), 0] = 0.5
    return RunLog(
        t=t, x1=x1, x2=np.zeros((n, 6)), ref_pose=np.zeros((n, 6)), ref_vel=np.zeros((n, 6)),
        action=np.full((n, 6), 650.0), rotor_speeds=np.full((n, 6), 650.0), saturated=np.zeros(n, bool),
        force_world=force, torque_body=np.zeros((n, 3)), estimate=np.zeros((n, 6)),
        mass_nominal=2.1, hover_speed=650.0, omega_max=1500.0,
    )  # fmt: skip


def span(patch) -> tuple[float, float]:
    """The time range of an ``axvspan`` (a Rectangle in recent matplotlib, a Polygon before)."""
    if hasattr(patch, "get_width"):
        return patch.get_x(), patch.get_x() + patch.get_width()
    x = np.asarray(patch.get_xy())[:, 0]
    return x.min(), x.max()


@pytest.fixture
def drawn(monkeypatch, tmp_path):
    """Capture every figure ``plots`` saves (by file name), and write the real file too."""
    figures = {}
    save = plots._save

    def capture(fig, out, name, policies):
        figures[name] = fig
        return save(fig, out, name, policies)

    monkeypatch.setattr(plots, "_save", capture)
    return figures


def test_built_ins_keep_their_colours_and_a_new_name_gets_its_own():
    assert plots.policy_color("adrc") == "#1f77b4" and plots.policy_color("smc") == "#d62728"
    assert plots.policy_color(FAKE) in plots.OTHER_COLORS
    assert not set(plots.OTHER_COLORS) & set(plots.POLICY_COLORS.values())
    # a hash of the name's bytes (not Python's per-process hash()): the same colour in every run and process
    assert plots.policy_color(FAKE) == plots.OTHER_COLORS[1] == "#e377c2"


def test_every_figure_takes_its_policies_from_the_run(drawn, tmp_path):
    (tmp_path / "logs").mkdir()
    policies = ["adrc", "smc", FAKE]
    for p, err in zip(policies, (1e-5, 0.05, 0.002)):
        fake_log(err).save(tmp_path / "logs" / f"paper_smc_comparison__{p}__seed0.npz")
    runs = [
        {"scenario": s, "policy": p, "seed": 0, "metrics": {"rms_position_error_m": 0.01, "crashed": False}}
        for s in ("paper_smc_comparison", "dryden")
        for p in policies
        if not (s == "paper_smc_comparison" and p == "adrc")  # a policy missing from the first scenario
    ]
    made = plots.make_figures(tmp_path, runs, ["paper_smc_comparison", "dryden"], policies)
    assert {p.name for p in made} == {"fig11_adrc_vs_smc.png", "comparison_rms.png"}

    fig11 = drawn["fig11_adrc_vs_smc.png"]
    top = fig11.axes[0]
    assert top.get_yscale() == "log"  # every line readable, the 1e-5 m one too
    colours = {line.get_label(): to_hex(line.get_color()) for line in top.get_lines()}
    assert colours == {p: plots.policy_color(p) for p in policies}
    assert min(np.min(line.get_ydata()) for line in top.get_lines()) >= plots.ERROR_FLOOR_CM

    bars = drawn["comparison_rms.png"].axes[0]
    legend = {t.get_text(): to_hex(h.get_facecolor()) for t, h in zip(bars.get_legend().get_texts(),
                                                                     bars.get_legend().legend_handles)}  # fmt: skip
    assert legend == {p: plots.policy_color(p) for p in policies}  # adrc listed, though absent from one scenario
    bar_colours = {to_hex(patch.get_facecolor()) for patch in bars.patches}
    assert bar_colours == {plots.policy_color(p) for p in policies}
    for name, fig in drawn.items():  # each caption names the run's policies
        assert any(FAKE in t.get_text() for t in fig.texts), name


def test_payload_names_its_policy_and_marks_the_observer_switch_on(drawn, tmp_path):
    (tmp_path / "logs").mkdir()
    fake_log(0.3, force_window=(2.0, 3.0)).save(tmp_path / "logs" / f"paper_payload__{FAKE}__seed0.npz")
    runs = [{"scenario": "paper_payload", "policy": FAKE, "seed": 0, "metrics": {"rms_position_error_m": 0.3, "crashed": False},
             "config": {"policy": {"observer": {"on_after_s": 1.0}}}}]  # fmt: skip
    plots.make_figures(tmp_path, runs, ["paper_payload"], [FAKE])  # no adrc in the run: the figure shows FAKE
    left, right = drawn["fig9_payload.png"].axes
    assert FAKE in left.get_title()
    switch = [line for line in left.get_lines() if "observer on" in line.get_label()]
    assert len(switch) == 1 and np.all(np.asarray(switch[0].get_xdata()) == 1.0)
    spans = [p for p in left.patches]  # the load's window, shaded
    assert len(spans) == 1
    assert span(spans[0]) == pytest.approx((2.0, 3.0), abs=0.11)  # one 0.1 s sample either way
    assert "observer" in plots.caption("fig9_payload.png", [FAKE]) and FAKE in plots.caption("fig9_payload.png", [FAKE])


def test_wind_shear_shades_the_wind_window(drawn, tmp_path):
    (tmp_path / "logs").mkdir()
    fake_log(0.01, t_end=50.0, force_window=(31.0, 45.0)).save(tmp_path / "logs" / "paper_wind_shear__adrc__seed0.npz")
    plots.make_figures(tmp_path, [], ["paper_wind_shear"], ["adrc"])
    fig = drawn["fig6_wind_shear.png"]
    for ax in fig.axes:
        (shaded,) = ax.patches
        assert span(shaded) == pytest.approx((31.0, 45.0), abs=1.3)  # the 1.25 s sampling of the fake log
    assert "31-45 s" in plots.caption("fig6_wind_shear.png", ["adrc"])
