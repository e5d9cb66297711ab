"""Lesson 08 (SAC and REDQ): the squashed Gaussian's log-probability, the soft target, the
temperature loss and SAC's update step; then REDQ's random subset, its ensemble target and
its update step. The student's SAC and REDQ are assembled from these and trained.

References are the library's own functions in :mod:`realant_edu.rl.nets`,
:mod:`realant_edu.rl.sac` and :mod:`realant_edu.rl.redq`; the update steps are compared
with the library's weight for weight, from the same weights and generator.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, assert_close, register, requires_graph
from realant_edu.course.exercises.lesson07 import ACT, OBS, SMALL, B, _batch, _numpy_batch, _tensor
from realant_edu.rl.nets import polyak_, squashed_gaussian_log_prob
from realant_edu.rl.redq import REDQ, REDQConfig, redq_batch_target, redq_update, sample_subset
from realant_edu.rl.sac import SAC, SACConfig, sac_target, sac_update, soft_actor_loss, soft_target, temperature_loss
from realant_edu.rl.td3 import critic_loss


def _naive_log_prob(u, mu, std):
    """log N - log(1 - tanh(u)^2) written directly: exact, but -inf once tanh(u) rounds to 1."""
    log_normal = -0.5 * ((u - mu) / std) ** 2 - torch.log(std) - 0.5 * math.log(2 * math.pi)
    return (log_normal - torch.log(1 - torch.tanh(u) ** 2)).sum(-1)


# -- 08.1 the squashed Gaussian's log-probability -----------------------------------------
def _test_log_prob(f, rng: np.random.Generator) -> None:
    for scale, label in ((1.0, "moderate u"), (3.0, "u up to about 9")):
        mu = torch.as_tensor(rng.normal(0, scale, (B, ACT)), dtype=torch.float32)
        std = torch.as_tensor(np.exp(rng.uniform(-2, 0.5, (B, ACT))), dtype=torch.float32)
        u = mu + std * torch.as_tensor(rng.normal(0, 1, (B, ACT)), dtype=torch.float32)
        want = squashed_gaussian_log_prob(u, mu, std)
        got = f(u.clone(), mu.clone(), std.clone())
        if isinstance(got, torch.Tensor) and got.shape == (B, ACT):
            raise Wrong(f"your log-probability has shape {tuple(got.shape)}: sum over the {ACT} action dimensions, "
                        "pi(a|s) is one density over the whole action vector")
        log_normal = (-0.5 * ((u - mu) / std) ** 2 - std.log() - 0.5 * math.log(2 * math.pi)).sum(-1)
        corr = (2 * (math.log(2.0) - u - torch.nn.functional.softplus(-2 * u))).sum(-1)
        assert_close(_tensor(got,
                     "your log pi(a|s)", (B,)), want, 2e-3 * scale, f"your log pi(a|s) ({label})", diagnoses=[
            (_naive_log_prob(u, mu, std), "log(1 - tanh(u)^2) loses its digits as |u| grows (tanh(u) rounds to 1): "
                                          "use the stable form 2 (log 2 - u - softplus(-2u))"),
            (log_normal, "add the tanh correction: a = tanh(u) squeezes the density, - sum log(1 - tanh(u)^2)"),
            (log_normal + corr, "SUBTRACT log(1 - tanh(u)^2): it is negative, the density of a grows where tanh "
                                "squeezes"),
            ((-0.5 * (u - mu) ** 2 / std - std.log() - 0.5 * math.log(2 * math.pi)).sum(-1) - corr,
             "the Gaussian's exponent is -(u - mu)^2 / (2 std^2): square std"),
            ((-0.5 * ((u - mu) / std) ** 2 - std.log()).sum(-1) - corr, "the Gaussian's log density has the "
                                                                        "constant -log(2 pi) / 2 per dimension"),
        ])
    u = torch.tensor([[20.0, -20.0, 0.0]])
    extreme = f(u, torch.zeros(1, 3), torch.ones(1, 3))
    e = as_array(extreme.detach() if isinstance(extreme, torch.Tensor) else extreme, None, "your log pi at u = +-20")
    if not np.all(np.isfinite(e)):
        raise Wrong("your log pi at u = +-20 is infinite: in float32 tanh(20) is exactly 1 and log(1 - 1) = -inf; "
                    "use the stable form log(1 - tanh(u)^2) = 2 (log 2 - u - softplus(-2u))")
    assert_close(e.reshape(-1), squashed_gaussian_log_prob(u, torch.zeros(1, 3), torch.ones(1, 3)), 1e-3,
                 "your log pi at u = (20, -20, 0)")


# -- 08.2 the soft target ------------------------------------------------------------------
def _common(rng: np.random.Generator):
    rew = torch.as_tensor(rng.normal(0, 0.1, B), dtype=torch.float32)
    terminated = torch.as_tensor((rng.random(B) < 0.25).astype(np.float32))
    next_log_pi = torch.as_tensor(rng.normal(-4, 2, B), dtype=torch.float32)
    return rew, terminated, next_log_pi


def _test_soft_target(f, rng: np.random.Generator) -> None:
    for alpha, gamma, m in ((0.2, 0.99, 2), (1.0, 0.9, 2), (0.0, 0.99, 2), (0.05, 0.5, 3)):
        rew, d, lp = _common(rng)
        next_q = torch.as_tensor(rng.normal(0, 1, (m, B)), dtype=torch.float32)
        want = soft_target(rew, d, next_q, lp, alpha, gamma)
        got = _tensor(f(rew.clone(), d.clone(), next_q.clone(), lp.clone(), alpha, gamma), "your soft target", (B,))
        qmin = next_q.min(0).values
        assert_close(got, want, 1e-5, f"your SAC target (alpha {alpha}, gamma {gamma}, {m} critics)", diagnoses=[
            (rew + gamma * (1 - d) * (qmin + alpha * lp), "SUBTRACT alpha log pi: log pi is negative for a spread-out "
                                                         "policy, so -alpha log pi is an entropy BONUS"),
            (rew + gamma * (1 - d) * qmin - alpha * lp, "the entropy term belongs to the next state: inside the "
                                                        "discounted, (1 - terminated) part"),
            (rew + gamma * (1 - d) * (next_q.mean(0) - alpha * lp), "SAC also takes the MIN of its critics"),
            (rew + gamma * (1 - d) * (next_q[:2].min(0).values - alpha * lp), "the min over ALL the critics given"),
            (rew + gamma * (1 - d) * qmin, "add the entropy term, - alpha log pi(a'|s')"),
        ])


# -- 08.3 the temperature loss -------------------------------------------------------------
def _test_temperature_loss(f, rng: np.random.Generator) -> None:
    for log_alpha0, target in ((math.log(0.05), -8.0), (math.log(2.0), -3.0), (0.0, 1.5)):
        log_alpha = torch.tensor(log_alpha0, requires_grad=True)
        log_pi = torch.as_tensor(rng.normal(-5, 3, B), dtype=torch.float32).requires_grad_(True)
        loss = f(log_alpha, log_pi, target)
        want = temperature_loss(log_alpha, log_pi, target).detach()
        assert_close(_tensor(loss, "your temperature loss", ()), want, 1e-5,
                     f"your temperature loss (alpha {math.exp(log_alpha0):.3g}, target entropy {target})", diagnoses=[
                  ((log_alpha * (log_pi + target)).mean().detach(), "MINUS: the loss is -log alpha (log pi + target)"),
                  ((-(log_alpha.exp() * (log_pi + target))).mean().detach(),
                   "use log alpha itself, the parameter that learns, not alpha = exp(log alpha)"),
                  ((-(log_alpha * (log_pi - target))).mean().detach(), "ADD the target entropy: log pi + target"),
                     ])
        requires_graph(loss, "your temperature loss")
        g_alpha, g_pi = torch.autograd.grad(loss, (log_alpha, log_pi), allow_unused=True)
        if g_alpha is None:
            raise Wrong("no gradient of your temperature loss reaches log_alpha: compute it from log_alpha")
        if g_pi is not None and float(g_pi.abs().max()) > 0:
            raise Wrong("your temperature loss sends gradient into log pi (the actor): detach log_pi, the temperature "
                        "loss must only move alpha")
        assert_close(g_alpha, -(log_pi.detach() + target).mean(), 1e-4, "d loss / d log_alpha")


# -- 08.4 SAC's update step ----------------------------------------------------------------
def _compare(mine, lib, step, what, hints: dict[str, str]) -> None:
    """Your agent's weights and log alpha against the library's after an update, group by group
    in the order of ``hints`` (group -> what to look at when that group differs)."""
    for group, hint in hints.items():
        a_sd, b_sd = getattr(mine, group).state_dict(), getattr(lib, group).state_dict()
        for name, b in b_sd.items():
            a = a_sd[name]
            if a.shape != b.shape or not torch.allclose(a, b, atol=1e-5, rtol=1e-4):
                raise Wrong(f"after update {step} your agent's {group}.{name} differs from the library's {what} "
                            f"started from the same weights: " + hint)
    if not torch.allclose(mine.log_alpha, lib.log_alpha, atol=1e-6):
        raise Wrong(f"after update {step} log_alpha is {float(mine.log_alpha):.6f}, expected "
                    f"{float(lib.log_alpha):.6f}: " + _HINTS["alpha"])


def _as_after_some_updates(agents, rng: np.random.Generator) -> None:
    """Move the online critics away from their targets and the temperature away from its
    start, the same way in each agent, as some updates would: in a new agent the critics are
    copies and alpha is cfg.init_alpha, so an answer reading agent.critic or cfg.init_alpha
    would give the right numbers."""
    with torch.no_grad():
        for params in zip(*(agent.critic.parameters() for agent in agents)):
            noise = torch.from_numpy(rng.normal(0.0, 0.05, params[0].shape)).to(params[0].dtype)
            for p in params:
                p.add_(noise)
        shift = float(rng.uniform(0.5, 1.0))
        for agent in agents:
            agent.log_alpha.add_(shift)


def _paired_updates(agent_class, cfg, reference, f, rng: np.random.Generator, updates: int, hints):
    """Your update ``f`` and the library's ``reference`` on two agents started from the same
    weights, on the same batches; after each update checks the count, the weights (``hints(step)``:
    the group -> hint map of :func:`_compare`) and the info dict, and yields (step, info, want)."""
    seed = int(rng.integers(1 << 30))
    mine, lib = agent_class(OBS, ACT, cfg, seed), agent_class(OBS, ACT, cfg, seed)
    _as_after_some_updates((mine, lib), rng)
    for step in range(1, updates + 1):
        batch = _numpy_batch(rng)
        want = reference(lib, {k: v.copy() for k, v in batch.items()})
        info = f(mine, {k: v.copy() for k, v in batch.items()})
        if mine.updates != lib.updates:
            raise Wrong(f"after {step} update(s) agent.updates is {mine.updates}, expected {lib.updates}")
        _compare(mine, lib, step, agent_class.__name__, hints(step))
        if not isinstance(info, dict) or "critic_loss" not in info:
            raise Wrong(f"return a dict with at least 'critic_loss' (a float), got {info!r:.80}")
        yield step, info, want


_HINTS = {
    "critic": ("the critic step differs: the target under torch.no_grad() (a' and log pi(a'|s') SAMPLED from "
               "agent.actor with agent.generator, the target critics, the soft target with alpha = exp(log_alpha) "
               "and gamma = agent.cfg.gamma), then the critic loss, zero_grad, backward, step"),
    "actor": ("the actor step differs: a fresh reparametrised sample a, log pi = agent.actor(obs, "
              "generator=agent.generator) AFTER the target's, the actor loss mean(alpha log pi - Q(s, a)) with alpha "
              "= exp(agent.log_alpha) detached (it learns: not cfg.init_alpha, where it starts), backward only into "
              "the actor's parameters, step"),
    "critic_target": "the target critics move by Polyak averaging (tau) once per update, after the other steps",
    "alpha": ("the temperature step: your temperature loss on the actor step's log pi (detached), zero_grad, "
              "backward, step of optimizers['alpha']"),
}
_SAC_HINTS = {group: _HINTS[group] for group in ("critic", "actor", "critic_target")}


def _test_sac_update(f, rng: np.random.Generator) -> None:
    # a large tau: a missing Polyak step shows at once; gamma off the default: a hard-coded 0.99 shows
    cfg = SACConfig(**SMALL, init_alpha=0.2, tau=0.5, gamma=0.9)
    for step, info, want in _paired_updates(SAC, cfg, sac_update, f, rng, 3, lambda step: _SAC_HINTS):
        assert_close(as_array(info["critic_loss"], (), "info['critic_loss']"), want["critic_loss"], 1e-4,
                     f"info['critic_loss'] of update {step}", hint="SAC's critic loss has a factor 1/2 (SAC eq. 5)")


# -- 08.5 REDQ's random subset -------------------------------------------------------------
def _test_subset(f, rng: np.random.Generator) -> None:
    g = torch.Generator().manual_seed(int(rng.integers(1 << 30)))
    for _ in range(30):
        idx = as_array(f(4, 3, g), (3,), "your subset of 3 of 4 critics").astype(int).tolist()
        if len(set(idx)) != 3:
            raise Wrong(f"your subset {idx} of 3 of 4 critics repeats a critic: draw WITHOUT replacement")
    for n, m in ((10, 2), (5, 3), (20, 2), (3, 3)):
        seed = int(rng.integers(1 << 30))
        got = f(n, m, torch.Generator().manual_seed(seed))
        idx = as_array(got, (m,), f"your subset of {m} of {n} critics").astype(int)
        if len(set(idx.tolist())) != m:
            raise Wrong(f"your subset {idx.tolist()} of {m} of {n} critics repeats a critic: draw WITHOUT replacement")
        if idx.min() < 0 or idx.max() >= n:
            raise Wrong(f"your subset {idx.tolist()} has an index outside 0..{n - 1}")
        want = sample_subset(n, m, torch.Generator().manual_seed(seed)).numpy()
        if sorted(idx.tolist()) == list(range(m)) and sorted(want.tolist()) != list(range(m)):
            raise Wrong(f"your subset is always the first {m} critics {idx.tolist()}: draw it at random")
        if idx.tolist() != want.tolist():
            raise Wrong(f"your subset {idx.tolist()} (N {n}, M {m}) is valid but is not drawn as "
                        "torch.randperm(n, generator=generator)[:m], which runs must use to repeat exactly "
                        f"(that gives {want.tolist()}); use the generator you are given")
    counts = np.zeros(10)
    g = torch.Generator().manual_seed(int(rng.integers(1 << 30)))
    for _ in range(400):
        counts[as_array(f(10, 2, g), (2,), "your subset").astype(int)] += 1
    if counts.min() < 40:  # each critic is expected 80 times; fewer than 40 is beyond chance
        raise Wrong(f"over 400 draws of 2 of 10 critics some are almost never chosen ({counts.astype(int).tolist()}): "
                    "every critic must be equally likely")


# -- 08.6 REDQ's ensemble target -----------------------------------------------------------
def _redq_target_from_online_critics(agent: REDQ, b, subset) -> torch.Tensor:
    """A typical mistake: the target read from the online critics instead of agent.critic_target."""
    with torch.no_grad():
        next_act, next_log_pi = agent.actor(b["next_obs"], generator=agent.generator)
        q = agent.critic(b["next_obs"], next_act, idx=subset)
        return soft_target(b["rew"], b["terminated"], q, next_log_pi, agent.log_alpha.exp(), agent.cfg.gamma)


def _redq_target_with_initial_alpha(agent: REDQ, b, subset) -> torch.Tensor:
    """A typical mistake: the temperature taken from the config, where it only starts."""
    with torch.no_grad():
        next_act, next_log_pi = agent.actor(b["next_obs"], generator=agent.generator)
        q = agent.critic_target(b["next_obs"], next_act, idx=subset)
        return soft_target(b["rew"], b["terminated"], q, next_log_pi, agent.cfg.init_alpha, agent.cfg.gamma)


def _test_redq_target(f, rng: np.random.Generator) -> None:
    for n, m in ((10, 2), (5, 3)):
        cfg = REDQConfig(**SMALL, n_critics=n, n_target=m, init_alpha=0.1)
        agent = REDQ(OBS, ACT, cfg, seed=int(rng.integers(1 << 30)))
        _as_after_some_updates((agent,), rng)
        b = _batch(rng)
        subset = sample_subset(n, m, agent.generator)
        state = agent.generator.get_state()
        want = redq_batch_target(agent, b, subset)
        agent.generator.set_state(state)
        got = _tensor(f(agent, {k: v.clone() for k, v in b.items()}, subset.clone()), "your REDQ target", (B,))
        agent.generator.set_state(state)
        with torch.no_grad():
            next_act, lp = agent.actor(b["next_obs"], generator=agent.generator)
            all_q = agent.critic_target(b["next_obs"], next_act)
            online = agent.critic(b["next_obs"], next_act)
        alpha, r, d = agent.log_alpha.exp().item(), b["rew"], b["terminated"]
        assert_close(got, want, 1e-5, f"your REDQ target (N {n}, subset {subset.tolist()})", diagnoses=[
            (soft_target(r, d, all_q, lp, alpha, cfg.gamma), "take the min over the sampled SUBSET only "
                                                             "(idx=subset): the min of all N is far too pessimistic"),
            (soft_target(r, d, all_q[:m], lp, alpha, cfg.gamma), "use the sampled indices, not the first M critics"),
            (r + cfg.gamma * (1 - d) * (all_q[subset].mean(0) - alpha * lp), "the MIN over the subset, not the mean"),
            (soft_target(r, d, online[subset], lp, alpha, cfg.gamma), "use the TARGET critics, agent.critic_target"),
            (soft_target(r, d, all_q[subset], lp, 0.0, cfg.gamma), "subtract the entropy term alpha log pi"),
            (soft_target(r, d, all_q[subset], lp, cfg.init_alpha, cfg.gamma),
             "alpha is agent.log_alpha.exp(), which learns: cfg.init_alpha is only where it starts"),
        ])
        if agent.generator.get_state().equal(state):
            raise Wrong("your REDQ target drew nothing from agent.generator: sample a' ~ pi(.|s') with "
                        "agent.actor(next_obs, generator=agent.generator)")


# -- 08.7 REDQ's update step ---------------------------------------------------------------
def _test_redq_update(f, rng: np.random.Generator) -> None:
    cfg = REDQConfig(**SMALL, n_critics=5, n_target=2, policy_delay=2, init_alpha=0.2, tau=0.5, gamma=0.9)

    def hints(step):
        return {"actor": (f"the actor and the temperature learn only when agent.updates is a multiple of policy_delay "
                          f"({cfg.policy_delay}); update {step} {'is' if step % cfg.policy_delay == 0 else 'is not'} "
                          "one. " + _REDQ_ACTOR),
                "critic": _REDQ_CRITIC, "critic_target": _HINTS["critic_target"]}

    for step, info, want in _paired_updates(REDQ, cfg, redq_update, f, rng, 5, hints):
        if step % cfg.policy_delay == 0:  # an actor step
            if not {"alpha", "entropy"} <= set(info):
                raise Wrong(f"on an actor step return 'alpha' and 'entropy' (-mean log pi) too, got {sorted(info)}: "
                            "the lesson plots them")
            assert_close(as_array(info["entropy"], (), "info['entropy']"), want["entropy"], 1e-4, "info['entropy']",
                         hint="the entropy estimate is -mean(log pi) of the actor step's actions")


_REDQ_CRITIC = ("the critic step differs: FIRST the subset (your sample_subset(N, M, agent.generator)), then the "
                "target with it under torch.no_grad() (alpha = exp(log_alpha), gamma = agent.cfg.gamma), then the "
                "loss of ALL N critics, zero_grad, backward, step, and the Polyak update of the target critics after "
                "every critic step")
_REDQ_ACTOR = ("The actor's loss uses the MEAN of all N online critics at the sampled action; alpha = "
               "exp(agent.log_alpha) detached (it learns: not cfg.init_alpha, where it starts); backward only into "
               "the actor's parameters")


# -- wrong answers -------------------------------------------------------------------------
def _misconfigured(update, field: str, value):
    """``update`` run as if ``agent.cfg.<field>`` were ``value``: a step that forgets what that
    field controls (tau 0: no Polyak step; policy_delay 1: no delay)."""

    def wrong(agent, batch):
        kept = getattr(agent.cfg, field)
        setattr(agent.cfg, field, value)
        try:
            return update(agent, batch)
        finally:
            setattr(agent.cfg, field, kept)

    return wrong


def _alpha_from_config(update):
    """``update`` with alpha taken as cfg.init_alpha wherever it appears (target and actor loss),
    the temperature still learning: the mistake of reading the config instead of log_alpha."""

    def wrong(agent, batch):
        kept, start = agent.log_alpha.detach().clone(), math.log(agent.cfg.init_alpha)
        with torch.no_grad():
            agent.log_alpha.fill_(start)
        info = update(agent, batch)
        with torch.no_grad():  # the temperature's step does not depend on its value: keep it
            agent.log_alpha.add_(kept - start)
        return info

    return wrong


def _sac_update_actor_alpha_from_config(agent, batch):
    """SAC's update whose actor loss (only) uses cfg.init_alpha instead of exp(log_alpha)."""
    b = {k: torch.from_numpy(v) for k, v in batch.items()}
    with torch.no_grad():
        next_act, next_log_pi = agent.actor(b["next_obs"], generator=agent.generator)
        y = soft_target(b["rew"], b["terminated"], agent.critic_target(b["next_obs"], next_act), next_log_pi,
                        agent.log_alpha.exp(), agent.cfg.gamma)
    loss = 0.5 * critic_loss(agent.critic(b["obs"], b["act"]), y)
    agent.optimizers["critic"].zero_grad()
    loss.backward()
    agent.optimizers["critic"].step()
    act, log_pi = agent.actor(b["obs"], generator=agent.generator)
    actor_loss = soft_actor_loss(agent.critic(b["obs"], act).min(0).values, log_pi, agent.cfg.init_alpha)
    agent.optimizers["actor"].zero_grad()
    actor_loss.backward(inputs=list(agent.actor.parameters()))
    agent.optimizers["actor"].step()
    alpha_loss = temperature_loss(agent.log_alpha, log_pi, agent.target_entropy)
    agent.optimizers["alpha"].zero_grad()
    alpha_loss.backward()
    agent.optimizers["alpha"].step()
    polyak_(agent.critic_target, agent.critic, agent.cfg.tau)
    agent.updates += 1
    return {"critic_loss": loss.detach(), "actor_loss": actor_loss.detach(), "alpha": agent.cfg.init_alpha,
            "entropy": -log_pi.detach().mean()}


