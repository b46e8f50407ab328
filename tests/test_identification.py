"""The search on a cheap objective: short walks, tiny populations."""

import json
import pickle
import subprocess
import sys
import tomllib

import numpy as np
import pytest

from conftest import ROOT
from cpg_mujoco import scenario
from cpg_mujoco.identification import (Parameter, current_values, is_integer_key, load_search,
                                       run_search, set_parameters)

SEARCH = f"""
[search]
scenario = "{(ROOT / 'scenarios' / 'taga1991_start_no_stability.toml').as_posix()}"
seed = 3
generations = 3
population = 4
sigma0 = 0.3
workers = 1

[objective]
duration = 0.15

[parameters]
"neurons.u0" = [2.0, 8.0]
"torques.gain.hip" = [10.0, 100.0]
[parameters.hip_coupling]
keys = ["neurons.weights[2][4]", "neurons.weights[4][2]"]
bounds = [-3.0, 0.0]
"""


@pytest.fixture
def search_file(tmp_path):
    p = tmp_path / "search.toml"
    p.write_text(SEARCH)
    return p


def _quiet(*_):
    pass


def test_parameter_keys_and_ties(search_file):
    cfg = load_search(search_file)
    sc = set_parameters(cfg.base, cfg.parameters, [6.0, 42.0, -1.5])
    assert sc["neurons.u0"] == 6.0 and sc["torques.gain.hip"] == 42.0
    w = np.array(sc["neurons.weights"])
    assert w[2, 4] == w[4, 2] == -1.5
    assert current_values(cfg.base, cfg.parameters) == pytest.approx([5.5, 60.0, -1.0])
    tied = set_parameters(cfg.base, [type(cfg.parameters[0])("V", ("stability.V[*]",), 0, 2)], [1.7])
    assert tied["stability.V"] == [1.7] * 6


def test_an_integer_key_takes_the_candidate_rounded_half_up():
    assert is_integer_key("adaptation.landing_swings") and is_integer_key("adaptation.mode_exit_steps")
    assert not is_integer_key("adaptation.foot_damping") and not is_integer_key("stability.V[*]")
    assert not is_integer_key("adaptation.no_such_key")
    base = scenario.load(ROOT / "scenarios" / "identified" / "stairs_f28.toml")  # landing_swings 2
    swings = [Parameter("swings", ("adaptation.landing_swings",), 0.0, 10.0)]
    for value, want in ((9.6, 10), (2.5, 3), (2.49, 2), (0.0, 0)):
        got = set_parameters(base, swings, [value])["adaptation.landing_swings"]
        assert got == want and isinstance(got, int)
    with pytest.raises(scenario.ScenarioError, match="landing_swings"):
        set_parameters(base, swings, [10.6])  # rounds to 11, past the key's range


def test_search_stays_in_bounds_and_writes_a_scenario_with_provenance(search_file, tmp_path):
    cfg = load_search(search_file)
    out = tmp_path / "run"
    summary = run_search(cfg, out, log=_quiet)
    vals = summary["parameters"]
    for p in cfg.parameters:
        assert p.lo <= vals[p.name] <= p.hi
    best = scenario.load(out / "best.toml")  # base + changes, resolving to a valid scenario
    assert best["neurons.u0"] == pytest.approx(vals["neurons.u0"])
    assert "seed 3" in best["meta.source"] and "generation" in best["meta.source"]
    expected = set_parameters(cfg.base, cfg.parameters, [vals[p.name] for p in cfg.parameters])
    assert best.data == {**expected.data, "meta": {**expected.data["meta"],
                                                   "source": best["meta.source"]}}
    text = (out / "best.toml").read_text()
    raw = tomllib.loads(text)  # only the base, the provenance and the searched keys
    assert (out / raw["base"]).resolve() == cfg.base.path
    assert raw["meta"] == {"source": best["meta.source"]}
    assert set(raw) == {"base", "meta", "neurons", "torques"}
    assert set(raw["neurons"]) == {"u0", "weights"} and raw["torques"] == {"gain": {"hip": vals["torques.gain.hip"]}}
    assert text.startswith("# Identified by cpg-walk identify search.toml (seed 3")
    assert "# Searched keys: neurons.u0, torques.gain.hip, hip_coupling" in text
    hist = [json.loads(x) for x in (out / "history.jsonl").read_text().splitlines()]
    assert [h["generation"] for h in hist] == [1, 2, 3]
    assert summary["score"] >= max(h["best"] for h in hist)  # the start point counts too


