"""HP baseline: the planner on synthetic two-layer maps, and the ``hp`` kind on a tiny CPU tunnel env.

Maps are (N, nx, ny) floor and ceiling heights relative to the base on the planner's default grid (x forward
-0.3..1.0 m, y left -0.6..0.6 m); cells outside a corridor are ray misses (floor -1 m, ceiling +1 m).
"""

from __future__ import annotations

import math
import os
import subprocess
import sys

import pytest
import torch

from squid import SQUID_ROOT_DIR
from squid.eval.hp_planner import HPPlanner, HPPlannerCfg, plan, plan_commands

CFG = HPPlannerCfg()
X = torch.tensor(CFG.points_x).view(-1, 1)
Y = torch.tensor(CFG.points_y).view(1, -1)


def corridor(half_width=0.35, floor=-0.3, ceiling=0.3, centre=0.0):
    """Return (1, nx, ny) floor and ceiling maps of a straight box corridor; misses outside it."""
    inside = (torch.abs(Y - centre) <= half_width + 1e-6).expand(len(CFG.points_x), -1)
    f = torch.where(inside, torch.full(inside.shape, float(floor)), torch.full(inside.shape, -1.0))
    c = torch.where(inside, torch.full(inside.shape, float(ceiling)), torch.full(inside.shape, 1.0))
    return f.unsqueeze(0), c.unsqueeze(0), inside


def test_flat_corridor_waypoint_on_centreline_height_standing():
    f, c, _ = corridor()
    p = plan(f, c, CFG)
    assert bool(p.row_valid.all())
    torch.testing.assert_close(p.waypoint_y, torch.zeros_like(p.waypoint_y), atol=1e-5, rtol=0)
    assert float(p.height) == pytest.approx(CFG.stand_height)
    assert float(p.roll) == pytest.approx(0.0, abs=1e-6)
    cmd = plan_commands(p, torch.tensor([0.5]), CFG)
    torch.testing.assert_close(cmd, torch.tensor([[0.5, 0.0, 0.0, CFG.stand_height, 0.0]]), atol=1e-5, rtol=0)


def test_off_centre_robot_steers_back_to_the_middle():
    f, c, _ = corridor(centre=-0.1)  # the corridor's middle is 0.1 m to the robot's right
    p = plan(f, c, CFG)
    torch.testing.assert_close(p.waypoint_y, torch.full_like(p.waypoint_y, -0.1), atol=1e-5, rtol=0)
    cmd = plan_commands(p, torch.tensor([0.5]), CFG)
    assert float(cmd[0, 1]) == pytest.approx(-0.1 * CFG.k_vy, abs=1e-5)  # vy to the right
    assert float(cmd[0, 2]) < -0.1  # yaw rate to the right


def test_low_ceiling_lowers_the_height_to_clearance_minus_margin():
    f, c, inside = corridor()
    low = (X >= 0.2) & (X <= 0.6) & inside  # a 0.3 m high section starting 0.2 m ahead
    c = torch.where(low.unsqueeze(0), torch.zeros_like(c), c)
    p = plan(f, c, CFG)
    assert float(p.clearance) == pytest.approx(0.3, abs=1e-5)
    assert float(p.height) == pytest.approx(0.3 - CFG.top_margin, abs=1e-5)
    # a section lower than the controller can go: the height bottoms out at min_height
    p2 = plan(f, torch.where(low.unsqueeze(0), torch.full_like(c, -0.12), c), CFG)
    assert float(p2.height) == pytest.approx(CFG.min_height)
    # out of the look-ahead (1.0 m ahead) it does not matter yet
    far = (X >= 0.95) & inside
    c0 = corridor()[1]
    p3 = plan(f, torch.where(far.unsqueeze(0), torch.zeros_like(c0), c0), CFG)
    assert float(p3.height) == pytest.approx(CFG.stand_height)


@pytest.mark.parametrize("tilt", [0.25, -0.18])
def test_floor_tilted_across_gives_the_roll_target(tilt):
    f, c, inside = corridor(half_width=0.4)
    floor = -0.3 + math.tan(tilt) * Y.expand_as(inside)  # left side higher for tilt > 0
    f = torch.where(inside, floor, f[0]).unsqueeze(0)
    c = torch.where(inside, floor + 0.5, c[0]).unsqueeze(0)
    p = plan(f, c, CFG)
    assert float(p.floor_slope) == pytest.approx(math.tan(tilt), abs=1e-4)
    assert float(p.roll) == pytest.approx(tilt, abs=0.01)
    assert math.copysign(1.0, float(p.roll)) == math.copysign(1.0, tilt)
    steep = torch.where(inside, -0.3 + math.tan(0.7) * Y.expand_as(inside), f[0]).unsqueeze(0)
    assert float(plan(steep, steep + 0.6, CFG).roll) == pytest.approx(CFG.roll_max)  # clipped to the range


def test_obstacle_on_one_side_shifts_the_waypoint_to_the_free_side():
    f, c, inside = corridor()
    box = (Y > 0.02) & inside  # left half: the ceiling hangs down to 0.15 m above the floor
    c = torch.where(box.unsqueeze(0), torch.full_like(c, -0.15), c)
    p = plan(f, c, CFG)
    # free cells: y in [-0.35, 0.0] (the corridor's right wall to the box); their middle is -0.175 m
    torch.testing.assert_close(p.waypoint_y, torch.full_like(p.waypoint_y, -0.175), atol=1e-5, rtol=0)
    cmd = plan_commands(p, torch.tensor([0.5]), CFG)
    assert float(cmd[0, 1]) < 0 and float(cmd[0, 2]) < 0
    # mirrored: an obstacle on the right sends it left
    c2 = torch.where(((Y < -0.02) & inside).unsqueeze(0), torch.full_like(c, -0.15), corridor()[1])
    assert bool((plan(f, c2, CFG).waypoint_y > 0.1).all())


