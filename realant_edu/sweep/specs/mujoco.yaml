# Every run goes to its episode total (none stops when a goal is passed) and is evaluated every
# 10 episodes on 10 deterministic episodes (eval_episodes.csv keeps each). Run: realant sweep NAME [--size smoke]
name: mujoco
description: >
  The paper's MuJoCo figure: REDQ, TD3 and SAC on stand, sleep, turn and walk, 10 seeds each,
  in the paper's setting (pose latency 2 steps, noise 0.01 m / 0.01 rad, dense connections;
  the TrainConfig and agent defaults). 150 episodes a run (25 minutes of experience); a REDQ
  run is 1-2 hours on 2 cores.
fixed: {backend: mujoco, episodes: 150, eval_episodes: 10, threads: 1}
grid:
  algo: [redq, td3, sac]
  task: [stand, sleep, turn, walk]
  seed: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]
sizes:
  paper: {trials: 120}
  stand-lesson:
    # REDQ stand alone with lesson 08's smaller REDQ (rl.presets.REDQ_LESSON's agent: 2 x 256,
    # 1000 updates an episode, the actor every 5th), 30 episodes, 5 seeds: whether a learner
    # finds the best constant command's true_return (stand's goal) within one session's time
    trials: 5
    fixed: {episodes: 30, hidden: [256, 256], updates_per_episode: 1000, policy_delay: 5}
    grid: {algo: [redq], task: [stand], seed: [0, 1, 2, 3, 4]}
  stand-lesson-60:
    # the same 5 trials taken on to 60 episodes: run it on stand-lesson's folder and they resume
    trials: 5
    fixed: {episodes: 60, hidden: [256, 256], updates_per_episode: 1000, policy_delay: 5}
    grid: {algo: [redq], task: [stand], seed: [0, 1, 2, 3, 4]}
  smoke:
    trials: 12
    fixed: {episodes: 2, random_episodes: 1, eval_every: 1, eval_episodes: 1, updates_per_episode: 2, threads: 1}
    grid: {seed: [0]}
