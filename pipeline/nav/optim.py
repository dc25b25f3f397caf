"""The optimisers and learning-rate schedule the navigation trainers share.

- :class:`ZhuRMSProp`: the original code's RMSProp (TF's RMSPropApplier), or torch-style RMSProp
  by its flags (:class:`RMSPropConfig`); ``make_optimizer`` gives it or torch's Adam by name.
- :func:`optimizer_step`: one step at a given learning rate, for either kind.
- :func:`clip_gradients`: one global norm, or each tensor on its own (tf.clip_by_norm).
- :func:`linear_lr`: the linear anneal to 0 over a phase's budget.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Iterable, Literal, get_args

import torch
from torch import nn

# The valid values of each option: declared once, as the types of the config fields (which
# pipeline.common.params checks when it builds a config) and as tuples for the error messages.
GradClip = Literal["global", "per_variable"]
OptimizerName = Literal["rmsprop", "adam"]
GRAD_CLIPS: tuple[str, ...] = get_args(GradClip)
OPTIMIZERS: tuple[str, ...] = get_args(OptimizerName)


@dataclass(frozen=True)
class RMSPropConfig:
    RANGES: ClassVar[dict[str, str]] = {
        "decay": "[0,1)", "momentum": "[0,1)", "epsilon": ">0", "init_square_avg": ">=0"
    }
    """the range of each number (:func:`pipeline.common.params.check_range`)"""
    decay: float = 0.99
    """running-average decay of the squared gradient (original 0.99)"""
    momentum: float = 0.0
    """momentum (original 0)"""
    epsilon: float = 0.1
    """added to the running average (original 0.1)"""
    eps_inside_sqrt: bool = True
    """original: g / sqrt(ms + eps); False gives torch's g / (sqrt(ms) + eps)"""
    init_square_avg: float = 1.0
    """initial running average (original 1.0; torch uses 0)"""


class ZhuRMSProp(torch.optim.Optimizer):
    """The original code's RMSProp (TF RMSPropApplier): running average initialised to
    ``init_square_avg``, epsilon inside the square root. ``lr`` is passed per step."""

    def __init__(self, params: Iterable[nn.Parameter], cfg: RMSPropConfig) -> None:
        super().__init__(params, dict(lr=0.0))
        self.cfg = cfg

    @torch.no_grad()
    def step(self, lr: float) -> None:  # type: ignore[override]
        c = self.cfg
        for group in self.param_groups:
            for p in group["params"]:
                if p.grad is None:
                    continue
                st = self.state[p]
                if not st:
                    st["square_avg"] = torch.full_like(p, c.init_square_avg)
                    if c.momentum:
                        st["momentum"] = torch.zeros_like(p)
                ms = st["square_avg"]
                ms.mul_(c.decay).addcmul_(p.grad, p.grad, value=1 - c.decay)
                denom = (ms + c.epsilon).sqrt_() if c.eps_inside_sqrt else ms.sqrt().add_(c.epsilon)
                if c.momentum:
                    mom = st["momentum"]
                    mom.mul_(c.momentum).addcdiv_(p.grad, denom, value=lr)
                    p.sub_(mom)
                else:
                    p.addcdiv_(p.grad, denom, value=-lr)



def clip_gradients(params: Iterable[nn.Parameter], max_norm: float, mode: str) -> float:
    """Clip gradients to ``max_norm`` in place; return the global norm before clipping.
    ``per_variable`` scales each tensor whose own norm exceeds ``max_norm`` (tf.clip_by_norm)."""
    params = [p for p in params if p.grad is not None]
    if mode == "global":
        return float(nn.utils.clip_grad_norm_(params, max_norm))
    if mode != "per_variable":
        raise ValueError(f"train.drl.grad_clip: {mode!r}; valid: {', '.join(GRAD_CLIPS)}")
    norms = torch.stack([p.grad.detach().norm() for p in params])
    for p, n in zip(params, norms):
        if n > max_norm:
            p.grad.mul_(max_norm / n)
    return float(norms.pow(2).sum().sqrt())


def make_optimizer(params: Iterable[nn.Parameter], name: str, rmsprop: RMSPropConfig, adam_eps: float,
                   where: str) -> torch.optim.Optimizer:
    if name == "rmsprop":
        return ZhuRMSProp(params, rmsprop)
    if name == "adam":
        return torch.optim.Adam(params, lr=0.0, eps=adam_eps)
    raise ValueError(f"{where}.optimizer: {name!r}; valid: {', '.join(OPTIMIZERS)}")


def optimizer_step(opt: torch.optim.Optimizer, lr: float) -> None:
    """One step at learning rate ``lr`` for either optimizer kind."""
    if isinstance(opt, ZhuRMSProp):
        opt.step(lr)
    else:
        for group in opt.param_groups:
            group["lr"] = lr
        opt.step()


def linear_lr(lr0: float, done: float, total: float) -> float:
    """lr annealed linearly from ``lr0`` at ``done = 0`` to 0 at ``done >= total``."""
    return lr0 * max(0.0, 1.0 - done / total) if total > 0 else lr0
