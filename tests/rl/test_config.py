"""Configs: paper defaults, a docstring for every field, clear errors for unknown fields."""

import argparse
import dataclasses

import pytest

from realant_edu import robot
from realant_edu.rl.cli import configure_train
from realant_edu.rl.config import field_docs, from_dict
from realant_edu.rl.redq import REDQConfig
from realant_edu.rl.sac import SACConfig
from realant_edu.rl.td3 import TD3Config
from realant_edu.rl.train import TrainConfig, make_agent


@pytest.mark.parametrize("cls", [TD3Config, SACConfig, REDQConfig, TrainConfig])
def test_every_field_has_a_one_line_docstring(cls):
    docs = field_docs(cls)
    for f in dataclasses.fields(cls):
        assert docs.get(f.name), f"{cls.__name__}.{f.name} has no docstring"
        assert "\n" not in docs[f.name]


def test_paper_defaults():
    for cls in (TD3Config, SACConfig, REDQConfig):
        c = cls()
        assert (c.lr, c.batch_size, c.gamma, c.tau, c.hidden, c.dense) == (3e-4, 256, 0.99, 0.005, (256,) * 3, True)
    assert TD3Config().updates_per_episode == SACConfig().updates_per_episode == 200
    r = REDQConfig()
    assert (r.n_critics, r.n_target, r.updates_per_episode) == (10, 2, 2000)
    assert r.policy_delay == r.updates_per_episode // robot.EPISODE_STEPS  # actor and temperature once per env step
    assert SACConfig().init_alpha == r.init_alpha == 0.05  # the small rewards: see SACConfig
    t = TrainConfig()
    assert (t.random_episodes, t.latency_steps, t.xyz_noise, t.rpy_noise) == (10, 2, 0.01, 0.01)


def test_unknown_field_is_a_clear_error():
    with pytest.raises(ValueError, match=r"unknown REDQConfig field\(s\) \['n_critic'\].*n_critics"):
        from_dict(REDQConfig, {"n_critic": 5})
    with pytest.raises(ValueError, match="policy_noise"):
        make_agent("sac", 4, 2, {"policy_noise": 0.1})  # a TD3 field given to SAC
    with pytest.raises(ValueError, match="unknown algo 'ppo'"):
        make_agent("ppo", 4, 2)
    with pytest.raises(ValueError, match="n_target"):
        make_agent("redq", 4, 2, {"n_target": 11})
    assert from_dict(TD3Config, {"hidden": [8, 8]}).hidden == (8, 8)
    with pytest.raises(ValueError, match=r"precision must be one of \['bfloat16', 'float32'\], got 'float16'"):
        make_agent("td3", 4, 2, {"precision": "float16"})
    with pytest.raises(ValueError, match="looped baseline critic runs in float32 only"):
        make_agent("redq", 4, 2, {"precision": "bfloat16", "vectorised": False})


def test_field_docstrings_are_the_cli_help():
    parser = argparse.ArgumentParser()
    configure_train(parser)
    text = " ".join(parser.format_help().split())
    assert "M, target critics sampled at random for the min in the target" in text
    assert "default td3 200, sac 200, redq 2000" in text
    args = parser.parse_args(["--algo", "td3", "--no-dense", "--hidden", "64", "64", "--lr", "1e-3"])
    assert (args.dense, args.hidden, args.lr, args.algo) == (False, [64, 64], 1e-3, "td3")


def test_stand_and_sleep_start_sac_and_redq_at_a_temperature_in_their_reward_units(tmp_path):
    import json

    from realant_edu.rl.train import Run

    def saved_alpha(name, algo, task, agent_cfg=None):
        Run.create(tmp_path / name, TrainConfig(algo=algo, task=task, episodes=1), agent_cfg)
        return json.loads((tmp_path / name / "config.json").read_text())["agent"].get("init_alpha")

    assert saved_alpha("a", "redq", "stand") == saved_alpha("b", "sac", "sleep") == 5e-4  # squared heights, m^2
    assert saved_alpha("c", "sac", "walk") == saved_alpha("d", "redq", "turn") == 0.05
    assert saved_alpha("e", "redq", "stand", {"init_alpha": 0.05}) == 0.05  # a given value wins
    assert saved_alpha("f", "td3", "stand") is None  # TD3 has no temperature
