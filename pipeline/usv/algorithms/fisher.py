"""The natural-gradient direction of a TRPO step: conjugate gradient on Fisher-vector products.

``F`` is the Hessian of the mean KL(pi_old || pi) at pi = pi_old. There it equals the
Gauss-Newton matrix ``J^T M J / B``: ``J`` the Jacobian of the distribution parameters (mean and
log-std, or logits) in the weights, ``M`` the Fisher metric of the distribution
(:meth:`pipeline.usv.policy.Actor.fisher_metric`). CG solves ``(F + damping I) s = g``.

Two exact ways to apply ``F``, chosen by ``TRPOConfig.fisher_form``:

``generic`` (:func:`fisher_vector_product`), any policy: ``J v`` by one forward-mode pass and
``J^T u`` by one reverse pass, about five forward passes of the subsample per product.

``auto`` uses :func:`low_rank_direction` where it applies: a Gaussian policy with a
state-independent log-std whose trainable layers are ``nn.Linear`` and
:class:`~pipeline.usv.policy.PatchConv2d`. There ``F = U^T diag(d) U`` has rank ``B + 1``; the
rows of ``U`` are the B per-sample gradients of the mean (weight ``1 / (B sigma^2)``) and the
unit vector of the log-std (weight 2). CG started at zero on ``b = g`` only ever forms vectors
``c g + U^T w``, so the very same CG recursion is run on the coordinates ``(c, w)``, with inner
products taken through the Gram matrix of ``[g; U]``. ``U U^T`` is assembled layer by layer
without forming ``U``: a Linear layer's per-sample weight gradient is ``e_i a_i^T`` (``a_i`` its
input, ``e_i`` the gradient of the mean in its output), so ``<e_i a_i^T, e_j a_j^T> =
(e_i . e_j)(a_i . a_j)``; the convolution's per-sample gradients are formed explicitly (B x 500).
Cost: one forward and backward of the subsample and a handful of B x B products, instead of
``cg_iters + 1`` Fisher-vector products. In exact arithmetic the iterates are those of plain CG;
the coordinates are float64 and the tests compare the two directions.
"""

from __future__ import annotations

from typing import Callable, Literal, get_args

import torch
from torch import nn

from pipeline.usv.policy import Actor, PatchConv2d

FisherForm = Literal["auto", "generic"]
FISHER_FORMS: tuple[str, ...] = get_args(FisherForm)


def conjugate_gradient(Avp: Callable[[torch.Tensor], torch.Tensor], b: torch.Tensor, iters: int = 10,
                       tol: float = 1e-10, dot: Callable[[torch.Tensor, torch.Tensor], torch.Tensor] | None = None
                       ) -> torch.Tensor:
    """Solve ``A x = b`` for symmetric positive-definite ``A`` given only ``v -> A v``.

    ``dot`` is the inner product (default: the Euclidean one); :func:`low_rank_direction` runs
    CG on coordinates whose inner product is a Gram matrix.
    """
    dot = dot or torch.dot
    x = torch.zeros_like(b)
    r = b.clone()
    p = b.clone()
    rr = dot(r, r)
    for _ in range(iters):
        Ap = Avp(p)
        alpha = rr / dot(p, Ap)
        x += alpha * p
        r -= alpha * Ap
        rr_new = dot(r, r)
        if rr_new < tol:
            break
        p = r + (rr_new / rr) * p
        rr = rr_new
    return x


def flat(tensors) -> torch.Tensor:
    """One vector of all ``tensors``, in order (the parameter-vector layout CG works in)."""
    return torch.cat([t.reshape(-1) for t in tensors])


