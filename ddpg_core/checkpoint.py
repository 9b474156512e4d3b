"""Save a trained agent and load it back, safely: a file is parsed before it is trusted.

A checkpoint is a ``torch.save`` file holding only tensors and plain Python values: the
algorithm, the environment, the config, the agent's weights and optimiser state. A file
a learner uploads, or one found on the internet, is hostile until each of these holds:

1. **The archive.** At most ``MAX_BYTES`` as a file, and its entries stored uncompressed
   (``torch.save`` never compresses) adding up to at most ``MAX_BYTES`` unpacked: a
   compressed entry can inflate a thousandfold inside ``torch.load``.
2. **The values.** ``torch.load(weights_only=True)`` refuses pickled code. Then every
   value must be a plain one (numbers, short strings, lists, dicts) or a dense CPU tensor
   laid out contiguously inside its own storage: a tensor with stride 0 stores 8 bytes
   and becomes full size the first time anything copies it.
3. **The header.** A known format, version and algorithm, a seed and step count, and an
   ``env_id`` that is a registered environment id without ``:`` (gymnasium imports the
   module named before a ``:``, which would run code from the file's directory).
4. **The agent** (``trainer_from_checkpoint``). Its config must be valid, and every
   entry of its state must be the one a fresh agent of that config has, with the same
   shape and dtype; each optimiser's state must be shaped as the parameter it belongs to.

Every refusal is a ``CheckpointError`` whose message is one plain sentence. The web
server goes further for an upload (``check_in_child``): it first loads the file in a
child process whose memory and time are capped, so that a file that would blow up
takes only the child with it.
"""

from __future__ import annotations

import io
import itertools
import os
import resource
import signal
import subprocess
import sys
import threading
import warnings
import zipfile
from collections.abc import Callable
from functools import partial
from typing import IO, Any

import gymnasium as gym
import torch

from ddpg_core.agents import ALGOS, get_algo
from ddpg_core.config import ConfigError, from_dict, shorten, to_dict
from ddpg_core.nets import set_torch_threads
from ddpg_core.serve.pool import child_env
from ddpg_core.trainer import Trainer

FORMAT = "ddpg-lab-checkpoint"
VERSION = 1
MAX_BYTES = 50 * 2**20  # as a file, and unpacked
MAX_ENTRIES = 1_000  # files inside the archive (an agent's checkpoint has about 100)
MAX_PICKLE = 256 * 2**10  # its data.pkl (a TD3 agent's: 10 kB); unpickling is Python code
MAX_VALUES = 100_000  # values inside the payload: tensors, numbers, strings, containers
MAX_TEXT = 1_000  # characters of one string
ZIP_MAGIC = b"PK\x03\x04"
HEADER = ("format", "version", "algo", "env_id", "seed", "steps", "config", "agent")
DTYPES = {torch.float32, torch.float64, torch.float16, torch.bfloat16, torch.int64,
          torch.int32, torch.int16, torch.int8, torch.uint8, torch.bool}  # fmt: skip
CHILD_MEMORY_MB = 1024  # what loading one upload may add to a fresh interpreter's memory
CHILD_TIMEOUT_S = 60.0  # ... and how long it may take (a fresh interpreter starts in ~2 s)
CHILDREN = 2  # uploads checked at once (each child holds ~230 MB); the others wait their turn
_CHECKING = threading.BoundedSemaphore(CHILDREN)
_REFUSED, _TOO_BIG = 3, 4  # the child's exit codes


class CheckpointError(ValueError):
    """The file is not a usable DDPG Lab checkpoint; the message says why."""


def save_checkpoint(trainer: Trainer, target: str | os.PathLike | IO[bytes]) -> None:
    """Write weights, optimiser state and config of ``trainer``'s agent."""
    payload = {
        "format": FORMAT,
        "version": VERSION,
        "algo": trainer.algo.name,
        "env_id": trainer.env_id,
        "seed": trainer.seed,
        "steps": trainer.steps,
        "config": to_dict(trainer.config),
        "agent": trainer.agent.state_dict(),
    }
    torch.save(payload, target)


def checkpoint_bytes(trainer: Trainer) -> bytes:
    """The checkpoint as bytes (for a download button)."""
    buffer = io.BytesIO()
    save_checkpoint(trainer, buffer)
    return buffer.getvalue()


