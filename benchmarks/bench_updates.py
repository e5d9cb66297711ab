"""Updates per second of TD3, SAC and REDQ on this CPU, and REDQ against looped baselines.

Prints figures; asserts nothing. Two baselines, measured in the same process, interleaved
with ours (same math, same batch, same policy delay):
- "straightforward": the way most REDQ implementations (the authors' redq_sac.py included)
  do it: 10 separately stored Q networks run in a Python loop, one Adam per network, and a
  Python loop over parameters for the Polyak update;
- "loop, fused optimiser": our REDQ with ``vectorised=False``: the same loop over 10 modules
  but sharing our fused Adam and one-call Polyak, to show what the batched matmuls alone give.
The bfloat16 rows are the same agents with ``precision="bfloat16"`` (mixed precision: bfloat16
matmuls in the hidden layers, float32 weights, gradients, optimiser and output layer). The
"share of matmul GFLOP/s" column is against the float32 throughput for every row.
Where torch sees a CUDA GPU, GPU rows follow (``--device cuda``: agent and replay buffer on
the GPU), timed with the GPU's queue drained at both ends; their share column is of the GPU's
own float32 matmul throughput, measured the same way.

    .venv/bin/python benchmarks/bench_updates.py --threads 2
    .venv/bin/python benchmarks/bench_updates.py --threads 2 --redq-only --no-loops   # REDQ against before issue 23
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import time

import numpy as np
import torch
from torch.nn import functional as F

from realant_edu import robot
from realant_edu.rl.buffer import ReplayBuffer
from realant_edu.rl.common import adam, agent_device, as_tensors, describe_device, synchronize, torch_build
from realant_edu.rl.nets import QEnsemble
from realant_edu.rl.redq import REDQ, REDQConfig, redq_target
from realant_edu.rl.sac import SAC, SACConfig
from realant_edu.rl.td3 import TD3, TD3Config

OBS, ACT, BATCH = robot.OBS_SIZE, robot.NUM_JOINTS, 256  # RealAnt: 4 stacked 29-value frames, 8 servos


class EnsembleBeforeIssue23(torch.nn.Module):
    """The critics as they were before issue 23 (the same numbers to float rounding): the raw
    input's weights of all layers in one (N, in, widths) tensor and the biases apart (checkpoint
    format v2's layout), the biases and the raw input's shares added in passes of their own,
    and in the actor's step a gradient for the whole input, observation included."""

    def __init__(self, ens: QEnsemble):
        super().__init__()
        assert ens.dense and ens.matmul_dtype == torch.float32, "the baseline is the default critic"
        with torch.no_grad():
            self.w_x = torch.nn.Parameter(torch.cat([w[:, :-1] for w in ens.w_in], -1))
            self.b = torch.nn.ParameterList(torch.nn.Parameter(w[:, -1:].clone()) for w in ens.w_in)
            self.w_h = torch.nn.ParameterList(torch.nn.Parameter(w.clone()) for w in ens.w_h)
            self.w_out, self.b_out = torch.nn.Parameter(ens.w_out.clone()), torch.nn.Parameter(ens.b_out.clone())
        self.widths = [w.shape[-1] for w in ens.w_in]

    def forward(self, obs, act, idx=None):
        w_x, w_h, b, w_out, b_out = self.w_x, list(self.w_h), list(self.b), self.w_out, self.b_out
        if idx is not None:
            w_x, w_h, b, w_out, b_out = w_x[idx], [w[idx] for w in w_h], [v[idx] for v in b], w_out[idx], b_out[idx]
        x_parts = torch.matmul(torch.cat([obs, act], -1), w_x).split(self.widths, -1)
        h = F.relu(x_parts[0] + b[0])
        for k, w in enumerate(w_h):
            h = F.relu(torch.baddbmm(b[k + 1], h, w) + x_parts[k + 1])
        return torch.baddbmm(b_out, h, w_out).squeeze(-1)


def redq_before_issue_23(cfg: REDQConfig) -> REDQ:
    """Our REDQ with the critics of before issue 23 (the baseline of the speed-up)."""
    agent = REDQ(OBS, ACT, cfg)
    agent.critic = EnsembleBeforeIssue23(agent.critic)
    agent.critic_target = EnsembleBeforeIssue23(agent.critic_target).requires_grad_(False)
    agent.optimizers["critic"] = adam(agent.critic.parameters(), cfg.lr)
    return agent