def test_same_seed_same_search(search_file, tmp_path):
    cfg = load_search(search_file)
    a = run_search(cfg, tmp_path / "a", log=_quiet)
    b = run_search(cfg, tmp_path / "b", log=_quiet)
    assert a["parameters"] == b["parameters"] and a["score"] == b["score"]


def test_resume_after_a_kill_reproduces_the_uninterrupted_search(search_file, tmp_path):
    cfg = load_search(search_file)
    full = run_search(cfg, tmp_path / "full", log=_quiet)
    cfg.generations = 1  # "killed" after generation 1
    run_search(cfg, tmp_path / "part", log=_quiet)
    assert pickle.loads((tmp_path / "part" / "checkpoint.pkl").read_bytes())["generation"] == 1
    cfg.generations = 3
    resumed = run_search(cfg, tmp_path / "part", resume=True, log=_quiet)
    assert resumed["parameters"] == full["parameters"] and resumed["score"] == full["score"]
    h_full = (tmp_path / "full" / "history.jsonl").read_text().splitlines()
    h_part = (tmp_path / "part" / "history.jsonl").read_text().splitlines()
    strip = lambda lines: [{k: v for k, v in json.loads(x).items() if k != "wall_s"} for x in lines]  # noqa: E731
    assert strip(h_full) == strip(h_part)


VALIDATED = SEARCH.replace("workers = 1\n", "workers = 1\nvalidate_starts = 2\n").replace(
    "duration = 0.15\n", "duration = 0.15\nstarts = 2\nstart_sigma = 0.05\nstart_seed = 7\n")


