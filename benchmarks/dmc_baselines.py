"""Baseline returns of the dm_control tasks: zero action and uniform random actions in [-1, 1],
1000 control steps (10 s) or to the fall, over 10 task seeds (0-9; the random actions of seed s
come from numpy's default_rng(s)). The numbers in cpg_mujoco/dmc.py's docstring and the README.

    PYTHONPATH=src python benchmarks/dmc_baselines.py [--tasks walk stairs] [--seeds 10]
"""

import argparse

import numpy as np

from cpg_mujoco import dmc


def episode(env, policy):
    ts = env.reset()
    ret, steps = 0.0, 0
    while not ts.last():
        ts = env.step(policy())
        ret += ts.reward
        steps += 1
    return ret, steps, env.physics.fallen()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--tasks", nargs="+", default=list(dmc.ALL_TASKS))
    ap.add_argument("--seeds", type=int, default=10)
    args = ap.parse_args()
    for task in args.tasks:
        for name in ("zero", "random"):
            rows = []
            for seed in range(args.seeds):
                env = dmc.load(task, task_kwargs={"random": seed})
                spec = env.action_spec()
                rng = np.random.default_rng(seed)
                if name == "zero":
                    policy = lambda: np.zeros(spec.shape)  # noqa: E731
                else:
                    policy = lambda: rng.uniform(spec.minimum, spec.maximum)  # noqa: E731
                rows.append(episode(env, policy))
            r = np.array([x[0] for x in rows])
            falls = sum(x[2] for x in rows)
            steps = np.mean([x[1] for x in rows])
            print(f"{task:18s} {name:6s} return {r.mean():6.1f} +- {r.std():5.1f} "
                  f"(min {r.min():6.1f}, max {r.max():6.1f}; {falls}/{len(rows)} fell; "
                  f"mean length {steps:.0f} steps)", flush=True)


if __name__ == "__main__":
    main()
