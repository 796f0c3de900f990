"""Evaluation kind ``hp``: the HP baseline = the geometric planner (hp_planner.py) + the go2_posture controller.

``python squid/scripts/evaluate.py --policies hp:logs/go2_posture/<run>``: the evaluation env is a tunnel env
(``eval_task``) with the posture run's PD gains and default pose; each step the actor casts its own two-layer map,
plans the five commands and feeds the blind posture policy an observation in exactly go2_posture's ``policy``
layout, built from the tunnel env's proprioceptive state (``posture_robot.policy_group``). The tunnel env's own
centreline heading command (privileged course knowledge) is not used; only the trial's forward speed is.
"""

from __future__ import annotations

import copy

import torch
from tensordict import TensorDict

from squid.eval.kinds import PolicyKind, register_kind


class _PostureView:
    """The tunnel env's state buffers as the posture env's, with the planner's commands and go2_posture's scales."""

    def __init__(self, env, posture_cfg, commands: torch.Tensor):
        from squid.envs.posture.posture_robot import command_scale

        self._env = env
        self.cfg = posture_cfg
        self.obs_scales = posture_cfg.normalization.obs_scales
        self.commands = commands
        self.command_scale = command_scale(posture_cfg, env.device)

    def __getattr__(self, name):  # only called for attributes not set above: the env's state buffers
        return getattr(self._env, name)


class HPActor:
    """Planner + posture policy on a tunnel env: ``actor(obs) -> actions``, ``actor.reset(dones)``."""

    def __init__(self, env, policy, posture_cfg, planner_cfg=None):
        from squid.envs.posture.posture_robot import policy_group
        from squid.eval.hp_planner import HPPlanner, HPPlannerCfg, TwoLayerMap

        self.env, self.policy = env, policy
        self.planner_cfg = planner_cfg or HPPlannerCfg(stand_height=float(posture_cfg.commands.stand_height))
        self.map = TwoLayerMap(env, self.planner_cfg)
        self.planner = HPPlanner(self.planner_cfg, env.num_envs, env.device)
        self.view = _PostureView(env, posture_cfg, self.planner.commands.clone())
        self.group = policy_group(self.view)
        self.last_obs = None

    def observation(self) -> torch.Tensor:
        """Plan on the current state and return the posture policy's observation (N, D)."""
        floor, ceiling = self.map.update()
        cmds = self.planner.step(floor, ceiling, speed=self.env.commands[:, 0])
        self.view.commands = cmds
        self.last_obs = self.group.compute()
        return self.last_obs

    def __call__(self, obs):
        x = self.observation()
        return self.policy(TensorDict({"policy": x}, batch_size=[x.shape[0]], device=x.device))

    def reset(self, dones) -> None:
        self.planner.reset(dones)


def posture_env_cfg(run):
    """Return go2_posture's env config with the run's saved values written in (its observation scales)."""
    from squid.envs import task_registry
    from squid.utils.config import update_class_from_dict

    env_cfg, _ = task_registry.get_cfgs("go2_posture")
    update_class_from_dict(env_cfg, copy.deepcopy(run.config["env_cfg"]))
    env_cfg.noise.add_noise = False  # evaluation observations are clean, as for every other kind
    return env_cfg


@register_kind("hp")
class HPKind(PolicyKind):
    """HP baseline: a ``go2_posture`` PPO run driven by the geometric two-layer-map planner."""

    tunnel_task = "squid_mixed"  # any tunnel task: the protocol sets the class, bands and courses

    def __init__(self, run):
        super().__init__(run)
        ranges = run.config.get("env_cfg", {}).get("commands", {}).get("ranges", {})
        if "base_height" not in ranges or "roll" not in ranges:
            raise ValueError(f"hp:{run.run_dir}: not a go2_posture run (task '{run.task}', no base_height/roll "
                             "commands); HP needs a controller trained with --task=go2_posture")

    def eval_task(self) -> str:
        return self.tunnel_task

    def env_changes(self, env_cfg) -> None:
        """Give the tunnel robot the posture run's PD gains, action scale and default pose; no height scan."""
        from squid.utils.config import update_class_from_dict

        ec = self.run.config["env_cfg"]
        update_class_from_dict(env_cfg.control, copy.deepcopy(ec["control"]))
        env_cfg.init_state.default_joint_angles = dict(ec["init_state"]["default_joint_angles"])
        env_cfg.normalization.clip_actions = ec["normalization"]["clip_actions"]
        env_cfg.height_scan.enable = False  # the planner casts its own two-layer map

    def build(self, env):
        from squid.runs.policy import ppo_actor, ppo_actor_cfg, read_checkpoint

        posture_cfg = posture_env_cfg(self.run)
        train_cfg = self.run.config["train_cfg"]
        groups = ppo_actor_cfg(train_cfg)[1]
        if groups != ["policy"]:
            raise ValueError(f"hp:{self.run.label}: the posture actor reads {groups}, HP builds only the 'policy' group")
        state = read_checkpoint(self.run.checkpoint, "actor_state_dict", env.device)["actor_state_dict"]
        actor = HPActor(env, None, posture_cfg)
        x = actor.observation()
        want = int(state["mlp.0.weight"].shape[1])
        if x.shape[-1] != want:
            raise ValueError(f"hp:{self.run.label}: the posture policy takes {want} values, the HP observation has "
                             f"{x.shape[-1]} ({dict(actor.group.slices)})")
        obs = TensorDict({"policy": x}, batch_size=[env.num_envs], device=env.device)
        actor.policy = ppo_actor(train_cfg, state, obs, env.num_actions, env.device)
        actor.planner.reset(torch.ones(env.num_envs, dtype=torch.bool, device=env.device))
        return actor
