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


DEVICES = ("auto", "cpu", "cuda")
"""What ``--device`` takes: auto (a CUDA GPU where torch sees one, else the CPU), cpu, cuda or cuda:N."""


class DeviceError(ValueError):
    """A device that is not there (``--device cuda`` without a usable CUDA GPU), or not one we know."""


def torch_build() -> str:
    """What this torch was built for, in words: its version and CUDA (or that it has none)."""
    cuda = torch.version.cuda
    return f"torch {torch.__version__}, " + (f"built with CUDA {cuda}" if cuda else "a CPU-only build (torch.version.cuda is None)")


def resolve_device(name: str | torch.device = "cpu") -> torch.device:
    """The torch device that ``--device name`` means; DeviceError at once for a CUDA device
    this machine does not have, naming what was found."""
    if isinstance(name, torch.device):
        name = str(name)
    if not isinstance(name, str) or not (name in DEVICES or name.startswith("cuda:")):
        raise DeviceError(f"device must be one of {', '.join(DEVICES)} (or cuda:N), got {name!r}")
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cpu":
        return torch.device("cpu")
    available = torch.cuda.is_available()
    count = torch.cuda.device_count() if available else 0
    index = int(name.split(":")[1]) if ":" in name and name.split(":")[1].isdigit() else (0 if name == "cuda" else None)
    if index is None:
        raise DeviceError(f"device must be one of {', '.join(DEVICES)} or cuda:N with N a GPU's number, got {name!r}")
    if not available or index >= count:
        raise DeviceError(f"--device {name}: no such CUDA GPU here. Found: torch.cuda.is_available() is {available}, "
                          f"{count} CUDA device(s), {torch_build()}. Use --device cpu (or auto), or install a CUDA "
                          "build of torch on a machine with an NVIDIA GPU and its driver (realant doctor shows both)")
    return torch.device("cuda", index)


def describe_device(device: torch.device | str) -> str:
    """``cpu``, or ``cuda:0 (NVIDIA H100 80GB HBM3)``: what a run records about where it trained."""
    device = torch.device(device)
    if device.type == "cuda":
        index = device.index if device.index is not None else torch.cuda.current_device()
        return f"cuda:{index} ({torch.cuda.get_device_name(index)})"
    return str(device)


def agent_device(agent: torch.nn.Module) -> torch.device:
    """The device of an agent's (or network's) parameters: where its update runs."""
    for p in agent.parameters():
        return p.device
    return torch.device("cpu")


