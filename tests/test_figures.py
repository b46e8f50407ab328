"""The bundle's panels (cpg_mujoco.figures) and the scorecard's low-pass."""

import numpy as np
import pytest

from conftest import FLAT_WALK, ROOT
from cpg_mujoco import figures, scenario
from cpg_mujoco.figures import plt


@pytest.fixture(scope="module")
def walk():
    from cpg_mujoco.simulation import Simulation

    sim = Simulation(scenario.load(FLAT_WALK))
    sim.run(2.0)
    return sim.scenarios[0], sim.bodies[0], sim.trajectory()


def test_lowpass_passes_gait_frequencies_and_removes_impact_noise():
    # 20 Hz zero-lag Butterworth: a 2 Hz component (the stride's force) passes unchanged in phase
    # and amplitude, a 100 Hz one (contact chatter) is cut to under 5%.
    from cpg_mujoco.scorecard import lowpass

    t = np.arange(0, 4, 0.002)
    slow, fast = np.sin(2 * np.pi * 2 * t), np.sin(2 * np.pi * 100 * t)
    y = lowpass(slow + fast, 500.0)
    core = slice(250, -250)
    assert np.abs(y[core] - slow[core]).max() < 0.05


def test_stick_panel_has_legend_window_and_terrain(walk):
    sc, body, traj = walk
    fig, ax = plt.subplots()
    t0, t1 = figures.panel_stick(ax, body, traj, scenario=sc)
    assert 0 <= t0 < t1 == pytest.approx(traj["time"][-1])
    labels = {t.get_text(): h.get_color() for t, h in zip(ax.get_legend().get_texts(),
                                                           ax.get_legend().legend_handles)}
    assert labels["right leg"] == figures.RIGHT and labels["left leg"] == figures.LEFT
    assert len(ax.collections) >= 4  # left, trunk, right stick figures and the ground fill
    plt.close(fig)


def test_stairs_are_drawn_as_steps():
    sc = scenario.load(ROOT / "scenarios" / "stairs.toml")
    st = sc["ground.stairs"]
    x, z = figures.terrain_profile(sc, st["start_x"] - 1.0, st["start_x"] + 2.5 * st["tread"])
    assert z[0] == 0.0 and z[-1] == pytest.approx(3 * st["rise"])
    assert sorted(set(np.round(z / st["rise"]).astype(int))) == [0, 1, 2, 3]
    flat = figures.terrain_profile(scenario.load(FLAT_WALK), 0.0, 5.0)[1]
    assert not flat.any()


def test_stick_panel_on_stairs_draws_the_climb():
    """On stairs panel (a) spans the COG from 0.5 m before the first riser (x = 3 m) to 0.5 m past
    the last (5.52 m), or the run's end; no window when the COG never got near the stair."""
    from cpg_mujoco.loop import trajectory

    sc = scenario.load(ROOT / "scenarios" / "stairs.toml")
    t = np.arange(0.0, 10.0, 0.01)
    cog = np.zeros((len(t), 2))
    cog[:, trajectory.column("cog", "x")] = 0.8 * t
    traj = {"time": t, "cog": cog}
    t0, t1 = figures.stairs_window(traj, sc)
    assert t0 == pytest.approx(2.5 / 0.8, abs=0.011) and t1 == pytest.approx(6.02 / 0.8, abs=0.011)
    short = {"time": t[:500], "cog": cog[:500]}  # ends at 4 m, on the stairs
    assert figures.stairs_window(short, sc) == (pytest.approx(2.5 / 0.8, abs=0.011), t[499])
    assert figures.stairs_window({"time": t[:100], "cog": cog[:100]}, sc) is None


def test_tau_s_panel_says_controller_off():
    traj = {"time": np.linspace(0, 1, 11), "tau_s": np.full(11, 27.0), "v_p": np.full(11, np.nan)}
    fig, (a, b) = plt.subplots(2)
    figures.panel_tau_s(a, traj, enabled=True)
    figures.panel_tau_s(b, traj, enabled=False)
    assert len(a.lines) == 1 and not b.lines
    assert "controller off" in b.get_title() and any("off" in t.get_text() for t in b.texts)
    plt.close(fig)


def test_write_panels_with_colour_bar(walk, tmp_path):
    sc, body, traj = walk
    names = figures.write_panels(body, traj, tmp_path, "test", sc)
    assert names == ["stick.png", "neurons.png", "phase.png", "tau_s.png"]
    fig = plt.figure()
    axes = [fig.add_subplot(1, 4, k + 1) for k in range(3)]
    figures.panel_phase(axes, body, traj, fig, fig.add_subplot(1, 4, 4))
    assert fig.axes[3].get_ylabel() == "time (s)"
    # thinned to PHASE_STEP: 2 s at 10 ms is 200 points, 199 segments
    assert len(axes[0].collections[0].get_segments()) == int(2.0 / figures.PHASE_STEP) - 1
    plt.close(fig)