def test_validating_starts_pick_the_written_candidate_and_leave_the_search_path(tmp_path):
    """search.validate_starts: each generation's best is also scored on starts of its own (seeds
    after the searched ones by default), the best there is written (provenance says so); the
    CMA-ES path (generation bests, best so far) is that of the same search without it, and a
    resume reproduces the uninterrupted run."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective

    plain_file, val_file = tmp_path / "plain.toml", tmp_path / "val.toml"
    plain_file.write_text(VALIDATED.replace("validate_starts = 2\n", ""))
    val_file.write_text(VALIDATED)
    cfg = load_search(val_file)
    assert cfg.validate_starts == 2 and cfg.validate_seed == 9  # start_seed 7 + 2 starts
    plain = run_search(load_search(plain_file), tmp_path / "plain", log=_quiet)
    full = run_search(cfg, tmp_path / "full", log=_quiet)
    hist = [json.loads(x) for x in (tmp_path / "full" / "history.jsonl").read_text().splitlines()]
    hist_plain = [json.loads(x) for x in (tmp_path / "plain" / "history.jsonl").read_text().splitlines()]
    assert [(h["best"], h["best_so_far"]) for h in hist] == [
        (h["best"], h["best_so_far"]) for h in hist_plain]
    assert full["validation"] == max([h["validated"] for h in hist] + [full["validation"]])
    assert hist[-1]["best_validated_so_far"] == full["validation"]
    assert plain["validation"] is None
    # the written candidate, scored on the validating starts, gives its recorded value
    best = scenario.load(tmp_path / "full" / "best.toml")
    (v, _), = evaluate_chunk([best], Objective(duration=0.15, starts=2, start_sigma=0.05,
                                               start_seed=9))
    assert v == pytest.approx(full["validation"])
    assert "validated" in best["meta.source"] and "seeds 9-10" in best["meta.source"]
    cfg.generations = 1
    run_search(cfg, tmp_path / "part", log=_quiet)
    cfg.generations = 3
    resumed = run_search(cfg, tmp_path / "part", resume=True, log=_quiet)
    assert resumed == full
    with pytest.raises(ValueError, match="validate_starts"):  # a checkpoint without validation
        run_search(cfg, tmp_path / "plain", resume=True, log=_quiet)


@pytest.mark.parametrize("edit,msg", [
    (("validate_starts = 2", "validate_starts = 1"), "search.validate_starts"),
    (("start_sigma = 0.05", "start_sigma = 0.0"), "objective.start_sigma > 0"),
    (("validate_starts = 2", "validate_starts = 2\nvalidate_seed = -1"), "search.validate_seed"),
])
def test_bad_validating_starts(tmp_path, edit, msg):
    p = tmp_path / "s.toml"
    p.write_text(VALIDATED.replace(*edit))
    with pytest.raises(scenario.ScenarioError, match=msg):
        load_search(p)


def test_refuses_to_overwrite_a_search(search_file, tmp_path):
    cfg = load_search(search_file)
    out = tmp_path / "run"
    out.mkdir()
    (out / "x").write_text("")
    with pytest.raises(FileExistsError):
        run_search(cfg, out, log=_quiet)


def test_local_processes_and_dask_give_the_same_result(search_file, tmp_path):
    cfg = load_search(search_file)
    cfg.generations = 2
    serial = run_search(cfg, tmp_path / "serial", log=_quiet)
    cfg.workers = 2
    local = run_search(cfg, tmp_path / "local", log=_quiet)
    cfg.engine = "dask"  # a LocalCluster of 2 worker processes on this machine
    dask = run_search(cfg, tmp_path / "dask", log=_quiet)
    assert serial["parameters"] == local["parameters"] == dask["parameters"]


@pytest.mark.parametrize("text,msg", [
    ('"neurons.nope" = [0.0, 1.0]', "not a scenario key"),
    ('"neurons.u0" = [3.0, 1.0]', "lo < hi"),
])
def test_bad_search_files(tmp_path, text, msg):
    p = tmp_path / "s.toml"
    p.write_text(SEARCH.split("[parameters]")[0] + "[parameters]\n" + text + "\n")
    with pytest.raises(scenario.ScenarioError, match=msg):
        load_search(p)


def test_cli_identify(search_file, tmp_path):
    out = tmp_path / "cli"
    r = subprocess.run([sys.executable, "-m", "cpg_mujoco.cli", "identify", str(search_file),
                        "--out", str(out), "--generations", "1"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "gen    1" in r.stdout
    tomllib.loads((out / "best.toml").read_text())


def test_several_starts_score_the_mean_over_perturbed_starts(flat):
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective

    obj = Objective(duration=0.2, starts=3, start_sigma=0.05)
    (s, terms), = evaluate_chunk([flat], obj)
    singles = []
    for seed in range(3):
        sc = flat.with_overrides({"simulation.initial_perturbation": 0.05, "simulation.seed": seed})
        (s1, _), = evaluate_chunk([sc], Objective(duration=0.2))
        singles.append(s1)
    assert len(terms["starts"]) == 3 and len(set(singles)) == 3
    assert s == pytest.approx(np.mean(singles))


def test_a_list_of_start_sigmas_is_taken_in_turn(flat):
    """start_sigma = [0.01, 0.05]: starts 0 and 2 at 0.01 rad, 1 and 3 at 0.05 (seeds 0-3)."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective, start_sigmas

    obj = Objective.from_table({"duration": 0.2, "starts": 4, "start_sigma": [0.01, 0.05]})
    assert start_sigmas(obj, 4) == [0.01, 0.05, 0.01, 0.05]
    (s, _), = evaluate_chunk([flat], obj)
    singles = []
    for seed, sigma in enumerate((0.01, 0.05, 0.01, 0.05)):
        sc = flat.with_overrides({"simulation.initial_perturbation": sigma, "simulation.seed": seed})
        singles.append(evaluate_chunk([sc], Objective(duration=0.2))[0][0])
    assert s == pytest.approx(np.mean(singles))
    for bad in ([], [0.01, 0.9], [0.01, "x"]):
        with pytest.raises(ValueError, match="objective.start_sigma"):
            Objective.from_table({"start_sigma": bad})