def synchronize(device: torch.device) -> None:
    """Wait for the device's queued work (a GPU runs ahead of the host); nothing on the CPU."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def as_tensors(batch: dict[str, np.ndarray | torch.Tensor], device: torch.device | None = None) -> dict[str, torch.Tensor]:
    """A batch -> torch tensors on ``device`` (None: the CPU). NumPy arrays share memory on the CPU
    (the buffer's sample already copied); tensors already there are used as they are."""
    out = {}
    for k, v in batch.items():
        t = v if isinstance(v, torch.Tensor) else torch.from_numpy(v)
        out[k] = t if device is None or t.device == device else t.to(device, non_blocking=True)
    return out


def randn(shape, generator: torch.Generator | None, device: torch.device) -> torch.Tensor:
    """Standard normal draws from ``generator`` (which lives on the CPU), on ``device``.

    Every agent draws its randomness on the CPU, whatever device it trains on, so a run's
    random stream (exploration, target noise, REDQ's subsets) is the same on a GPU and on the
    CPU, and a checkpoint saved on one continues on the other. The copy of a few thousand
    numbers to a GPU is queued, not waited for.
    """
    z = torch.randn(shape, generator=generator)
    return z if device.type == "cpu" else z.to(device, non_blocking=True)


def adam(params, lr: float) -> torch.optim.Adam:
    """Adam with the fused CPU kernel.

    Also turns on flush-to-zero for denormal floats, for the whole process
    (``flush_denormals``): after some thousand updates many of Adam's second moments (squared
    gradients of weights that barely matter) fall below float32's smallest normal number,
    1.2e-38, and denormal arithmetic is slow on x86 CPUs; flushed, the numbers change by less
    than 1e-38. The timings: docs/results/defaults.md and bench_updates.md.
    """
    flush_denormals()
    keep_freed_memory()
    return torch.optim.Adam(params, lr=lr, fused=True)


_OPENMP_CALLBACK = None  # the ctypes function type of an OpenMP region's body, made once


def flush_denormals(on: bool = True) -> bool:
    """Flush denormal floats to zero (``on``), or stop, on every thread torch computes on.

    ``torch.set_flush_denormal`` sets the flags (MXCSR) of the calling thread only. Threads
    take them from the thread that starts them, and torch's OpenMP workers start at its first
    parallel operation, usually long before an agent is built: so, with 2 threads, half of
    every kernel went on running on denormals (benchmarks/bench_denormals.py). Here each
    worker of the OpenMP pool sets its own flags too, in one parallel region entered through
    the OpenMP runtime torch loaded (GNU libgomp on Linux, whose ``GOMP_parallel`` Intel's
    runtime provides as well). Returns whether the CPU has the flags (torch's answer); where
    no such runtime is loaded (macOS, Windows builds), only the calling thread's change.
    """
    import ctypes

    global _OPENMP_CALLBACK
    supported = torch.set_flush_denormal(on)
    runtime = _openmp_runtime()
    if supported and runtime is not None:
        if _OPENMP_CALLBACK is None:
            _OPENMP_CALLBACK = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
            runtime.GOMP_parallel.argtypes = [_OPENMP_CALLBACK, ctypes.c_void_p, ctypes.c_uint, ctypes.c_uint]
            runtime.GOMP_parallel.restype = None

        def each_thread(_):
            torch.set_flush_denormal(on)

        # torch's threads as set now (set them first: a worker started later by a larger count
        # takes the caller's flags, but an idle one kept from before does not); returns when all
        # ran it. No more than torch's count: in a forked child torch keeps 1, and libgomp hangs
        # starting threads there.
        runtime.GOMP_parallel(_OPENMP_CALLBACK(each_thread), None, torch.get_num_threads(), 0)
    return supported


def _openmp_runtime():
    """The OpenMP runtime loaded into this process (libgomp or libiomp), or None."""
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return None
    try:
        with open("/proc/self/maps") as maps:
            paths = {line.split()[-1] for line in maps if "omp" in line.rsplit("/", 1)[-1]}
    except OSError:
        return None
    for path in sorted(paths):
        name = path.rsplit("/", 1)[-1]
        if name.startswith(("libgomp", "libiomp")):
            try:
                lib = ctypes.CDLL(path)
            except OSError:
                continue
            if hasattr(lib, "GOMP_parallel"):  # in both runtimes (GCC >= 4.9's ABI)
                return lib
    return None


_M_TRIM_THRESHOLD, _M_MMAP_THRESHOLD = -1, -3  # glibc's mallopt parameters (malloc.h)


def keep_freed_memory() -> bool:
    """Have glibc keep freed blocks of up to 32 MB for reuse instead of handing them back to the
    kernel (for the whole process; Linux with glibc only; returns whether it took effect).

    By default glibc serves blocks over 128 kB, and the top of the heap beyond a few MB, from
    fresh pages, so every update's activations and gradients come back as page faults. Kept,
    the same memory is reused; a process holds on to at most 256 MB it has freed. The
    measurements: docs/results/defaults.md.
    """
    import ctypes
    import sys

    if not sys.platform.startswith("linux"):
        return False
    try:
        libc = ctypes.CDLL("libc.so.6")
        return bool(libc.mallopt(_M_MMAP_THRESHOLD, 32 << 20) and libc.mallopt(_M_TRIM_THRESHOLD, 256 << 20))
    except (OSError, AttributeError):  # not glibc (musl, ...): nothing to do
        return False


def obs_tensor(obs: np.ndarray, device: torch.device | None = None) -> torch.Tensor:
    """One observation (obs_dim,) as a float32 batch of one (on ``device``; None: the CPU)."""
    t = torch.as_tensor(np.asarray(obs, np.float32)).unsqueeze(0)
    return t if device is None or device.type == "cpu" else t.to(device)
