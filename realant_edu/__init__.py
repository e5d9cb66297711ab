"""realant_edu: learn real-world robot RL on RealAnt, in simulation, on a virtual robot, and on the real one.

Importing the package registers the Gymnasium ids RealAnt-Stand-v0, RealAnt-Sleep-v0,
RealAnt-Turn-v0 and RealAnt-Walk-v0 (the env module itself is imported only on make).
"""

__version__ = "0.1.0"

ENV_IDS = {f"RealAnt-{t.capitalize()}-v0": t for t in ("stand", "sleep", "turn", "walk")}


def _register_envs() -> None:
    import gymnasium

    for env_id, task in ENV_IDS.items():
        if env_id not in gymnasium.registry:
            # the env truncates itself at 200 steps; no extra TimeLimit or checker wrappers
            gymnasium.register(
                id=env_id,
                entry_point="realant_edu.envs:RealAntEnv",
                kwargs={"task": task},
                disable_env_checker=True,
                order_enforce=True,
            )


_register_envs()
