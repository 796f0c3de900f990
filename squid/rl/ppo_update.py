"""PPO's update without host reads per mini-batch, and on CUDA one captured graph per mini-batch step.

rsl-rl 5.5.1's ``PPO.update`` reads the GPU four times per mini-batch: the adaptive learning rate compares the
KL on the host, and three ``.item()`` add up the logged losses. Each read makes the host wait until the GPU is
done before it launches the next mini-batch, so its 20 mini-batches (5 epochs x 4) run one launch after the
other; on the H100 the update took 0.31 s of a 0.55 s iteration at 4096 envs (docs/PERFORMANCE.md), for a few
milliseconds of matrix work. ``PPOUpdate`` makes the same update with the learning rate and the loss sums kept
on the device (one host read per update), and on CUDA it copies each mini-batch into static buffers and replays
one CUDA graph of forward, backward, gradient clipping and Adam (``capturable=True``, a tensor learning rate).

Same calls in the same order as rsl-rl (the same ``randperm`` of the mini-batch indices; the actor's distribution
set as its forward sets it, without the unused action draw), so on the CPU it gives rsl-rl's update to float
rounding (``tests/rl/test_ppo_update.py``). On CUDA the first capture is checked against an eager step from the
same state; a mismatch falls back to the eager (still read-free) path and says so, a failed capture stops the run.
Off by default (``train.runner.update_graph``): on the H200 of 2026-12-24 the read-free eager update was no faster
than rsl-rl's with one process on the card, and the graph has not run on a card since its capture was fixed.
"""

from __future__ import annotations

import torch
from rsl_rl.algorithms import PPO
from rsl_rl.models import MLPModel
from tensordict import TensorDict

LOSS_KEYS = ("value", "surrogate", "entropy")


def unsupported(alg) -> str | None:
    """Return why ``PPOUpdate`` cannot stand in for ``alg.update`` (None when it can)."""
    checks = (
        (type(alg) is not PPO, f"the algorithm is {type(alg).__name__}, not rsl-rl's PPO"),
        (alg.actor.is_recurrent or alg.critic.is_recurrent, "a recurrent actor or critic"),
        (type(alg.actor).forward is not MLPModel.forward or alg.actor.distribution is None,
         f"an actor ({type(alg.actor).__name__}) whose forward is not rsl-rl's stochastic MLPModel's"),
        (alg.rnd is not None, "RND"), (alg.symmetry is not None, "symmetry augmentation"),
        (alg.is_multi_gpu, "multi-GPU training (the KL and gradients are all-reduced per mini-batch)"),
        (alg.use_mixed_precision, "mixed precision"),
        (not isinstance(alg.optimizer, torch.optim.Adam) or len(alg.optimizer.param_groups) != 1,
         "an optimizer other than one Adam parameter group"),
    )
    return next((why for bad, why in checks if bad), None)


