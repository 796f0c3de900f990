"""Play a trained run: find it, rebuild its env with play-time changes, load and export its policy, and log it.

The logic behind ``scripts/play.py``. A run folder is what ``train`` (PPO experts) or ``distill`` (DAgger
students) wrote: ``config.json`` plus ``model_<it>.pt``. Play-time changes (few envs, no observation noise, no
pushes, no randomisation) are applied to the run's own resolved config here, so the script stays thin and every
task gets the same treatment. A student run is told by ``train_cfg.algorithm.class_name == "DAgger"``: its env
gets the depth camera, the policy carries the student's GRU state (zeroed on done), and the export is
``squid.distill.export``'s (``student.pt`` / ``student.onnx`` with the GRU state as explicit input and output).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import torch

from squid import logs_dir
from squid.utils.config import update_class_from_dict
from squid.runs.config import load_run_config
from squid.runs.folders import find_checkpoint, find_run
from squid.rl.config import ppo_runner_dict

EXPORT_DIR = "exported"
EXPORT_ATOL = 1e-4  # [action units] largest |exported - PyTorch| accepted by check_exported_policy


@dataclass
class PlayRun:
    """A run chosen for play: its folder, checkpoint and saved configuration."""

    run_dir: str
    checkpoint: str
    task: str
    config: dict

    @property
    def algorithm(self) -> str:
        """Return the run's algorithm class name ("PPO" for experts, "DAgger" for students)."""
        return str(self.config.get("train_cfg", {}).get("algorithm", {}).get("class_name", "PPO"))


DEFAULT_TASK = "go2_flat"  # when neither --task nor a run folder nor --experiment_name says which run


def student_experiment() -> str:
    """Return the experiment folder the student runs are written to (``logs/squid_student``)."""
    from legged_gym_style_configs.squid.student_config import SquidStudentCfg

    return str(SquidStudentCfg.runner.experiment_name)


def find_play_run(task: str | None, load_run=None, checkpoint=None, experiment: str | None = None) -> PlayRun:
    """Return the run to play and its checkpoint.

    ``load_run`` is a run folder path (``task`` may then be None: the run's config.json names it), a run name,
    or None for the latest run. Names and "latest" are looked up under ``experiment`` if given, else under the
    task's experiment; a name not found there is also looked up among the student runs (``logs/squid_student``),
    so ``--task=squid_mixed --load_run <student run>`` works.
    """
    from squid.envs import task_registry

    if load_run is not None and os.path.isdir(str(load_run)):
        run_dir = os.path.abspath(str(load_run))
    elif experiment is not None:
        run_dir = find_run(str(experiment), -1 if load_run is None else load_run)
    else:
        task = task or DEFAULT_TASK
        _, train_cfg = task_registry.get_cfgs(task)  # an unknown task raises, listing the registered ones
        try:
            run_dir = find_run(train_cfg.runner.experiment_name, -1 if load_run is None else load_run)
        except FileNotFoundError:
            student_dir = os.path.join(logs_dir(), student_experiment(), str(load_run))
            if load_run is None or not os.path.isdir(student_dir):
                raise
            run_dir = student_dir
    config = load_run_config(run_dir)
    ckpt = find_checkpoint(run_dir, -1 if checkpoint is None else checkpoint)
    return PlayRun(run_dir=run_dir, checkpoint=ckpt, task=str(config.get("task") or task or DEFAULT_TASK),
                   config=config)


def apply_play_changes(env_cfg, num_envs: int = 4, device: str | None = None) -> None:
    """Make a run's env config fit for viewing: few envs, no noise, no pushes, no randomisation, given device."""
    env_cfg.env.num_envs = int(num_envs)
    env_cfg.noise.add_noise = False
    dr = env_cfg.domain_rand
    for key in dir(dr):  # every randomize_* / push_* switch, so subclasses' added ones are covered too
        if key.startswith(("randomize_", "push_")) and isinstance(getattr(dr, key), bool):
            setattr(dr, key, False)
    if device is not None:
        env_cfg.sim.device = device


def play_device(device: str | None = None) -> str:
    """Return the device to play on: the one asked for, else CUDA when torch sees it, else the CPU."""
    return device or ("cuda:0" if torch.cuda.is_available() else "cpu")


