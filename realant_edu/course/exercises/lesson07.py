"""Lesson 07 (TD3 from scratch): the student writes every piece of a TD3 update, assembles
them into an update step and an agent of their own, trains it, and must pass a bar.

References are the library's own functions in :mod:`realant_edu.rl.td3` and
:mod:`realant_edu.rl.nets`; the answer's tests compare with them on batches, the update step
on whole agents (weight for weight), and the trained agent on fixed-seed episodes
(:data:`realant_edu.rl.presets.TD3_LESSON`).
"""

from __future__ import annotations

import copy
from dataclasses import replace
from functools import lru_cache

import numpy as np
import torch

from realant_edu import robot
from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, assert_close, register, requires_graph
from realant_edu.rl.agent import AgentError, check_agent
from realant_edu.rl.nets import DenseMLP, QEnsemble, polyak_
from realant_edu.rl.presets import TD3_LESSON
from realant_edu.rl.td3 import (
    TD3,
    TD3Config,
    clipped_double_q_target,
    critic_loss,
    deterministic_actor_loss,
    smoothed_target_action,
    td3_target,
    td3_update,
)

B = 32  # batch size of the test batches
OBS, ACT = robot.OBS_SIZE, robot.NUM_JOINTS
SMALL = dict(hidden=(32, 32), batch_size=B)  # networks small enough to test in milliseconds


def _tensor(value, what: str, shape) -> torch.Tensor:
    """An answer's value as a float tensor of ``shape`` (detached: for comparing values only)."""
    if isinstance(value, torch.Tensor):
        value = value.detach().numpy()
    return torch.as_tensor(as_array(value, shape, what), dtype=torch.float32)


def _batch(rng: np.random.Generator, n: int = B, obs_dim: int = OBS, act_dim: int = ACT,
           p_terminal: float = 0.25) -> dict[str, torch.Tensor]:
    return {
        "obs": torch.as_tensor(rng.normal(0, 1, (n, obs_dim)), dtype=torch.float32),
        "act": torch.as_tensor(rng.uniform(-1, 1, (n, act_dim)), dtype=torch.float32),
        "rew": torch.as_tensor(rng.normal(0, 0.1, n), dtype=torch.float32),
        "next_obs": torch.as_tensor(rng.normal(0, 1, (n, obs_dim)), dtype=torch.float32),
        "terminated": torch.as_tensor((rng.random(n) < p_terminal).astype(np.float32)),
    }


def _numpy_batch(rng: np.random.Generator, n: int = B) -> dict[str, np.ndarray]:
    return {k: v.numpy() for k, v in _batch(rng, n).items()}


def _unchanged(before: dict[str, torch.Tensor], after: dict[str, torch.Tensor], what: str) -> None:
    for k, v in before.items():
        if not torch.equal(v, after[k]):
            raise Wrong(f"your {what} changed its input {k!r} in place: compute a new tensor instead "
                        "(no +=, no out=, no .add_())")


# -- 07.1 the clipped double-Q target ------------------------------------------------------
def _test_target(f, rng: np.random.Generator) -> None:
    for gamma, p_terminal in ((0.99, 0.25), (0.9, 0.0), (0.5, 1.0), (0.97, 0.5)):
        b = _batch(rng, p_terminal=p_terminal)
        next_q = torch.as_tensor(rng.normal(0, 1, (2, B)), dtype=torch.float32)
        want = clipped_double_q_target(b["rew"], b["terminated"], next_q, gamma)
        inputs = {"rew": b["rew"].clone(), "terminated": b["terminated"].clone(), "next_q": next_q.clone()}
        got = _tensor(f(inputs["rew"], inputs["terminated"], inputs["next_q"], gamma), "your target y", (B,))
        _unchanged({"rew": b["rew"], "terminated": b["terminated"], "next_q": next_q}, inputs, "target")
        r, d = b["rew"], b["terminated"]
        assert_close(got, want, 1e-5, f"your TD3 target on a batch of {B} (gamma {gamma}, {int(d.sum())} terminal)",
                     diagnoses=[
                  (r + gamma * (1 - d) * next_q.max(0).values, "take the MIN of the two critics: the max overestimates"),
                  (r + gamma * (1 - d) * next_q.mean(0), "take the MIN of the two critics, not their mean"),
                  (r + gamma * (1 - d) * next_q[0], "take the MIN of BOTH critics, not the first one alone"),
                  (r + gamma * next_q.min(0).values, "no bootstrap after a terminal step: multiply by (1 - terminated)"),
                  (r + gamma * d * next_q.min(0).values, "bootstrap where terminated is 0: (1 - terminated)"),
                  (r + (1 - d) * next_q.min(0).values, "discount the next value by gamma"),
                  (r + 0.99 * (1 - d) * next_q.min(0).values, "use the gamma you are given, not 0.99"),
                     ])