def load_checkpoint(source: str | os.PathLike | bytes) -> dict[str, Any]:
    """Read and check a checkpoint from a path or from bytes (steps 1 to 3 above)."""
    data = _read_bytes(source)
    _check_archive(data)
    try:
        with warnings.catch_warnings():  # e.g. "Detected pickle protocol 4": we refuse it anyway
            warnings.simplefilter("ignore")
            payload = torch.load(io.BytesIO(data), map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises many types here: pickle, zip, EOF, runtime errors
        raise CheckpointError(_why_unreadable(err)) from None
    _check_values(payload)
    _check_header(payload)
    return payload


def checkpoint_recipe(payload: dict[str, Any], **trainer_kwargs: Any) -> Callable[..., Trainer]:
    """``build(config)`` for ``trainer_from_checkpoint(payload, ...)`` with the live knobs
    of ``config`` (the page's; its structural settings must be the checkpoint's), evaluated
    once as it loads, as the page's copy is when the file is uploaded: both Histories start
    with that evaluation, so the page's view lines up with the worker's rows. It pickles,
    for a worker process."""
    return partial(_from_checkpoint, payload, trainer_kwargs)


def _from_checkpoint(payload: dict[str, Any], trainer_kwargs: dict[str, Any], config) -> Trainer:
    trainer = trainer_from_checkpoint(payload, **trainer_kwargs)
    trainer.configure(config)
    trainer.evaluate()
    return trainer


def trainer_from_checkpoint(payload: dict[str, Any], **trainer_kwargs: Any) -> Trainer:
    """A Trainer whose agent carries the checkpoint's weights (its step count starts at 0);
    ``payload`` comes from ``load_checkpoint``."""
    algo = get_algo(payload["algo"])
    try:
        config = from_dict(algo.config_cls, payload["config"])
    except ConfigError as err:
        raise CheckpointError(f"its settings are not valid: {err}") from None
    try:
        trainer = Trainer(algo.name, config, payload["env_id"], payload["seed"], **trainer_kwargs)
    except (ConfigError, TypeError, gym.error.Error) as err:  # e.g. DDPG on discrete actions,
        # or an environment whose package is not installed here
        raise CheckpointError(f"its agent cannot run on {payload['env_id']}: {err}") from None
    _check_agent(trainer, payload["agent"])
    try:
        trainer.agent.load_state_dict(payload["agent"])
    except (KeyError, TypeError, RuntimeError, ValueError) as err:
        raise CheckpointError(f"checkpoint contents do not fit its algorithm: {err}") from None
    return trainer


# ------------------------------------------------------------------ the archive
def _read_bytes(source: str | os.PathLike | bytes) -> bytes:
    if isinstance(source, bytes):
        data = source
    else:
        try:
            if os.path.getsize(source) > MAX_BYTES:
                raise CheckpointError(f"the file is over {MAX_BYTES // 2**20} MB, the limit")
            with open(source, "rb") as f:
                data = f.read(MAX_BYTES + 1)
        except OSError as err:
            raise CheckpointError(f"cannot read {source}: {err.strerror}") from None
    if len(data) > MAX_BYTES:
        raise CheckpointError(
            f"the file is {len(data) / 2**20:.1f} MB; checkpoints are at most "
            f"{MAX_BYTES // 2**20} MB"
        )
    return data


def _check_archive(data: bytes) -> None:
    """A zip of at most MAX_ENTRIES stored (uncompressed) entries, at most MAX_BYTES in all."""
    if not data.startswith(ZIP_MAGIC):  # torch.save writes a zip archive; anything else is not ours
        raise CheckpointError("not a readable checkpoint (it is not a file written by torch.save)")
    try:
        with zipfile.ZipFile(io.BytesIO(data)) as archive:
            entries = archive.infolist()
    except Exception:  # BadZipFile, and whatever a damaged header makes zipfile raise
        raise CheckpointError(
            "not a readable checkpoint (the file is truncated or damaged)"
        ) from None
    if len(entries) > MAX_ENTRIES:
        raise CheckpointError(f"the file holds {len(entries):,} parts; a checkpoint has far fewer")
    if any(e.compress_type != zipfile.ZIP_STORED or e.compress_size != e.file_size
           for e in entries):  # fmt: skip
        raise CheckpointError(
            "refused: parts of the file are compressed, which torch.save never does (a "
            "compressed part can unpack to far more than the file's size)"
        )
    unpacked = sum(e.file_size for e in entries)
    if unpacked > MAX_BYTES:
        raise CheckpointError(f"its contents unpack to {unpacked / 2**20:.0f} MB, over the limit")
    if any(e.filename.endswith(".pkl") and e.file_size > MAX_PICKLE for e in entries):
        raise CheckpointError(
            f"its table of contents is over {MAX_PICKLE // 2**10} kB; an agent's takes about 10 kB"
        )


def _why_unreadable(err: Exception) -> str:
    text = str(err)
    if "weights_only" in text or "Unsupported global" in text or "pickle" in text.lower():
        return "refused: the file contains pickled Python objects, not just weights"
    return "not a readable checkpoint (the file is truncated or damaged)"


# ------------------------------------------------------------------- the values
def _check_values(payload: Any) -> None:
    """Every value plain, every tensor dense and inside its storage; each container is
    visited once, so shared parts cannot multiply the work."""
    stack, seen, count = [payload], set(), 0
    while stack:
        value = stack.pop()
        count += 1
        if count > MAX_VALUES:
            raise CheckpointError(f"the file holds more than {MAX_VALUES:,} values")
        if isinstance(value, torch.Tensor):
            _check_tensor(value)
        elif isinstance(value, str):
            if len(value) > MAX_TEXT:
                raise CheckpointError(f"a text in the file is over {MAX_TEXT:,} characters long")
        elif isinstance(value, dict | list | tuple):
            if id(value) not in seen:
                seen.add(id(value))
                stack.extend([*value.keys(), *value.values()] if isinstance(value, dict) else value)
        elif value is not None and not isinstance(value, int | float):
            raise CheckpointError(f"the file holds a value of type {type(value).__name__}")


def _check_tensor(t: torch.Tensor) -> None:
    if t.layout != torch.strided or t.device.type != "cpu" or t.dtype not in DTYPES:
        raise CheckpointError("the file holds a tensor that is not plain numbers in memory")
    if not t.is_contiguous():
        raise CheckpointError(
            "refused: a tensor in the file is laid out as a view with repeated or skipped "
            "elements, which can grow far beyond the file once it is used"
        )
    needed = (t.storage_offset() + t.numel()) * t.element_size()
    if needed > t.untyped_storage().nbytes():
        raise CheckpointError("refused: a tensor in the file has more elements than it stores")


# ------------------------------------------------------------------- the header
def _check_header(payload: Any) -> None:
    if not isinstance(payload, dict) or payload.get("format") != FORMAT:
        raise CheckpointError("this file is a torch file but not a DDPG Lab checkpoint")
    if payload.get("version") != VERSION:
        raise CheckpointError(f"checkpoint version {_short(payload.get('version'))} is not "
                              f"supported (this course writes version {VERSION})")  # fmt: skip
    unknown = [k for k in payload if k not in HEADER]
    missing = [k for k in HEADER if k not in payload]
    if unknown or missing:
        what = f"unknown entries {_names(unknown)}" if unknown else f"no {_names(missing)}"
        raise CheckpointError(f"the checkpoint has {what}")
    if not isinstance(payload["algo"], str) or payload["algo"] not in ALGOS:
        raise CheckpointError(
            f"it holds an agent of an unknown algorithm {_short(payload['algo'])}"
        )
    check_env_id(payload["env_id"])
    for name in ("seed", "steps"):
        value = payload[name]
        if isinstance(value, bool) or not isinstance(value, int) or not 0 <= value < 2**63:
            raise CheckpointError(f"its {name} is not a whole number ≥ 0")
    for name in ("config", "agent"):
        if not isinstance(payload[name], dict):
            raise CheckpointError(f"its {name} is not a table of settings")
    _check_networks(payload["config"].get("hidden_sizes"))


def _check_networks(sizes: Any) -> None:
    """Networks (actor and critic) whose hidden layers alone hold more than a checkpoint can
    are refused before anything is built: a file cannot hold their weights."""
    if not isinstance(sizes, list | tuple) or not all(isinstance(s, int) for s in sizes):
        return  # no networks, or settings the config's own check refuses
    weights = 2 * 4 * sum(a * b for a, b in itertools.pairwise(sizes))  # bytes, float32
    if weights > MAX_BYTES:
        raise CheckpointError(
            f"its settings describe networks of {weights / 2**20:,.0f} MB, more than a "
            f"checkpoint of at most {MAX_BYTES // 2**20} MB can hold"
        )


def check_env_id(env_id: Any) -> None:
    """Raise CheckpointError unless ``env_id`` names a registered environment, without a
    module to import (``module:Env-v0`` would make gymnasium import ``module``)."""
    if not isinstance(env_id, str) or ":" in env_id or env_id not in gym.registry:
        raise CheckpointError(f"its environment {_short(env_id)} is not one this course can run")


def _short(value: Any, most: int = 60) -> str:
    return shorten(repr(value), most)


def _names(keys: list[Any]) -> str:
    return ", ".join(_short(k, 30) for k in keys[:5]) + (" …" if len(keys) > 5 else "")


# -------------------------------------------------------------------- the agent
def _check_agent(trainer: Trainer, given: dict) -> None:
    """The file's agent state has the entries of a fresh agent of its config, each of
    the same shape and kind; an optimiser's (``Agent.OPTIMISERS``) as ``_check_optimiser``."""
    agent, reference = trainer.agent, trainer.agent.state_dict()
    _same_entries(reference, given, "the agent")
    for key, value in reference.items():
        if key in agent.OPTIMISERS:
            params = [p for group in getattr(agent, key).param_groups for p in group["params"]]
            _check_optimiser(value, given[key], f"the agent → {key}", [p.shape for p in params])
        else:
            _check_state(value, given[key], f"the agent → {key}")


def _check_state(reference: Any, given: Any, where: str) -> None:
    """``given`` has the entries, shapes and kinds of ``reference`` (a fresh agent's state)."""
    if isinstance(reference, torch.Tensor):
        if not isinstance(given, torch.Tensor) or given.shape != reference.shape:
            raise CheckpointError(
                f"{where} should be a tensor of shape {tuple(reference.shape)}; "
                f"the file has {_described(given)}"
            )
        if given.dtype != reference.dtype:
            raise CheckpointError(f"{where} should hold {reference.dtype}, not {given.dtype}")
    elif isinstance(reference, dict):
        _same_entries(reference, given, where)
        for key, value in reference.items():
            _check_state(value, given[key], f"{where} → {key}")
    elif isinstance(reference, list | tuple):
        if not isinstance(given, list | tuple) or len(given) != len(reference):
            raise CheckpointError(f"{where} should be a list of {len(reference)}")
        for i, (ref, value) in enumerate(zip(reference, given, strict=True)):
            _check_state(ref, value, f"{where} → {i}")
    elif not _same_kind(reference, given):
        raise CheckpointError(f"{where} should be {_described(reference)}, not {_described(given)}")


def _same_entries(reference: dict, given: Any, where: str) -> None:
    if not isinstance(given, dict):
        raise CheckpointError(f"{where} should be a table; the file has {_described(given)}")
    if set(given) != set(reference):
        odd = [k for k in given if k not in reference] or [k for k in reference if k not in given]
        raise CheckpointError(f"{where} does not have the entries of this agent ({_names(odd)})")


def _check_optimiser(reference: dict, given: Any, where: str, shapes: list[torch.Size]) -> None:
    """An optimiser's state: its parameter groups as the fresh one's, and each parameter's
    state tensors either a scalar (Adam's step) or shaped as that parameter."""
    if not isinstance(given, dict) or set(given) != {"state", "param_groups"}:
        raise CheckpointError(f"{where} is not an optimiser's state")
    _check_state(reference["param_groups"], given["param_groups"], f"{where} → groups")
    params = [[g["params"] for g in groups] for groups in (given["param_groups"],
                                                         reference["param_groups"])]  # fmt: skip
    if params[0] != params[1]:
        raise CheckpointError(f"{where}'s groups name other parameters than this agent's")
    state = given["state"]
    if not isinstance(state, dict) or any(
        isinstance(i, bool) or not isinstance(i, int) or not 0 <= i < len(shapes) for i in state
    ):
        raise CheckpointError(f"{where} keeps state for parameters this agent does not have")
    for i, entries in state.items():
        if not isinstance(entries, dict):
            raise CheckpointError(f"{where} → state {i} is not a table")
        for name, value in entries.items():
            if isinstance(value, torch.Tensor):
                if value.numel() != 1 and value.shape != shapes[i]:
                    raise CheckpointError(
                        f"{where} → state {i} → {_short(name, 30)} has shape "
                        f"{tuple(value.shape)}, but its parameter has {tuple(shapes[i])}"
                    )
            elif not _same_kind(0.0, value):
                raise CheckpointError(f"{where} → state {i} holds {_described(value)}")


def _same_kind(reference: Any, given: Any) -> bool:
    if isinstance(reference, bool) or reference is None or isinstance(reference, str):
        return type(given) is type(reference)
    if isinstance(reference, int):
        return isinstance(given, int) and not isinstance(given, bool)
    if isinstance(reference, float):
        return isinstance(given, int | float) and not isinstance(given, bool)
    return False


def _described(value: Any) -> str:
    if isinstance(value, torch.Tensor):
        return f"a tensor of shape {tuple(value.shape)}"
    return f"a {type(value).__name__}"


# ------------------------------------------------- an upload, loaded in a child
def check_in_child(data: bytes, memory_mb: int = CHILD_MEMORY_MB,
                   timeout_s: float = CHILD_TIMEOUT_S) -> None:  # fmt: skip
    """Load ``data`` as ``load_checkpoint`` and ``trainer_from_checkpoint`` would, in a
    child process allowed ``memory_mb`` MB more than a fresh interpreter and
    ``timeout_s`` seconds; raise CheckpointError with the child's reason, or with the
    limit it ran into. Loading the same bytes here afterwards does the same work (bounded by
    ``_check_archive``: at most ``MAX_PICKLE`` of Python unpickling, the rest plain reads).
    At most ``CHILDREN`` checks run at once, server-wide; a file waits its turn."""
    if not _CHECKING.acquire(timeout=timeout_s):
        raise CheckpointError(
            "the server is busy checking other learners' files: upload it again in a minute"
        )
    try:
        _check_in_child(data, memory_mb, timeout_s)
    finally:
        _CHECKING.release()


def _check_in_child(data: bytes, memory_mb: int, timeout_s: float) -> None:
    try:
        child = subprocess.run(
            [sys.executable, "-m", "ddpg_core.checkpoint", str(memory_mb)], input=data,
            capture_output=True, timeout=timeout_s, env=child_env(),
        )  # fmt: skip
    except subprocess.TimeoutExpired:
        raise CheckpointError(f"refused: loading it took longer than {timeout_s:.0f} s") from None
    if child.returncode == _REFUSED:
        raise CheckpointError(child.stdout.decode("utf-8", "replace").strip())
    if child.returncode in (_TOO_BIG, -signal.SIGKILL, -signal.SIGSEGV):
        raise CheckpointError(
            f"refused: loading it needed more than the {memory_mb:,} MB of memory one "
            "upload may use on this server"
        )
    if child.returncode != 0:
        raise CheckpointError(f"it could not be checked (the check ended with {child.returncode})")


def _child(memory_mb: int) -> int:
    """The child of ``check_in_child``: the file on stdin; exit 0 if it loads."""
    data = sys.stdin.buffer.read(MAX_BYTES + 1)
    set_torch_threads(1)  # as every entry point: no thread pools to reserve memory for
    with open("/proc/self/statm") as f:  # pages of virtual memory in use, torch imported
        in_use = int(f.read().split()[0]) * os.sysconf("SC_PAGE_SIZE")
    limit = in_use + memory_mb * 2**20
    resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    try:
        trainer_from_checkpoint(load_checkpoint(data), eval_episodes=1)
    except CheckpointError as err:
        print(err)
        return _REFUSED
    except (MemoryError, RuntimeError):  # torch's allocator raises RuntimeError when refused
        return _TOO_BIG
    return 0


if __name__ == "__main__":
    sys.exit(_child(int(sys.argv[1])))