def make_play_env(run: PlayRun, num_envs: int = 4, device: str | None = None, overrides: list[str] | None = None):
    """Return (env, env_cfg, train_cfg) rebuilt from the run's ``config.json`` with play-time changes."""
    from squid.envs import task_registry
    from squid.utils.config import apply_overrides

    spec = task_registry.get(run.task)
    env_cfg, train_cfg = task_registry.get_cfgs(run.task)
    update_class_from_dict(env_cfg, run.config["env_cfg"])
    if run.algorithm == "DAgger":  # the run's train config is the student's, not the task's PPO config
        from legged_gym_style_configs.squid.student_config import SquidStudentCfg

        train_cfg = SquidStudentCfg()
        if not hasattr(env_cfg, "depth"):
            raise ValueError(f"{run.run_dir} is a student run but task '{run.task}' has no depth camera")
        env_cfg.depth.enable = True  # the student sees depth (distill.py enables it the same way)
    update_class_from_dict(train_cfg, run.config["train_cfg"])
    apply_play_changes(env_cfg, num_envs, play_device(device))
    apply_overrides(env_cfg, [o[len("env."):] for o in overrides or [] if o.startswith("env.")], "env")
    return spec.env_class(env_cfg), env_cfg, train_cfg


class StudentPlayPolicy:
    """The DAgger depth student as a play policy: ``policy(obs) -> actions`` carrying its GRU state.

    ``reset(dones)`` zeroes the state of envs whose episode ended (call it after every ``env.step``), as the
    DAgger rollouts and the evaluation do. Inputs: ``obs_groups`` (the student's 1-D groups, concatenated) and
    ``depth_group`` (N, C, H, W) in the env's unit (TunnelRobot: augmented and normalised to [0, 1]).
    """

    def __init__(self, actor):
        self.actor = actor  # squid.eval.policies.StudentActor: the student and its hidden state
        self.student = actor.student
        self.obs_groups, self.depth_group = list(actor.groups), actor.depth_group

    @property
    def hidden(self) -> torch.Tensor:
        """Return the current GRU state (layers, N, hidden)."""
        return self.actor.hidden

    def __call__(self, obs) -> torch.Tensor:
        return self.actor(obs)

    def reset(self, dones: torch.Tensor) -> None:
        """Zero the GRU state of the envs marked in ``dones``."""
        self.actor.reset(dones)

    def inputs(self, obs) -> tuple[torch.Tensor, torch.Tensor]:
        """Return (proprio (N, D), depth (N, C, H, W)) as the exported student takes them."""
        return torch.cat([obs[g] for g in self.obs_groups], dim=-1), obs[self.depth_group]


def load_student_policy(env, run: PlayRun) -> StudentPlayPolicy:
    """Build the run's StudentPolicy from its config.json, load ``student_state_dict`` and wrap it for play."""
    from squid.eval.policies import PolicyRun, StudentKind

    try:
        saved = torch.load(run.checkpoint, map_location="cpu", weights_only=True)
    except Exception as exc:  # an empty or truncated file: say which one
        raise ValueError(f"{run.checkpoint}: cannot read the student checkpoint ({exc})") from None
    if not isinstance(saved, dict) or "student_state_dict" not in saved:
        raise ValueError(f"{run.checkpoint} is not a DAgger student checkpoint (no student_state_dict)")
    label = f"{os.path.basename(os.path.dirname(run.run_dir))}/{os.path.basename(run.run_dir)}"
    kind = StudentKind(PolicyRun(label=label, run_dir=run.run_dir, checkpoint=run.checkpoint, config=run.config,
                                 kind="student"))
    return StudentPlayPolicy(kind.build(env))