# -- 07.2 target policy smoothing ----------------------------------------------------------
def _test_smoothing_clips(f, rng: np.random.Generator) -> None:
    for noise_clip in (0.5, 0.2, 1.5):
        pi_next = torch.as_tensor(rng.uniform(-1, 1, (B, ACT)), dtype=torch.float32)
        pi_next[:4] = torch.tensor([0.99, -0.99, 1.0, -1.0]).view(4, 1)  # actions at the edge of the range
        noise = torch.as_tensor(rng.normal(0, 1, (B, ACT)), dtype=torch.float32)
        want = smoothed_target_action(pi_next, noise, noise_clip)
        got = _tensor(f(pi_next.clone(), noise.clone(), noise_clip), "your smoothed action", (B, ACT))
        assert_close(got, want, 1e-6, f"your smoothed target actions (noise_clip {noise_clip})", diagnoses=[
            ((pi_next + noise).clamp(-1, 1), "clip the NOISE to [-noise_clip, noise_clip] before adding it"),
            (pi_next + noise.clamp(-noise_clip, noise_clip), "clip the result to the action range [-1, 1]"),
            ((pi_next.clamp(-1, 1) + noise).clamp(-noise_clip, noise_clip),
             "clip the noise to +-noise_clip and the action to +-1, not the other way round"),
            ((pi_next + noise.clamp(-0.5, 0.5)).clamp(-1, 1), "use the noise_clip you are given, not 0.5"),
            (pi_next.clamp(-1, 1), "add the clipped noise: this is the target action without smoothing"),
        ])


def _test_smoothing_in_target(f, rng: np.random.Generator) -> None:
    cfg = TD3Config(**SMALL)
    agent = TD3(OBS, ACT, cfg, seed=int(rng.integers(1 << 30)))
    b = _batch(rng)
    state = agent.generator.get_state()
    noise = torch.randn(b["act"].shape, generator=agent.generator) * cfg.policy_noise
    agent.generator.set_state(state)
    want_y = td3_target(agent, b)  # the library's TD3, same noise
    with torch.no_grad():
        next_act = _tensor(f(agent.actor_target(b["next_obs"]), noise.clone(), cfg.noise_clip), "your smoothed action",
                           (B, ACT))
        y = clipped_double_q_target(b["rew"], b["terminated"], agent.critic_target(b["next_obs"], next_act), cfg.gamma)
    assert_close(y, want_y, 1e-5, "the TD3 target built with your smoothed actions")


# -- 07.3 the critic loss ------------------------------------------------------------------
def _test_critic_loss(f, rng: np.random.Generator) -> None:
    for n in (B, 5, 1):
        q = torch.as_tensor(rng.normal(0, 1, (2, n)), dtype=torch.float32).requires_grad_(True)
        y = torch.as_tensor(rng.normal(0, 1, n), dtype=torch.float32)
        loss = f(q, y.clone())
        got = _tensor(loss, "your critic loss", ())
        with torch.no_grad():
            want = critic_loss(q, y)
            assert_close(got, want, 1e-5, f"your critic loss on a batch of {n}", diagnoses=[
                ((q - y).pow(2).mean(), "average over the batch, but ADD the two critics' losses (each learns on its own)"),
                ((q - y).pow(2).sum(), "average over the batch: the loss should not grow with the batch size"),
                ((q - y).abs().mean(1).sum(), "square the errors"),
                ((q[0] - y).pow(2).mean(), "train BOTH critics: add the second critic's loss"),
            ])
        requires_graph(loss, "your critic loss")
        (grad,) = torch.autograd.grad(loss, q)
        assert_close(grad, 2 * (q - y).detach() / n, 1e-5, "the gradient of your critic loss with respect to q",
                     hint="the gradient must reach q: compute the loss from q itself, with torch operations")


