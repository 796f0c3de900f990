"""No evaluation trial begins in contact: the standing Go2 at the spawn fits the entry of every band course.

With a 0.5 m entry the head (0.34 m ahead of the base, spawned 0.4 m in) began inside a band course's lead-in taper:
holding the default pose for one step ended 6 of 10 circle medium trials and all 10 high ones by a head contact
(benchmarks/spawn_contacts.py). The first step is policy-independent here (zero action: the default pose).
"""

import pytest
import torch

from squid.eval.policies import make_kind
from squid.eval.protocol import FAILURE_REASONS, Protocol, build_env, eval_env_cfg, make_layout, start_trials
from tests.eval.test_protocol import _run


# trials: with the 0.5 m entry, 4 circle trials per band and 4 of the 10 half-circle high trials began in contact
@pytest.mark.parametrize("tunnel_class,bands,trials", [("circle", ["medium", "high"], 4), ("half_circle", ["high"], 10)])
def test_first_step_in_the_default_pose_ends_no_trial(tmp_path, tunnel_class, bands, trials):
    run = _run(tmp_path, task="squid_" + tunnel_class)
    proto = Protocol(classes=[tunnel_class], bands=bands, trials=trials, seed=0)
    lay = make_layout(proto.trials, proto.bands, proto.seed)
    env = build_env("squid_" + tunnel_class, eval_env_cfg(run, make_kind(run), tunnel_class, lay, proto, len(lay.row)))
    start_trials(env, lay.row, lay.col, lay.speed, proto.seed)
    head = env.terrain.grid.courses[-1][0].sections[0]
    assert head[0] == "entry" and head[2] >= 0.4 + 0.34  # the entry holds the spawn and the head in front of it
    with torch.inference_mode():
        env.step(torch.zeros(env.num_envs, env.num_actions, device=env.device))
    ended = {r: env.termination_reasons[r].bool().tolist() for r in FAILURE_REASONS}
    assert not any(any(v) for v in ended.values()), ended
