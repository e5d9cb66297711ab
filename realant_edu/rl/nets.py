"""Networks: the D2RL dense MLP, actors, and a vectorised Q ensemble.

D2RL (Sinha et al. 2020): the network input is concatenated to the input of every hidden
layer after the first, so each layer sees the raw observation again. With ``hidden=(256,)*3``
that is three ReLU layers of 256; ``dense=False`` gives the plain MLP of the ablation.

The ensemble stores the weights of all N critics stacked, ``(N, fan_in, fan_out)``, and
evaluates them with batched matmuls over the members (``torch.bmm``). On this CPU that is
faster than a Python loop over N modules (dependencies-measured.md section 6), and its
optional bfloat16 matmuls faster again (benchmarks/bench_updates.py).
"""

from __future__ import annotations

import math

import torch
from torch import nn
from torch.nn import functional as F

LOG_STD_MIN, LOG_STD_MAX = -20.0, 2.0  # clamp of the Gaussian actor's log std (SAC code)


def _uniform_(tensor: torch.Tensor, fan_in: int, generator: torch.Generator | None) -> None:
    """nn.Linear's default init, U(-1/sqrt(fan_in), 1/sqrt(fan_in)), from ``generator``."""
    bound = 1.0 / math.sqrt(fan_in)
    with torch.no_grad():
        tensor.uniform_(-bound, bound, generator=generator)


class DenseMLP(nn.Module):
    """MLP with optional D2RL dense connections: layer k>0 gets ``[h_{k-1}, x]``."""

    def __init__(self, in_dim: int, out_dim: int, hidden: tuple[int, ...] = (256, 256, 256),
                 dense: bool = True, generator: torch.Generator | None = None):
        super().__init__()
        self.in_dim, self.out_dim, self.hidden, self.dense = in_dim, out_dim, tuple(hidden), dense
        layers, width = [], in_dim
        for k, h in enumerate(self.hidden):
            layers.append(nn.Linear(width + (in_dim if dense and k > 0 else 0), h))
            width = h
        self.hidden_layers = nn.ModuleList(layers)
        self.out = nn.Linear(width, out_dim)
        for layer in [*layers, self.out]:
            _uniform_(layer.weight, layer.in_features, generator)
            _uniform_(layer.bias, layer.in_features, generator)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = x
        for k, layer in enumerate(self.hidden_layers):
            h = F.relu(layer(torch.cat([h, x], -1) if self.dense and k > 0 else h))
        return self.out(h)


class DeterministicActor(nn.Module):
    """TD3's actor: a = tanh(MLP(s)), in [-1, 1]^act_dim."""

    def __init__(self, obs_dim: int, act_dim: int, hidden=(256, 256, 256), dense=True, generator=None):
        super().__init__()
        self.net = DenseMLP(obs_dim, act_dim, hidden, dense, generator)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        return torch.tanh(self.net(obs))


def squashed_gaussian_log_prob(u: torch.Tensor, mu: torch.Tensor, std: torch.Tensor) -> torch.Tensor:
    """log pi(a|s) of a = tanh(u), u ~ N(mu, std^2) per action dimension, summed over the last axis:
    log N(u; mu, std) - log(1 - tanh(u)^2), the correction in its stable form
    log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u)) (SAC paper, appendix C)."""
    log_normal = -0.5 * ((u - mu) / std).pow(2) - std.log() - 0.5 * math.log(2 * math.pi)
    return (log_normal - 2 * (math.log(2.0) - u - F.softplus(-2 * u))).sum(-1)