# -- 07.4 the actor loss -------------------------------------------------------------------
def _test_actor_loss(f, rng: np.random.Generator) -> None:
    agent = TD3(OBS, ACT, TD3Config(**SMALL), seed=int(rng.integers(1 << 30)))
    obs = _batch(rng)["obs"]
    critic_before = {k: v.clone() for k, v in agent.critic.state_dict().items()}
    loss = f(agent.critic, agent.actor, obs.clone())
    got = _tensor(loss, "your actor loss", ())
    with torch.no_grad():
        q = agent.critic(obs, agent.actor(obs))
    assert_close(got, deterministic_actor_loss(agent.critic, agent.actor, obs).detach(), 1e-5, "your actor loss",
                 diagnoses=[
              (q[0].mean(), "the actor MAXIMISES Q: its loss is MINUS the mean of Q_1(s, pi(s))"),
              (-q.mean(), "TD3's actor follows the FIRST critic only: -Q_1(s, pi(s)), not the mean of both"),
              (-q.min(0).values.mean(), "TD3's actor follows Q_1 alone, not the min of both critics"),
              (-q[1].mean(), "use the first critic, Q_1 (index 0)"),
                 ])
    requires_graph(loss, "your actor loss")
    actor_params = list(agent.actor.parameters())
    grads = torch.autograd.grad(loss, actor_params, allow_unused=True)
    if any(g is None for g in grads):
        raise Wrong("no gradient of your actor loss reaches the actor: evaluate Q at pi(s) itself, not at a "
                    "detached copy or one computed under torch.no_grad()")
    want = torch.autograd.grad(deterministic_actor_loss(agent.critic, agent.actor, obs), actor_params)
    assert_close(torch.cat([g.flatten() for g in grads]), torch.cat([g.flatten() for g in want]), 1e-5,
                 "the gradient of your actor loss with respect to the actor's weights")
    for k, v in agent.critic.state_dict().items():
        if not torch.equal(v, critic_before[k]):
            raise Wrong("your actor loss changed the critic's weights: only compute the loss here, no optimiser step")


# -- 07.5 the Polyak update ----------------------------------------------------------------
def _test_polyak(f, rng: np.random.Generator) -> None:
    g = torch.Generator().manual_seed(int(rng.integers(1 << 30)))
    for tau in (0.005, 0.3, 1.0):
        online = DenseMLP(6, 2, (8, 8), True, g)
        target = DenseMLP(6, 2, (8, 8), True, g).requires_grad_(False)
        want, online_before = copy.deepcopy(target), copy.deepcopy(online)
        polyak_(want, online, tau)
        tensors = [p for p in target.parameters()]
        f(target, online, tau)
        if [p for p in target.parameters()] != tensors or any(
                a.data_ptr() != b.data_ptr() for a, b in zip(target.parameters(), tensors)):
            raise Wrong("update the target's weights IN PLACE (p.mul_(...).add_(...), p.copy_(...) or torch.lerp "
                        "with out=), inside torch.no_grad(): the optimiser and the rest of the agent hold these tensors")
        for (name, p), w, o_before, o in zip(target.named_parameters(), want.parameters(), online_before.parameters(),
                                             online.parameters()):
            if p.requires_grad or p.grad_fn is not None:
                raise Wrong("your Polyak update made the target's weights part of the autograd graph: wrap it in "
                            "`with torch.no_grad():`")
            if not torch.equal(o, o_before):
                raise Wrong("your Polyak update changed the ONLINE network: only the target moves")
            assert_close(p.detach().flatten(), w.flatten(), 1e-6,
                         f"your target weights {name} after one update (tau {tau})",
                         diagnoses=[(o.detach().flatten(), "average, do not copy: (1 - tau) target + tau online")])


def _test_polyak_direction(f, rng: np.random.Generator) -> None:
    """tau is small: the target moves a little towards the online net (a direct test of the order)."""
    net_t, net_o = torch.nn.Linear(2, 2), torch.nn.Linear(2, 2)
    with torch.no_grad():
        for p in net_t.parameters():
            p.zero_()
        for p in net_o.parameters():
            p.fill_(1.0)
    net_t.requires_grad_(False)
    f(net_t, net_o, 0.01)
    got = torch.cat([p.detach().flatten() for p in net_t.parameters()])
    assert_close(got, torch.full_like(got, 0.01), 1e-7,
                 "a target of zeros after one update towards an online net of ones "
                 "(tau 0.01)", diagnoses=[(torch.full_like(got, 0.99), "tau is small: the TARGET moves a little towards the "
                                    "online net, (1 - tau) target + tau online"),
                                   (torch.ones_like(got), "average, do not copy: (1 - tau) target + tau online")])


# -- 07.6 the update step ------------------------------------------------------------------
GROUPS = ("critic", "actor", "critic_target", "actor_target")


def _first_difference(mine: TD3, lib: TD3) -> str | None:
    for group in GROUPS:
        for (name, a), b in zip(getattr(mine, group).state_dict().items(), getattr(lib, group).state_dict().values()):
            if a.shape != b.shape or not torch.allclose(a, b, atol=1e-5, rtol=1e-4):
                return f"{group}.{name}"
    return None