def test_start_seed_moves_the_searched_starts(flat):
    """start_seed = 7 evaluates seeds 7 and 8, not 0 and 1 (those `cpg-walk starts` judges on)."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective

    (s, _), = evaluate_chunk([flat], Objective(duration=0.2, starts=2, start_sigma=0.05, start_seed=7))
    singles = []
    for seed in (7, 8):
        sc = flat.with_overrides({"simulation.initial_perturbation": 0.05, "simulation.seed": seed})
        singles.append(evaluate_chunk([sc], Objective(duration=0.2))[0][0])
    (s0, _), = evaluate_chunk([flat], Objective(duration=0.2, starts=2, start_sigma=0.05))
    assert s == pytest.approx(np.mean(singles)) and s != s0
    with pytest.raises(ValueError, match="objective.start_seed"):
        Objective.from_table({"start_seed": -1})


def test_fine_timestep_adds_each_start_at_the_finer_step(flat):
    """fine_timestep: the score is the mean over the starts at the scenario's dt and at the finer
    one (controller on), the finer runs' terms reported as on_fine."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective

    base = dict(duration=0.2, starts=2, start_sigma=0.05)
    (s, terms), = evaluate_chunk([flat], Objective(fine_timestep=2.5e-4, **base))
    (s0, _), = evaluate_chunk([flat], Objective(**base))
    fine = flat.with_overrides({"simulation.timestep": 2.5e-4})
    (s1, _), = evaluate_chunk([fine], Objective(**base))
    assert s == pytest.approx((s0 + s1) / 2)
    assert all("on_fine" in t for t in terms["starts"])
    with pytest.raises(ValueError, match="objective.fine_timestep"):
        Objective.from_table({"fine_timestep": 0.5})


def test_stair_terms_reward_steps_climbed_and_penalise_bad_landings():
    """objective.steps / bad_landing: + w_steps * distinct steps landed on cleanly - w_bad * bad
    landings, measured from the heel strikes on the stair (cpg_mujoco.stairs); 0 without the
    weights."""
    from cpg_mujoco.loop import Simulation
    from cpg_mujoco.objective import Objective, score, walk_terms

    obj = Objective(duration=5.0, steps=3.0, bad_landing=1.0)
    # Stage S1's adaptation on a 5 cm stair: today's flat gait lands cleanly on one step and
    # badly on others before it falls, so both terms are exercised.
    sc = scenario.load(ROOT / "scenarios" / "identified" / "stairs_s1.toml").with_overrides(
        {"ground.stairs.rise": 0.05})
    sim = Simulation([sc])
    sim.run(obj.duration)
    on = walk_terms(sim, 0, obj)
    assert on["steps_climbed"] >= on["steps_landed"] >= 1 and on["bad_landings"] >= 1
    assert 0 <= on["treads_stood"] <= on["steps_climbed"] and on["bridging"] >= 0
    assert on["placement_error"] >= 0.0
    plain = score(Objective(duration=5.0), on)
    assert score(obj, on) == pytest.approx(plain + 3.0 * on["steps_landed"] - on["bad_landings"])
    assert "steps_climbed" not in walk_terms(sim, 0, Objective(duration=5.0))
    flown = walk_terms(sim, 0, Objective(duration=5.0, flight=1.0))["flight"]
    assert 0.0 <= flown <= 1.0 and "flight" not in on


def test_treads_stood_on_and_bridging_stances_are_scored():
    """objective.treads / bridging: + w_treads * treads stood on cleanly - w_bridging * stances
    across an edge (cpg_mujoco.stairs.stances); unweighted, neither counts."""
    from cpg_mujoco.objective import Objective, score

    on = dict(distance=3.0, duration=8.0, fell=True, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6, treads_stood=3, bridging=5)
    plain = score(Objective(duration=10.0), on)
    obj = Objective(duration=10.0, treads=0.5, bridging=0.2)
    assert score(obj, on) == pytest.approx(plain + 0.5 * 3 - 0.2 * 5)
    assert score(obj, dict(on, treads_stood=0, bridging=0)) == pytest.approx(plain)
    placed = Objective(duration=10.0, placement=20.0)
    assert score(placed, dict(on, placement_error=0.1)) == pytest.approx(plain - 2.0)


