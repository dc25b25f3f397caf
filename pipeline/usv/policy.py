"""Networks of the study (its Fig. 3): an image trunk joined late with the vector input.

Trunk: the ``N x N`` radar image goes through one convolution (10 kernels, 7x7, stride 4, ReLU)
and is flattened; the vector part (goal, and for the discriminator the action) is concatenated;
then two fully connected layers of 400 and 300 units (tanh). With positional observations the
convolution is dropped and the vector goes straight into the 400/300 layers.

Heads:
* Gaussian actor: mean ``mu(x)`` (linear) and a state-independent log-std parameter. An action
  sample ``z ~ N(mu, std)`` is mapped to the heading adjustment ``30 * clip(z, -1, 1)`` degrees.
* Categorical actor: 40 logits; bin ``k`` means the centre ``-29.25 + 1.5 k`` degrees.
* Critic: its own trunk, linear value head.
* Discriminator: a trunk whose vector input is ``[obs vector, u / 30, goal_absorbing,
  fail_absorbing]`` and a single logit (see :mod:`pipeline.usv.algorithms.gail`).
"""

from __future__ import annotations

import torch
from torch import nn

from pipeline.usv.env import MAX_ADJUST_DEG, MIN_RADAR_SIZE, N_BINS, SetupError, bin_to_degrees

CONV_KERNELS, CONV_SIZE, CONV_STRIDE = 10, 7, 4
HIDDEN = (400, 300)


class PatchConv2d(nn.Conv2d):
    """``nn.Conv2d`` (no padding, dilation 1, one group) computed as patches @ kernel.

    Same parameters and outputs as the oneDNN convolution. It exists for the backward pass: on
    this CPU oneDNN takes ~7 ms for the weight gradient of the 10x7x7/4 convolution on 256 radar
    images, against ~2 ms for taking the patches (a strided view, one copy) and one matmul. The
    critic fit and the policy gradient each back-propagate through the convolution.
    """

    def __init__(self, in_channels: int, out_channels: int, kernel_size: int, stride: int):
        super().__init__(in_channels, out_channels, kernel_size, stride)

    def patches(self, x: torch.Tensor) -> torch.Tensor:
        """(B, C, H, W) -> (B, L, C*k*k): one row per output position, in the kernel's layout."""
        (k, _), (s, _) = self.kernel_size, self.stride
        cols = x.unfold(2, k, s).unfold(3, k, s)  # (B, C, oh, ow, k, k), a view
        b, c, oh, ow = cols.shape[:4]
        return cols.permute(0, 2, 3, 1, 4, 5).reshape(b, oh * ow, c * k * k)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        (k, _), (s, _) = self.kernel_size, self.stride
        b, oh, ow = x.shape[0], (x.shape[2] - k) // s + 1, (x.shape[3] - k) // s + 1
        p = self.patches(x)
        out = torch.addmm(self.bias, p.reshape(b * oh * ow, -1), self.weight.reshape(self.out_channels, -1).T)
        return out.view(b, oh * ow, self.out_channels).transpose(1, 2).reshape(b, self.out_channels, oh, ow)


def conv_output_side(size: int) -> int:
    """Side of the feature map of the 7x7 stride-4 convolution on a ``size`` image (no padding)."""
    return (size - CONV_SIZE) // CONV_STRIDE + 1


