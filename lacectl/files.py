"""One place where lacectl reads the files people hand it, and turns a bad one into a clear error.

Every reader names the file and what is wrong with it (missing, a folder, truncated,
binary, malformed, not the kind of file expected) as a FileFormatError. None of them
runs code from the file: YAML is read with a safe loader, .npz without pickles, and
model files with torch's weights-only loader. None of them lets a file exhaust memory:
text has a size cap, YAML a cap on what its anchors and aliases expand to, and every
.npz member's declared shape is checked against the bytes the member really holds
before anything is allocated.

Each reader takes `what` (the kind of file, for the message: "scene", "dataset", ...)
and `error`, the FileFormatError subclass to raise (DatasetError, CheckpointError).
"""
from __future__ import annotations

import json
import pickle
import re
import xml.etree.ElementTree as ET
import zipfile
from contextlib import contextmanager
from importlib import resources
from pathlib import Path

import numpy as np
import yaml

from lacectl.errors import FileFormatError

def shipped(kind: str, name: str = "", suffix: str = ".yaml") -> Path:
    """A data file shipped in the package, lacectl/data/<kind>/<name><suffix> (name empty: the folder)."""
    folder = Path(str(resources.files("lacectl") / "data" / kind))
    return folder / f"{name}{suffix}" if name else folder


def shipped_names(kind: str, suffix: str = ".yaml") -> list[str]:
    """The names of the files shipped in lacectl/data/<kind>/."""
    return sorted(p.name[:-len(suffix)] for p in shipped(kind).iterdir() if p.name.endswith(suffix))


MAX_TEXT_BYTES = 64 * 2 ** 20      # a YAML or JSON file people write by hand (or we write) is far smaller
MAX_YAML_VALUES = 10 ** 6          # values a YAML document may expand to through its aliases
DEFLATE_MAX_RATIO = 1100           # deflate cannot expand data more than ~1032 times

# YAML 1.1 (PyYAML's) reads a number with an exponent but no point, or no sign in the exponent (5e-4, 1.0e4, 2E3),
# as a string; YAML 1.2 and people read it as a number, and so does lacectl: (tag, regexp, first characters)
YAML_RESOLVERS = [("tag:yaml.org,2002:float",
                   re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$"),
                   list("-+0123456789."))]


class PyYamlLoader(yaml.SafeLoader):
    """PyYAML's own safe loader (pure Python), plus YAML_RESOLVERS."""


class YamlDumper(yaml.SafeDumper):
    """yaml.safe_dump's dumper, which quotes a string such as '5e-4' that the loaders would read as a number."""


for _tag, _regexp, _first in YAML_RESOLVERS:
    PyYamlLoader.add_implicit_resolver(_tag, _regexp, _first)
    YamlDumper.add_implicit_resolver(_tag, _regexp, _first)
if getattr(yaml, "__with_libyaml__", False):
    class YamlLoader(yaml.CSafeLoader):
        """libyaml's safe loader (C, several times faster: benchmarks/yaml_load.py), plus YAML_RESOLVERS."""
    for _tag, _regexp, _first in YAML_RESOLVERS:
        YamlLoader.add_implicit_resolver(_tag, _regexp, _first)
else:
    YamlLoader = PyYamlLoader
MAX_YAML_RECHECK_BYTES = 2 ** 20       # a malformed YAML file up to this size is read again for PyYAML's message


def _load_yaml(text: str):
    """The document in `text`, read with YamlLoader. Where libyaml finds it malformed, PyYAML's loader reads it again
    for its error, the one lacectl always gave: libyaml's are terser (an undefined alias without its name, a
    truncated file's end a line late, deep nesting not as such); not for a file over MAX_YAML_RECHECK_BYTES."""
    try:
        return yaml.load(text, Loader=YamlLoader)
    except yaml.YAMLError:
        if YamlLoader is PyYamlLoader or len(text) > MAX_YAML_RECHECK_BYTES:
            raise
        return yaml.load(text, Loader=PyYamlLoader)


def yaml_text(data, **options) -> str:
    """`data` as YAML text that read_yaml reads back the same (options as yaml.safe_dump's)."""
    return yaml.dump(data, Dumper=YamlDumper, **options)


def existing_file(path, what: str, error=FileFormatError) -> Path:
    """`path` as a Path, or a FileFormatError if it is not a readable file."""
    p = Path(path)
    if p.is_dir():
        raise error(f"{what} {p}: is a folder, expected a file")
    if not p.is_file():
        raise error(f"{what} {p}: no such file")
    return p


