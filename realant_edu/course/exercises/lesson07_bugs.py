"""Lesson 07's bug hunt (exercises 07.9 to 07.12): four functions of a TD3 that runs but does
not learn, each with one realistic, silent bug that the student finds and fixes. The lesson's
cells hand out the buggy versions (their ``### BUGGY`` parts, the same as ``_bug`` here); the
tests check the fix by behaviour against the library's named pieces.
"""

from __future__ import annotations

import copy

import numpy as np
import torch

from realant_edu.course.check import Exercise, Wrong, WrongAnswer, as_array, assert_close, register
from realant_edu.course.exercises.lesson07 import ACT, OBS, SMALL, B, _batch, _move_online_from_targets, _tensor
from realant_edu.envs import push_frame
from realant_edu.rl.buffer import store_episode
from realant_edu.rl.td3 import TD3, TD3Config, actor_step, clipped_double_q_target, smoothed_target_action, td3_target


def _episode(rng: np.random.Generator, steps: int, terminal_at: int | None = None):
    """An Episode of ``steps`` transitions of small spaces (obs 5, act 2), cut by the time
    limit, or ended by the MDP at ``terminal_at``."""
    from realant_edu.rl.collect import Episode

    terminated, truncated = np.zeros(steps, bool), np.zeros(steps, bool)
    if terminal_at is None:
        truncated[-1] = True
    else:
        steps = terminal_at + 1
        terminated, truncated = terminated[:steps], truncated[:steps]
        terminated[-1] = True
    f32 = np.float32
    return Episode(rng.normal(size=(steps, 5)).astype(f32), rng.uniform(-1, 1, (steps, 2)).astype(f32),
                   rng.normal(size=steps).astype(f32), rng.normal(size=(steps, 5)).astype(f32), terminated, truncated)


def _test_store_episode(f, rng: np.random.Generator) -> None:
    from realant_edu.rl.buffer import ReplayBuffer

    for ep, label in ((_episode(rng, 6), "an episode cut by the time limit"),
                      (_episode(rng, 6, terminal_at=3), "an episode that really ended (terminated)")):
        buf = ReplayBuffer(5, 2, capacity=16)
        f(buf, ep)
        n = len(ep)
        if len(buf) != n:
            raise Wrong(f"{label} of {n} steps left {len(buf)} transitions in the buffer: store every step once")
        for name in ("obs", "act", "rew", "next_obs"):
            assert_close(getattr(buf, name)[:n], getattr(ep, name), 1e-7, f"the stored {name} of {label}")
        assert_close(buf.terminated[:n], ep.terminated.astype(float), 0.0, f"the stored terminated flags of {label}",
                     diagnoses=[((ep.terminated | ep.truncated).astype(float),
                          "a time-limit TRUNCATION is stored as terminal: the robot did not stop existing when the "
                          "10 s were up, so that step's target must still bootstrap from Q(s', a'); store "
                          "episode.terminated only")])


def _test_bug_target(f, rng: np.random.Generator) -> None:
    agent = TD3(OBS, ACT, TD3Config(**SMALL), seed=int(rng.integers(1 << 30)))
    _move_online_from_targets((agent,), rng)  # in a new agent the targets are copies of the online nets
    b = _batch(rng)
    state = agent.generator.get_state()
    want = td3_target(agent, b)
    agent.generator.set_state(state)
    got = _tensor(f(agent, {k: v.clone() for k, v in b.items()}), "the buggy TD3's target", (B,))
    c = agent.cfg
    agent.generator.set_state(state)
    with torch.no_grad():
        noise = torch.randn(b["act"].shape, generator=agent.generator) * c.policy_noise
        unsmoothed = clipped_double_q_target(b["rew"], b["terminated"],
                                             agent.critic_target(b["next_obs"], agent.actor_target(b["next_obs"])),
                                             c.gamma)
        online_actor = clipped_double_q_target(b["rew"], b["terminated"], agent.critic_target(
            b["next_obs"], smoothed_target_action(agent.actor(b["next_obs"]), noise, c.noise_clip)), c.gamma)
        online_critic = clipped_double_q_target(b["rew"], b["terminated"], agent.critic(
            b["next_obs"], smoothed_target_action(agent.actor_target(b["next_obs"]), noise, c.noise_clip)), c.gamma)
    assert_close(got, want, 1e-5, "the target of the TD3 under repair", diagnoses=[
        (unsmoothed, "the smoothing noise never reaches the critics: the target critics must be evaluated at the "
                     "SMOOTHED target action (target policy smoothing)"),
        (online_actor, "the target action comes from the TARGET actor, agent.actor_target, not agent.actor (in a new "
                       "agent the two are copies, but they part as soon as the actor learns)"),
        (online_critic, "the target's Q values come from the TARGET critics, agent.critic_target, not agent.critic"),
    ])


