"""JSON encoding (orjson) shared by summaries, logs and batch results."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import orjson

_OPTS = orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS


def dumps(obj: Any, *, indent: bool = False) -> bytes:
    """Encode ``obj`` (numpy arrays and scalars allowed); NaN and inf become null."""
    return orjson.dumps(obj, option=_OPTS | (orjson.OPT_INDENT_2 if indent else 0))


def write_json(path: str | Path, obj: Any, *, indent: bool = True) -> Path:
    """Write ``obj`` to ``path`` atomically (temporary file, then rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_bytes(dumps(obj, indent=indent) + b"\n")
    tmp.replace(path)
    return path


def read_json(path: str | Path) -> Any:
    """Read a JSON file."""
    return orjson.loads(Path(path).read_bytes())
