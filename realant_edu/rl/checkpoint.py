"""Checkpoints that cannot run code on load: tensors in safetensors, the rest in JSON.

``<stem>.safetensors`` holds the agent's parameters (networks, targets, log alpha), every
optimiser's state tensors and the agent's torch generator state. ``<stem>.json`` holds the
algorithm, its config, the optimisers' hyperparameters and the update count. Files are
written to a temporary name and renamed, so an interrupted save never leaves half a file.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import torch

FORMAT = "realant_edu.rl checkpoint v2"
FORMAT_V1 = "realant_edu.rl checkpoint v1"  # critics' w_x stored (in, N, widths); read and migrated


def _atomic(path: Path, write) -> None:
    tmp = path.with_name(path.name + ".tmp")
    write(tmp)
    os.replace(tmp, path)


def save_agent(agent: torch.nn.Module, stem: str | Path, algo: str, config: dict[str, Any],
               extra: dict[str, Any] | None = None) -> None:
    """Write ``stem``.safetensors and ``stem``.json for ``agent`` (TD3, SAC or REDQ)."""
    from safetensors.torch import save_file

    stem = Path(stem)
    tensors = {f"agent/{k}": v.detach().contiguous() for k, v in agent.state_dict().items()}
    groups = {}
    for name, opt in agent.optimizers.items():
        sd = opt.state_dict()
        groups[name] = sd["param_groups"]
        for idx, state in sd["state"].items():
            for k, v in state.items():
                tensors[f"optim/{name}/{idx}/{k}"] = v.detach().clone().contiguous()
    tensors["generator"] = agent.generator.get_state()
    meta = {"format": FORMAT, "algo": algo, "config": config, "obs_dim": agent.obs_dim,
            "act_dim": agent.act_dim, "updates": agent.updates, "param_groups": groups, **(extra or {})}
    _atomic(stem.with_suffix(".safetensors"), lambda p: save_file(tensors, str(p)))
    _atomic(stem.with_suffix(".json"), lambda p: p.write_text(json.dumps(meta, indent=1)))


def read_meta(stem: str | Path) -> dict[str, Any]:
    """The JSON half of a checkpoint, with a clear error if it is missing or not ours."""
    path = Path(stem).with_suffix(".json")
    try:
        meta = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise ValueError(f"cannot read checkpoint metadata {path}: {err}") from err
    if meta.get("format") not in (FORMAT, FORMAT_V1):
        raise ValueError(f"{path} is not a {FORMAT!r} file (format {meta.get('format')!r})")
    return meta


def _migrate_v1(tensors: dict[str, torch.Tensor], own: dict[str, torch.Tensor]) -> dict[str, torch.Tensor]:
    """v1 -> v2: a QEnsemble's input weights (and their Adam moments) were (in, N, widths),
    now (N, in, widths). w_x is the critic's first parameter, so its optimiser state is index 0.
    Decided by shape, as the last v1 files were already written member-major."""
    w_x = own.get("critic.w_x")
    if w_x is None or tensors.get("agent/critic.w_x", w_x).shape == w_x.shape:
        return tensors
    out = dict(tensors)
    for k, v in tensors.items():
        if k.endswith("w_x") or (k.startswith("optim/critic/0/") and v.dim() == 3):
            out[k] = v.transpose(0, 1).contiguous()
    return out


def load_agent(agent: torch.nn.Module, stem: str | Path) -> dict[str, Any]:
    """Load a checkpoint into ``agent`` (built with the same algo and config); return its metadata.

    A checkpoint of another architecture, or a corrupt file, raises ValueError saying which.
    """
    from safetensors import SafetensorError
    from safetensors.torch import load_file

    stem = Path(stem)
    meta = read_meta(stem)
    path = stem.with_suffix(".safetensors")
    try:
        tensors = load_file(str(path))
    except (OSError, SafetensorError) as err:
        raise ValueError(f"cannot read checkpoint {path}: {err} (corrupt or truncated file?)") from err
    own = agent.state_dict()
    if meta["format"] == FORMAT_V1:
        tensors = _migrate_v1(tensors, own)
    saved = {k[len("agent/"):]: v for k, v in tensors.items() if k.startswith("agent/")}
    wrong = sorted(k for k in own.keys() | saved.keys()
                   if k not in own or k not in saved or own[k].shape != saved[k].shape)
    if wrong:
        detail = ", ".join(f"{k}: checkpoint {tuple(saved[k].shape) if k in saved else 'missing'}, "
                           f"agent {tuple(own[k].shape) if k in own else 'missing'}" for k in wrong[:4])
        raise ValueError(f"checkpoint {path} ({meta['algo']}, obs {meta['obs_dim']}, act {meta['act_dim']}) "
                         f"does not fit this {type(agent).__name__} ({len(wrong)} tensors differ: {detail}); "
                         "build the agent with the checkpoint's config (its .json file)")
    agent.load_state_dict(saved)
    for name, opt in agent.optimizers.items():
        state: dict[int, dict[str, torch.Tensor]] = {}
        prefix = f"optim/{name}/"
        for k, v in tensors.items():
            if k.startswith(prefix):
                idx, key = k[len(prefix):].split("/")
                state.setdefault(int(idx), {})[key] = v
        opt.load_state_dict({"state": state, "param_groups": meta["param_groups"][name]})
    agent.generator.set_state(tensors["generator"])
    agent.updates = int(meta["updates"])
    return meta
