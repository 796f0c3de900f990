"""Test helpers for the distillation: a dummy tunnel VecEnv, dummy teacher runs and a small student config."""

from __future__ import annotations

import os

import torch
from rsl_rl.env import VecEnv
from rsl_rl.models import MLPModel
from tensordict import TensorDict

from legged_gym_style_configs.base.legged_robot_config import BaseConfig, LeggedRobotCfgPPO
from legged_gym_style_configs.squid.student_config import SquidStudentCfg
from squid.tunnels import TUNNEL_CLASSES
from squid.runs.config import save_run_config
from squid.rl.config import ppo_runner_dict

NUM_ENVS = 8
NUM_ACTIONS = 12
POLICY_DIM = 10
CRITIC_DIM = 14
STUDENT_DIM = 8
DEPTH_SHAPE = (1, 48, 64)
TEACHER_HIDDEN = [16, 16]


class DummyEnvCfg(BaseConfig):
    """The fields ``apply_args`` and the tests touch."""

    seed = 1

    class env:
        num_envs = NUM_ENVS
        num_actions = NUM_ACTIONS
        episode_length_s = 1.0

    class sim:
        device = "cpu"

    class tunnel:
        tunnel_classes = list(TUNNEL_CLASSES)
        env_classes = None  # per-env class indices (None: env i has class i % 4)


class DummyTunnelEnv(VecEnv):
    """Random linear-tanh dynamics with the tunnel tasks' five observation groups; auto-resets like rsl-rl wants."""

    def __init__(self, cfg: DummyEnvCfg | None = None):
        self.cfg = cfg or DummyEnvCfg()
        self.num_envs, self.num_actions = int(self.cfg.env.num_envs), int(self.cfg.env.num_actions)
        self.device = torch.device(self.cfg.sim.device)
        self.max_episode_length = 20
        self.gen = torch.Generator().manual_seed(int(self.cfg.seed))
        self.mix = torch.randn(self.num_actions, POLICY_DIM, generator=self.gen) * 0.3
        classes = self.cfg.tunnel.env_classes
        self.tunnel_class = torch.tensor(classes if classes is not None else
                                         [i % 4 for i in range(self.num_envs)]).view(-1, 1).long()
        self.state = torch.randn(self.num_envs, POLICY_DIM, generator=self.gen)
        self.episode_length_buf = torch.zeros(self.num_envs, dtype=torch.long)
        self.obs_buf = self._observe()

    def get_observations(self) -> TensorDict:
        """Return the current observations (as LeggedRobot's obs_buf: asking again draws nothing)."""
        return self.obs_buf

    def _observe(self) -> TensorDict:
        """Return the five groups; depth (normalised to [0, 1] like TunnelRobot's) follows the state."""
        s = self.state
        noise = 0.02 * torch.randn(self.num_envs, *DEPTH_SHAPE, generator=self.gen)
        depth = (0.5 + 0.3 * torch.tanh(s[:, :1, None, None]) + noise).clamp(0.0, 1.0)
        return TensorDict({
            "policy": s.clone(),
            "critic": torch.cat([s, s[:, :4] ** 2], dim=-1),
            "student": s[:, :STUDENT_DIM].clone(),
            "depth": depth.float(),
            "tunnel_class": self.tunnel_class.clone(),
        }, batch_size=[self.num_envs])

    def step(self, actions: torch.Tensor):
        """Advance the random dynamics one step; end episodes at random or on time-out, then reset them."""
        noise = 0.05 * torch.randn(self.state.shape, generator=self.gen)
        self.state = torch.tanh(0.9 * self.state + actions @ self.mix) + noise
        self.episode_length_buf += 1
        time_outs = self.episode_length_buf >= self.max_episode_length
        dones = time_outs | (torch.rand(self.num_envs, generator=self.gen) < 0.05)
        rewards = -self.state.square().mean(-1)
        success = {f"/tunnel/{c}/success": (dones & (self.tunnel_class[:, 0] == k)).float().mean()
                   for k, c in enumerate(TUNNEL_CLASSES)}
        self.state[dones] = torch.randn(int(dones.sum()), POLICY_DIM, generator=self.gen)
        self.episode_length_buf[dones] = 0
        self.obs_buf = self._observe()
        return self.obs_buf, rewards, dones.long(), {"time_outs": time_outs, "log": success}


    # an exact resume, as LeggedRobot offers it: the random dynamics' state and generator
    def get_rng_state(self) -> dict:
        return {"gen": self.gen.get_state()}

    def set_rng_state(self, state: dict) -> None:
        self.gen.set_state(state["gen"])

    def get_exact_state(self) -> dict:
        return {"num_envs": self.num_envs, "state": self.state.clone(), "length": self.episode_length_buf.clone(),
                "obs": {k: v.clone() for k, v in self.obs_buf.items()}}

    def fits_exact_state(self, state: dict) -> bool:
        return state.get("num_envs") == self.num_envs

    def set_exact_state(self, state: dict) -> None:
        self.state, self.episode_length_buf = state["state"].clone(), state["length"].clone()
        self.obs_buf = TensorDict({k: v.clone() for k, v in state["obs"].items()}, batch_size=[self.num_envs])