class PPOUpdate:
    """Stands in for ``PPO.update`` of one algorithm instance; allocates its buffers and graph once.

    Args:
        alg: rsl-rl's PPO (see ``unsupported`` for what it must not use).
        use_graph: capture the mini-batch step as a CUDA graph (only on CUDA; the CPU runs it eagerly).
    """

    def __init__(self, alg: PPO, use_graph: bool = True) -> None:
        why = unsupported(alg)
        if why:
            raise ValueError(f"PPOUpdate cannot replace this PPO update: {why}")
        self.alg = alg
        self.device = torch.device(alg.device)
        self.cuda = self.device.type == "cuda"
        self.use_graph = bool(use_graph) and self.cuda
        # the CPU keeps rsl-rl's float64 learning rate; CUDA's capturable Adam takes a float32 tensor
        self._lr = torch.tensor(float(alg.learning_rate), dtype=torch.float32 if self.cuda else torch.float64,
                                device=self.device)
        self._sums = torch.zeros(len(LOSS_KEYS), device=self.device)
        self._batch = None  # static mini-batch buffers (a dict of tensors; observations a TensorDict)
        self._graph = None
        self._captured = {}  # (kind, owner id, key) -> the tensor the graph reads

    # ------------------------------------------------------------------------------------------ the update
    def update(self) -> dict[str, float]:
        """Run PPO's epochs over the stored rollout; return the mean losses (``PPO.update``'s dict)."""
        alg, storage = self.alg, self.alg.storage
        self._bind_learning_rate()
        mini = storage.num_envs * storage.num_transitions_per_env // alg.num_mini_batches
        indices = torch.randperm(alg.num_mini_batches * mini, requires_grad=False, device=self.device)
        flat = self._flat_rollout(storage)
        if self._batch is None:
            self._allocate_batch(flat, mini)
        if self._graph is not None:
            self._readopt()  # nothing the step reads is rebound between mini-batches: once per update does
        self._sums.zero_()
        for _ in range(alg.num_learning_epochs):
            for i in range(alg.num_mini_batches):
                self._fill(flat, indices[i * mini:(i + 1) * mini])
                if self.use_graph:
                    self._replay()
                else:
                    self._step(zero_grad=True)
        n = alg.num_learning_epochs * alg.num_mini_batches
        means = (self._sums / n).tolist()  # the update's one host read (with the learning rate's below)
        alg.learning_rate = float(self._lr)
        obs = storage.observations.flatten(0, 1)
        alg.actor.update_normalization(obs)
        alg.critic.update_normalization(obs)
        storage.clear()
        return dict(zip(LOSS_KEYS, means))

    @staticmethod
    def _flat_rollout(storage) -> dict:
        """Return the rollout flattened over (step, env), as rsl-rl's ``mini_batch_generator`` does."""
        return {"observations": storage.observations.flatten(0, 1), "actions": storage.actions.flatten(0, 1),
                "values": storage.values.flatten(0, 1), "returns": storage.returns.flatten(0, 1),
                "old_actions_log_prob": storage.actions_log_prob.flatten(0, 1),
                "advantages": storage.advantages.flatten(0, 1),
                "old_distribution_params": tuple(p.flatten(0, 1) for p in storage.distribution_params)}

    def _allocate_batch(self, flat: dict, mini: int) -> None:
        """Allocate the static mini-batch buffers (shaped as ``mini`` rows of the flat rollout)."""
        self._batch = {k: (v[:mini].clone() if not isinstance(v, tuple) else tuple(p[:mini].clone() for p in v))
                       for k, v in flat.items()}

    def _fill(self, flat: dict, idx: torch.Tensor) -> None:
        """Gather one mini-batch into the static buffers (in place: the graph reads their addresses)."""
        for key, src in flat.items():
            dst = self._batch[key]
            if isinstance(src, tuple):
                for s, d in zip(src, dst):
                    torch.index_select(s, 0, idx, out=d)
            elif isinstance(src, TensorDict):
                for group in src.keys():
                    torch.index_select(src[group], 0, idx, out=dst[group])
            else:
                torch.index_select(src, 0, idx, out=dst)

    def _step(self, zero_grad: bool) -> None:
        """One mini-batch of ``PPO.update`` on the static buffers: losses, adaptive learning rate, Adam step.

        No host reads: the KL test and the learning rate stay on the device (on the CPU the float goes back into
        Adam's parameter group, which costs nothing there), and the losses are added into ``_sums``.
        """
        alg, b = self.alg, self._batch
        advantages = b["advantages"]
        if alg.normalize_advantage_per_mini_batch:
            with torch.no_grad():
                advantages = (advantages - advantages.mean()) / (advantages.std() + 1e-8)
        # rsl-rl's update runs the actor's forward with stochastic_output=True, which also draws an action that the
        # update never uses; the draw (torch.normal with a tensor std) checks std >= 0 on the host, which no CUDA
        # graph can hold (2026-12-24, H200: "operation not permitted when stream is capturing"). So the step sets
        # the distribution as that forward does and draws nothing (the losses are the same)
        actor = alg.actor
        actor.distribution.update(actor.mlp(actor.get_latent(b["observations"])))
        actions_log_prob = alg.actor.get_output_log_prob(b["actions"])
        values = alg.critic(b["observations"], masks=None, hidden_state=None)
        distribution_params = alg.actor.output_distribution_params
        entropy = alg.actor.output_entropy
        if alg.desired_kl is not None and alg.schedule == "adaptive":
            with torch.no_grad():
                kl_mean = torch.mean(alg.actor.get_kl_divergence(b["old_distribution_params"], distribution_params))
                self._adapt_learning_rate(kl_mean)
        ratio = torch.exp(actions_log_prob - torch.squeeze(b["old_actions_log_prob"]))
        surrogate = -torch.squeeze(advantages) * ratio
        surrogate_clipped = -torch.squeeze(advantages) * torch.clamp(ratio, 1.0 - alg.clip_param, 1.0 + alg.clip_param)
        surrogate_loss = torch.max(surrogate, surrogate_clipped).mean()
        if alg.use_clipped_value_loss:
            value_clipped = b["values"] + (values - b["values"]).clamp(-alg.clip_param, alg.clip_param)
            value_loss = torch.max((values - b["returns"]).pow(2), (value_clipped - b["returns"]).pow(2)).mean()
        else:
            value_loss = (b["returns"] - values).pow(2).mean()
        entropy_mean = entropy.mean()
        loss = surrogate_loss + alg.value_loss_coef * value_loss - alg.entropy_coef * entropy_mean
        if zero_grad:
            alg.optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(alg.actor.parameters(), alg.max_grad_norm)
        torch.nn.utils.clip_grad_norm_(alg.critic.parameters(), alg.max_grad_norm)
        alg.optimizer.step()
        with torch.no_grad():
            self._sums += torch.stack([value_loss, surrogate_loss, entropy_mean]).detach().to(self._sums.dtype)

    def _adapt_learning_rate(self, kl_mean: torch.Tensor) -> None:
        """rsl-rl's adaptive schedule (/1.5 above 2 x desired KL, x1.5 below half of it) on the device."""
        lr, d = self._lr, self.alg.desired_kl
        down, up = torch.clamp(lr / 1.5, min=1e-5), torch.clamp(lr * 1.5, max=1e-2)
        lr.copy_(torch.where(kl_mean > d * 2.0, down, torch.where((kl_mean < d / 2.0) & (kl_mean > 0.0), up, lr)))
        if not self.cuda:
            self.alg.optimizer.param_groups[0]["lr"] = float(lr)

    # ------------------------------------------------------------------------------------------ optimizer state
    def _bind_learning_rate(self) -> None:
        """Start from ``alg.learning_rate`` (what a load sets); on CUDA Adam reads ``_lr`` itself (capturable)."""
        group = self.alg.optimizer.param_groups[0]
        self._lr.fill_(float(self.alg.learning_rate))
        if not self.cuda:
            group["lr"] = float(self.alg.learning_rate)
            return
        group["lr"], group["capturable"] = self._lr, True
        for p in group["params"]:  # capturable Adam keeps its step counts on the device
            state = self.alg.optimizer.state.get(p)
            if state and state["step"].device != p.device:
                state["step"] = state["step"].to(device=p.device, dtype=torch.float32)

    @staticmethod
    def portable(optimizer_state: dict) -> dict:
        """Return an optimizer state dict as a plain Adam writes it (float learning rate, step counts on the host,
        ``capturable`` off), so checkpoints load anywhere as before."""
        groups = [{**g, "lr": float(g["lr"]), "capturable": False} for g in optimizer_state["param_groups"]]
        state = {k: {**s, "step": s["step"].detach().to("cpu", torch.float32)} if "step" in s else s
                 for k, s in optimizer_state["state"].items()}
        return {**optimizer_state, "param_groups": groups, "state": state}

    # ------------------------------------------------------------------------------------------ CUDA graph
    def _tensors_read(self) -> dict:
        """The tensors a replay reads by address that code outside the graph may rebind: the models' buffers and
        Adam's state, as {key: (owner dict, name, tensor)} (parameters and the learning rate are updated in place)."""
        out = {}
        for m in (self.alg.actor, self.alg.critic):
            for mod in m.modules():
                for name, t in mod._buffers.items():
                    if t is not None:
                        out[("buffer", id(mod), name)] = (mod._buffers, name, t)
        for p, state in self.alg.optimizer.state.items():
            for k, t in state.items():
                if torch.is_tensor(t):
                    out[("state", id(p), k)] = (state, k, t)
        return out

    def _readopt(self) -> None:
        """Copy into the captured tensors whatever was rebound since the capture, and rebind them back.

        rsl-rl's normaliser assigns a new ``_std`` tensor on every update, and a load replaces Adam's state:
        the graph would read the old memory without this.
        """
        for key, (owner, name, tensor) in self._tensors_read().items():
            captured = self._captured.get(key)
            if captured is None:
                raise RuntimeError(f"PPOUpdate: {key[0]} '{key[2]}' appeared after the graph capture")
            if tensor is not captured:
                captured.copy_(tensor)
                owner[name] = captured

    def _replay(self) -> None:
        """Replay the captured step (capturing it, and checking it once, on first use)."""
        if self._graph is None:
            try:
                self._capture()
            except RuntimeError as err:
                # no fallback: after a failed capture torch's CUDA generator stays in its capture state, and the
                # next random draw of the process fails ("Offset increment outside graph capture encountered
                # unexpectedly", 2026-12-24, H200), so stop here, before this iteration's update
                raise RuntimeError(
                    f"PPO update graph: the capture of the mini-batch step failed ({str(err).splitlines()[0]}); "
                    "the process's CUDA random state cannot be trusted after it: train with "
                    "train.runner.update_graph=False (rsl-rl's update)") from err
            if not self._check():
                return self._step(zero_grad=True)
        self._graph.replay()

    def _snapshot(self) -> dict:
        """Clone every tensor the step writes (parameters, buffers, Adam's state, learning rate, loss sums)."""
        params = [p for m in (self.alg.actor, self.alg.critic) for p in m.parameters()]
        return {"params": [(p, p.detach().clone()) for p in params],
                "read": {k: (o, n, t, t.clone()) for k, (o, n, t) in self._tensors_read().items()},
                "lr": self._lr.clone(), "sums": self._sums.clone()}

    def _restore(self, snap: dict) -> None:
        """Write a snapshot back in place; Adam state created after it (a fresh optimizer's first step) is zeroed,
        which is what a fresh Adam starts from."""
        with torch.no_grad():
            for p, v in snap["params"]:
                p.copy_(v)
            for key, (_, _, tensor) in self._tensors_read().items():
                if key in snap["read"]:
                    tensor.copy_(snap["read"][key][3])
                else:
                    tensor.zero_()
            self._lr.copy_(snap["lr"])
            self._sums.copy_(snap["sums"])

    def _capture(self) -> None:
        """Capture one mini-batch step on the filled static buffers; the weights end as they were before."""
        snap = self._snapshot()
        try:
            stream = torch.cuda.Stream(device=self.device)
            stream.wait_stream(torch.cuda.current_stream(self.device))
            with torch.cuda.stream(stream):  # warm-up on a side stream, as CUDA graph capture asks
                for _ in range(3):
                    self._step(zero_grad=True)
            torch.cuda.current_stream(self.device).wait_stream(stream)
            self.alg.optimizer.zero_grad(set_to_none=True)  # the backward in the graph allocates the gradients
            graph = torch.cuda.CUDAGraph()
            with torch.cuda.graph(graph):
                self._step(zero_grad=False)
        finally:  # captured or not, the weights, Adam and the learning rate are as before the warm-up
            self._restore(snap)
        self._graph = graph
        self._captured = {k: t for k, (_, _, t) in self._tensors_read().items()}

    def _check(self) -> bool:
        """Compare one replay with one eager step from the same state; fall back to eager steps on a mismatch."""
        snap = self._snapshot()
        self._graph.replay()
        replayed = [p.detach().clone() for p, _ in snap["params"]] + [self._lr.clone(), self._sums.clone()]
        self._restore(snap)
        self.alg.optimizer.zero_grad(set_to_none=False)  # in place: the gradients stay the graph's tensors
        self._step(zero_grad=False)
        eager = [p.detach().clone() for p, _ in snap["params"]] + [self._lr.clone(), self._sums.clone()]
        self._restore(snap)
        worst = max(float((a - b).abs().max() / (b.abs().max() + 1e-6)) for a, b in zip(replayed, eager))
        if worst > 1e-4:
            print(f"[train] PPO update graph: a replay differs from the eager step by {worst:.2e} (relative); "
                  "updating eagerly from now on")
            self.use_graph, self._graph = False, None
            return False
        print(f"[train] PPO update graph: one replay matches the eager step (max relative difference {worst:.1e}); "
              "replaying from now on")
        return True
