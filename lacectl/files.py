"""One place where lacectl reads the files people hand it, and turns a bad one into a clear error.

Every reader names the file and what is wrong with it (missing, a folder, truncated,
binary, malformed, not the kind of file expected) as a FileFormatError. None of them
runs code from the file: YAML is read with safe_load, .npz without pickles, and
model files with torch's weights-only loader.
"""
from __future__ import annotations

from pathlib import Path

from lacectl.errors import FileFormatError


def existing_file(path, what: str) -> Path:
    """`path` as a Path, or a FileFormatError if it is not a readable file."""
    p = Path(path)
    if p.is_dir():
        raise FileFormatError(f"{what} {p}: is a folder, expected a file")
    if not p.is_file():
        raise FileFormatError(f"{what} {p}: no such file")
    return p


def read_model(path) -> dict:
    """A model file's contents: tensors and plain metadata (numbers, strings, lists, dicts) only."""
    import pickle

    import torch
    p = existing_file(path, "model")
    try:
        return torch.load(p, map_location="cpu", weights_only=True)
    except (pickle.UnpicklingError, RuntimeError, EOFError, OSError) as e:
        raise FileFormatError(f"model {p}: not a lacectl model file ({type(e).__name__}: {str(e).splitlines()[0]})") from e
