"""Reading tensor files safely, and matching their keys and shapes against a model.

Pickles can run code when loaded, so a file is identified by its leading bytes before anything
parses it: safetensors is read as such; a torch pickle is refused unless the caller allows
``torch.load(weights_only=True)`` (AudioCLIP's published ``.pt`` files need that).
"""
from __future__ import annotations

import struct
from collections.abc import Mapping
from pathlib import Path

import torch
from safetensors import SafetensorError
from safetensors.torch import load_file

from audio_vla_core.model.errors import CheckpointError, cause

_ZIP_MAGIC = b"PK\x03\x04"
_PICKLE_PROTOCOL = 0x80
_LISTED = 8


def file_kind(path: Path) -> str:
    """``"safetensors"``, ``"pickle"`` (torch.save, zip or legacy), ``"empty"`` or ``"unknown"``.

    safetensors starts with its JSON header's length (8 bytes, little-endian) and then ``{``.
    """
    try:
        with path.open("rb") as f:
            head = f.read(9)
        size = path.stat().st_size
    except OSError as e:
        raise CheckpointError(f"cannot read {path}: {e.strerror}") from e
    if not size:
        return "empty"
    if len(head) == 9 and head[8:9] == b"{" and 0 < struct.unpack("<Q", head[:8])[0] <= size - 8:
        return "safetensors"
    if head[:4] == _ZIP_MAGIC or (len(head) > 1 and head[0] == _PICKLE_PROTOCOL):
        return "pickle"
    return "unknown"


def refuse_pickle(path: Path) -> CheckpointError:
    return CheckpointError(
        f"refusing to load {path}: it is a pickle (torch.save) file, and unpickling can run "
        "arbitrary code; Audio-VLA checkpoints are safetensors + JSON "
        "(write them with audio_vla_core.model.save_checkpoint)"
    )


def read_tensors(path: str | Path, *, allow_torch_pickle: bool = False) -> dict[str, torch.Tensor]:
    """All tensors of a safetensors file, or of a torch file loaded with ``weights_only=True``."""
    path = Path(path)
    try:
        is_file = path.is_file()
    except OSError as e:  # a name too long, say
        raise CheckpointError(f"cannot read {path}: {e.strerror}") from e
    if not is_file:
        raise CheckpointError(f"no such checkpoint file: {path}")
    kind = file_kind(path)
    if kind == "safetensors":
        try:
            return load_file(path)
        except (SafetensorError, OSError) as e:
            raise CheckpointError(f"{path} is a damaged safetensors file ({cause(e)})") from e
    if kind == "empty":
        raise CheckpointError(f"{path} is empty (0 bytes)")
    if kind != "pickle":
        raise CheckpointError(f"{path} is neither a safetensors file (an 8-byte header length "
                              "that fits the file, then a JSON header) nor a torch file")
    if not allow_torch_pickle:
        raise refuse_pickle(path)
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as e:  # a damaged file fails anywhere in torch's unpickler, as anything
        raise CheckpointError(f"{path} is not a plain tensor dictionary ({cause(e)})") from e
    if not isinstance(state, Mapping) or not all(
        isinstance(k, str) and isinstance(v, torch.Tensor) for k, v in state.items()
    ):
        raise CheckpointError(f"{path} does not hold a flat name -> tensor dictionary")
    return dict(state)


def _listed(names: list[str]) -> str:
    shown = ", ".join(names[:_LISTED])
    return shown + (f" and {len(names) - _LISTED} more" if len(names) > _LISTED else "")


def match_state(expected: Mapping[str, torch.Size], found: Mapping[str, torch.Tensor],
                source: str) -> None:
    """Raise a CheckpointError naming every missing, unexpected or differently shaped tensor."""
    missing = sorted(set(expected) - set(found))
    unexpected = sorted(set(found) - set(expected))
    shapes = sorted(
        f"{k}: file {list(found[k].shape)} vs model {list(expected[k])}"
        for k in set(expected) & set(found) if tuple(found[k].shape) != tuple(expected[k])
    )
    problems = [
        f"{len(items)} {what} ({_listed(items)})"
        for what, items in (("missing", missing), ("unexpected", unexpected),
                            ("with other shapes", shapes)) if items
    ]
    if problems:
        raise CheckpointError(f"{source} does not fit the model: " + "; ".join(problems))
