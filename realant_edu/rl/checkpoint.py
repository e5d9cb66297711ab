"""Checkpoints that cannot run code on load: tensors in safetensors, the rest in JSON.

``<stem>.safetensors`` holds the agent's parameters (networks, targets, log alpha), every
optimiser's state tensors and the agent's torch generator state. ``<stem>.json`` holds the
algorithm, its config, the optimisers' hyperparameters, the update count and
``device``, where the agent trained when it was saved (the tensors are always stored from the
CPU, and load onto whatever device the agent being loaded is on: a checkpoint of a GPU run
continues on a CPU), and ``tensors_sha256``, the SHA-256 of the ``.safetensors`` file, checked on every load: a
flipped bit, swapped tensors or a tensor file from another save are refused. Files are
written to a temporary name and renamed, so an interrupted save never leaves half a file.

Format v3 stores the critics in ``QEnsemble``'s layout of now (each layer's raw-input weights
with its bias as their last row). v2 and v1 files (the raw input's weights of all layers in one
tensor, the biases apart; v1 also transposed) load through a migration of the same numbers,
Adam's moments included, and continue as they would have; the next save writes v3.

Checkpoints saved before the hash existed have no ``tensors_sha256``: they still load,
with a :class:`CheckpointWarning` (they cannot be verified); the next save adds the hash.
We chose a warning over a refusal so that runs started before it can still be resumed.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import warnings
from pathlib import Path
from typing import Any

import torch

FORMAT = "realant_edu.rl checkpoint v3"
FORMAT_V2 = "realant_edu.rl checkpoint v2"  # critics' input weights in one w_x, biases apart; read and migrated
FORMAT_V1 = "realant_edu.rl checkpoint v1"  # as v2, w_x stored (in, N, widths); read and migrated
MAX_META_BYTES = 16 * 1024 * 1024  # a checkpoint's JSON is a few kB


class CheckpointError(ValueError):
    """A checkpoint that is missing, damaged, not ours, or of another architecture (the message says which)."""


class CheckpointWarning(UserWarning):
    """A checkpoint that loads but cannot be verified (saved before checkpoints had a hash)."""


def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def save_agent(agent: torch.nn.Module, stem: str | Path, algo: str, config: dict[str, Any],
               extra: dict[str, Any] | None = None) -> None:
    """Write ``stem``.safetensors and ``stem``.json for ``agent`` (TD3, SAC or REDQ)."""
    from safetensors.torch import save_file

    stem = Path(stem)
    from realant_edu.rl.common import agent_device

    tensors = {f"agent/{k}": v.detach().cpu().contiguous() for k, v in agent.state_dict().items()}
    groups = {}
    for name, opt in agent.optimizers.items():
        sd = opt.state_dict()
        groups[name] = sd["param_groups"]
        for idx, state in sd["state"].items():
            for k, v in state.items():
                tensors[f"optim/{name}/{idx}/{k}"] = v.detach().cpu().clone().contiguous()
    tensors["generator"] = agent.generator.get_state()
    meta = {"format": FORMAT, "algo": algo, "config": config, "obs_dim": agent.obs_dim,
            "act_dim": agent.act_dim, "updates": agent.updates, "param_groups": groups,
            "device": str(agent_device(agent)), **(extra or {})}

    def write_tensors(p: Path) -> None:
        save_file(tensors, str(p))
        meta["tensors_sha256"] = _sha256(p.read_bytes())

    _atomic(stem.with_suffix(".safetensors"), write_tensors)
    _atomic(stem.with_suffix(".json"), lambda p: p.write_text(json.dumps(meta, indent=1)))


def _shown(value: Any) -> str:
    return "null" if value is None else f"{value!r:.60} ({type(value).__name__})"


def read_meta(stem: str | Path) -> dict[str, Any]:
    """The JSON half of a checkpoint, checked: raises :class:`CheckpointError` (a ValueError),
    naming the file, the key and the value, if it is missing, not JSON, not ours or malformed."""
    path = Path(stem).with_suffix(".json")
    try:
        if path.stat().st_size > MAX_META_BYTES:
            raise CheckpointError(f"checkpoint metadata {path} is {path.stat().st_size} bytes, over "
                                  f"{MAX_META_BYTES}: not a checkpoint's JSON")
        meta = json.loads(path.read_bytes().decode("utf-8"))
    except (OSError, ValueError, RecursionError) as err:
        if isinstance(err, CheckpointError):
            raise
        raise CheckpointError(f"cannot read checkpoint metadata {path}: {err}") from None
    if not isinstance(meta, dict):
        raise CheckpointError(f"{path} must hold a JSON object, got {_shown(meta)}")
    if meta.get("format") not in (FORMAT, FORMAT_V2, FORMAT_V1):
        raise CheckpointError(f"{path} is not a {FORMAT!r} file (format {meta.get('format')!r:.60})")
    want = {"algo": (str, "a string"), "config": (dict, "an object"), "param_groups": (dict, "an object"),
            "obs_dim": (int, "a positive integer"), "act_dim": (int, "a positive integer"),
            "updates": (int, "an integer >= 0")}
    for key, (kind, what) in want.items():
        value = meta.get(key)
        if not isinstance(value, kind) or isinstance(value, bool) or (kind is int and value < (key != "updates")):
            raise CheckpointError(f"{path}: {key} must be {what}, got {_shown(value)}; the file is damaged or not "
                                  "a checkpoint (resume from another checkpoint, or start the run again)")
    for name, groups in meta["param_groups"].items():
        if not isinstance(groups, list) or not all(isinstance(g, dict) and isinstance(g.get("params"), list)
                                                   for g in groups):
            raise CheckpointError(f"{path}: param_groups.{name} must be a list of optimiser parameter groups "
                                  f"(objects with 'params'), got {_shown(groups)}")
    digest = meta.get("tensors_sha256")
    if digest is not None and not (isinstance(digest, str) and re.fullmatch(r"[0-9a-f]{64}", digest)):
        raise CheckpointError(f"{path}: tensors_sha256 must be 64 hex digits, got {_shown(digest)}")
    return meta


def _migrate_v1(tensors: dict[str, torch.Tensor], agent: torch.nn.Module) -> dict[str, torch.Tensor]:
    """v1 -> v2: a QEnsemble's input weights (and their Adam moments) were (in, N, widths),
    in v2 (N, in, widths). w_x is the critic's first v2 parameter, so its optimiser state is
    index 0. Decided by shape, as the last v1 files were already written member-major."""
    from realant_edu.rl.nets import QEnsemble

    critic, w_x = getattr(agent, "critic", None), tensors.get("agent/critic.w_x")
    if not isinstance(critic, QEnsemble) or w_x is None or w_x.shape[:2] == (critic.n, critic.in_dim):
        return tensors
    out = dict(tensors)
    for k, v in tensors.items():
        if k.endswith("w_x") or (k.startswith("optim/critic/0/") and v.dim() == 3):
            out[k] = v.transpose(0, 1).contiguous()
    return out


def _migrate_v2(tensors: dict[str, torch.Tensor], meta: dict[str, Any], agent: torch.nn.Module) -> dict[str, torch.Tensor]:
    """v2 -> v3: a QEnsemble's raw-input weights and biases are laid out anew
    (``QEnsemble.from_v2``), in its parameters, its target's, and the critic optimiser's Adam
    moments, whose indices and ``param_groups`` follow the new order of the parameters."""
    from realant_edu.rl.nets import QEnsemble

    critic = getattr(agent, "critic", None)
    if not isinstance(critic, QEnsemble) or "agent/critic.w_x" not in tensors:
        return tensors
    out = dict(tensors)
    for module in ("critic", "critic_target"):
        prefix = f"agent/{module}."
        old = {k[len(prefix):]: out.pop(k) for k in list(out) if k.startswith(prefix)}
        out.update({prefix + k: v for k, v in critic.from_v2(old).items()})
    names, states = critic.v2_names(), {}
    for k in [k for k in out if k.startswith("optim/critic/")]:
        _, _, idx, what = k.split("/")
        states.setdefault(what, {})[names[int(idx)]] = out.pop(k)
    order = [name for name, _ in critic.named_parameters()]
    for what, by_name in states.items():
        # every parameter has its own step tensor (the fused Adam counts each one in place)
        new = critic.from_v2(by_name) if what != "step" else {k: by_name["w_x"].clone() for k in order}
        out.update({f"optim/critic/{order.index(name)}/{what}": v for name, v in new.items()})
    groups = meta["param_groups"]["critic"]
    if len(groups) == 1:
        groups[0]["params"] = list(range(len(order)))
    return out


def _check_optimiser_shapes(agent: torch.nn.Module, states: dict[str, dict[int, dict[str, torch.Tensor]]],
                            path: Path) -> None:
    """Every optimiser state tensor has its parameter's shape (``step`` one number): torch does
    not check, and its fused Adam writes out of bounds on a moment of the wrong shape."""
    for name, opt in agent.optimizers.items():
        params = [p for group in opt.param_groups for p in group["params"]]
        for idx, state in sorted(states[name].items()):
            for key, v in state.items():
                want = () if key == "step" else tuple(params[idx].shape) if idx < len(params) else None
                if want is None or (tuple(v.shape) != want and not (key == "step" and v.numel() == 1)):
                    raise CheckpointError(
                        f"checkpoint {path}: optimiser state {name}/{idx}/{key} has shape {tuple(v.shape)}, but this "
                        f"{type(agent).__name__}'s {name} optimiser " + (f"has {len(params)} parameters" if want is None
                                                                      else f"parameter {idx} has shape {want}")
                        + ": the file is damaged, or of another architecture (build the agent with its config)")


def load_agent(agent: torch.nn.Module, stem: str | Path) -> dict[str, Any]:
    """Load a checkpoint into ``agent`` (built with the same algo and config); return its metadata.

    The tensors go onto the device of ``agent``, whatever device saved them (its ``device``).

    Raises :class:`CheckpointError` (a ValueError) and nothing else for a missing, corrupt,
    altered (its SHA-256 differs) or malformed checkpoint, or one of another architecture,
    saying which. A checkpoint without a hash (saved before there was one) loads with a
    :class:`CheckpointWarning`. After an error the agent may be partly loaded: build a
    fresh one before loading another checkpoint into it.
    """
    from safetensors.torch import load as load_safetensors

    stem = Path(stem)
    meta = read_meta(stem)
    path = stem.with_suffix(".safetensors")
    try:
        data = path.read_bytes()
    except OSError as err:
        raise CheckpointError(f"cannot read checkpoint {path}: {err}") from None
    digest = meta.get("tensors_sha256")
    if digest is None:
        warnings.warn(f"checkpoint {stem.with_suffix('.json')} has no tensors_sha256 (saved before checkpoints had "
                      f"one): {path} cannot be verified; it loads as it is, and is hashed when saved again",
                      CheckpointWarning, stacklevel=2)
    elif _sha256(data) != digest:
        raise CheckpointError(f"the sha256 of {path} is not the one its .json recorded: the file is corrupt or "
                              "truncated, or its tensors changed since it was saved (a damaged disk, a copy cut short, "
                              "a file from another save); resume from another checkpoint or start the run again")
    try:
        tensors = load_safetensors(data)
    except Exception as err:  # noqa: BLE001 - safetensors raises several types on damaged bytes
        raise CheckpointError(f"cannot read checkpoint {path}: {err} (corrupt or truncated file?)") from None
    own = agent.state_dict()
    try:
        if meta["format"] == FORMAT_V1:
            tensors = _migrate_v1(tensors, agent)
        if meta["format"] in (FORMAT_V1, FORMAT_V2):
            tensors = _migrate_v2(tensors, meta, agent)
    except (KeyError, IndexError, ValueError, RuntimeError) as err:  # tensors missing, extra or of other shapes
        raise CheckpointError(f"checkpoint {path} ({meta['format']}) does not migrate to this {type(agent).__name__}'s "
                              f"critics: {type(err).__name__}: {err}; the file is damaged or of another architecture "
                              "(build the agent with its config)") from None
    saved = {k[len("agent/"):]: v for k, v in tensors.items() if k.startswith("agent/")}
    wrong = sorted(k for k in own.keys() | saved.keys()
                   if k not in own or k not in saved or own[k].shape != saved[k].shape)
    if wrong:
        detail = ", ".join(f"{k}: checkpoint {tuple(saved[k].shape) if k in saved else 'missing'}, "
                           f"agent {tuple(own[k].shape) if k in own else 'missing'}" for k in wrong[:4])
        raise CheckpointError(f"checkpoint {path} ({meta['algo']}, obs {meta['obs_dim']}, act {meta['act_dim']}) "
                              f"does not fit this {type(agent).__name__} ({len(wrong)} tensors differ: {detail}); "
                              "build the agent with the checkpoint's config (its .json file)")
    states: dict[str, dict[int, dict[str, torch.Tensor]]] = {name: {} for name in agent.optimizers}
    for k, v in tensors.items():
        parts = k.split("/")
        if parts[0] != "optim":
            continue
        if len(parts) != 4 or parts[1] not in states or not parts[2].isdigit():
            raise CheckpointError(f"checkpoint {path} has a tensor {k!r:.80} that is no optimiser state of this "
                                  f"{type(agent).__name__} (optimisers: {sorted(states)})")
        states[parts[1]].setdefault(int(parts[2]), {})[parts[3]] = v
    missing = sorted(set(agent.optimizers) - set(meta["param_groups"]))
    if missing or "generator" not in tensors:
        raise CheckpointError(f"checkpoint {path} lacks {'the optimisers ' + str(missing) if missing else 'the generator state'}"
                              f" of this {type(agent).__name__}: build the agent with the checkpoint's config")
    _check_optimiser_shapes(agent, states, path)
    agent.load_state_dict(saved)
    try:
        for name, opt in agent.optimizers.items():
            opt.load_state_dict({"state": states[name], "param_groups": meta["param_groups"][name]})
        agent.generator.set_state(tensors["generator"])
    except (ValueError, KeyError, TypeError, IndexError, RuntimeError) as err:
        raise CheckpointError(f"checkpoint {path}: the optimiser or generator state does not fit this "
                              f"{type(agent).__name__}: {type(err).__name__}: {err}") from None
    agent.updates = int(meta["updates"])
    return meta
