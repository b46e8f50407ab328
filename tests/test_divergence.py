"""Finite blow-ups end as "diverged" with what and when; the walking scenarios are untouched."""

import pytest

from conftest import FLAT_WALK, ROOT
from cpg_mujoco import scenario
from cpg_mujoco.scenario import DEFAULTS, ScenarioError
from cpg_mujoco.simulation import Simulation


def _all(v):
    return dict(trunk=v, hip=v, knee=v, ankle=v)


BLOW_UPS = [  # (overrides, what the detail names, latest time it may take)
    ({"simulation.timestep": 0.01, "simulation.record_interval": 0.01, "neurons.tau": _all(0.001)},
     "beyond divergence.neuron_state", 0.1),
    ({"passive.stiffness": _all(1e6), "simulation.integrator": "Euler"},
     "beyond divergence.joint_speed", 0.01),
    ({"torques.gain": _all(1e4), "torques.limit": _all(1e4)}, "beyond divergence.joint_speed", 0.05),
]


@pytest.mark.parametrize("overrides,what,latest", BLOW_UPS)
def test_finite_blow_ups_are_divergence_not_falls(overrides, what, latest):
    sc = scenario.load(FLAT_WALK).with_overrides({"simulation.duration": 1.0, **overrides})
    sim = Simulation(sc)
    sim.run()
    out = sim.outcome()
    assert out.cause == "diverged" and not out.fell
    assert what in out.detail and out.time <= latest


def test_too_stiff_spring_ground_is_refused_before_the_run():
    sc = scenario.load(FLAT_WALK).with_overrides({"ground.model": "spring_damper",
                                                  "ground.stiffness": 1e7})
    with pytest.raises(ScenarioError, match=r"ground.stiffness: 1e\+07 N/m is too stiff.*allowed"):
        Simulation(sc)
    ok = sc.with_overrides({"ground.stiffness": 1e4})  # Taga's ground passes
    Simulation(ok)


@pytest.mark.parametrize("name", ["flat_walk", "flat_walk_no_stability", "stairs",
                                  "taga1991_start", "identified/flat_gait_stage2"])
def test_shipped_scenarios_do_not_diverge(name):
    sc = scenario.load(ROOT / "scenarios" / f"{name}.toml").with_overrides(
        {"simulation.duration": 3.0})
    sim = Simulation(sc)
    sim.run()
    assert sim.outcome().cause != "diverged"


def test_divergence_table_is_optional_with_documented_defaults():
    sc = scenario.load(ROOT / "scenarios" / "identified" / "flat_pair_walking.toml")
    assert "divergence" not in (ROOT / "scenarios" / "identified" / "flat_pair_walking.toml").read_text()
    for key, value in DEFAULTS.items():
        assert sc[key] == value
    assert scenario.load(ROOT / "scenarios" / "taga1991_start.toml")["divergence.joint_speed"] == 200.0
    with pytest.raises(ScenarioError, match="divergence.cog_speed"):
        sc.with_overrides({"divergence.cog_speed": 0.0})


def test_memory_estimate_refuses_a_run_memory_cannot_hold(flat, monkeypatch):
    from cpg_mujoco.simulation import MEMORY_LIMIT_ENV, MemoryLimitError, recording_bytes

    sc = flat.with_overrides({"simulation.duration": 7200.0, "simulation.timestep": 1e-5,
                              "simulation.record_interval": 1e-5})
    with pytest.raises(MemoryLimitError, match=r"needs 525.7 GiB.*--memory-limit"):
        Simulation(sc).run()
    monkeypatch.setenv(MEMORY_LIMIT_ENV, "0.001")  # 1 MiB: 0.2 s at 500 Hz fits, 10 s does not
    with pytest.raises(MemoryLimitError, match="above the memory limit of 0.0 GiB"):
        Simulation(flat).run(10.0)
    sim = Simulation(flat)
    sim.run(0.2)
    R = sim.recording
    assert recording_bytes(1, R.qpos.shape[1], R.qpos.shape[2], R.qvel.shape[2]) == sum(
        a.nbytes for a in R.buffers())


@pytest.mark.parametrize("extra,what", [
    ('[simulation]\ntimestep = 0.01\nrecord_interval = 0.01\n'
     '[neurons]\ntau = { trunk = 0.001, hip = 0.001, knee = 0.001, ankle = 0.001 }\n', "neuron_state"),
    ('[simulation]\nintegrator = "Euler"\n'
     '[passive]\nstiffness = { trunk = 1e6, hip = 1e6, knee = 1e6, ankle = 1e6 }\n', "joint_speed"),
    ('[torques]\ngain = { trunk = 1e4, hip = 1e4, knee = 1e4, ankle = 1e4 }\n'
     'limit = { trunk = 1e4, hip = 1e4, knee = 1e4, ankle = 1e4 }\n', "joint_speed"),
])
def test_cli_reports_a_blow_up_as_diverged_exit_3(tmp_path, capsys, extra, what):
    from cpg_mujoco import cli

    p = tmp_path / "blow_up.toml"
    p.write_text(f'base = "{FLAT_WALK.as_posix()}"\n{extra}')
    code = cli.main(["run", str(p), "--out", str(tmp_path / "run"), "--duration", "1", "--quiet",
                     "--no-figures"])
    err = capsys.readouterr().err
    print(f"\n| {extra.splitlines()[-1]} | {code} | {err.strip()} |")
    assert code == 3 and "diverged at t = " in err and f"divergence.{what}" in err
