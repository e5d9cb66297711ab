"""What TD3, SAC and REDQ share: the config fields every agent has, and batch conversion."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch


@dataclass
class AgentConfig:
    """Fields common to every agent (paper defaults)."""

    hidden: tuple[int, ...] = (256, 256, 256)
    """widths of the hidden layers of actor and critics"""
    dense: bool = True
    """D2RL dense connections (the input fed to every hidden layer); --no-dense for a plain MLP"""
    lr: float = 3e-4
    """Adam learning rate of actor and critics"""
    batch_size: int = 256
    """transitions per gradient step"""
    gamma: float = 0.99
    """discount factor"""
    tau: float = 0.005
    """Polyak rate of the target networks"""
    updates_per_episode: int = 200
    """gradient steps in the block after each collected episode"""
    precision: str = "float32"
    """matmuls of the critics' hidden layers: float32, or bfloat16 (mixed precision; fast only on CPUs with AMX/AVX512-BF16)"""

    def __post_init__(self) -> None:
        if self.precision not in MATMUL_DTYPES:
            raise ValueError(f"precision must be one of {sorted(MATMUL_DTYPES)}, got {self.precision!r}")

    @property
    def matmul_dtype(self) -> torch.dtype:
        """The torch dtype named by ``precision``."""
        return MATMUL_DTYPES[self.precision]


MATMUL_DTYPES = {"float32": torch.float32, "bfloat16": torch.bfloat16}


def as_tensors(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    """NumPy batch -> torch tensors (shares memory; the buffer's sample already copied)."""
    return {k: torch.from_numpy(v) for k, v in batch.items()}


def adam(params, lr: float) -> torch.optim.Adam:
    """Adam with the fused CPU kernel (measured the same or faster than foreach here).

    Also turns on flush-to-zero for denormal floats, for the whole process: after some
    thousand updates many of Adam's second moments (squared gradients of weights that barely
    matter) fall below float32's smallest normal number, 1.2e-38, and denormal arithmetic is
    slow on x86 CPUs. A REDQ stand run at episode 19 (666k of the critics' 4.5M optimiser
    values denormal) did 12.3 updates/s on one thread, 23.3 with denormals flushed to zero;
    the change in the numbers is below 1e-38.
    """
    torch.set_flush_denormal(True)
    return torch.optim.Adam(params, lr=lr, fused=True)


def obs_tensor(obs: np.ndarray) -> torch.Tensor:
    """One observation (obs_dim,) as a float32 batch of one."""
    return torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