class StraightforwardREDQ(REDQ):
    """REDQ as most code writes it: a list of Q networks, one Adam each, loops everywhere."""

    def __init__(self, obs_dim: int, act_dim: int, cfg: REDQConfig):
        super().__init__(obs_dim, act_dim, dataclasses.replace(cfg, vectorised=False))
        self.q_nets = list(self.critic.nets)
        self.q_targets = list(self.critic_target.nets)
        self.q_optimizers = [torch.optim.Adam(q.parameters(), lr=cfg.lr) for q in self.q_nets]
        self.optimizers["actor"] = torch.optim.Adam(self.actor.parameters(), lr=cfg.lr)

    def update(self, batch):
        b, c = as_tensors(batch), self.cfg
        x = torch.cat([b["obs"], b["act"]], -1)
        with torch.no_grad():
            next_act, next_log_pi = self.actor(b["next_obs"], generator=self.generator)
            x2 = torch.cat([b["next_obs"], next_act], -1)
            next_q = torch.stack([self.q_targets[i](x2).squeeze(-1) for i in self.sample_subset().tolist()])
            y = redq_target(b["rew"], b["terminated"], next_q, next_log_pi, self.log_alpha.exp().item(), c.gamma)
        loss = sum((q(x).squeeze(-1) - y).pow(2).mean() for q in self.q_nets)
        for opt in self.q_optimizers:
            opt.zero_grad()
        loss.backward()
        for opt in self.q_optimizers:
            opt.step()
        with torch.no_grad():
            for q, q_targ in zip(self.q_nets, self.q_targets):
                for p, p_targ in zip(q.parameters(), q_targ.parameters()):
                    p_targ.data.mul_(1 - c.tau).add_(c.tau * p.data)
        self.updates += 1
        if self.updates % c.policy_delay == 0:
            alpha = self.log_alpha.exp().detach()
            act, log_pi = self.actor(b["obs"], generator=self.generator)
            xa = torch.cat([b["obs"], act], -1)
            actor_loss = (alpha * log_pi - torch.stack([q(xa).squeeze(-1) for q in self.q_nets]).mean(0)).mean()
            self.optimizers["actor"].zero_grad()
            actor_loss.backward()
            self.optimizers["actor"].step()
            alpha_loss = -(self.log_alpha * (log_pi.detach() + self.target_entropy)).mean()
            self.optimizers["alpha"].zero_grad()
            alpha_loss.backward()
            self.optimizers["alpha"].step()
        return {}


CPU_RATES: dict[int, list[float]] = {}
"""Per agent (id): its updates per second of this process's CPU time, beside the wall-clock rates."""
CPU_GFLOPS: list[float] = []


def matmul_gflops(seconds: float = 2.0) -> float:
    """Measured GFLOP/s of a (256 x 256) @ (256 x 256) float32 matmul, the critics' typical shape
    (wall clock; its rate per second of CPU time goes to CPU_GFLOPS)."""
    a, b = torch.randn(BATCH, 256), torch.randn(256, 256)
    for _ in range(50):
        a @ b
    n, t0, c0 = 0, time.perf_counter(), time.process_time()
    while time.perf_counter() - t0 < seconds:
        for _ in range(100):
            a @ b
        n += 100
    CPU_GFLOPS.append(2 * BATCH * 256 * 256 * n / (time.process_time() - c0) / 1e9)
    return 2 * BATCH * 256 * 256 * n / (time.perf_counter() - t0) / 1e9


def flops_per_update(agent, n: int = 20) -> float:
    """FLOPs of one update (matmuls, as torch's FLOP counter counts them, the in-place
    ``baddbmm_`` of the critics included), averaged over n updates so that the delayed actor
    updates are included in proportion."""
    from torch.utils.flop_counter import FlopCounterMode, flop_registry, register_flop_formula

    if torch.ops.aten.baddbmm_ not in flop_registry:  # torch counts only the out-of-place baddbmm
        register_flop_formula(torch.ops.aten.baddbmm_, get_raw=True)(flop_registry[torch.ops.aten.baddbmm])

    batch = agent._bench_buffer.sample(BATCH, np.random.default_rng(1))
    with FlopCounterMode(display=False) as counter:
        for _ in range(n):
            agent.update(batch)
    return counter.get_total_flops() / n


def gpu_matmul_gflops(seconds: float = 1.0) -> float:
    """The same matmul's GFLOP/s on the GPU (queue drained before the clock stops)."""
    a, b = torch.randn(BATCH, 256, device="cuda"), torch.randn(256, 256, device="cuda")
    for _ in range(50):
        a @ b
    torch.cuda.synchronize()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        for _ in range(1000):
            a @ b
        torch.cuda.synchronize()
        n += 1000
    return 2 * BATCH * 256 * 256 * n / (time.perf_counter() - t0) / 1e9