def load_play_policy(env, run: PlayRun, train_cfg):
    """Return (runner, policy) with the run's checkpoint loaded; the policy maps observations to actions.

    For a student run the runner is None and the policy a ``StudentPlayPolicy`` (call ``policy.reset(dones)``
    after each step).
    """
    if run.algorithm == "DAgger":
        return None, load_student_policy(env, run)
    if run.algorithm != "PPO":
        raise ValueError(f"{run.run_dir}: unknown algorithm '{run.algorithm}' in config.json")
    from rsl_rl.runners import OnPolicyRunner

    from squid.rl.runner import SquidOnPolicyRunner

    cfg = ppo_runner_dict(train_cfg)
    runner = SquidOnPolicyRunner(env, cfg, log_dir=None, device=str(env.device))
    # OnPolicyRunner.load, not ours: play starts fresh envs instead of restoring a training curriculum state;
    # models only, so committed release checkpoints (no optimizer state) play too
    OnPolicyRunner.load(runner, run.checkpoint, load_cfg={"actor": True, "critic": True}, map_location=str(env.device))
    return runner, runner.get_inference_policy(device=str(env.device))


def policy_input(policy, obs) -> torch.Tensor:
    """Return the flat observation tensor the exported policies take (the actor's groups, concatenated)."""
    return torch.cat([obs[g] for g in policy.obs_groups], dim=-1)


def export_policy(runner, run_dir: str, policy=None) -> dict[str, str]:
    """Export the policy as TorchScript and ONNX into ``<run>/exported/``; return their paths.

    Experts: ``policy.pt`` / ``policy.onnx`` (flat observation in, actions out). Students (``policy`` a
    ``StudentPlayPolicy``): ``squid.distill.export.export_student``'s ``student.pt`` / ``student.onnx`` /
    ``export.json``, (proprio, depth, h_in) -> (actions, h_out), checked there over a 50-step sequence.
    """
    out = os.path.join(run_dir, EXPORT_DIR)
    if isinstance(policy, StudentPlayPolicy):
        from squid.distill.export import export_student

        report = export_student(policy.student, out)
        return {"jit": report["torchscript"], "onnx": report["onnx"]}
    runner.export_policy_to_jit(out, filename="policy.pt")
    runner.export_policy_to_onnx(out, filename="policy.onnx")
    return {"jit": os.path.join(out, "policy.pt"), "onnx": os.path.join(out, "policy.onnx")}


def check_exported_policy(policy, paths: dict[str, str], obs, atol: float = EXPORT_ATOL) -> dict[str, float]:
    """Run the exported files on ``obs`` and return max |exported - PyTorch| per format; raise beyond ``atol``."""
    import numpy as np
    import onnx
    from onnx.reference import ReferenceEvaluator

    if isinstance(policy, StudentPlayPolicy):
        return check_exported_student(policy, paths, obs, atol)
    with torch.inference_mode():
        expected = policy(obs).detach().cpu().numpy()
        x = policy_input(policy, obs).detach().cpu()
    jit = torch.jit.load(paths["jit"], map_location="cpu")
    with torch.inference_mode():
        got_jit = jit(x).numpy()
    session = ReferenceEvaluator(onnx.load(paths["onnx"]))  # onnxruntime is not a dependency
    # one row at a time: the export traces a batch of 1, which may be a fixed dimension of the graph
    got_onnx = np.concatenate([session.run(None, {"obs": x[i:i + 1].numpy()})[0] for i in range(x.shape[0])])
    errors = {"jit": float(np.abs(got_jit - expected).max()), "onnx": float(np.abs(got_onnx - expected).max())}
    bad = {k: v for k, v in errors.items() if not v <= atol}
    if bad:
        raise RuntimeError(f"exported policy differs from the PyTorch policy by {bad} (atol {atol}): {paths}")
    return errors


