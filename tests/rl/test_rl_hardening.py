"""Issue 20, learning files: damaged or crafted checkpoints and replay buffers (findings 4 and 6).

Each test failed on the code before its fix: flipped or swapped tensor bytes loaded silently,
a JSON null gave AttributeError, and the replay buffer leaked BadZipFile and MemoryError or
accepted a ring position that add() then failed on.
"""

from __future__ import annotations

import dataclasses
import io
import json
import warnings
import zipfile

import numpy as np
import pytest
import torch

from realant_edu import robot
from realant_edu.rl import checkpoint
from realant_edu.rl.buffer import ReplayBuffer
from realant_edu.rl.checkpoint import load_agent, save_agent
from realant_edu.rl.train import make_agent

OBS, ACT = robot.OBS_SIZE, robot.NUM_JOINTS
SMALL = {"hidden": [16, 16], "batch_size": 8}


@pytest.fixture
def saved(tmp_path):
    agent = make_agent("td3", OBS, ACT, SMALL, seed=0)
    stem = tmp_path / "ck"
    save_agent(agent, stem, "td3", dataclasses.asdict(agent.cfg))
    return stem


def _fresh():
    return make_agent("td3", OBS, ACT, SMALL, seed=1)


# -- finding 4: checkpoints --------------------------------------------------------------------
def test_a_flipped_tensor_byte_is_detected(saved):
    path = saved.with_suffix(".safetensors")
    data = bytearray(path.read_bytes())
    data[-3] ^= 0x01  # the last tensor's data: the header still parses, the tensor just differs
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match=r"sha256.*ck.safetensors.*changed since it was saved"):
        load_agent(_fresh(), saved)


def test_swapped_tensors_are_detected(saved):
    from safetensors.torch import load_file, save_file

    path = saved.with_suffix(".safetensors")
    tensors = load_file(str(path))
    a, b = "agent/actor.net.hidden_layers.0.bias", "agent/actor.net.hidden_layers.1.bias"  # both (16,)
    assert tensors[a].shape == tensors[b].shape
    tensors[a], tensors[b] = tensors[b], tensors[a]
    save_file(tensors, str(path))
    with pytest.raises(ValueError, match="sha256"):
        load_agent(_fresh(), saved)


@pytest.mark.parametrize("where", ["", "param_groups", "config", "param_groups.actor"])
def test_a_json_null_where_an_object_belongs_is_a_clear_error(saved, where):
    path = saved.with_suffix(".json")
    meta = json.loads(path.read_text())
    if not where:
        meta = None
    elif where == "param_groups.actor":
        meta["param_groups"]["actor"] = None
    else:
        meta[where] = None
    path.write_text(json.dumps(meta))
    with pytest.raises(ValueError, match=r"ck.json.*null"):
        load_agent(_fresh(), saved)


def test_a_checkpoint_without_a_hash_loads_with_a_warning(saved):
    path = saved.with_suffix(".json")
    meta = json.loads(path.read_text())
    del meta["tensors_sha256"]
    path.write_text(json.dumps(meta))
    agent = _fresh()
    with pytest.warns(checkpoint.CheckpointWarning, match="no tensors_sha256.*cannot be verified.*saved again"):
        load_agent(agent, saved)
    reference = make_agent("td3", OBS, ACT, SMALL, seed=0)
    for k, v in reference.state_dict().items():
        torch.testing.assert_close(agent.state_dict()[k], v)


@pytest.mark.parametrize("index", [1, 99])
def test_an_optimiser_moment_that_does_not_fit_its_parameter_is_refused(tmp_path, index):
    """A consistent file (its hash matches) whose Adam moment has the wrong shape, or belongs to a
    parameter that does not exist: torch's fused Adam would write out of bounds (a segfault)."""
    import hashlib

    from safetensors.torch import load_file, save_file

    agent = make_agent("td3", OBS, ACT, SMALL, seed=0)
    rng = np.random.default_rng(0)
    agent.update({"obs": rng.normal(size=(8, OBS)).astype(np.float32), "act": rng.uniform(-1, 1, (8, ACT)).astype(np.float32),
                  "rew": np.zeros(8, np.float32), "next_obs": rng.normal(size=(8, OBS)).astype(np.float32),
                  "terminated": np.zeros(8, np.float32)})
    stem = tmp_path / "ck"
    save_agent(agent, stem, "td3", dataclasses.asdict(agent.cfg))
    tensors = load_file(str(stem.with_suffix(".safetensors")))
    tensors[f"optim/critic/{index}/exp_avg"] = torch.zeros(3, 5)
    save_file(tensors, str(stem.with_suffix(".safetensors")))
    meta = json.loads(stem.with_suffix(".json").read_text())
    meta["tensors_sha256"] = hashlib.sha256(stem.with_suffix(".safetensors").read_bytes()).hexdigest()
    stem.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(checkpoint.CheckpointError, match=rf"optimiser state critic/{index}/exp_avg has shape \(3, 5\)"):
        load_agent(_fresh(), stem)


