"""Bootstrapping on the simulated arm2, from Python: the paper's Fig. 3 loop.

For each training task τ (fig7's repetition `rep` of `--seed`, in its
order): θ₀ = PS(τ) from the skill memory, ILC on the plant until the stop
rule, (τ, θ*) consolidated. The plant is `skillmem.Arm2()`, but any robot
with a Python driver fits: `rollout` takes u_ffwd (samples × DOF) and
returns q (samples × DOF).

    python bootstrap_arm2.py [--seed 1] [--rep 0] [--samples 15] [--save DIR]

With `--save DIR` the memory is written as a learner's `--memory DIR`; it
equals `skillmem-learner experiment fig7 --seed S --reps R+1 --samples N
--save-memory M`'s `M/rep<R>` bit for bit (learner/python/tests).
"""

import argparse

import numpy as np

import skillmem


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--seed", type=int, default=1, help="fig7's master seed")
    p.add_argument("--rep", type=int, default=0, help="its repetition")
    p.add_argument("--samples", type=int, default=15, help="training tasks")
    p.add_argument("--save", help="write the memory as a --memory directory here")
    args = p.parse_args()

    skill = skillmem.Skill("arm2", seed=skillmem.rep_seed(args.seed, args.rep))
    arm = skillmem.Arm2()
    test = skillmem.test_set("arm2")
    zero = np.zeros((skill.dof, skillmem.Dmp.of_skill("arm2").per_dof))
    dmp = skillmem.Dmp.of_skill("arm2")

    def test_mse(theta_of) -> float:
        """Mean tracking MSE over the test set with θ = theta_of(τ), rad²."""
        mses = []
        for task in test:
            n = arm.samples(task)
            u = dmp.decode(theta_of(task), n, arm.period_s)
            q = arm.rollout(task, u)
            mses.append(float(np.mean((arm.reference(task) - q) ** 2)))
        return float(np.mean(mses))

    print(f"test-set MSE, zero feed-forward: {test_mse(lambda t: zero):.3e} rad²")
    tasks = skillmem.training_tasks("arm2", args.seed, args.rep, args.samples)
    for n, task in enumerate(tasks, 1):
        out = skill.train(lambda u, task=task: arm.rollout(task, u), task)
        print(f"task {n:2}: τ = ({task[0]:.3f}, {task[1]:.2f} kg): {out.rollouts} rollouts, "
              f"MSE {out.mse[0]:.2e} → {out.best_mse:.2e} rad² ({out.stop})")
    print(f"test-set MSE after {len(tasks)} samples: {test_mse(skill.predict):.3e} rad²")
    if args.save:
        skill.save(args.save)
        print(f"memory written to {args.save} (version {skill.memory.version})")


if __name__ == "__main__":
    main()