def _update_hint(where: str, step: int, delay: int, actor_step: bool) -> str:
    group = where.split(".")[0]
    if group == "critic":
        return ("the critic step differs: y from td3_target's recipe under torch.no_grad() (the smoothing noise drawn "
                "as torch.randn(act.shape, generator=agent.generator) * policy_noise, before anything else random), "
                "then critic_loss(agent.critic(obs, act), y), zero_grad, backward, step")
    if group == "actor":
        return (f"the actor should change only when agent.updates (after adding 1) is a multiple of policy_delay "
                f"({delay}); update {step} {'is' if actor_step else 'is not'} one. Step only the actor's optimiser, "
                "after zero_grad, with the gradient of your actor loss")
    return ("the target networks move by Polyak averaging (with cfg.tau) right after each actor step, "
            f"and only then; update {step} {'is' if actor_step else 'is not'} an actor step")


def _move_online_from_targets(agents, rng: np.random.Generator) -> None:
    """Move the online actor and critics away from their targets, the same way in each agent, as
    some updates would: in a new TD3 the targets are exact copies, so an update whose target read
    agent.actor or agent.critic would give the right numbers."""
    with torch.no_grad():
        for group in ("actor", "critic"):
            for params in zip(*(getattr(agent, group).parameters() for agent in agents)):
                noise = torch.from_numpy(rng.normal(0.0, 0.05, params[0].shape)).to(params[0].dtype)
                for p in params:
                    p.add_(noise)


# typical mistakes of the target, each found by replaying it from the agent before the update
_TARGET_MISTAKES = {
    "online actor": "the target action a' comes from the TARGET actor, agent.actor_target(next_obs), not agent.actor "
                    "(in a new agent the two are copies, but they part as soon as the actor learns)",
    "online critic": "the target's Q values come from the TARGET critics, agent.critic_target(next_obs, a'), not "
                     "agent.critic (in a new agent they are copies, but they part as soon as the critics learn)",
    "default gamma": "discount by agent.cfg.gamma ({gamma:g} here), not 0.99",
    "default policy noise": "scale the smoothing noise by agent.cfg.policy_noise ({policy_noise:g} here), not 0.2",
    "default noise clip": "clip the smoothing noise to agent.cfg.noise_clip ({noise_clip:g} here), not 0.5",
}


def _target_mistake(mine: TD3, before: TD3, batch: dict[str, np.ndarray]) -> str | None:
    """Which of the typical target mistakes, replayed on a copy of ``before`` (the agent before
    the update), gives the critic weights ``mine`` has; None when none does."""
    for bug, hint in _TARGET_MISTAKES.items():
        replay = copy.deepcopy(before)
        _buggy_update(bug)(replay, {k: v.copy() for k, v in batch.items()})
        if all(torch.allclose(a, b, atol=1e-6, rtol=1e-5)
               for a, b in zip(mine.critic.state_dict().values(), replay.critic.state_dict().values())):
            c = before.cfg
            return hint.format(gamma=c.gamma, policy_noise=c.policy_noise, noise_clip=c.noise_clip)
    return None


def _test_update(f, rng: np.random.Generator) -> None:
    for delay in (2, 3):
        # a large tau: a missing Polyak step shows at once; gamma and the smoothing noise off the defaults
        cfg = TD3Config(**SMALL, policy_delay=delay, tau=0.5, gamma=0.9, policy_noise=0.3, noise_clip=0.4)
        seed = int(rng.integers(1 << 30))
        mine, lib = TD3(OBS, ACT, cfg, seed), TD3(OBS, ACT, cfg, seed)
        _move_online_from_targets((mine, lib), rng)
        for step in range(1, 2 * delay + 2):
            batch = _numpy_batch(rng)
            before = copy.deepcopy(lib)
            want = td3_update(lib, {k: v.copy() for k, v in batch.items()})
            info = f(mine, {k: v.copy() for k, v in batch.items()})
            if mine.updates != lib.updates:
                raise Wrong(f"after {step} update(s) agent.updates is {mine.updates}, expected {lib.updates}: add 1 "
                            "once per call, before deciding whether this is an actor step")
            where = _first_difference(mine, lib)
            if where is not None:
                mistake = _target_mistake(mine, before, batch) if where.startswith("critic.") else None
                raise Wrong(f"after update {step} (policy_delay {delay}) your agent's {where} differs from the "
                            f"library's TD3 started from the same weights: "
                            + (f"the critic step differs: {mistake}" if mistake
                               else _update_hint(where, step, delay, step % delay == 0)))
            if not isinstance(info, dict) or "critic_loss" not in info:
                raise Wrong(f"return a dict with at least 'critic_loss' (a float), got {info!r:.80}")
            assert_close(as_array(info["critic_loss"], (), "info['critic_loss']"), want["critic_loss"], 1e-4,
                         f"info['critic_loss'] of update {step}")