def read_text(path, what: str, error=FileFormatError, max_bytes: int = MAX_TEXT_BYTES) -> str:
    """A UTF-8 text file's contents; a binary file, or one over `max_bytes`, is an error."""
    p = existing_file(path, what, error)
    try:
        size = p.stat().st_size
        if size > max_bytes:
            raise error(f"{what} {p}: {size} bytes, more than the {max_bytes} a {what} file may have")
        raw = p.read_bytes()
    except OSError as e:
        raise error(f"{what} {p}: cannot be read ({type(e).__name__}: {e.strerror or e})") from e
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{what} {p}: a binary file, not UTF-8 text (byte {raw[e.start]:#04x} at offset {e.start})") from e
    if "\x00" in text:
        raise error(f"{what} {p}: a binary file, not text (a NUL byte at offset {text.index(chr(0))})")
    return text


def _expanded_size(data, budget: int) -> int:
    """How many values `data` holds counting every alias again (a YAML 'billion laughs' shares
    its lists); stops counting past `budget`."""
    n, stack = 0, [data]
    while stack and n <= budget:
        x = stack.pop()
        n += 1
        if isinstance(x, dict):
            stack.extend(x.keys())
            stack.extend(x.values())
        elif isinstance(x, (list, tuple)):
            stack.extend(x)
    return n


def read_yaml(path, what: str, error=FileFormatError, allow_empty: bool = False) -> dict:
    """A YAML file holding a mapping, read with YamlLoader, a safe loader (no tags that build Python objects).

    An empty file is {} where `allow_empty`, else an error; a top level that is not a mapping is an error."""
    p = existing_file(path, what, error)
    text = read_text(p, what, error)
    try:
        data = _load_yaml(text)
    except yaml.constructor.ConstructorError as e:
        where = f" (line {e.problem_mark.line + 1})" if e.problem_mark else ""
        raise error(f"{what} {p}: {e.problem}{where}: lacectl reads plain YAML only (mappings, lists, numbers, "
                    f"strings); a tag that builds a Python object is refused") from e
    except yaml.MarkedYAMLError as e:
        mark = e.problem_mark
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        context = f" {e.context}:" if e.context else ""
        raise error(f"{what} {p}: malformed YAML{where}:{context} {e.problem} (truncated or not YAML?)") from e
    except yaml.YAMLError as e:
        raise error(f"{what} {p}: malformed YAML: {str(e).splitlines()[0]}") from e
    except RecursionError as e:
        raise error(f"{what} {p}: YAML nested too deeply") from e
    if data is None:
        if allow_empty:
            return {}
        raise error(f"{what} {p}: an empty file")
    if not isinstance(data, dict):
        raise error(f"{what} {p}: expected a YAML mapping at the top, got a {type(data).__name__}")
    if _expanded_size(data, MAX_YAML_VALUES) > MAX_YAML_VALUES:
        raise error(f"{what} {p}: expands to more than {MAX_YAML_VALUES} values through its YAML aliases; "
                    f"refused")
    return data


def read_xml(path, what: str, error=FileFormatError):
    """An XML file's root element (a URDF). ElementTree builds elements and strings only; a document type
    declaration (where entity expansion lives) is refused."""
    p = existing_file(path, what, error)
    text = read_text(p, what, error)
    if "<!DOCTYPE" in text or "<!ENTITY" in text:
        raise error(f"{what} {p}: declares a document type or entities; refused")
    try:
        return ET.fromstring(text)
    except ET.ParseError as e:
        raise error(f"{what} {p}: malformed XML: {e}") from e


def read_json(path, what: str, error=FileFormatError):
    """A JSON file's contents (json only ever builds dicts, lists, strings and numbers)."""
    p = existing_file(path, what, error)
    text = read_text(p, what, error)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise error(f"{what} {p}: malformed JSON at line {e.lineno}, column {e.colno}: {e.msg}") from e
    except RecursionError as e:
        raise error(f"{what} {p}: JSON nested too deeply") from e


def _npy_header(f, version):
    if version == (1, 0):
        return np.lib.format.read_array_header_1_0(f)
    if version == (2, 0):
        return np.lib.format.read_array_header_2_0(f)
    return np.lib.format._read_array_header(f, version)     # 3.0: 2.0 with a UTF-8 header


def read_npz(path, what: str, keys=(), error=FileFormatError) -> dict:
    """An .npz file's arrays as a dict; `keys` must all be there.

    Reads plain arrays only: a member holding Python objects (which np.load would unpickle) is
    refused, and so is one whose header declares more data than the member holds (a crafted header
    declaring a huge array), before anything is allocated."""
    p = existing_file(path, what, error)
    try:
        archive = zipfile.ZipFile(p)
    except (zipfile.BadZipFile, OSError, ValueError) as e:
        raise error(f"{what} {p}: unreadable, not an .npz archive (truncated, or another kind of file: {e})") from e
    out = {}
    with archive:
        for info in archive.infolist():
            name = info.filename
            if not name.endswith(".npy"):
                raise error(f"{what} {p}: member {name!r} is not a .npy array")
            key = name[:-4]
            if info.compress_type not in (zipfile.ZIP_STORED, zipfile.ZIP_DEFLATED):
                raise error(f"{what} {p}: member {key!r} uses compression {info.compress_type}; "
                            f"expected stored or deflated")
            limit = info.compress_size * (1 if info.compress_type == zipfile.ZIP_STORED else DEFLATE_MAX_RATIO)
            if info.file_size > max(limit, 1024):
                raise error(f"{what} {p}: member {key!r} declares {info.file_size} bytes from {info.compress_size} "
                            f"stored: more than its compression can hold (a crafted or corrupt file)")
            try:
                with archive.open(info) as f:
                    version = np.lib.format.read_magic(f)
                    shape, fortran, dtype = _npy_header(f, version)
                    if dtype.hasobject:
                        raise error(f"{what} {p}: member {key!r} holds Python objects (dtype {dtype}); lacectl "
                                    f"reads plain numeric and text arrays only (loading objects would run code)")
                    count = int(np.prod(shape, dtype=object))
                    nbytes = count * dtype.itemsize
                    held = info.file_size - f.tell()
                    if nbytes != held:
                        raise error(f"{what} {p}: member {key!r} declares shape {tuple(shape)} of {dtype} "
                                    f"({nbytes} bytes), but holds {held} bytes (truncated or crafted)")
                    buf = bytearray(nbytes)
                    got = f.readinto(buf) if nbytes else 0
                    if got != nbytes:
                        raise error(f"{what} {p}: member {key!r} is truncated ({got} of {nbytes} bytes)")
            except FileFormatError:
                raise
            except (zipfile.BadZipFile, OSError, ValueError, EOFError, SyntaxError, TypeError) as e:
                raise error(f"{what} {p}: member {key!r} is unreadable (truncated or corrupt: "
                            f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from e
            except Exception as e:       # zlib.error and friends
                raise error(f"{what} {p}: member {key!r} is unreadable (truncated or corrupt: "
                            f"{type(e).__name__}: {str(e).splitlines()[0] if str(e) else ''})") from e
            out[key] = np.frombuffer(buf, dtype=dtype).reshape(shape, order="F" if fortran else "C")
    missing = [k for k in keys if k not in out]
    if missing:
        raise error(f"{what} {p}: missing {', '.join(repr(k) for k in missing)} (it holds {sorted(out) or 'nothing'})")
    return out


def npz_json(arrays: dict, key: str, path, what: str, error=FileFormatError) -> dict:
    """The JSON mapping stored as text in member `key` of an .npz read by read_npz."""
    a = arrays[key]
    if a.shape != () or a.dtype.kind != "U":
        raise error(f"{what} {path}: member {key!r} is a {a.dtype} array of shape {a.shape}, expected JSON text")
    try:
        value = json.loads(str(a))
    except (json.JSONDecodeError, RecursionError) as e:
        raise error(f"{what} {path}: member {key!r} is not JSON ({type(e).__name__}: {e})") from e
    if not isinstance(value, dict):
        raise error(f"{what} {path}: member {key!r} is a JSON {type(value).__name__}, expected a mapping")
    return value


CONVERT = "python -m lacectl.ais.convert"


def read_model(path, what: str = "model", error=FileFormatError) -> dict:
    """A model file's contents: tensors and plain metadata (numbers, strings, lists, dicts) only,
    through torch's weights-only loader. A file that only loads by running code from it (an older
    format, or a hostile one) is refused with the command that converts a trusted one."""

    import torch
    p = existing_file(path, what, error)
    try:
        data = torch.load(p, map_location="cpu", weights_only=True)
    except pickle.UnpicklingError as e:
        text = str(e)
        if "Weights only load failed" not in text:
            raise error(f"{what} {p}: not a torch model file (truncated or corrupt: {text.splitlines()[0]})") from e
        m = (re.search(r"WeightsUnpickler error: (.*)", text)
             or re.search(r"^(.*(?:GLOBAL|Unsupported|unsupported).*)$", text, flags=re.M))
        detail = m.group(1).split(" was not an allowed global")[0].strip(" .") if m else "unsupported content"
        raise error(f"{what} {p}: saved in a format that loads only by running Python code from the file "
                    f"({detail}); lacectl loads model files with torch's weights-only loader. If you trust "
                    f"where the file came from, convert it once: {CONVERT} {p} NEW.pt") from e
    except Exception as e:          # RuntimeError (not a zip), EOFError, struct.error, ... : not a model file
        first = str(e).splitlines()[0] if str(e) else ""
        raise error(f"{what} {p}: not a torch model file (truncated or corrupt: {type(e).__name__}: {first})") from e
    if not isinstance(data, dict):
        raise error(f"{what} {p}: holds a {type(data).__name__}, expected a checkpoint (a dict)")
    return data


def require_keys(data: dict, keys, path, what: str, error=FileFormatError) -> dict:
    """`data` (a checkpoint's dict) if it has every one of `keys`, else an error naming those missing."""
    missing = [k for k in keys if k not in data]
    if missing:
        raise error(f"{what} {path}: missing {', '.join(repr(k) for k in missing)} "
                    f"(it holds {sorted(map(str, data)) or 'nothing'})")
    return data


@contextmanager
def writing(path):
    """Name `path` in an OSError raised while writing it: a full disk's error names no file of its own."""
    try:
        yield
    except OSError as e:
        if e.filename is not None or e.errno is None:
            raise
        raise type(e)(e.errno, e.strerror, str(path)) from e