def _test_bug_actor_step(f, rng: np.random.Generator) -> None:
    seed = int(rng.integers(1 << 30))
    mine, lib = TD3(OBS, ACT, TD3Config(**SMALL), seed), TD3(OBS, ACT, TD3Config(**SMALL), seed)
    other = TD3(OBS, ACT, TD3Config(**SMALL), seed + 1)  # targets that differ from the online critics, as in training
    for agent in (mine, lib):
        agent.critic_target.load_state_dict(other.critic.state_dict())
    through_target = copy.deepcopy(lib)
    obs = _batch(rng)["obs"]
    critic_before = copy.deepcopy(mine.critic.state_dict())
    f(mine, obs.clone())
    actor_step(lib, obs)
    loss = -through_target.critic_target(obs, through_target.actor(obs), idx=torch.tensor([0]))[0].mean()
    through_target.optimizers["actor"].zero_grad()
    loss.backward(inputs=list(through_target.actor.parameters()))
    through_target.optimizers["actor"].step()
    got = torch.cat([p.detach().flatten() for p in mine.actor.parameters()])
    assert_close(got, torch.cat([p.detach().flatten() for p in lib.actor.parameters()]), 1e-6,
                 "the actor's weights after one step of the TD3 under repair", diagnoses=[
              (torch.cat([p.detach().flatten() for p in through_target.actor.parameters()]),
               "the actor climbs the TARGET critic: it must follow the online critic Q_1, which is what learns; the "
               "target critics are only for building targets")])
    if any(not torch.equal(v, critic_before[k]) for k, v in mine.critic.state_dict().items()):
        raise Wrong("the actor step changed the critic: step only the actor's optimiser")


def _test_push_frame(f, rng: np.random.Generator) -> None:
    for stack in (4, 3):
        frames = np.repeat(np.arange(stack, dtype=np.float32)[:, None], 3, axis=1)  # row k holds k: oldest first
        before = frames.copy()
        new = np.full(3, 9.0, np.float32)
        got = as_array(f(frames, new), frames.shape, f"the stack of {stack} after one push")
        if not np.array_equal(frames, before):
            raise Wrong("the push changed the stack it was given: return a new one")
        want = push_frame(before, new)
        assert_close(got[:, 0], want[:, 0], 0.0,
                     f"the stack of {stack} frames 0..{stack - 1} (oldest first) after pushing "
                     "frame 9, as the frames' labels", diagnoses=[
                  (np.r_[before[:-1, 0], 9.0], "off by one: the oldest frames never move. Every frame must shift one "
                                               "row towards the old end, frames[1:] into rows [:-1], before the newest "
                                               "goes last"),
                  (np.r_[9.0, before[:-1, 0]], "the stack is oldest FIRST: the newest frame goes in the last row"),
                     ])


def _bug(name: str):
    """The buggy functions the lesson hands out (its cells' ### BUGGY parts), as wrong answers."""
    def store_episode(buffer, episode):
        for t in range(len(episode)):
            done = episode.terminated[t] or episode.truncated[t]
            buffer.add(episode.obs[t], episode.act[t], episode.rew[t], episode.next_obs[t], done)

    def target(agent, b):
        c = agent.cfg
        with torch.no_grad():
            noise = torch.randn(b["act"].shape, generator=agent.generator) * c.policy_noise
            next_act = agent.actor_target(b["next_obs"])
            smoothed = (next_act + noise.clamp(-c.noise_clip, c.noise_clip)).clamp(-1, 1)  # noqa: F841 (the bug)
            next_q = agent.critic_target(b["next_obs"], next_act)
            return b["rew"] + c.gamma * (1 - b["terminated"]) * next_q.min(0).values

    def target_fixed_with(actor: str, critic: str):
        """The target repaired, but rewritten with the online networks (a wrong fix)."""
        def target(agent, b):
            c = agent.cfg
            with torch.no_grad():
                noise = torch.randn(b["act"].shape, generator=agent.generator) * c.policy_noise
                next_act = getattr(agent, actor)(b["next_obs"])
                smoothed = (next_act + noise.clamp(-c.noise_clip, c.noise_clip)).clamp(-1, 1)
                next_q = getattr(agent, critic)(b["next_obs"], smoothed)
                return b["rew"] + c.gamma * (1 - b["terminated"]) * next_q.min(0).values
        return target

    def actor_step(agent, obs):
        loss = -agent.critic_target(obs, agent.actor(obs), idx=torch.tensor([0]))[0].mean()
        agent.optimizers["actor"].zero_grad()
        loss.backward(inputs=list(agent.actor.parameters()))
        agent.optimizers["actor"].step()
        return loss.item()

    def push_frame(frames, frame):
        out = np.empty_like(frames)
        out[:-1] = frames[:-1]
        out[-1] = frame
        return out

    return {"store_episode": store_episode, "target": target, "actor_step": actor_step, "push_frame": push_frame,
            "target with the online actor": target_fixed_with("actor", "critic_target"),
            "target with the online critics": target_fixed_with("actor_target", "critic")}[name]


register(
    Exercise(
        id="l07_bug_truncation",
        title="bug hunt: storing an episode",
        reference=store_episode,
        tests=[_test_store_episode],
        wrong_answers=[WrongAnswer(_bug("store_episode"), "TRUNCATION is stored as terminal")],
    ),
    Exercise(
        id="l07_bug_smoothing",
        title="bug hunt: the target",
        reference=td3_target,
        tests=[_test_bug_target],
        timeout_s=60.0,
        wrong_answers=[WrongAnswer(_bug("target"), "SMOOTHED target action"),
                       WrongAnswer(_bug("target with the online actor"), "the TARGET actor, agent.actor_target"),
                       WrongAnswer(_bug("target with the online critics"), "the TARGET critics, agent.critic_target")],
    ),
    Exercise(
        id="l07_bug_actor",
        title="bug hunt: the actor step",
        reference=actor_step,
        tests=[_test_bug_actor_step],
        timeout_s=60.0,
        wrong_answers=[WrongAnswer(_bug("actor_step"), "climbs the TARGET critic")],
    ),
    Exercise(
        id="l07_bug_stacking",
        title="bug hunt: stacking frames",
        reference=push_frame,
        tests=[_test_push_frame],
        wrong_answers=[WrongAnswer(_bug("push_frame"), "off by one")],
    ),
)