def test_a_run_to_the_finish_line_scores_as_one_that_walked_the_whole_time():
    """A candidate that reached simulation.finish_x at 8 s of a 10 s objective scores as one that
    walked the 10 s: the time term and the distance cap count T, not the 8 s it ran."""
    from cpg_mujoco.objective import Objective, score

    obj = Objective(duration=10.0, time=2.0, fall_bonus=5.0)
    on = dict(distance=3.0, duration=8.0, fell=False, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6)
    walked_on = dict(on, duration=10.0)
    assert score(obj, dict(on, finished=True)) == pytest.approx(score(obj, walked_on))
    assert score(obj, dict(on, finished=True)) > score(obj, on)


def test_flight_charges_the_time_with_neither_foot_on_the_ground():
    """objective.flight: - w * the fraction of the time after tau_s_skip in the global state
    FLIGHT (eq. 3); a run recorded only before tau_s_skip counts 1; unweighted, not measured."""
    from cpg_mujoco.objective import Objective, flight_fraction, score

    t = np.arange(0.0, 10.0, 0.5)  # 20 samples, 14 of them at or after 3 s
    g = np.ones(20, dtype=int)
    g[[2, 10, 11, 19]] = -1  # one flight sample before 3 s, three after
    traj = dict(time=t, global_state=g)
    assert flight_fraction(traj, 3.0) == pytest.approx(3 / 14)
    assert flight_fraction(traj, 20.0) == 1.0
    on = dict(distance=3.0, duration=8.0, fell=True, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6, flight=0.1)
    plain = score(Objective(duration=10.0), on)
    assert score(Objective(duration=10.0, flight=25.0), on) == pytest.approx(plain - 2.5)
    with pytest.raises(ValueError, match="objective.flight"):
        Objective.from_table({"flight": -1.0})


def test_climb_lean_charges_the_trunk_lean_over_the_climb_above_its_limit():
    """objective.climb_lean: - w * max(0, mean lean over the climb - climb_lean_max) in rad; a
    walk with no climb is not charged."""
    import math

    from cpg_mujoco.objective import Objective, score

    on = dict(distance=3.0, duration=8.0, fell=True, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6, steps_climbed=4, steps_landed=4,
              bad_landings=0, climb_lean=30.0)
    plain = score(Objective(duration=10.0), on)
    obj = Objective(duration=10.0, climb_lean=10.0, climb_lean_max=20.0)
    assert score(obj, on) == pytest.approx(plain - 10.0 * math.radians(10.0))
    assert score(obj, dict(on, climb_lean=15.0)) == pytest.approx(plain)
    assert score(obj, dict(on, climb_lean=None)) == pytest.approx(plain)
    with pytest.raises(ValueError, match="objective.climb_lean_max"):
        Objective.from_table({"climb_lean_max": -1.0})


def test_placement_share_charges_the_climb_on_the_placement_spring_above_its_limit():
    """objective.placement_share: - w * max(0, share - placement_share_max), the share of the
    foot placement's torque in the muscles' over the climb; a walk with no climb is not charged."""
    from cpg_mujoco.objective import Objective, score

    on = dict(distance=3.0, duration=8.0, fell=True, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6, placement_share=0.9)
    plain = score(Objective(duration=10.0), on)
    obj = Objective(duration=10.0, placement_share=20.0, placement_share_max=0.5)
    assert score(obj, on) == pytest.approx(plain - 20.0 * 0.4)
    assert score(obj, dict(on, placement_share=0.3)) == pytest.approx(plain)
    assert score(obj, dict(on, placement_share=None)) == pytest.approx(plain)
    with pytest.raises(ValueError, match="objective.placement_share_max"):
        Objective.from_table({"placement_share_max": -0.1})


def test_placement_share_term_is_the_climbs_share_on_a_stair_walk():
    """walk_terms reports the climb's placement share of stairs.parts for a stair scenario."""
    from cpg_mujoco import scenario, stairs
    from cpg_mujoco.objective import Objective, walk_terms
    from cpg_mujoco.simulation import Simulation

    sc = scenario.load("identified/stairs_f35").with_overrides({"simulation.timestep": 2.5e-4,
                                                               "simulation.duration": 6.0})
    sim = Simulation(sc)
    sim.run()
    terms = walk_terms(sim, 0, Objective(duration=6.0, placement_share=1.0))
    want = stairs.metrics(sim.trajectory(0), sim.bodies[0], sc)["parts"]["climb"]
    assert want is not None and terms["placement_share"] == pytest.approx(want["placement_share"])
    assert terms["placement_share"] > 0