def _reported(update, **changes):
    """``update`` whose returned info is changed by ``changes`` (a value, or None to drop the key)."""

    def wrong(agent, batch):
        info = update(agent, batch)
        for key, change in changes.items():
            if change is None:
                info.pop(key, None)
            else:
                info[key] = change(info[key])
        return info

    return wrong


register(
    Exercise(
        id="l08_log_prob",
        title="log pi(a|s) of the squashed Gaussian",
        reference=squashed_gaussian_log_prob,
        tests=[_test_log_prob],
        points=2,
        wrong_answers=[
            WrongAnswer(lambda u, mu, std: (-0.5 * ((u - mu) / std) ** 2 - std.log() - 0.5 * math.log(2 * math.pi))
                        .sum(-1), "add the tanh correction"),
            WrongAnswer(lambda u, mu, std: (-0.5 * ((u - mu) / std) ** 2 - std.log() - 0.5 * math.log(2 * math.pi)
                                            - torch.log(1 - torch.tanh(u) ** 2)), "sum over the"),
            WrongAnswer(_naive_log_prob, "stable form"),
        ],
    ),
    Exercise(
        id="l08_soft_target",
        title="SAC's soft target",
        reference=soft_target,
        tests=[_test_soft_target],
        wrong_answers=[
            WrongAnswer(lambda r, d, q, lp, a, g: r + g * (1 - d) * (q.min(0).values + a * lp), "SUBTRACT alpha log pi"),
            WrongAnswer(lambda r, d, q, lp, a, g: r + g * (1 - d) * q.min(0).values - a * lp, "belongs to the next"),
            WrongAnswer(lambda r, d, q, lp, a, g: r + g * (1 - d) * (q[:2].min(0).values - a * lp), "ALL the critics"),
        ],
    ),
    Exercise(
        id="l08_temperature_loss",
        title="the temperature loss",
        reference=temperature_loss,
        tests=[_test_temperature_loss],
        wrong_answers=[
            WrongAnswer(lambda la, lp, t: (la * (lp.detach() + t)).mean(), "MINUS"),
            WrongAnswer(lambda la, lp, t: -(la.exp() * (lp.detach() + t)).mean(), "log alpha itself"),
            WrongAnswer(lambda la, lp, t: -(la * (lp + t)).mean(), "detach log_pi"),
        ],
    ),
    Exercise(
        id="l08_sac_update",
        title="one SAC update step",
        reference=sac_update,
        forbidden=(sac_target, SAC.update, SAC.target),
        tests=[_test_sac_update],
        timeout_s=120.0,
        points=3,
        wrong_answers=[
            WrongAnswer(_misconfigured(sac_update, "tau", 0.0), "Polyak averaging"),
            WrongAnswer(_reported(sac_update, critic_loss=lambda v: 2 * v), "factor 1/2"),
            WrongAnswer(_misconfigured(sac_update, "gamma", 0.99), "gamma = agent.cfg.gamma"),
            WrongAnswer(_alpha_from_config(sac_update), "alpha = exp(log_alpha)"),
            WrongAnswer(_sac_update_actor_alpha_from_config, "not cfg.init_alpha"),
        ],
    ),
    Exercise(
        id="l08_subset",
        title="REDQ's random subset of critics",
        reference=sample_subset,
        tests=[_test_subset],
        wrong_answers=[
            WrongAnswer(lambda n, m, g: torch.randint(0, n, (m,), generator=g), "WITHOUT replacement"),
            WrongAnswer(lambda n, m, g: torch.arange(m), "at random"),
            WrongAnswer(lambda n, m, g: torch.randperm(n)[:m], "use the generator you are given"),
        ],
    ),
    Exercise(
        id="l08_redq_target",
        title="REDQ's target over the subset",
        reference=redq_batch_target,
        forbidden=(REDQ.target,),
        tests=[_test_redq_target],
        timeout_s=60.0,
        points=2,
        wrong_answers=[
            WrongAnswer(lambda agent, b, subset: redq_batch_target(agent, b, torch.arange(agent.cfg.n_critics)),
                        "SUBSET only"),
            WrongAnswer(lambda agent, b, subset: redq_batch_target(agent, b, torch.arange(len(subset))),
                        "not the first M"),
            WrongAnswer(_redq_target_from_online_critics, "TARGET critics"),
            WrongAnswer(_redq_target_with_initial_alpha, "cfg.init_alpha is only where it starts"),
        ],
    ),
    Exercise(
        id="l08_redq_update",
        title="one REDQ update step",
        reference=redq_update,
        forbidden=(redq_batch_target, REDQ.update, REDQ.target, sac_update),
        tests=[_test_redq_update],
        timeout_s=120.0,
        points=3,
        wrong_answers=[
            WrongAnswer(_misconfigured(redq_update, "policy_delay", 1), "multiple of policy_delay"),
            WrongAnswer(_reported(redq_update, entropy=None), "'entropy'"),
            WrongAnswer(_misconfigured(redq_update, "gamma", 0.99), "gamma = agent.cfg.gamma"),
            WrongAnswer(_alpha_from_config(redq_update), "alpha = exp(log_alpha)"),
        ],
    ),
)