def test_an_intact_checkpoint_loads_without_a_warning(saved):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_agent(_fresh(), saved)


# -- finding 6: replay buffers -------------------------------------------------------------------
def _buffer_file(tmp_path, **over):
    buf = ReplayBuffer(3, 2, capacity=10)
    for i in range(4):
        buf.add(np.full(3, i), np.full(2, -i), float(i), np.full(3, i + 1), False)
    path = tmp_path / "replay.npz"
    buf.save(path)
    if over:
        with np.load(path) as data:
            arrays = {k: data[k] for k in data.files}
        arrays.update(over)
        np.savez(path, **arrays)
    return path


def test_a_huge_declared_capacity_is_refused_before_allocating(tmp_path):
    path = _buffer_file(tmp_path, capacity=np.array(10**12))
    with pytest.raises(ValueError, match=r"capacity 1000000000000.*TiB"):
        ReplayBuffer.load(path)


def test_a_ring_position_outside_the_buffer_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"next 99.*capacity 10"):
        ReplayBuffer.load(_buffer_file(tmp_path, next=np.array(99)))


def test_a_loaded_buffer_can_be_added_to(tmp_path):
    buf = ReplayBuffer.load(_buffer_file(tmp_path))
    buf.add(np.zeros(3), np.zeros(2), 0.0, np.zeros(3), True)
    assert len(buf) == 5 and buf.next == 5


def test_a_corrupt_zip_is_a_value_error(tmp_path):
    path = _buffer_file(tmp_path)
    data = bytearray(path.read_bytes())
    data[40:60] = b"\xff" * 20  # inside the first member
    path.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="replay.npz"):
        ReplayBuffer.load(path)
    path.write_bytes(b"PK\x03\x04" + b"\x00" * 50)
    with pytest.raises(ValueError, match="replay.npz"):
        ReplayBuffer.load(path)


def test_a_member_declaring_a_huge_array_is_refused_before_reading(tmp_path):
    path = _buffer_file(tmp_path)
    header = np.lib.format.header_data_from_array_1_0(np.zeros((1, 3), np.float32))
    header["shape"] = (10**9, 10**6)
    member = io.BytesIO()
    np.lib.format.write_array_header_1_0(member, header)
    with zipfile.ZipFile(path) as z:
        members = {name: z.read(name) for name in z.namelist()}
    members["obs.npy"] = member.getvalue()  # 4 PB declared, no data
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    with pytest.raises(ValueError, match=r"obs.*\(1000000000, 1000000\)"):
        ReplayBuffer.load(path)


def test_an_exported_actor_whose_weights_changed_is_refused(tmp_path):
    import shutil

    from realant_edu.rl.reference_policies import POLICY_DIR, load_actor_file

    for suffix in (".json", ".safetensors"):
        shutil.copy(POLICY_DIR / f"redq-walk{suffix}", tmp_path / f"actor{suffix}")
    load_actor_file(tmp_path / "actor.json")
    weights = tmp_path / "actor.safetensors"
    data = bytearray(weights.read_bytes())
    data[-1] ^= 0x01
    weights.write_bytes(bytes(data))
    with pytest.raises(ValueError, match="sha256 of actor.safetensors"):
        load_actor_file(tmp_path / "actor.json")


def test_an_exported_actor_over_the_size_limit_is_refused_before_it_is_built(tmp_path):
    from realant_edu.rl.reference_policies import load_actor_file

    spec = {"kind": "deterministic", "obs_dim": OBS, "act_dim": ACT, "hidden": [4096] * 8, "dense": True}
    (tmp_path / "big.json").write_text(json.dumps({"actor": spec, "about": ""}))
    (tmp_path / "big.safetensors").write_bytes(b"")
    with pytest.raises(ValueError, match="parameters"):
        load_actor_file(tmp_path / "big.json")