# -- 07.7 an agent of your own -------------------------------------------------------------
def _own_class(cls) -> None:
    if not isinstance(cls, type):
        raise Wrong(f"answer with the class itself (MyTD3), not {type(cls).__name__}")
    if issubclass(cls, TD3) and cls is not TD3:
        raise Wrong("MyTD3 must be your own class (class MyTD3(nn.Module)), not a subclass of the library's TD3")


def _build(cls, cfg: TD3Config, seed: int = 0):
    try:
        return cls(OBS, ACT, cfg, seed=seed)
    except TypeError as e:
        raise Wrong(f"MyTD3(obs_dim, act_dim, cfg, seed=0) raised TypeError: {e}: keep that signature") from None


def _test_agent_parts(cls, rng: np.random.Generator) -> None:
    _own_class(cls)
    cfg = TD3Config(**SMALL, lr=1e-3)  # not the default sizes or learning rate: the answer must use cfg's
    agent = _build(cls, cfg, seed=int(rng.integers(1 << 30)))
    try:
        check_agent(agent, OBS, ACT)
    except AgentError as e:
        raise Wrong(str(e)) from None
    lib = TD3(OBS, ACT, cfg)
    for name in ("actor", "critic"):
        mine_shapes = {k: tuple(v.shape) for k, v in getattr(agent, name).state_dict().items()}
        lib_shapes = {k: tuple(v.shape) for k, v in getattr(lib, name).state_dict().items()}
        if mine_shapes != lib_shapes:
            raise Wrong(f"self.{name}'s layers are not those cfg asks for (cfg.hidden {cfg.hidden}, cfg.dense "
                        f"{cfg.dense}): build it from cfg.hidden and cfg.dense, not sizes of your own")
    for online, target in (("actor", "actor_target"), ("critic", "critic_target")):
        net, tnet = getattr(agent, online, None), getattr(agent, target, None)
        if not isinstance(tnet, torch.nn.Module):
            raise Wrong(f"MyTD3 needs self.{target}, a slow copy of self.{online} (copy.deepcopy)")
        if tnet is net or any(a is b for a, b in zip(tnet.parameters(), net.parameters())):
            raise Wrong(f"self.{target} shares weights with self.{online}: make it a copy (copy.deepcopy)")
        if any(p.requires_grad for p in tnet.parameters()):
            raise Wrong(f"self.{target}'s weights require gradients: .requires_grad_(False) on the copy "
                        "(targets learn only by Polyak averaging)")
        for (name, a), b in zip(net.state_dict().items(), tnet.state_dict().values()):
            if not torch.equal(a, b):
                raise Wrong(f"self.{target} starts different from self.{online} ({name}): copy it after building it")
    if not isinstance(agent.critic, QEnsemble) or agent.critic.n != 2:
        raise Wrong("TD3 has TWO critics: self.critic = nets.QEnsemble(2, obs_dim, act_dim, cfg.hidden, cfg.dense, g)")
    for name, net in (("actor", agent.actor), ("critic", agent.critic)):
        opt = agent.optimizers.get(name)
        if opt is None:
            raise Wrong(f"self.optimizers needs an {name!r} optimiser (its keys are {sorted(agent.optimizers)})")
        in_opt = {id(p) for group in opt.param_groups for p in group["params"]}
        if in_opt != {id(p) for p in net.parameters()}:
            raise Wrong(f"self.optimizers[{name!r}] must hold exactly self.{name}'s parameters")
        rates = sorted({group["lr"] for group in opt.param_groups})
        if rates != [cfg.lr]:
            raise Wrong(f"self.optimizers[{name!r}] learns at lr {', '.join(f'{r:g}' for r in rates)}, but cfg.lr is "
                        f"{cfg.lr:g}: build it as adam(params, cfg.lr)")