def test_step_rise_adds_each_start_over_one_step_up(flat):
    """step_rise: the score is the mean over the starts on flat ground and over one step up at
    step_x (controller on), those runs' terms reported as on_step."""
    from cpg_mujoco.identification import evaluate_chunk, step_up
    from cpg_mujoco.objective import Objective

    base = dict(duration=0.3, starts=2, start_sigma=0.05)
    obj = Objective(step_rise=0.01, step_x=0.5, **base)
    (s, terms), = evaluate_chunk([flat], obj)
    (s0, _), = evaluate_chunk([flat], Objective(**base))
    (s1, _), = evaluate_chunk([flat.with_overrides(step_up(obj))], Objective(**base))
    assert s == pytest.approx((s0 + s1) / 2)
    assert all("on_step" in t for t in terms["starts"])
    with pytest.raises(ValueError, match="objective.step_rise"):
        Objective.from_table({"step_rise": 1.0})


def test_step_rise_list_and_inclines_add_one_walk_each(flat):
    """step_rise = [h1, h2] and inclines = [a1, a2]: every start is also walked over each step and
    on each incline; the score is the mean over all of them, each run reported by name."""
    from dataclasses import replace

    from cpg_mujoco.identification import evaluate_chunk, step_up
    from cpg_mujoco.objective import Objective

    base = dict(duration=0.3, starts=2, start_sigma=0.05)
    obj = Objective.from_table(dict(step_rise=[0.02, 0.03], step_x=0.5, inclines=[3.0], **base))
    assert obj.step_rise == (0.02, 0.03) and obj.inclines == (3.0,)
    (s, terms), = evaluate_chunk([flat], obj)
    plain = Objective(**base)
    (s0, _), = evaluate_chunk([flat], plain)
    (s1, _), = evaluate_chunk([flat.with_overrides(step_up(obj, 0.02))], plain)
    (s2, _), = evaluate_chunk([flat.with_overrides(step_up(obj, 0.03))], plain)
    (s3, _), = evaluate_chunk([flat.with_overrides({"ground.incline": 3.0})], plain)
    assert s == pytest.approx((s0 + s1 + s2 + s3) / 4)
    assert all({"on_step_0.02", "on_step_0.03", "on_incline_3"} <= set(t) for t in terms["starts"])
    # eq. 5's terms are charged on level ground and over steps, not uphill (the brake is off there)
    (_, t_idle), = evaluate_chunk([flat], replace(obj, tau_s_idle=3.0))
    first = t_idle["starts"][0]
    assert "tau_s_idle" in first["on"] and "tau_s_idle" in first["on_step_0.02"]
    assert "tau_s_idle" not in first["on_incline_3"]
    for table, msg in (({"step_rise": [0.02, 1.0]}, "objective.step_rise"),
                       ({"inclines": [20.0]}, "objective.inclines"),
                       ({"inclines": 2.0}, "objective.inclines"),
                       ({"inclines": ["up"]}, "objective.inclines")):
        with pytest.raises(ValueError, match=msg):
            Objective.from_table(table)