def teacher_train_cfg(hidden=TEACHER_HIDDEN) -> LeggedRobotCfgPPO:
    """Return a PPO train config as an expert run would save it (small actor)."""
    cfg = LeggedRobotCfgPPO()
    cfg.policy.actor_hidden_dims = list(hidden)
    cfg.policy.critic_hidden_dims = list(hidden)
    return cfg


def write_teacher(logs: str, tunnel_class: str, bias: float, policy_dim: int = POLICY_DIM, iterations=(5, 10),
                  run: str = "2026-01-01_00-00-00", env_cfg: dict | None = None) -> str:
    """Write an expert run folder (config.json + model_<it>.pt) whose actor adds ``bias`` to every action."""
    train_cfg = teacher_train_cfg()
    obs = TensorDict({"policy": torch.zeros(2, policy_dim)}, batch_size=[2])
    actor_cfg = {k: v for k, v in ppo_runner_dict(train_cfg)["actor"].items() if k != "class_name"}
    torch.manual_seed(int(bias * 7) + policy_dim)
    actor = MLPModel(obs, {"actor": ["policy"]}, "actor", NUM_ACTIONS, **actor_cfg)
    with torch.no_grad():
        actor.mlp[-1].bias.fill_(bias)  # distinguishable teachers: teacher k's actions sit near bias k
        actor.obs_normalizer._mean.normal_(0.0, 0.1)  # non-trivial normaliser, so that loading it matters
    run_dir = os.path.join(logs, f"squid_{tunnel_class}", run)
    os.makedirs(run_dir, exist_ok=True)
    env = env_cfg if env_cfg is not None else {"tunnel": {"tunnel_classes": [tunnel_class]}}
    save_run_config(run_dir, f"squid_{tunnel_class}", env, train_cfg)
    for it in iterations:
        torch.save({"actor_state_dict": actor.state_dict(), "critic_state_dict": {}, "optimizer_state_dict": {},
                    "iter": it, "infos": None}, os.path.join(run_dir, f"model_{it}.pt"))
    return run_dir


def teacher_bias(k: int) -> float:
    """Return the action offset of the dummy teacher of class index k."""
    return 10.0 * (k + 1)


def small_cfg() -> SquidStudentCfg:
    """Return a SquidStudentCfg with sizes small enough for CPU tests."""
    cfg = SquidStudentCfg()
    s = cfg.student
    s.cnn_channels, s.cnn_kernel_sizes, s.cnn_strides = [4, 8], [5, 3], [3, 2]
    s.depth_latent_dim, s.rnn_hidden_dim, s.mlp_hidden_dims = 16, 16, [16]
    cfg.runner.num_steps_per_env, cfg.runner.save_interval, cfg.runner.export_on_finish = 8, 1, False
    cfg.buffer.capacity, cfg.buffer.chunk_length = 64, 4
    cfg.algorithm.mini_batch_chunks, cfg.algorithm.num_mini_batches, cfg.algorithm.gradient_length = 8, 2, 4
    cfg.algorithm.learning_rate = 1e-3
    return cfg
