"""The README's main job trains each task for the budget of its committed policy: a task's default iterations x envs x
steps per iteration equal the env-steps of the committed chain of legs (``squid.runs.lineage``), rounded up to a
whole iteration. A new committed leg that changes a chain's env-steps makes this fail until the default follows."""

import glob
import math
import os

import pytest

from squid import SQUID_ROOT_DIR
from squid.runs.lineage import chain

# task -> the experiment whose newest committed run is the task's committed policy
POLICIES = {"squid_triangle": "squid_triangle", "squid_circle": "squid_circle", "squid_half_circle": "squid_half_circle",
            "squid_gap": "squid_gap", "squid_vrl": "squid_vrl", "distill": "squid_student"}


def _newest_committed_run(experiment: str) -> str:
    runs = sorted(os.path.dirname(p) for p in glob.glob(os.path.join(SQUID_ROOT_DIR, "logs", experiment, "*", "model_*.pt")))
    if not runs:
        pytest.skip(f"no committed run of {experiment}")
    return runs[-1]


@pytest.mark.parametrize("task", sorted(POLICIES))
def test_default_iterations_give_the_committed_chains_env_steps(task):
    if task == "distill":
        from legged_gym_style_configs.squid.student_config import SquidStudentCfg
        from squid.envs import task_registry

        env, _ = task_registry.get_cfgs("squid_mixed")
        runner = SquidStudentCfg.runner
    else:
        from squid.envs import task_registry

        env, train = task_registry.get_cfgs(task)
        runner = train.runner
    legs, _ = chain(_newest_committed_run(POLICIES[task]))
    committed = sum(leg.env_steps for leg in legs)
    per_iteration = env.env.num_envs * runner.num_steps_per_env
    assert runner.max_iterations == math.ceil(committed / per_iteration), (
        f"{task}: default {runner.max_iterations} iterations x {per_iteration} env-steps, the committed chain has "
        f"{committed} env-steps ({math.ceil(committed / per_iteration)} iterations)")
