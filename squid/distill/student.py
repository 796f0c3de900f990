"""The depth student of the paper: a CNN on the depth image and the proprioception, into a GRU, then an MLP head."""

from __future__ import annotations

import torch
import torch.nn as nn
from rsl_rl.modules import CNN, MLP, EmpiricalNormalization


class StudentPolicy(nn.Module):
    """Map (proprioception, depth, GRU state) to (joint targets, next GRU state), one step or a sequence.

    The GRU state is explicit (``(num_layers, B, rnn_hidden_dim)``), never stored in the module, so that the same
    module is used in rollouts, in truncated backpropagation through time, and in the exported deployment model.
    Depth is clipped to [depth_min_range, depth_max_range] and mapped to [0, 1] inside the model, so that the
    deployed model takes depth in the env's unit (metres, or already normalised: then the range is [0, 1]).
    """

    def __init__(
        self,
        proprio_dim: int,
        depth_shape: tuple[int, int, int],
        num_actions: int,
        cnn_channels: list[int] = (16, 32, 32),
        cnn_kernel_sizes: list[int] = (5, 3, 3),
        cnn_strides: list[int] = (2, 2, 2),
        depth_latent_dim: int = 64,
        rnn_hidden_dim: int = 256,
        rnn_num_layers: int = 1,
        mlp_hidden_dims: list[int] = (256, 128),
        activation: str = "elu",
        obs_normalization: bool = True,
        depth_min_range: float = 0.0,
        depth_max_range: float = 1.0,
    ) -> None:
        super().__init__()
        if not 0.0 <= depth_min_range < depth_max_range:
            raise ValueError(f"need 0 <= depth_min_range < depth_max_range, got {depth_min_range}, {depth_max_range}")
        channels, height, width = (int(v) for v in depth_shape)
        self.proprio_dim, self.depth_shape, self.num_actions = int(proprio_dim), (channels, height, width), num_actions
        self.rnn_hidden_dim, self.rnn_num_layers = int(rnn_hidden_dim), int(rnn_num_layers)
        self.depth_min_range, self.depth_max_range = float(depth_min_range), float(depth_max_range)
        self.obs_normalization = bool(obs_normalization)
        self.obs_normalizer = EmpiricalNormalization(self.proprio_dim) if obs_normalization else nn.Identity()
        cnn = CNN((height, width), channels, list(cnn_channels), list(cnn_kernel_sizes), list(cnn_strides),
                  activation=activation)
        self.depth_encoder = nn.Sequential(cnn, nn.Linear(cnn.output_dim, depth_latent_dim), nn.ELU())
        self.rnn = nn.GRU(self.proprio_dim + depth_latent_dim, self.rnn_hidden_dim, self.rnn_num_layers)
        self.head = MLP(self.rnn_hidden_dim, num_actions, list(mlp_hidden_dims), activation)

    def initial_hidden(self, batch_size: int, device: torch.device | str | None = None) -> torch.Tensor:
        """Return the zero GRU state for ``batch_size`` envs."""
        device = device if device is not None else self.head[0].weight.device
        return torch.zeros(self.rnn_num_layers, batch_size, self.rnn_hidden_dim, device=device)

    def encode(self, proprio: torch.Tensor, depth: torch.Tensor) -> torch.Tensor:
        """Return the GRU input for a flat batch: normalised proprioception next to the depth latent."""
        depth = depth.float()  # the buffer keeps depth in float16
        depth = (depth.clamp(self.depth_min_range, self.depth_max_range) - self.depth_min_range) / (
            self.depth_max_range - self.depth_min_range
        )
        return torch.cat([self.obs_normalizer(proprio), self.depth_encoder(depth)], dim=-1)

    def forward(self, proprio: torch.Tensor, depth: torch.Tensor, hidden: torch.Tensor):
        """Return (actions (B, A), next hidden) for one step of proprio (B, D) and depth (B, C, H, W)."""
        out, hidden = self.rnn(self.encode(proprio, depth).unsqueeze(0), hidden)
        return self.head(out[0]), hidden

    def forward_sequence(self, proprio: torch.Tensor, depth: torch.Tensor, hidden: torch.Tensor, dones: torch.Tensor):
        """Return (actions (T, B, A), last hidden) over a sequence, zeroing the state after each done step.

        ``dones[t]`` marks that the env reset after step t (as recorded in rollouts), so the state is zeroed
        before step t + 1. The CNN runs once over all T * B images; only the GRU steps in time.
        """
        steps, batch = proprio.shape[:2]
        latent = self.encode(proprio.flatten(0, 1), depth.flatten(0, 1)).view(steps, batch, -1)
        keep = (~dones.bool()).to(latent.dtype).view(steps, 1, batch, 1)
        outs = []
        for t in range(steps):
            out, hidden = self.rnn(latent[t : t + 1], hidden)
            outs.append(out[0])
            hidden = hidden * keep[t]
        return self.head(torch.stack(outs)), hidden

    def update_normalization(self, proprio: torch.Tensor) -> None:
        """Update the proprioception normaliser from a batch (B, D) (only in training mode)."""
        if self.obs_normalization:
            self.obs_normalizer.update(proprio)

    def export_copy(self) -> "StudentPolicy":
        """Return a CPU, eval-mode copy for TorchScript/ONNX export."""
        import copy

        return copy.deepcopy(self).cpu().eval()


def make_student(cfg, proprio_dim: int, depth_shape: tuple[int, int, int], num_actions: int) -> StudentPolicy:
    """Build the student from the ``student`` section of ``SquidStudentCfg``."""
    from squid.utils.config import class_to_dict

    return StudentPolicy(proprio_dim, depth_shape, num_actions, **class_to_dict(cfg))