def _test_agent_acts(cls, rng: np.random.Generator) -> None:
    _own_class(cls)
    cfg = TD3Config(**SMALL, exploration_noise=0.2)
    agent = _build(cls, cfg, seed=int(rng.integers(1 << 30)))
    _move_online_from_targets((agent,), rng)  # in a new agent actor_target is a copy of the actor
    obs = rng.normal(0, 0.1, OBS).astype(np.float32)
    det = np.asarray(agent.act(obs, deterministic=True), np.float64)
    again = np.asarray(agent.act(obs.copy(), deterministic=True), np.float64)
    assert_close(again, det, 1e-7, "a second deterministic action for the same observation",
                 hint="deterministic=True means no exploration noise")
    with torch.no_grad():
        pi = agent.actor(torch.as_tensor(obs).unsqueeze(0))[0].numpy()
        slow = agent.actor_target(torch.as_tensor(obs).unsqueeze(0))[0].numpy()
    assert_close(det, pi, 1e-6, "your deterministic action", hint="deterministic=True returns pi(s), the actor's output",
                 diagnoses=[(slow, "act with self.actor, the policy that learns, not self.actor_target (its slow "
                                   "copy, only for building targets)")])
    noisy = np.array([agent.act(obs) for _ in range(400)], np.float64)
    if np.any(np.abs(noisy) > 1.0):
        raise Wrong(f"an exploring action left [-1, 1] ({noisy.min():.3f} .. {noisy.max():.3f}): clip it")
    inside = np.abs(det) < 0.5
    spread = float((noisy - det)[:, inside].std())
    if not 0.17 <= spread <= 0.23:
        raise Wrong(f"your exploring actions spread by {spread:.3f} around pi(s); with exploration_noise 0.2 they "
                    "should spread by 0.2: add cfg.exploration_noise * N(0, 1) noise (torch.randn with the agent's "
                    "generator) when not deterministic")


BANDIT_OBS, BANDIT_ACT = 3, 2


def _bandit_batch(rng: np.random.Generator, n: int) -> dict[str, np.ndarray]:
    """One-step episodes: reward -|a - a*(s)|^2 with a*(s) = 0.6 tanh(s[:2]); every step terminal."""
    obs = rng.normal(0, 1, (n, BANDIT_OBS)).astype(np.float32)
    act = rng.uniform(-1, 1, (n, BANDIT_ACT)).astype(np.float32)
    rew = -((act - 0.6 * np.tanh(obs[:, :BANDIT_ACT])) ** 2).sum(1)
    return {"obs": obs, "act": act, "rew": rew.astype(np.float32), "next_obs": obs.copy(),
            "terminated": np.ones(n, np.float32)}


def _test_agent_learns(cls, rng: np.random.Generator) -> None:
    """A one-step problem with a known best action: the agent's own update must find it."""
    _own_class(cls)
    cfg = TD3Config(hidden=(64, 64), batch_size=64, lr=3e-3, policy_delay=1)
    try:
        agent = cls(BANDIT_OBS, BANDIT_ACT, cfg, seed=int(rng.integers(1 << 30)))
    except TypeError as e:
        raise Wrong(f"MyTD3(obs_dim, act_dim, cfg, seed=0) raised TypeError: {e}: keep that signature") from None
    data = _bandit_batch(rng, 4096)
    for _ in range(500):
        idx = rng.integers(0, 4096, 64)
        agent.update({k: v[idx] for k, v in data.items()})
    test = rng.normal(0, 1, (64, BANDIT_OBS)).astype(np.float32)
    acts = np.array([agent.act(s, deterministic=True) for s in test])
    err = float(np.sqrt(((acts - 0.6 * np.tanh(test[:, :BANDIT_ACT])) ** 2).mean()))
    if err > 0.15:
        raise Wrong(f"after 500 of its own updates on a one-step problem with a known best action your agent is "
                    f"off by {err:.2f} (rms; a learning TD3 gets within 0.1): does update() use your update step, "
                    "and does act() use self.actor?")


# -- 07.8 the trained agent ----------------------------------------------------------------
@lru_cache(maxsize=1)
def _bar_collector():
    from realant_edu.rl.collect import EnvCollector
    from realant_edu.rl.train import make_env

    return EnvCollector(make_env(TD3_LESSON.train))


def _test_trained(agent, rng: np.random.Generator) -> None:
    from realant_edu.course import FAST

    if isinstance(agent, type):
        raise Wrong("answer with your TRAINED agent (run.agent), not its class")
    if isinstance(agent, TD3) or type(agent).__module__.startswith("realant_edu."):
        # the lesson trained the library's TD3 because MyTD3 has not passed 07.7 yet
        raise NotImplementedError(f"this is the library's {type(agent).__name__}: pass 07.7, then train your MyTD3")
    try:
        check_agent(agent, OBS, ACT)
    except AgentError as e:
        raise Wrong(str(e)) from None
    if FAST:
        print(f"fast mode (REALANT_FAST=1): the bar ({TD3_LESSON.bar.min_return:g}) is checked in full mode only, "
              "where the agent trains for real")
        return
    bar = TD3_LESSON.bar
    returns = bar.returns(agent, _bar_collector())
    print(f"your trained agent's mean return over the bar's {bar.episodes} episodes: {returns.mean():.0f} "
          f"(the bar: {bar.min_return:g})")
    if returns.mean() < bar.min_return:
        raise Wrong(f"your trained agent's mean return over the bar's {bar.episodes} deterministic episodes is "
                    f"{returns.mean():.0f} (each: {', '.join(f'{r:.0f}' for r in returns)}); the bar is "
                    f"{bar.min_return:g}: {bar.meaning}. Did training run in full mode to the end? If it did, look "
                    "at its learning curve, and at your update step's info['critic_loss']")


