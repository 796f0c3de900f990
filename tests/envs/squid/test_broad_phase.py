"""Newton's explicit broad phase (sim.broad_phase="explicit") finds exactly the contacts of its sort-and-sweep one.

Reference: the default SAP pipeline run on the same state. The explicit mode tests the AABBs of the shape pairs
the collision filters allow, listed once at build time; with the per-world collision window those are the robot's
shapes against its own window boxes, so nothing is missed when boxes are refilled each step.
"""

import newton
import numpy as np
import pytest
import torch
import warp as wp
from tunnel_helpers import small_tunnel_cfg


def _contact_set(contacts) -> list[tuple]:
    """Return the sorted (shape0, shape1, point0 rounded to 0.1 mm) of every rigid contact."""
    n = int(contacts.rigid_contact_count.numpy()[0])
    s0, s1 = contacts.rigid_contact_shape0.numpy()[:n], contacts.rigid_contact_shape1.numpy()[:n]
    p0 = np.round(contacts.rigid_contact_point0.numpy()[:n], 4)
    return sorted((int(a), int(b), *map(float, p)) for a, b, p in zip(s0, s1, p0))


@pytest.fixture(scope="module")
def env():
    from squid.envs.squid.tunnel_robot import TunnelRobot

    return TunnelRobot(small_tunnel_cfg("squid_circle", num_envs=2, num_blocks=1))


def test_explicit_pairs_give_the_same_contacts_as_sap(env):
    scene = env.scene
    torch.manual_seed(0)
    for _ in range(20):
        env.step(0.5 * torch.randn(env.num_envs, env.num_actions))
    # press env 0's base into the circle's ceiling so that wall contacts are in the set, not only feet on floor
    env.joint_q[0, 2] += env.ceiling_clearance[0] - 0.01
    scene.reset_worlds(wp.from_torch(torch.tensor([True, False])))
    explicit = newton.CollisionPipeline(scene.model, broad_phase="explicit",
                                        rigid_contact_max=scene.contacts.rigid_contact_max)
    got = explicit.contacts()
    scene.pipeline.collide(scene.state_0, scene.contacts)
    explicit.collide(scene.state_0, got)
    want = _contact_set(scene.contacts)
    shapes = {a for a, *_ in want} | {b for _, b, *_ in want}
    body = scene.model.shape_body.numpy()
    assert any(body[s] == -1 for s in shapes), "the set should hold contacts with static tunnel boxes"
    assert len(want) > 8 and _contact_set(got) == want


def test_explicit_rollout_matches_sap():
    """Same actions, same trajectories (up to contact-order round-off) with either broad phase."""
    from squid.envs.squid.tunnel_robot import TunnelRobot

    trajectories = []
    for mode in ("sap", "explicit"):
        cfg = small_tunnel_cfg("squid_circle", num_envs=2, num_blocks=1)
        cfg.sim.broad_phase = mode
        env = TunnelRobot(cfg)
        torch.manual_seed(0)
        poses = []
        for a in 0.5 * torch.randn(30, env.num_envs, env.num_actions):
            env.step(a)
            poses.append(env.base_pos.clone())
        trajectories.append(torch.stack(poses))
    np.testing.assert_allclose(trajectories[0].numpy(), trajectories[1].numpy(), atol=2e-3)


def test_auto_picks_explicit_for_the_window_and_sap_for_a_shared_grid(env):
    from types import SimpleNamespace

    from squid.envs.base.newton_scene import choose_broad_phase

    assert env.scene.broad_phase == "explicit"  # the default ("auto") with the collision window
    per_world = env.scene.model.shape_contact_pair_count // env.num_envs
    assert 1000 < per_world <= 16384  # robot shapes x window boxes
    auto = SimpleNamespace(broad_phase="auto", explicit_pairs_per_world_max=16384)
    # the shared 6 x 4 circle grid: ~27 robot shapes x 12,868 panels per world
    assert choose_broad_phase(auto, 27 * 12868 * 4096, 4096) == "sap"
    assert choose_broad_phase(auto, 16384 * 8, 8) == "explicit"
    assert choose_broad_phase(SimpleNamespace(broad_phase="nxn"), 10**9, 1) == "nxn"
    with pytest.raises(ValueError, match=r"sim.broad_phase must be one of auto, explicit, sap, nxn, got 'sweep'"):
        choose_broad_phase(SimpleNamespace(broad_phase="sweep"), 1, 1)