class SquashedGaussianActor(nn.Module):
    """SAC's actor: u ~ N(mu(s), sigma(s)), a = tanh(u), with the tanh log-prob correction.

    ``log_prob`` computes log pi(a|s) from (u, mu, std); lesson 08 passes the student's own.
    """

    def __init__(self, obs_dim: int, act_dim: int, hidden=(256, 256, 256), dense=True, generator=None,
                 log_prob=squashed_gaussian_log_prob):
        super().__init__()
        self.act_dim, self.log_prob = act_dim, log_prob
        self.net = DenseMLP(obs_dim, 2 * act_dim, hidden, dense, generator)

    def forward(self, obs: torch.Tensor, deterministic: bool = False,
                generator: torch.Generator | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """Return (a, log pi(a|s)); ``deterministic`` gives a = tanh(mu) (log-prob still returned)."""
        mu, log_std = self.net(obs).split(self.act_dim, -1)
        std = log_std.clamp(LOG_STD_MIN, LOG_STD_MAX).exp()
        if deterministic:
            u = mu
        else:  # drawn on the CPU generator whatever the device (rl.common.randn)
            z = torch.randn(mu.shape, generator=generator)
            u = mu + std * (z if mu.device.type == "cpu" else z.to(mu.device, non_blocking=True))
        return torch.tanh(u), self.log_prob(u, mu, std)


class QEnsemble(nn.Module):
    """N Q-networks Q_i(s, a), each a DenseMLP on [s, a], as one batched computation.

    Every weight is stacked over the members, and every layer is batched matmuls over them.
    Each layer that reads the raw input (the first, and with ``dense`` every one) has its
    weights for it in ``w_in[k]``, of shape ``(N, in_dim + 1, width_k)``: the rows of [s, a]
    and, last, the layer's bias, which meets a column of ones appended to the input. So the
    raw input's share of a layer, bias included, is one matmul straight into a fresh output,
    and the previous layer's share is accumulated onto it in place (``baddbmm_``): no bias is
    broadcast into an output, and backward concatenates nothing (benchmarks/bench_updates.py;
    the layout of checkpoint format v3, rl/checkpoint.py). Layers that do not read the raw
    input (``dense=False``) keep their bias in ``b_h``. Autograd never computes a gradient with
    respect to the data. All members read the same batch (that is all TD3, SAC and REDQ need).

    ``matmul_dtype=torch.bfloat16`` runs the hidden layers' matmuls in bfloat16 (mixed
    precision: the weights, their gradients, Adam and the output layer stay float32). On CPUs
    with bfloat16 matrix units (Intel AMX) those matmuls run about 3.5x faster than float32 and
    the whole REDQ update about 1.5x; on CPUs without them bfloat16 is slower.
    ``benchmarks/bench_updates.py`` measures both.
    """

    def __init__(self, n: int, obs_dim: int, act_dim: int, hidden=(256, 256, 256), dense=True,
                 generator: torch.Generator | None = None, matmul_dtype: torch.dtype = torch.float32):
        super().__init__()
        self.n, self.in_dim, self.hidden, self.dense = n, obs_dim + act_dim, tuple(hidden), dense
        self.obs_dim, self.matmul_dtype = obs_dim, matmul_dtype
        self.reads_input = [k == 0 or dense for k in range(len(hidden))]
        self.w_in = nn.ParameterList(nn.Parameter(torch.empty(n, self.in_dim + 1, h))
                                     for h, reads in zip(hidden, self.reads_input) if reads)
        self.w_h = nn.ParameterList(nn.Parameter(torch.empty(n, a, b)) for a, b in zip(hidden[:-1], hidden[1:]))
        self.b_h = nn.ParameterList(nn.Parameter(torch.empty(n, 1, h))
                                    for h, reads in zip(hidden, self.reads_input) if not reads)
        self.w_out = nn.Parameter(torch.empty(n, hidden[-1], 1))
        self.b_out = nn.Parameter(torch.empty(n, 1, 1))
        # Same init as N separate DenseMLPs (each layer's fan-in counts the raw input it reads),
        # drawn in the order of every earlier version, so a seed gives the same initial critics.
        fan_ins = [self.in_dim] + [a + (self.in_dim if dense else 0) for a in hidden[:-1]]
        input_widths = [h for h, reads in zip(hidden, self.reads_input) if reads]
        w_x = torch.empty(self.in_dim, n, sum(input_widths))
        start = 0
        for k, w in enumerate(input_widths):
            _uniform_(w_x[:, :, start:start + w], fan_ins[k], generator)
            start += w
        for k, w in enumerate(self.w_h):
            _uniform_(w, fan_ins[k + 1], generator)
        biases = [torch.empty(n, 1, h) for h in hidden]
        for k, b in enumerate(biases):
            _uniform_(b, fan_ins[k], generator)
        _uniform_(self.w_out, hidden[-1], generator)
        _uniform_(self.b_out, hidden[-1], generator)
        drawn = self.from_v2({"w_x": w_x.transpose(0, 1), **{f"b.{k}": b for k, b in enumerate(biases)}})
        with torch.no_grad():
            for name, p in self.named_parameters():
                if name in drawn:
                    p.copy_(drawn[name])

    def from_v2(self, old: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
        """This ensemble's parameters, by name, from those of checkpoint formats v1 and v2
        (``v2_names``: the raw input's weights of all layers in one (N, in_dim, widths) tensor
        ``w_x``, and every hidden layer's bias apart, ``b.k``): the same numbers, laid out anew.
        Adam's moments, kept per number, convert the same way."""
        new = {k: v for k, v in old.items() if k.startswith("w_h.") or k in ("w_out", "b_out")}
        start, parts, rest = 0, 0, 0
        for k, reads in enumerate(self.reads_input):
            b = old[f"b.{k}"]
            if reads:
                new[f"w_in.{parts}"] = torch.cat([old["w_x"][:, :, start:start + b.shape[-1]], b], 1)
                start, parts = start + b.shape[-1], parts + 1
            else:
                new[f"b_h.{rest}"], rest = b, rest + 1
        return new

    def v2_names(self) -> list[str]:
        """The names of this ensemble's parameters in checkpoint format v2, in their order."""
        layers = len(self.hidden)  # a module's own parameters come before its lists' (named_parameters)
        return ["w_x", "w_out", "b_out", *(f"w_h.{k}" for k in range(layers - 1)), *(f"b.{k}" for k in range(layers))]

    def forward(self, obs: torch.Tensor, act: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """Q values of the batch (B, obs_dim), (B, act_dim): shape (N, B), or (len(idx), B)
        for the members ``idx`` only."""
        w_in, w_h, b_h, w_out, b_out = list(self.w_in), list(self.w_h), list(self.b_h), self.w_out, self.b_out
        if idx is not None:
            idx = idx if idx.device == w_out.device else idx.to(w_out.device, non_blocking=True)
            w_in, w_h, b_h = [w[idx] for w in w_in], [w[idx] for w in w_h], [v[idx] for v in b_h]
            w_out, b_out = w_out[idx], b_out[idx]
        low = self.matmul_dtype  # a no-op cast in float32
        n, batch = w_out.shape[0], obs.shape[0]
        if act.requires_grad and not obs.requires_grad:
            # The actor's step: only the action needs a gradient, so its 8 columns are a matmul of
            # their own and autograd computes none for the observation.
            s, a = obs.to(low).expand(n, batch, self.obs_dim), act.to(low).expand(n, batch, act.shape[-1])

            def from_input(w: torch.Tensor) -> torch.Tensor:
                w = w.to(low)
                return torch.bmm(s, w[:, :self.obs_dim]).baddbmm_(a, w[:, self.obs_dim:-1]).add_(w[:, -1:])
        else:
            x = torch.cat([obs, act, obs.new_ones(batch, 1)], -1).to(low).expand(n, batch, self.in_dim + 1)

            def from_input(w: torch.Tensor) -> torch.Tensor:
                return torch.bmm(x, w.to(low))
        parts, rest = iter(w_in), iter(b_h)
        h = torch.relu_(from_input(next(parts)))
        for reads, w in zip(self.reads_input[1:], w_h):
            if reads:  # in place: from_input's output is fresh, and no backward needs it
                z = from_input(next(parts)).baddbmm_(h, w.to(low))
            else:
                z = torch.baddbmm(next(rest).to(low), h, w.to(low))
            h = torch.relu_(z)
        return torch.baddbmm(b_out, h.float(), w_out).squeeze(-1)

    def load_members(self, nets: list[DenseMLP]) -> None:
        """Copy the weights of N separate DenseMLPs on [s, a] into the ensemble."""
        if len(nets) != self.n:
            raise ValueError(f"need {self.n} networks, got {len(nets)}")
        with torch.no_grad():
            for i, net in enumerate(nets):
                parts, rest = iter(self.w_in), iter(self.b_h)
                for k, (reads, layer) in enumerate(zip(self.reads_input, net.hidden_layers)):
                    w = layer.weight.T  # (fan_in, fan_out): [h_{k-1}, x] rows
                    if k > 0:
                        self.w_h[k - 1][i].copy_(w[: self.hidden[k - 1]])
                        w = w[self.hidden[k - 1]:]
                    if reads:
                        part = next(parts)
                        part[i, :-1].copy_(w)
                        part[i, -1].copy_(layer.bias)
                    else:
                        next(rest)[i, 0].copy_(layer.bias)
                self.w_out[i].copy_(net.out.weight.T)
                self.b_out[i, 0].copy_(net.out.bias)


class LoopQEnsemble(nn.Module):
    """The straightforward ensemble: N separately stored DenseMLPs run one after another.

    Same interface as QEnsemble; it is the baseline in benchmarks/bench_updates.py.
    """

    def __init__(self, n: int, obs_dim: int, act_dim: int, hidden=(256, 256, 256), dense=True,
                 generator: torch.Generator | None = None):
        super().__init__()
        self.n = n
        self.nets = nn.ModuleList(DenseMLP(obs_dim + act_dim, 1, hidden, dense, generator) for _ in range(n))

    def forward(self, obs: torch.Tensor, act: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        members = range(self.n) if idx is None else idx.tolist()
        x = torch.cat([obs, act], -1)
        return torch.stack([self.nets[i](x).squeeze(-1) for i in members])


def polyak_(target: nn.Module, source: nn.Module, tau: float) -> None:
    """theta_target <- (1 - tau) theta_target + tau theta (in place, one fused call)."""
    with torch.no_grad():
        torch._foreach_lerp_(list(target.parameters()), list(source.parameters()), tau)


def make_critic(n: int, obs_dim: int, act_dim: int, hidden, dense: bool, vectorised: bool,
                generator: torch.Generator | None, matmul_dtype: torch.dtype = torch.float32) -> nn.Module:
    """A QEnsemble (vectorised) or a LoopQEnsemble (baseline, float32 only) of n critics."""
    if vectorised:
        return QEnsemble(n, obs_dim, act_dim, hidden, dense, generator, matmul_dtype)
    if matmul_dtype != torch.float32:
        raise ValueError("the looped baseline critic runs in float32 only; drop --precision or use --vectorised")
    return LoopQEnsemble(n, obs_dim, act_dim, hidden, dense, generator)