def _untrained(seed: int = 0):
    """An untrained agent that, to the bar, looks like a student's MyTD3 (a class of its own)."""
    own = type("MyTD3", (torch.nn.Module,), {k: v for k, v in vars(TD3).items() if k not in ("__dict__", "__weakref__")})
    own.__module__ = "__main__"
    return own(OBS, ACT, TD3Config(**TD3_LESSON.agent), seed)


def _buggy_agent(bug: str):
    """A class like MyTD3 with one typical mistake (the agent's wrong answers)."""

    def __init__(self, obs_dim, act_dim, cfg=TD3Config(), seed=0):
        TD3.__init__(self, obs_dim, act_dim, replace(cfg, hidden=TD3Config().hidden) if bug == "own sizes" else cfg,
                     seed)
        self.cfg = cfg
        if bug == "shared target":
            self.actor_target = self.actor
        if bug == "target requires grad":
            self.critic_target.requires_grad_(True)
        if bug == "default lr":
            for opt in self.optimizers.values():
                for group in opt.param_groups:
                    group["lr"] = TD3Config().lr

    def act(self, obs, deterministic=False):
        if bug == "acts with the target":
            with torch.no_grad():
                a = self.actor_target(torch.as_tensor(obs, dtype=torch.float32).unsqueeze(0))[0]
                if not deterministic:
                    a = a + self.cfg.exploration_noise * torch.randn(a.shape, generator=self.generator)
                return a.clamp(-1.0, 1.0).numpy()
        a = TD3.act(self, obs, deterministic=False if bug == "always explores" else deterministic)
        return a

    body = {k: v for k, v in vars(TD3).items() if k not in ("__dict__", "__weakref__")}
    body.update(__init__=__init__, act=act)
    return type("MyTD3", (torch.nn.Module,), body)


def _buggy_update(bug: str):
    """td3_update with one typical mistake (the update step's wrong answers)."""

    def update(agent, batch):
        b, c = {k: torch.from_numpy(v) for k, v in batch.items()}, agent.cfg
        actor_t = agent.actor if bug == "online actor" else agent.actor_target
        critic_t = agent.critic if bug == "online critic" else agent.critic_target
        with torch.no_grad():
            noise = torch.randn(b["act"].shape, generator=agent.generator) * (
                0.2 if bug == "default policy noise" else c.policy_noise)
            next_act = smoothed_target_action(actor_t(b["next_obs"]), noise,
                                              0.5 if bug == "default noise clip" else c.noise_clip)
            if bug == "no smoothing":
                next_act = actor_t(b["next_obs"])
            y = clipped_double_q_target(b["rew"], b["terminated"], critic_t(b["next_obs"], next_act),
                                        0.99 if bug == "default gamma" else c.gamma)
        loss = critic_loss(agent.critic(b["obs"], b["act"]), y)
        if bug != "no zero_grad":
            agent.optimizers["critic"].zero_grad()
        loss.backward()
        agent.optimizers["critic"].step()
        agent.updates += 1
        if bug == "no delay" or agent.updates % c.policy_delay == 0:
            actor_loss = deterministic_actor_loss(agent.critic, agent.actor, b["obs"])
            agent.optimizers["actor"].zero_grad()
            actor_loss.backward(inputs=list(agent.actor.parameters()))
            agent.optimizers["actor"].step()
            if bug != "no polyak":
                polyak_(agent.actor_target, agent.actor, c.tau)
                polyak_(agent.critic_target, agent.critic, c.tau)
        return {"critic_loss": loss.item()}

    return update