def rate(agent, n: int) -> float:
    """Updates per second over n updates (after 5 warm-up updates)."""
    rng = np.random.default_rng(0)
    buf = agent._bench_buffer
    device = agent_device(agent)
    for _ in range(5):
        agent.update(buf.sample(BATCH, rng))
    synchronize(device)
    t0, c0 = time.perf_counter(), time.process_time()
    for _ in range(n):
        agent.update(buf.sample(BATCH, rng))
    synchronize(device)
    CPU_RATES.setdefault(id(agent), []).append(n / (time.process_time() - c0))
    return n / (time.perf_counter() - t0)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--threads", type=int, default=2, help="torch.set_num_threads")
    p.add_argument("--updates", type=int, default=200, help="updates per REDQ measurement (TD3/SAC: 3x)")
    p.add_argument("--rounds", type=int, default=2, help="interleaved rounds of REDQ vs baseline")
    p.add_argument("--redq-only", action="store_true", help="only REDQ and its baselines (a quicker run)")
    p.add_argument("--no-loops", action="store_true", help="leave out the two looped REDQ baselines (the slowest rows)")
    args = p.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    buf = ReplayBuffer(OBS, ACT, 100_000)
    for _ in range(20_000):
        buf.add(rng.normal(size=OBS), rng.uniform(-1, 1, ACT), rng.normal(), rng.normal(size=OBS), False)
    agents = {
        "TD3 (2 critics, policy delay 2)": TD3(OBS, ACT, TD3Config()),
        "TD3, bfloat16 matmuls": TD3(OBS, ACT, TD3Config(precision="bfloat16")),
        "SAC (2 critics)": SAC(OBS, ACT, SACConfig()),
        "SAC, bfloat16 matmuls": SAC(OBS, ACT, SACConfig(precision="bfloat16")),
        f"REDQ (10 critics, vectorised, policy delay {REDQConfig().policy_delay})": REDQ(OBS, ACT, REDQConfig()),
        "REDQ before issue 23 (v2 layout, separate passes)": redq_before_issue_23(REDQConfig()),
        "REDQ, bfloat16 matmuls (--precision bfloat16)": REDQ(OBS, ACT, REDQConfig(precision="bfloat16")),
        "REDQ baseline: loop, fused optimiser": REDQ(OBS, ACT, REDQConfig(vectorised=False)),
        "REDQ baseline: straightforward (loops, 10 Adams)": StraightforwardREDQ(OBS, ACT, REDQConfig()),
    }
    if args.redq_only:
        agents = {k: v for k, v in agents.items() if "REDQ" in k}
    if args.no_loops:
        agents = {k: v for k, v in agents.items() if "baseline" not in k}
    for a in agents.values():
        a._bench_buffer = buf
    gpu: dict[str, torch.nn.Module] = {}
    if torch.cuda.is_available():
        gpu_buf = ReplayBuffer(OBS, ACT, 100_000, device="cuda")
        for k in ReplayBuffer.FIELDS:
            getattr(gpu_buf, k)[:] = getattr(buf, k)
        gpu_buf.size, gpu_buf.next, gpu_buf.total = buf.size, buf.next, buf.total
        gpu = {"GPU: TD3": TD3(OBS, ACT, TD3Config(), device="cuda"),
               "GPU: SAC": SAC(OBS, ACT, SACConfig(), device="cuda"),
               "GPU: REDQ": REDQ(OBS, ACT, REDQConfig(), device="cuda"),
               "GPU: REDQ, bfloat16 matmuls": REDQ(OBS, ACT, REDQConfig(precision="bfloat16"), device="cuda")}
        if args.redq_only:
            gpu = {k: v for k, v in gpu.items() if "REDQ" in k}
        for a in gpu.values():
            a._bench_buffer = gpu_buf
    load_before = os.getloadavg()
    names = list(agents)
    rates: dict[str, list[float]] = {k: [] for k in names}
    peaks = []
    for _ in range(args.rounds):
        peaks.append(matmul_gflops())
        for k in names:
            n = args.updates * (3 if "REDQ" not in k else 1)
            rates[k].append(rate(agents[k], n))
    peaks.append(matmul_gflops())
    gflops = float(np.median(peaks))
    print(f"torch {torch.__version__}, {args.threads} thread(s), batch {BATCH}, obs {OBS}, act {ACT}")
    print(f"measured matmul throughput (256x256 @ 256x256, float32): {gflops:.1f} GFLOP/s "
          f"(median of {len(peaks)}, between the rounds: {', '.join(f'{p:.0f}' for p in peaks)})")
    load_after = os.getloadavg()
    print(f"1-min load average before {load_before[0]:.1f}, after {load_after[0]:.1f}"
          + ("  WARNING: other processes share these cores; figures understate this CPU" if
             max(load_before[0], load_after[0]) > args.threads + 0.5 else "") + "\n")
    print(f"| {'agent':52s} | updates/s (median; min-max) | GFLOP/update | share of matmul GFLOP/s |")
    print(f"|{'-' * 54}|-----------------------------|--------------|-------------------------|")
    med, flops = {}, {}
    for k in names:
        r = sorted(rates[k])
        med[k] = float(np.median(r))
        fl = flops[k] = flops_per_update(agents[k]) / 1e9
        print(f"| {k:52s} | {med[k]:6.1f} ({r[0]:.1f}-{r[-1]:.1f})          | {fl:12.2f} | "
              f"{100 * fl * med[k] / gflops:22.0f}% |")
    redq = [k for k in names if k.startswith("REDQ (")][0]
    ours, before = med[redq], med["REDQ before issue 23 (v2 layout, separate passes)"]
    cpu_g = float(np.median(CPU_GFLOPS))
    cpu = {k: float(np.median(CPU_RATES[id(agents[k])])) for k in names}
    print(f"\nper second of this process's CPU time (steadier than the wall clock on a loaded machine; with more "
          f"than one thread it counts the threads' spinning too): matmul {cpu_g:.1f} GFLOP/s")
    for k in names:
        print(f"  {k:52s} {cpu[k]:6.1f} updates per CPU-second, {100 * flops[k] * cpu[k] / cpu_g:3.0f}% of the matmul's")
    print(f"  REDQ float32 / before issue 23, per CPU-second: {cpu[redq] / cpu['REDQ before issue 23 (v2 layout, separate passes)']:.2f}x")
    bf16 = med["REDQ, bfloat16 matmuls (--precision bfloat16)"]
    print(f"\nREDQ float32 / before issue 23: {ours / before:.2f}x; share of matmul GFLOP/s "
          f"{100 * flops[redq] * ours / gflops:.0f}% (before: {100 * flops[redq] * before / gflops:.0f}%)")
    print(f"2000 REDQ updates (one episode block): {2000 / ours:.0f} s float32 (before issue 23 {2000 / before:.0f} s), "
          f"{2000 / bf16:.0f} s bfloat16 matmuls; at the measured matmul throughput: {2000 * flops[redq] / gflops:.0f} s")
    if not args.no_loops:
        loop = med["REDQ baseline: loop, fused optimiser"]
        base = med["REDQ baseline: straightforward (loops, 10 Adams)"]
        print(f"REDQ vectorised / straightforward baseline: {ours / base:.2f}x float32, {bf16 / base:.2f}x bfloat16 matmuls")
        print(f"REDQ vectorised / loop with fused optimiser: {ours / loop:.2f}x float32, {bf16 / loop:.2f}x bfloat16 "
              f"matmuls (straightforward baseline {2000 / base:.0f} s, loop with fused optimiser {2000 / loop:.0f} s "
              "per 2000 updates)")
    if not gpu:
        print(f"\nno GPU rows: torch.cuda.is_available() is False ({torch_build()})")
        return
    gpu_gflops = gpu_matmul_gflops()
    print(f"\nGPU {describe_device('cuda')}: float32 matmul (256x256 @ 256x256) {gpu_gflops:.0f} GFLOP/s")
    print(f"| {'agent':52s} | updates/s (median; min-max) | GFLOP/update | share of GPU matmul GFLOP/s |")
    print(f"|{'-' * 54}|-----------------------------|--------------|-----------------------------|")
    for k, a in gpu.items():
        r = sorted(rate(a, args.updates * (3 if "REDQ" not in k else 1)) for _ in range(args.rounds))
        fl = flops_per_update(a) / 1e9
        m = float(np.median(r))
        print(f"| {k:52s} | {m:6.1f} ({r[0]:.1f}-{r[-1]:.1f})          | {fl:12.2f} | {100 * fl * m / gpu_gflops:26.0f}% |")
        if k == "GPU: REDQ":
            print(f"  2000 REDQ updates on the GPU: {2000 / m:.1f} s ({m / ours:.1f}x this CPU's float32)")


if __name__ == "__main__":
    main()