def fisher_vector_product(actor: Actor, obs: torch.Tensor, damping: float):
    """``v -> (F + damping I) v`` for any actor: ``J^T M J v / B`` by forward then reverse mode."""
    names = [k for k, p in actor.named_parameters() if p.requires_grad]
    primals = tuple(p.detach() for k, p in actor.named_parameters() if p.requires_grad)

    def f(*weights):
        return torch.func.functional_call(actor, dict(zip(names, weights)), (obs,))

    out, vjp_fn = torch.func.vjp(f, *primals)
    out = out.detach()
    shapes = [p.shape for p in primals]
    sizes = [p.numel() for p in primals]

    def fvp(v: torch.Tensor) -> torch.Tensor:
        tangents = tuple(t.view(s) for t, s in zip(torch.split(v, sizes), shapes))
        _, jv = torch.func.jvp(f, primals, tangents)
        jtmjv = vjp_fn(actor.fisher_metric(out, jv) / obs.shape[0])
        return flat(jtmjv) + damping * v

    return fvp


# ------------------------------------------------------------------ low-rank form (Gaussian)
class _LinearRows:
    """Per-sample gradients ``e_i [a_i, 1]^T`` of one scalar output in a Linear layer."""

    def __init__(self, module: nn.Linear, a: torch.Tensor, e: torch.Tensor):
        self.params = [module.weight] + ([module.bias] if module.bias is not None else [])
        self.a, self.e = a, e

    def gram(self) -> torch.Tensor:
        aa = self.a @ self.a.T
        if len(self.params) == 2:
            aa = aa + 1.0
        return aa * (self.e @ self.e.T)

    def dot(self, v: list[torch.Tensor]) -> torch.Tensor:
        """``(row_i . v)`` for every sample: the layer's part of ``U v``."""
        out = ((self.e @ v[0]) * self.a).sum(1)
        return out + self.e @ v[1] if len(v) == 2 else out

    def combine(self, w: torch.Tensor) -> list[torch.Tensor]:
        """``sum_i w_i row_i``: the layer's part of ``U^T w``."""
        ew = self.e * w[:, None]
        return [ew.T @ self.a] + ([ew.sum(0)] if len(self.params) == 2 else [])


class _ConvRows:
    """Per-sample gradients of one scalar output in a :class:`PatchConv2d`, formed explicitly."""

    def __init__(self, module: PatchConv2d, x: torch.Tensor, e: torch.Tensor):
        self.params = [module.weight, module.bias]
        b, c = e.shape[:2]
        e = e.reshape(b, c, -1)  # (B, out, L)
        pw = e @ module.patches(x)  # (B, out, in*k*k): sum over positions of e ⊗ patch
        self.rows = torch.cat([pw.reshape(b, -1), e.sum(2)], dim=1)
        self.n_weight = pw[0].numel()

    def gram(self) -> torch.Tensor:
        return self.rows @ self.rows.T

    def dot(self, v: list[torch.Tensor]) -> torch.Tensor:
        return self.rows @ torch.cat([v[0].reshape(-1), v[1]])

    def combine(self, w: torch.Tensor) -> list[torch.Tensor]:
        flat = self.rows.T @ w
        return [flat[: self.n_weight].view_as(self.params[0]), flat[self.n_weight:]]


def low_rank_applies(actor: Actor) -> bool:
    """Gaussian head, state-independent log-std, every other trainable weight in a supported layer."""
    if actor.action_type != "gaussian":
        return False
    covered = [actor.log_std]
    for m in actor.modules():
        if isinstance(m, (nn.Linear, PatchConv2d)):
            covered.extend(m.parameters(recurse=False))
    ids = {id(p) for p in covered}
    return all(p.requires_grad for p in covered) and all(id(p) in ids for p in actor.parameters())


