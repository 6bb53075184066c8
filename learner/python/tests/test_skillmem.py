"""The Python package against the learner: the same core, bit for bit.

The learner binary is `$SKILLMEM_LEARNER` (CI sets it), else it is looked
for in `$CARGO_TARGET_DIR` or `target/` (debug, then release); the tests
that need it are skipped without it.
"""

import json
import os
import pathlib
import struct
import subprocess
import sys

import numpy as np
import pytest

import skillmem

HERE = pathlib.Path(__file__).resolve().parent
REPO = HERE.parents[2]


def learner():
    exe = os.environ.get("SKILLMEM_LEARNER")
    if exe:
        return exe
    roots = [os.environ.get("CARGO_TARGET_DIR"), str(REPO / "target")]
    for root in filter(None, roots):
        for profile in ("debug", "release"):
            p = pathlib.Path(root) / profile / "skillmem-learner"
            if p.exists():
                return str(p)
    pytest.skip("no skillmem-learner binary (set SKILLMEM_LEARNER)")


def bits(a) -> list:
    return [struct.pack("<d", float(x)) for x in np.asarray(a).ravel()]


def test_dmp_fits_and_decodes_a_signal_it_can_carry():
    dmp = skillmem.Dmp.of_skill("arm2")
    theta = np.zeros((2, dmp.per_dof))
    theta[0, 5] = 3.0
    theta[1, 12] = -2.0
    u = dmp.decode(theta, 200, 0.02)
    assert u.shape == (200, 2)
    back = dmp.fit(u, 0.02)
    u2 = dmp.decode(back, 200, 0.02)
    # A decoded θ is in the DMP's span: fitting it again reproduces the signal.
    assert np.max(np.abs(u2 - u)) <= 1e-6 * np.max(np.abs(u))


def test_ilc_on_a_python_rollout_improves_the_tracking():
    arm = skillmem.Arm2()
    skill = skillmem.Skill("arm2", seed=3)
    task = [0.5, 1.0]
    calls = []

    def rollout(u):
        calls.append(u.shape)
        return arm.rollout(task, u)

    out = skill.optimize(rollout, task)
    assert out.rollouts == len(out.mse) == len(calls) >= 2
    assert out.best_mse < 0.2 * out.mse[0]
    assert out.theta.shape == (2, skillmem.Dmp.of_skill("arm2").per_dof)
    assert out.version is None and skill.memory.version == 0


def test_a_custom_skill_learns_a_delayed_first_order_plant():
    """Any robot with a Python driver: here a plant written in numpy."""
    period, n, delay = 0.02, 150, 3
    t = np.arange(n) * period
    q_ref = np.stack([np.sin(2 * np.pi * t / 3.0), 0.5 * np.cos(2 * np.pi * t / 3.0)], axis=1)

    def plant(u):
        q = np.zeros_like(u)
        for k in range(1, n):
            src = u[k - 1 - delay] if k - 1 - delay >= 0 else 0.0 * u[0]
            q[k] = 0.8 * q[k - 1] + 0.2 * src
        return q

    spec = {
        "name": "toy", "dof": 2, "axes": [["amplitude", 0.0, 1.0]], "period_s": period,
        "reference": lambda task: q_ref,
        "ilc": {"kp": [0.5, 0.5], "max_rollouts": 30, "tolerance": 1e-6},
    }
    skill = skillmem.Skill(spec)
    out = skill.train(plant, [0.5])
    assert out.best_mse < 0.05 * out.mse[0], out.mse
    assert out.version == 1 and skill.memory.samples == 1


def test_a_python_error_in_the_rollout_comes_back_as_itself():
    skill = skillmem.Skill("arm2")

    def broken(u):
        raise KeyError("the robot is unplugged")

    with pytest.raises(KeyError, match="unplugged"):
        skill.optimize(broken, [0.5, 1.0])
    with pytest.raises(ValueError, match="returned q of 3 × 2"):
        skill.optimize(lambda u: u[:3], [0.5, 1.0])


def test_memory_predict_in_python_is_the_learners_bit_for_bit(tmp_path):
    exe = learner()
    subprocess.run([exe, "experiment", "fig7", "--reps", "1", "--samples", "4", "--seed", "5",
                    "--out", str(tmp_path / "fig7"), "--save-memory", str(tmp_path / "mem")],
                   check=True, capture_output=True)
    mem = tmp_path / "mem" / "rep0"
    m = skillmem.Memory.open(str(mem))
    assert (m.skill, m.version, m.samples) == ("arm2", 4, 4)
    for task in ([0.3, 0.5], [0.9, 1.7], [0.0, 0.0]):
        out = subprocess.run([exe, "memory", "predict", str(mem), "--task", f"{task[0]},{task[1]}"],
                             check=True, capture_output=True, text=True).stdout
        cli = json.loads(out)
        assert bits(m.predict(task)) == bits(cli["theta"])


def test_a_memory_moves_between_python_and_the_learner(tmp_path):
    exe = learner()
    skill = skillmem.Skill("arm2", seed=9)
    arm = skillmem.Arm2()
    for task in ([0.2, 0.5], [0.7, 1.5]):
        skill.train(lambda u, task=task: arm.rollout(task, u), task)
    m = skill.memory
    m.consolidate([0.5, 1.0], m.predict([0.4, 1.0]) * 0.5)
    m.save(str(tmp_path / "py"))
    # The learner reads it: the same version and PS(τ).
    inspect = json.loads(subprocess.run([exe, "memory", "inspect", str(tmp_path / "py")],
                                        check=True, capture_output=True, text=True).stdout)
    assert inspect["version"] == 3 and inspect["skill"] == "arm2"
    back = skillmem.Memory.open(str(tmp_path / "py"))
    assert bits(back.beta) == bits(m.beta)
    cli = json.loads(subprocess.run([exe, "memory", "predict", str(tmp_path / "py"), "--task", "0.6,1.2"],
                                    check=True, capture_output=True, text=True).stdout)
    assert bits(cli["theta"]) == bits(m.predict([0.6, 1.2]))


def test_the_example_ends_with_fig7s_memory_bit_for_bit(tmp_path):
    exe = learner()
    seed, samples = 2, 6
    subprocess.run([exe, "experiment", "fig7", "--reps", "1", "--samples", str(samples),
                    "--seed", str(seed), "--out", str(tmp_path / "fig7"),
                    "--save-memory", str(tmp_path / "rust")], check=True, capture_output=True)
    example = HERE.parent / "examples" / "bootstrap_arm2.py"
    subprocess.run([sys.executable, str(example), "--seed", str(seed), "--samples", str(samples),
                    "--save", str(tmp_path / "py")], check=True, capture_output=True)
    rust = skillmem.Memory.open(str(tmp_path / "rust" / "rep0"))
    py = skillmem.Memory.open(str(tmp_path / "py"))
    assert (py.version, py.samples) == (rust.version, rust.samples) == (samples, samples)
    assert bits(py.beta) == bits(rust.beta)
    for task in skillmem.test_set("arm2"):
        assert bits(py.predict(task)) == bits(rust.predict(task))


def test_the_simulated_affetto_runs_a_rollout():
    aff = skillmem.Affetto(model="smooth")
    task = [0.5, 1.6]
    n = aff.samples(task)
    q = aff.rollout(task, np.zeros((n, aff.dof)))
    assert q.shape == (n, 6) and np.all(np.isfinite(q))
    ref = aff.reference(task)
    assert ref.shape == q.shape
    with pytest.raises(ValueError):
        skillmem.Affetto(model="nonsense")