register(
    Exercise(
        id="l07_td3_target",
        title="the clipped double-Q target",
        reference=clipped_double_q_target,
        tests=[_test_target],
        wrong_answers=[
            WrongAnswer(lambda r, d, q, g: r + g * (1 - d) * q.mean(0), "not their mean"),
            WrongAnswer(lambda r, d, q, g: r + g * q.min(0).values, "(1 - terminated)"),
            WrongAnswer(lambda r, d, q, g: r + 0.99 * (1 - d) * q.min(0).values, "the gamma you are given"),
        ],
        points=2,
    ),
    Exercise(
        id="l07_smoothing",
        title="target policy smoothing",
        reference=smoothed_target_action,
        tests=[_test_smoothing_clips, _test_smoothing_in_target],
        timeout_s=120.0,  # the first TD3 built in a process warms torch up (seconds on a busy machine)
        wrong_answers=[
            WrongAnswer(lambda a, n, c: (a + n).clamp(-1, 1), "clip the NOISE"),
            WrongAnswer(lambda a, n, c: (a + n.clamp(-0.5, 0.5)).clamp(-1, 1), "noise_clip you are given"),
            WrongAnswer(lambda a, n, c: a.clamp(-1, 1), "without smoothing"),
        ],
    ),
    Exercise(
        id="l07_critic_loss",
        title="the critic loss of both critics",
        reference=critic_loss,
        tests=[_test_critic_loss],
        wrong_answers=[
            WrongAnswer(lambda q, y: (q - y).pow(2).mean(), "ADD the two critics"),
            WrongAnswer(lambda q, y: torch.tensor((q - y).pow(2).mean(1).sum().item()), ".item()"),
            WrongAnswer(lambda q, y: (q.detach() - y).pow(2).mean(1).sum(), ".detach()"),
            WrongAnswer(lambda q, y: (q - y).pow(2).sum(), "grow with the batch size"),
        ],
    ),
    Exercise(
        id="l07_actor_loss",
        title="the deterministic actor loss through Q_1",
        reference=deterministic_actor_loss,
        tests=[_test_actor_loss],
        timeout_s=60.0,
        wrong_answers=[
            WrongAnswer(lambda critic, actor, obs: critic(obs, actor(obs))[0].mean(), "MAXIMISES Q"),
            WrongAnswer(lambda critic, actor, obs: -critic(obs, actor(obs)).mean(), "FIRST critic only"),
            WrongAnswer(lambda critic, actor, obs: -critic(obs, actor(obs).detach())[0].mean(), "reaches the actor"),
        ],
    ),
    Exercise(
        id="l07_polyak",
        title="the Polyak update of a target network",
        reference=polyak_,
        tests=[_test_polyak, _test_polyak_direction],
        timeout_s=60.0,
        wrong_answers=[
            WrongAnswer(lambda t, o, tau: polyak_(t, o, 1 - tau), "tau is small"),
            WrongAnswer(lambda t, o, tau: t.load_state_dict(o.state_dict()), "average, do not copy"),
        ],
    ),
    Exercise(
        id="l07_update",
        title="one TD3 update step",
        reference=td3_update,
        forbidden=(td3_target, TD3.update, TD3.target),
        tests=[_test_update],
        timeout_s=120.0,
        points=3,
        wrong_answers=[
            WrongAnswer(_buggy_update("no smoothing"), "the critic step differs"),
            WrongAnswer(_buggy_update("no delay"), "only when agent.updates"),
            WrongAnswer(_buggy_update("no polyak"), "Polyak averaging (with cfg.tau)"),
            WrongAnswer(_buggy_update("online actor"), "the TARGET actor, agent.actor_target"),
            WrongAnswer(_buggy_update("online critic"), "the TARGET critics, agent.critic_target"),
            WrongAnswer(_buggy_update("default gamma"), "agent.cfg.gamma (0.9 here)"),
            WrongAnswer(_buggy_update("default policy noise"), "agent.cfg.policy_noise (0.3 here)"),
            WrongAnswer(_buggy_update("default noise clip"), "agent.cfg.noise_clip (0.4 here)"),
        ],
    ),
    Exercise(
        id="l07_agent",
        title="an agent of your own: MyTD3",
        reference=TD3,
        forbidden=(TD3.__init__, TD3.act, TD3.update),
        tests=[_test_agent_parts, _test_agent_acts, _test_agent_learns],
        timeout_s=180.0,
        points=3,
        wrong_answers=[
            WrongAnswer(_buggy_agent("shared target"), "shares weights"),
            WrongAnswer(_buggy_agent("target requires grad"), "require gradients"),
            WrongAnswer(_buggy_agent("always explores"), "no exploration noise"),
            WrongAnswer(_buggy_agent("acts with the target"), "not self.actor_target"),
            WrongAnswer(_buggy_agent("own sizes"), "build it from cfg.hidden and cfg.dense"),
            WrongAnswer(_buggy_agent("default lr"), "adam(params, cfg.lr)"),
        ],
    ),
    Exercise(
        id="l07_trained",
        title="your trained TD3 passes the bar",
        reference=None,
        trained=True,  # benchmarks/bench_lesson_bar.py shows the library's TD3 passing
        tests=[_test_trained],
        timeout_s=300.0,
        points=3,
        wrong_answers=[WrongAnswer(_untrained(), "the bar is")],
    ),
)

from realant_edu.course.exercises import lesson07_bugs  # noqa: E402,F401 (registers 07.9-07.12)
