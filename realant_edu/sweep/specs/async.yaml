# Every run goes to its episode total (none stops when a goal is passed) and is evaluated every
# 10 episodes on 10 deterministic episodes (eval_episodes.csv keeps each). Run: realant sweep NAME [--size smoke]
name: async
description: >
  The asynchronous protocol (realant train --async: each block of updates runs while the next
  episode is collected) against the paper's synchronous one, REDQ walk in MuJoCo, 10 seeds
  each: the same episodes, so the curves against episodes show what the staler acting policy
  costs in sample efficiency. Two threads a trial (the learner and the collector run at once).
fixed: {algo: redq, task: walk, backend: mujoco, episodes: 150, eval_episodes: 10, threads: 2}
grid:
  protocol: [sync, async]
  seed: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
sizes:
  paper: {trials: 20}
  lesson:
    # lesson 08's smaller REDQ (rl.presets.REDQ_LESSON's agent: 2 x 256, 1000 updates an
    # episode, the actor every 5th), 40 episodes, 5 seeds: the comparison a 2-core machine
    # gives in about 2 hours (seeds 0-2 first, then 3 and 4 on the same folder)
    trials: 10
    fixed: {episodes: 40, hidden: [256, 256], updates_per_episode: 1000, policy_delay: 5, threads: 1}
    grid: {seed: [0, 1, 2, 3, 4]}
  smoke:
    trials: 2
    fixed: {episodes: 2, random_episodes: 1, eval_every: 1, eval_episodes: 1, updates_per_episode: 2, threads: 1}
    grid: {seed: [0]}