def test_set_speeds_add_one_walk_each_at_that_set_speed(flat):
    """set_speeds = [v]: every start is also walked with stability.V at v (the thresholds moved
    with it) and its speed term measured against v; the score is the mean over all the walks."""
    from dataclasses import replace

    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective, set_speed_overrides

    over = set_speed_overrides(flat, 0.6)
    shift = 0.6 - float(np.mean(flat["stability.V"]))
    assert over["stability.V"] == [0.6] * 6
    assert over["stability.v_upper"] == pytest.approx(flat["stability.v_upper"] + shift)
    assert over["stability.v_lower"] == pytest.approx(flat["stability.v_lower"] + shift)
    base = dict(duration=0.3, starts=2, start_sigma=0.05, speed=2.0, target_speed=1.2)
    obj = Objective.from_table(dict(set_speeds=[0.6], **base))
    assert obj.set_speeds == (0.6,)
    (s, terms), = evaluate_chunk([flat], obj)
    plain = Objective(**base)
    (s0, _), = evaluate_chunk([flat], plain)
    (s1, _), = evaluate_chunk([flat.with_overrides(over)], replace(plain, target_speed=0.6))
    (s1_wrong, _), = evaluate_chunk([flat.with_overrides(over)], plain)
    assert s == pytest.approx((s0 + s1) / 2) and s1 != pytest.approx(s1_wrong)
    assert all("on_set_speed_0.6" in t for t in terms["starts"])
    for table in ({"set_speeds": [5.0]}, {"set_speeds": 0.6}, {"set_speeds": ["slow"]}):
        with pytest.raises(ValueError, match="objective.set_speeds"):
            Objective.from_table(table)