def test_planner_filters_height_and_roll_and_resets():
    f, c, inside = corridor()
    planner = HPPlanner(CFG, 2, "cpu")
    ff, cc = f.expand(2, -1, -1), c.expand(2, -1, -1).clone()
    speed = torch.tensor([0.4, 0.6])
    out = planner.step(ff, cc, speed)
    torch.testing.assert_close(out[:, 3], torch.full((2,), CFG.stand_height))  # fresh: taken as it is
    low = torch.where(inside, torch.zeros_like(cc[0]), cc[0])
    out = planner.step(ff, low.expand(2, -1, -1), speed).clone()
    step = CFG.smoothing * (0.2 - CFG.stand_height)
    torch.testing.assert_close(out[:, 3], torch.full((2,), CFG.stand_height + step))
    torch.testing.assert_close(out[:, 0], speed)
    planner.reset(torch.tensor([True, False]))
    out = planner.step(ff, low.expand(2, -1, -1), speed)
    assert float(out[0, 3]) == pytest.approx(0.2, abs=1e-6)
    assert float(out[1, 3]) == pytest.approx(CFG.stand_height + step + CFG.smoothing * (0.2 - CFG.stand_height - step))


# ------------------------------------------------------------------------------------------ the hp kind
@pytest.fixture(scope="module")
def posture_run(tmp_path_factory):
    """A 1-iteration go2_posture PPO run (4 envs, CPU) under a temporary logs root."""
    logs = tmp_path_factory.mktemp("logs")
    cmd = [sys.executable, "squid/scripts/train.py", "--task=go2_posture", "--num_envs", "4", "--device", "cpu",
           "--max_iterations", "1"]
    proc = subprocess.run(cmd, cwd=SQUID_ROOT_DIR, env={**os.environ, "SQUID_LOGS_DIR": str(logs)},
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    (run,) = sorted((logs / "go2_posture").iterdir())
    assert (run / "model_0.pt").is_file()
    return str(run)


def test_hp_kind_refuses_a_run_without_posture_commands(tmp_path):
    from squid.eval.policies import KINDS
    from squid.runs.run import Run

    run = Run(str(tmp_path), None, {"task": "squid_circle", "env_cfg": {"commands": {"ranges": {}}}}, "x", "hp")
    with pytest.raises(ValueError, match="go2_posture"):
        KINDS["hp"](run)


def test_hp_kind_builds_and_runs_on_a_tiny_tunnel_env(posture_run):
    from squid.envs.posture.posture_robot import command_scale
    from squid.eval.kinds import parse_policy_arg
    from squid.eval.policies import load_policy_run
    from squid.eval.protocol import Protocol, run_class

    assert parse_policy_arg(f"hp:{posture_run}")[1] == "hp"
    run = load_policy_run(f"hp:{posture_run}")
    assert run.kind == "hp" and run.task == "go2_posture" and run.checkpoint.endswith("model_0.pt")
    seen = {}

    def on_env(env, actor):
        seen["env"], seen["actor"] = env, actor
        seen["speed"] = env.commands[:, 0].clone()

    protocol = Protocol(classes=["circle"], bands=["low"], trials=2, max_steps=6, num_blocks=2)
    rec = run_class(run, "circle", protocol, on_env=on_env)
    assert len(rec["success"]) == 2 and bool(rec["truncated"].all()) and int(rec["steps"][0]) == 6
    env, actor = seen["env"], seen["actor"]
    assert env.height_scanner is None and actor.map.scanner.layers == ("floor", "ceiling")
    # the observation is go2_posture's policy layout; the commands slice is the planner's commands, scaled
    widths = {k: s.stop - s.start for k, s in actor.group.slices.items()}
    assert widths == {"base_lin_vel": 3, "base_ang_vel": 3, "projected_gravity": 3, "commands": 5, "dof_pos": 12,
                      "dof_vel": 12, "actions": 12}
    with torch.inference_mode():
        x = actor.observation()
        cmds = actor.planner.commands
        pcfg = actor.view.cfg
        torch.testing.assert_close(x[:, 9:14], cmds * command_scale(pcfg, env.device))
        sc = pcfg.normalization.obs_scales
        torch.testing.assert_close(x[:, 0:3], env.base_lin_vel * sc.lin_vel)
        torch.testing.assert_close(x[:, 14:26], (env.dof_pos - env.default_dof_pos) * sc.dof_pos)
        torch.testing.assert_close(x[:, 38:50], env.actions)
        torch.testing.assert_close(cmds[:, 0], seen["speed"])  # the trial's forward speed
        p = actor.planner.last_plan
        # in a low-band circle near its entry: the passage middle is near the base, the floor symmetric
        assert bool(p.row_valid[:, :8].all())
        assert float(p.waypoint_y[:, 3:8].abs().max()) < 0.15
        assert bool((cmds[:, 3] >= 0.15).all() & (cmds[:, 3] <= 0.3 + 1e-6).all())
        assert float(cmds[:, 4].abs().max()) < 0.1
        a = actor(env.get_observations())
    assert a.shape == (2, 12) and bool(torch.isfinite(a).all())