class Trunk(nn.Module):
    """Features of ``obs`` (B, D) with ``extra`` (B, k) vector inputs joined late."""

    def __init__(self, obs_dim: int, radar_size: int | None, extra_dim: int = 0, hidden=HIDDEN):
        super().__init__()
        self.radar_size = radar_size
        if radar_size is not None:
            if radar_size < MIN_RADAR_SIZE or conv_output_side(radar_size) < 1:
                raise SetupError(
                    f"radar_size={radar_size}: the 7x7 stride-4 convolution needs an image of at "
                    f"least {MIN_RADAR_SIZE}x{MIN_RADAR_SIZE} (its output would be empty)"
                )
            self.n_pix = radar_size * radar_size
            if obs_dim < self.n_pix:
                raise SetupError(f"observation has {obs_dim} features, fewer than the {radar_size}x{radar_size} image")
            self.conv = nn.Sequential(PatchConv2d(1, CONV_KERNELS, CONV_SIZE, CONV_STRIDE), nn.ReLU())
            flat = CONV_KERNELS * conv_output_side(radar_size) ** 2
            in_dim = flat + obs_dim - self.n_pix + extra_dim
        else:
            self.n_pix = 0
            in_dim = obs_dim + extra_dim
        self.fc = nn.Sequential(nn.Linear(in_dim, hidden[0]), nn.Tanh(),
                                nn.Linear(hidden[0], hidden[1]), nn.Tanh())
        self.out_dim = hidden[1]

    def forward(self, obs: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        if self.radar_size is not None:
            img = obs[:, : self.n_pix].reshape(-1, 1, self.radar_size, self.radar_size)
            parts = [self.conv(img).flatten(1), obs[:, self.n_pix:]]
        else:
            parts = [obs]
        if extra is not None:
            parts.append(extra)
        return self.fc(torch.cat(parts, dim=1))


class Actor(nn.Module):
    """Policy pi(a | x). ``action_type``: 'gaussian' (a = z, one float) or 'categorical' (bin index)."""

    def __init__(self, obs_dim: int, radar_size: int | None, action_type: str, log_std_init: float = -0.5):
        super().__init__()
        if action_type not in ("gaussian", "categorical"):
            raise SetupError(f"unknown action_type '{action_type}'; valid: categorical, gaussian")
        self.action_type = action_type
        self.trunk = Trunk(obs_dim, radar_size)
        if action_type == "gaussian":
            self.head = nn.Linear(self.trunk.out_dim, 1)
            self.log_std = nn.Parameter(torch.full((1,), float(log_std_init)))
        else:
            self.head = nn.Linear(self.trunk.out_dim, N_BINS)
        with torch.no_grad():  # small initial outputs: a near-uniform / near-zero-mean start
            self.head.weight.mul_(0.01)
            self.head.bias.zero_()

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        """Distribution parameters: (B, 2) ``[mean, log_std]`` or (B, 40) logits."""
        out = self.head(self.trunk(obs))
        if self.action_type == "gaussian":
            return torch.cat([out, self.log_std.expand(out.shape[0], 1)], dim=1)
        return out

    def dist_from(self, out: torch.Tensor) -> torch.distributions.Distribution:
        if self.action_type == "gaussian":
            return torch.distributions.Normal(out[:, 0], out[:, 1].exp())
        return torch.distributions.Categorical(logits=out)

    def dist(self, obs: torch.Tensor) -> torch.distributions.Distribution:
        return self.dist_from(self(obs))

    def fisher_metric(self, out: torch.Tensor, u: torch.Tensor) -> torch.Tensor:
        """``M u``: the Hessian of KL(p_out || p_out') in the distribution parameters at out'=out.

        Gaussian ``[mean, log_std]``: diag(1 / std^2, 2). Categorical logits: diag(p) - p p^T.
        """
        if self.action_type == "gaussian":
            return torch.stack([u[:, 0] * torch.exp(-2 * out[:, 1]), 2.0 * u[:, 1]], dim=1)
        p = torch.softmax(out, dim=1)
        return p * u - p * (p * u).sum(1, keepdim=True)

    def mode(self, obs: torch.Tensor) -> torch.Tensor:
        """The deterministic action used at validation: the mean, or the most likely bin."""
        out = self.head(self.trunk(obs))
        return out.squeeze(-1) if self.action_type == "gaussian" else out.argmax(-1)

    def to_degrees(self, action: torch.Tensor):
        """Heading adjustment in degrees (numpy) of raw actions ``z`` or bin indices."""
        a = action.detach().cpu().numpy()
        if self.action_type == "gaussian":
            return MAX_ADJUST_DEG * a.clip(-1.0, 1.0)
        return bin_to_degrees(a)


class Critic(nn.Module):
    """State value V(x) with its own trunk."""

    def __init__(self, obs_dim: int, radar_size: int | None):
        super().__init__()
        self.trunk = Trunk(obs_dim, radar_size)
        self.head = nn.Linear(self.trunk.out_dim, 1)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return self.head(self.trunk(obs)).squeeze(-1)


class Discriminator(nn.Module):
    """D(x, u) as a logit; ``u`` in degrees, ``absorbing`` (B, 2) one-hot [goal, fail] or zeros."""

    def __init__(self, obs_dim: int, radar_size: int | None):
        super().__init__()
        self.trunk = Trunk(obs_dim, radar_size, extra_dim=3)
        self.head = nn.Linear(self.trunk.out_dim, 1)

    def forward(self, obs: torch.Tensor, action_deg: torch.Tensor, absorbing: torch.Tensor) -> torch.Tensor:
        extra = torch.cat([action_deg.reshape(-1, 1) / MAX_ADJUST_DEG, absorbing], dim=1)
        return self.head(self.trunk(obs, extra)).squeeze(-1)


def build_actor(meta: dict) -> Actor:
    """The actor network a ``policy.pt``'s ``meta`` describes (weights not loaded)."""
    return Actor(meta["obs_dim"], meta["radar_size"], meta["action_type"])


def save_policy(path, actor: Actor, meta: dict) -> None:
    """``policy.pt`` at ``path``: the actor's weights and the ``meta`` that rebuilds it."""
    torch.save({"state_dict": actor.state_dict(), "meta": meta}, path)


def load_actor(model_dir) -> tuple[Actor, dict]:
    """The trained actor in ``model_dir/policy.pt`` and its ``meta``; a file that is not one (or
    whose pickle would run code: it is read weights-only) is refused in one line naming it."""
    from pathlib import Path

    from pipeline.common.io import load_torch, reading_torch_file

    path = Path(model_dir) / "policy.pt"
    with reading_torch_file(path, "policy saved by the usv_train stage", "rerun its usv_train stage or pull it again"):
        blob = load_torch(path)
        actor = build_actor(blob["meta"])
        actor.load_state_dict(blob["state_dict"])
    return actor, blob["meta"]