def test_stair_rises_add_one_walk_each_on_the_stair_with_that_rise(flat, tmp_path):
    """stair_rises = [r]: every start is also walked on the scenario's stair with rise r (the
    rest of the stair as it is); the score is the mean over all the walks; flat ground is an
    error that names the key."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import Objective, stair_rise_overrides

    stairs = scenario.load(ROOT / "scenarios" / "stairs.toml")
    assert stair_rise_overrides(stairs, 0.09) == {"ground.stairs.rise": 0.09}
    base = dict(duration=0.3, starts=2, start_sigma=0.05)
    obj = Objective.from_table(dict(stair_rises=[0.09], **base))
    assert obj.stair_rises == (0.09,)
    (s, terms), = evaluate_chunk([stairs], obj)
    plain = Objective(**base)
    (s0, _), = evaluate_chunk([stairs], plain)
    (s1, _), = evaluate_chunk([stairs.with_overrides({"ground.stairs.rise": 0.09})], plain)
    assert s == pytest.approx((s0 + s1) / 2)
    assert all("on_rise_0.09" in t for t in terms["starts"])
    with pytest.raises(ValueError, match="objective.stair_rises.*terrain"):
        evaluate_chunk([flat], obj)
    search = tmp_path / "s.toml"  # a search file says so before any work
    search.write_text(f'[search]\nscenario = "{(ROOT / "scenarios" / "flat_walk.toml").as_posix()}"\n'
                      '[objective]\nstair_rises = [0.09]\n[parameters]\n"stability.k_p" = [1.0, 2.0]\n')
    with pytest.raises(scenario.ScenarioError, match="objective.stair_rises.*terrain"):
        load_search(search)
    for table in ({"stair_rises": [0.5]}, {"stair_rises": 0.09}, {"stair_rises": ["high"]}):
        with pytest.raises(ValueError, match="objective.stair_rises"):
            Objective.from_table(table)


def test_stair_shift_moves_each_start_s_stair_over_an_even_grid(flat, tmp_path):
    """stair_shift = a: start j's stair (first riser and finish line) is moved by the j-th of
    `starts` shifts evenly spaced over [-a, a], so the score is the mean over those stairs; it
    needs more than one start and a stair, and says so naming the key."""
    from cpg_mujoco.identification import evaluate_chunk
    from cpg_mujoco.objective import (Objective, score, stair_shift_overrides, stair_shifts,
                                      walk_terms)
    from cpg_mujoco.simulation import Simulation

    assert stair_shifts(0.4, 5) == pytest.approx([-0.4, -0.2, 0.0, 0.2, 0.4])
    assert stair_shifts(0.4, 1) == [0.0]
    stairs = scenario.load(ROOT / "scenarios" / "stairs.toml")
    assert stair_shift_overrides(stairs, 0.25) == {"ground.stairs.start_x": 3.25}
    f35 = scenario.load(ROOT / "scenarios" / "identified" / "stairs_f35.toml")
    moved = stair_shift_overrides(f35, -0.1)
    assert moved["simulation.finish_x"] == pytest.approx(f35["simulation.finish_x"] - 0.1)
    assert moved["ground.stairs.start_x"] == pytest.approx(f35["ground.stairs.start_x"] - 0.1)
    base = dict(duration=0.3, starts=2, start_sigma=0.05)
    obj = Objective.from_table(dict(stair_shift=0.3, **base))
    (s, terms), = evaluate_chunk([stairs], obj)
    runs = [stairs.with_overrides({"ground.stairs.start_x": 3.0 + d,
                                   "simulation.initial_perturbation": 0.05}) for d in (-0.3, 0.3)]
    sim = Simulation(runs, seeds=[0, 1])  # the same two starts by hand
    sim.run(0.3)
    assert s == pytest.approx(np.mean([score(obj, walk_terms(sim, j, obj)) for j in (0, 1)]))
    assert terms["starts"][0]["on"] == walk_terms(sim, 0, obj)
    with pytest.raises(ValueError, match="objective.stair_shift.*terrain"):
        evaluate_chunk([flat], obj)
    for table in ({"stair_shift": 1.5}, {"stair_shift": -0.1}, {"stair_shift": 0.2, "starts": 1}):
        with pytest.raises(ValueError, match="objective.stair_shift"):
            Objective.from_table(table)


def test_pair_term_charges_a_run_without_the_controller_that_does_not_fall():
    """The off run's distance is pushed into [off_min, off_max]; one that does not fall pays as if
    it went off_max further (a slow gait that covers 13 m in T without falling is not the
    paper's pair)."""
    from cpg_mujoco.objective import Objective, score

    obj = Objective(duration=20.0, pair=True, off=2.0, off_distance_min=3.0, off_distance_max=15.0)
    on = dict(diverged=False, duration=20.0, distance=25.0, speed=1.25, upright=0.0, stride_cv=0.0,
              stance=0.6, fell=False)
    base = score(obj, on, dict(distance=7.0, fell=True))
    assert score(obj, on, dict(distance=20.0, fell=True)) == pytest.approx(base - 2.0 * 5.0)
    assert score(obj, on, dict(distance=1.0, fell=True)) == pytest.approx(base - 2.0 * 2.0)
    assert score(obj, on, dict(distance=13.0, fell=False)) == pytest.approx(base - 2.0 * 15.0)


def test_brake_push_charges_the_brakes_positive_share_of_its_work():
    """objective.brake_push: - w * P+ / (P+ + |P-|) of the braking torque's power at the ankles
    (unmeasured: 1); a brake that does no work pays nothing."""
    from cpg_mujoco.objective import Objective, brake_push_share, score

    assert brake_push_share(dict(brake_push_power=30.0, brake_brake_power=-10.0)) == 0.75
    assert brake_push_share(dict(brake_push_power=0.0, brake_brake_power=-9.0)) == 0.0
    assert brake_push_share(dict(brake_push_power=0.0, brake_brake_power=0.0)) == 0.0
    on = dict(distance=3.0, duration=8.0, fell=True, diverged=False, speed=0.5, upright=0.1,
              stride_cv=0.1, stance=0.6, strides=6, brake_push=0.75)
    plain = score(Objective(duration=10.0), on)
    assert score(Objective(duration=10.0, brake_push=4.0), on) == pytest.approx(plain - 3.0)
    assert score(Objective(duration=10.0, brake_push=4.0), dict(on, brake_push=None)) == \
        pytest.approx(plain - 4.0)
    with pytest.raises(ValueError, match="objective.brake_push"):
        Objective.from_table({"brake_push": -1.0})


def test_brake_push_is_measured_on_a_walk():
    """walk_terms reports the brake's positive share on a simulated walk when weighed: flat_walk's
    brake only brakes (docs/stairs.md, "Eq. 4's work")."""
    from cpg_mujoco.objective import Objective, walk_terms
    from cpg_mujoco.simulation import Simulation
    from conftest import FLAT_WALK

    sim = Simulation([scenario.load(FLAT_WALK)])
    sim.run(6.0)
    terms = walk_terms(sim, 0, Objective(duration=6.0, brake_push=1.0, tau_s_skip=2.0))
    assert terms["brake_push"] is not None and 0.0 <= terms["brake_push"] < 0.05
    assert "brake_push" not in walk_terms(sim, 0, Objective(duration=6.0))
