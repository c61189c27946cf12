"""Rewrite a model or training checkpoint saved in an older, pickle-dependent format as plain data.

    python -m lacectl.ais.convert OLD.pt NEW.pt

lacectl reads every model file with torch's weights-only loader, which refuses a
file that would run Python code to load (numpy arrays and scalars pickled as such,
or any other object). Such a file can only be read with the unsafe loader, which
runs whatever the file holds: convert only a file you trust (your own, or from
someone you trust). This command is that one explicit step: it loads OLD.pt with
the unsafe loader, turns numpy arrays into tensors (same dtype, same bits) and
numpy scalars into Python numbers, refuses anything else that is not a tensor,
number, string, None, list, tuple or dict, writes NEW.pt, and checks that NEW.pt
loads with the weights-only loader and holds the same tensors, bit for bit.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import torch

from lacectl.errors import FileFormatError, LacectlError
from lacectl.files import existing_file, read_model


def plain(obj, where: str = "checkpoint"):
    """`obj` with numpy values made tensors / Python numbers; anything else not plain is an error."""
    if isinstance(obj, torch.Tensor) or type(obj) in (str, int, float, bool, type(None)):
        return obj
    if isinstance(obj, np.ndarray):
        if obj.dtype.hasobject:
            raise FileFormatError(f"{where}: a numpy array of Python objects; cannot convert it to plain data")
        return torch.from_numpy(np.ascontiguousarray(obj).copy())
    if isinstance(obj, np.generic):
        return obj.item()
    if isinstance(obj, dict):
        out = {}
        for k, v in obj.items():
            key = k.item() if isinstance(k, np.generic) else k
            if type(key) not in (str, int):
                raise FileFormatError(f"{where}: key {k!r} is a {type(k).__name__}; cannot convert it")
            out[key] = plain(v, f"{where}[{key!r}]")
        return out
    if isinstance(obj, (list, tuple)):
        items = [plain(v, f"{where}[{i}]") for i, v in enumerate(obj)]
        return items if isinstance(obj, list) else tuple(items)
    raise FileFormatError(f"{where}: a {type(obj).__module__}.{type(obj).__name__}; not a tensor, number, "
                          f"string, list or dict, so it cannot be converted to plain data")


def _tensors(obj, where="", out=None) -> dict:
    out = {} if out is None else out
    if isinstance(obj, torch.Tensor):
        out[where] = obj
    elif isinstance(obj, dict):
        for k, v in obj.items():
            _tensors(v, f"{where}[{k!r}]", out)
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            _tensors(v, f"{where}[{i}]", out)
    return out


def _same(a: torch.Tensor, b: torch.Tensor) -> bool:
    """Bit for bit: dtype, shape and every byte (NaNs included)."""
    if a.dtype != b.dtype or a.shape != b.shape:
        return False
    a, b = a.detach().cpu().contiguous(), b.detach().cpu().contiguous()
    return a.reshape(-1).view(torch.uint8).numpy().tobytes() == b.reshape(-1).view(torch.uint8).numpy().tobytes()


def convert(old, new) -> dict:
    """Convert the trusted file `old` into `new` (see the module's docstring); returns a summary."""
    old, new = existing_file(old, "model"), Path(new)
    try:
        unsafe = torch.load(old, map_location="cpu", weights_only=False)     # the one explicit, unsafe load
    except Exception as e:
        raise FileFormatError(f"model {old}: cannot be loaded even with the unsafe loader "
                              f"({type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from e
    data = plain(unsafe, str(old))
    tmp = new.with_name(new.name + ".tmp")
    torch.save(data, tmp)
    back = read_model(tmp)                       # the weights-only loader, as lacectl reads it
    expected, got = _tensors(plain(unsafe, str(old))), _tensors(back)
    if expected.keys() != got.keys() or not all(_same(expected[k], got[k]) for k in expected):
        tmp.unlink()
        raise FileFormatError(f"model {old}: the converted file does not hold the same tensors; not written")
    tmp.replace(new)
    return {"tensors": len(got), "numbers": sum(t.numel() for t in got.values())}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m lacectl.ais.convert", description=__doc__.split("\n\n")[0],
                                 epilog="Loading OLD runs code from it: convert only files you trust.")
    ap.add_argument("old", help="the file in the old format (loaded with torch's unsafe loader)")
    ap.add_argument("new", help="where to write it in the safe format")
    args = ap.parse_args(argv)
    try:
        s = convert(args.old, args.new)
    except LacectlError as e:
        print(f"lacectl.ais.convert: error: {e}", file=sys.stderr)
        return 2
    print(f"wrote {args.new}: {s['tensors']} tensors ({s['numbers']} numbers), the same bit for bit as in "
          f"{args.old}; it loads with torch's weights-only loader")
    return 0


if __name__ == "__main__":
    sys.exit(main())