def _mean_rows(actor: Actor, obs: torch.Tensor) -> tuple[list, torch.Tensor]:
    """Per-layer row factors of ``J_mean`` on ``obs`` and the distribution parameters (B, 2)."""
    records = []
    hooks = [m.register_forward_hook(lambda m, i, o: records.append((m, i[0], o)))
             for m in actor.modules() if isinstance(m, (nn.Linear, PatchConv2d))]
    try:
        with torch.enable_grad():
            out = actor(obs)
            if len({id(m) for m, _, _ in records}) != len(records):
                raise RuntimeError("a layer is applied twice in one forward pass; use fisher_form=generic")
            # samples are independent, so the gradient of the summed mean in a layer's output is,
            # row by row, each sample's own gradient e_i
            grads = torch.autograd.grad(out[:, 0].sum(), [o for _, _, o in records])
    finally:
        for h in hooks:
            h.remove()
    layers = []
    for (m, x, _), e in zip(records, grads):
        x = x.detach()
        layers.append(_LinearRows(m, x, e) if isinstance(m, nn.Linear) else _ConvRows(m, x, e))
    return layers, out.detach()


def low_rank_direction(actor: Actor, obs: torch.Tensor, g: torch.Tensor, damping: float, iters: int,
                       tol: float = 1e-10) -> tuple[torch.Tensor, float]:
    """CG's ``s ~ (F + damping I)^-1 g`` on the subsample ``obs`` and ``s^T (F + damping I) s``."""
    params = [p for p in actor.parameters() if p.requires_grad]
    index = {id(p): k for k, p in enumerate(params)}
    parts = list(torch.split(g, [p.numel() for p in params]))
    parts = [t.view_as(p) for t, p in zip(parts, params)]
    layers, out = _mean_rows(actor, obs)
    n = obs.shape[0]
    jg = sum(layer.dot([parts[index[id(p)]] for p in layer.params]) for layer in layers)
    k_mean = sum(layer.gram() for layer in layers).double()
    # rows of U: the n mean gradients, then the log-std unit vector (orthogonal to all of them)
    r = n + 1
    k = torch.zeros(r, r, dtype=torch.float64)
    k[:n, :n] = k_mean
    k[n, n] = 1.0
    ug = torch.cat([jg.double(), parts[index[id(actor.log_std)]].double().reshape(1)])
    sigma2 = float(torch.exp(2 * out[0, 1]))
    d = torch.cat([torch.full((n,), 1.0 / (n * sigma2), dtype=torch.float64),
                   torch.tensor([2.0], dtype=torch.float64)])
    gram = torch.empty(r + 1, r + 1, dtype=torch.float64)  # Gram matrix of [g; U]
    gram[0, 0] = g.double() @ g.double()
    gram[0, 1:] = ug
    gram[1:, 0] = ug
    gram[1:, 1:] = k

    def apply(u: torch.Tensor) -> torch.Tensor:  # (F + damping I)(c g + U^T w) in coordinates
        c, w = u[0], u[1:]
        return torch.cat([damping * c.reshape(1), damping * w + d * (c * ug + k @ w)])

    def dot(x: torch.Tensor, y: torch.Tensor) -> torch.Tensor:
        return x @ (gram @ y)

    b = torch.zeros(r + 1, dtype=torch.float64)
    b[0] = 1.0
    x = conjugate_gradient(apply, b, iters, tol, dot)
    shs = float(dot(x, apply(x)))
    w = x[1:].to(g.dtype)
    step = [torch.zeros_like(p) for p in params]
    for layer in layers:
        for p, t in zip(layer.params, layer.combine(w[:n])):
            step[index[id(p)]] += t
    step[index[id(actor.log_std)]] += w[n]
    return float(x[0]) * g + flat(step), shs


def natural_direction(actor: Actor, obs: torch.Tensor, g: torch.Tensor, damping: float, iters: int,
                      form: str = "auto") -> tuple[torch.Tensor, float]:
    """``(s, s^T (F + damping I) s)`` with ``s`` from ``iters`` CG steps on ``(F + damping I) s = g``."""
    if form not in FISHER_FORMS:
        raise ValueError(f"fisher_form '{form}' unknown; valid: {', '.join(FISHER_FORMS)}")
    if form == "auto" and low_rank_applies(actor):
        return low_rank_direction(actor, obs, g, damping, iters)
    fvp = fisher_vector_product(actor, obs, damping)
    s = conjugate_gradient(fvp, g, iters)
    return s, float(s @ fvp(s))