def check_exported_student(policy: StudentPlayPolicy, paths: dict[str, str], obs, atol: float = EXPORT_ATOL,
                           num_steps: int = 3) -> dict[str, float]:
    """Step the exported student and the PyTorch one ``num_steps`` times on the env's observations, per env.

    Each env row runs as a batch of 1 (the export's fixed batch) with its own GRU state carried through the
    steps, so the state path is checked on real depth images too. Returns max |exported - PyTorch| over
    actions and states per format; raises beyond ``atol``.
    """
    import warnings

    import numpy as np

    from squid.distill.export import _onnx_runner

    model = policy.student.export_copy()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        jit = torch.jit.load(paths["jit"], map_location="cpu")
    onnx_step = _onnx_runner(paths["onnx"])
    proprio, depth = (t.detach().cpu().float() for t in policy.inputs(obs))
    errors = {"jit": 0.0, "onnx": 0.0}
    with torch.inference_mode():
        for i in range(proprio.shape[0]):
            p, d = proprio[i:i + 1], depth[i:i + 1]
            h_ref = h_jit = model.initial_hidden(1, "cpu")
            h_onnx = h_ref.numpy()
            for _ in range(int(num_steps)):
                a_ref, h_ref = model(p, d, h_ref)
                a_jit, h_jit = jit(p, d, h_jit)
                a_onnx, h_onnx = onnx_step(p.numpy(), d.numpy(), h_onnx)
                errors["jit"] = max(errors["jit"], float((a_jit - a_ref).abs().max()), float((h_jit - h_ref).abs().max()))
                errors["onnx"] = max(errors["onnx"], float(np.abs(a_onnx - a_ref.numpy()).max()),
                                     float(np.abs(h_onnx - h_ref.numpy()).max()))
    bad = {k: v for k, v in errors.items() if not v <= atol}
    if bad:
        raise RuntimeError(f"exported student differs from the PyTorch student by {bad} (atol {atol}): {paths}")
    return errors


def tap_reward_terms(env) -> dict[str, torch.Tensor]:
    """Return a dict that holds each reward term's value of the last step (scaled, per env), kept up to date.

    ``LeggedRobot`` only keeps per-episode sums, and resets zero them inside ``step``; wrapping this
    instance's ``compute_reward`` reads each term as the change of its sum, before any reset.
    """
    terms: dict[str, torch.Tensor] = {}
    original = env.compute_reward

    def compute_reward_and_keep_terms() -> None:
        before = {k: v.clone() for k, v in env.episode_sums.items()}
        original()
        terms.update({k: env.episode_sums[k] - before[k] for k in before})

    env.compute_reward = compute_reward_and_keep_terms
    return terms


def reward_terms_of(env) -> dict[str, torch.Tensor]:
    """Return the dict of this step's scaled reward terms: ``env.reward_terms`` if the env keeps one, else tapped."""
    terms = getattr(env, "reward_terms", None)
    return terms if isinstance(terms, dict) else tap_reward_terms(env)


def play(args) -> dict:
    """Play a run as the arguments say; return the paths written (``rrd``, ``jit``, ``onnx``) and errors."""
    from squid.viz.rerun_logger import RerunPlayLogger, open_recording

    run = find_play_run(args.task, args.load_run, args.checkpoint, getattr(args, "experiment_name", None))
    env, _, train_cfg = make_play_env(run, args.num_envs or 4, args.device, getattr(args, "overrides", None))
    runner, policy = load_play_policy(env, run, train_cfg)
    obs = env.get_observations()
    result = {"run": run.run_dir, "checkpoint": run.checkpoint, "task": run.task, "algorithm": run.algorithm,
              "rrd": None, "url": None}
    if not getattr(args, "no_export", False):
        result.update(export_policy(runner, run.run_dir, policy))
        result["export_error"] = check_exported_policy(policy, result, obs)
    save = args.save
    if save is None and not (args.spawn or args.serve):
        stem = os.path.splitext(os.path.basename(run.checkpoint))[0]
        save = os.path.join(run.run_dir, f"play_{stem}.rrd")
    rec, info = open_recording(f"squid_play_{run.task}", save=save, spawn=args.spawn, serve=args.serve)
    result.update(info)
    logger = RerunPlayLogger(env, rec)
    logger.log_static()
    terms = reward_terms_of(env)
    reset = getattr(policy, "reset", None)  # the student's GRU state is zeroed on done
    with torch.inference_mode():
        for _ in range(int(args.steps)):
            obs, rew, dones, extras = env.step(policy(obs))
            if reset is not None:
                reset(dones)
            logger.log_step(obs, rew, dones, extras, terms)
    if info["url"] is None:
        logger.close()  # writes the .rrd footer / hands the data to the spawned viewer
    else:
        logger.flush()  # the served recording lives in this process until it exits
    result["steps"] = logger.step
    return result
