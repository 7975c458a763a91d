"""Reading and checking command-line input: files or stdin, JSON documents, numeric
flags, output paths. Every failure is an :class:`InvalidInputError` naming the flag,
file or JSON path, which ``armpose.cli.main`` prints on one line (exit 2)."""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path
from typing import Any

import numpy as np

from armpose.errors import InvalidInputError

MAX_DEPTH = 64          # nesting levels accepted in an input document (the schemas need < 6)
_FLOAT_DIGITS = 309     # an integer literal with more digits is beyond the float range


def read_text(path: str, field: str = "input") -> str:
    """The UTF-8 text of ``path`` (``-``: stdin); refuses missing files, folders,
    unreadable or non-UTF-8 files and empty input."""
    where = "stdin" if path == "-" else path
    check_path(path, field)
    try:
        if path == "-":
            text = sys.stdin.read()
        else:
            if Path(path).is_dir():
                raise InvalidInputError(field, f"{path} is a folder, not a file")
            with open(path, encoding="utf-8") as fh:
                text = fh.read()
    except UnicodeDecodeError as exc:
        raise InvalidInputError(field, f"{where} is not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise InvalidInputError(field, f"cannot read {where}: {exc.strerror or exc}") from None
    if not text.strip():
        raise InvalidInputError(field, f"{where} is empty")
    return text


def _parse_int(literal: str) -> int | float:
    # Integers beyond the float range become ±inf, reported with their path by _check_tree
    # (int("1" + 4300 zeros) would raise a ValueError with no field).
    if len(literal.lstrip("-")) > _FLOAT_DIGITS:
        return -math.inf if literal.startswith("-") else math.inf
    return int(literal)


def _constant(name: str) -> float:
    raise InvalidInputError("input", f"{name} is not a JSON number (give a finite number or null)")


def parse_json(text: str, field: str = "input") -> Any:
    """A JSON document whose numbers are all finite and whose nesting is at most
    :data:`MAX_DEPTH` levels."""
    try:
        doc = json.loads(text, parse_int=_parse_int, parse_constant=_constant)
    except json.JSONDecodeError as exc:
        raise InvalidInputError(field, f"not valid JSON: {exc.msg} at line {exc.lineno} column {exc.colno}") from None
    except RecursionError:
        raise InvalidInputError(field, f"nested deeper than {MAX_DEPTH} levels") from None
    _check_tree(doc, field)
    return doc


def read_json(path: str, field: str = "input") -> Any:
    """:func:`parse_json` of :func:`read_text`."""
    return parse_json(read_text(path, field), field)


def _check_tree(doc: Any, field: str) -> None:
    """Refuse non-finite numbers and deep nesting, naming the JSON path (iterative, so
    that the check itself cannot overflow the stack)."""
    # (value, its path, depth, the path of the nearest enclosing object key)
    stack: list[tuple[Any, str, int, str]] = [(doc, "", 0, "")]
    while stack:
        value, path, depth, key_path = stack.pop()
        if depth > MAX_DEPTH:  # name the key that holds the deep part, not 64 "[0]"
            raise InvalidInputError(key_path or field, f"nested deeper than {MAX_DEPTH} levels")
        if isinstance(value, float) and not math.isfinite(value):
            raise InvalidInputError(path or field, "number beyond the float range")
        if isinstance(value, dict):
            for k, v in value.items():
                p = f"{path}.{k}" if path else str(k)
                stack.append((v, p, depth + 1, p))
        elif isinstance(value, list):
            stack += [(v, f"{path or field}[{i}]", depth + 1, key_path) for i, v in enumerate(value)]


def require_object(doc: Any, field: str = "input") -> dict:
    """``doc`` when it is a JSON object."""
    if not isinstance(doc, dict):
        raise InvalidInputError(field, f"must be a JSON object, got {type(doc).__name__}")
    return doc


def check_number(value: float | None, flag: str, low: float | None = None, high: float | None = None,
                 low_open: bool = False) -> None:
    """Refuse a non-finite ``value`` or one outside ``[low, high]`` (``(low, high]`` with
    ``low_open``); None passes (flag not given)."""
    if value is None:
        return
    if not math.isfinite(value):
        raise InvalidInputError(flag, f"must be a finite number, got {value!r}")
    if low is not None and (value <= low if low_open else value < low):
        raise InvalidInputError(flag, f"must be {'>' if low_open else '>='} {low:g}, got {value!r}")
    if high is not None and value > high:
        raise InvalidInputError(flag, f"must be <= {high:g}, got {value!r}")


def check_path(path: str, flag: str) -> None:
    """Refuse a file name the OS cannot take (empty, or with a NUL byte)."""
    if not path or "\x00" in path:
        raise InvalidInputError(flag, f"{path!r} is not a valid file name")


def check_output_path(path: str | None, flag: str) -> None:
    """Refuse an output file that cannot be written: a folder, a missing or read-only
    parent folder."""
    if path is None:
        return
    check_path(path, flag)
    p = Path(path)
    if p.is_dir():
        raise InvalidInputError(flag, f"{path} is a folder, not a file")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise InvalidInputError(flag, f"folder {parent} does not exist")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InvalidInputError(flag, f"{path} is not writable")


def json_number(value: Any, key: str) -> float:
    """A JSON number (not a bool) as a float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise InvalidInputError(key, f"must be a number, got {type(value).__name__}")
    return float(value)


def json_array(value: Any, key: str, size: int | None = None, scalar: bool = False) -> np.ndarray:
    """A (nested) list of numbers as a float array, ``size`` values if given; with
    ``scalar`` one number is accepted too."""
    if scalar and not isinstance(value, list):
        return np.asarray(json_number(value, key))
    if not isinstance(value, list) or any(not isinstance(v, (int, float)) or isinstance(v, bool)
                                          for v in _leaves(value)):
        raise InvalidInputError(key, "must be a list of numbers")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(key, "must be a regular nested list of numbers (all rows the same length)") from None
    if size is not None and arr.size != size:
        raise InvalidInputError(key, f"must hold {size} numbers, got {arr.size}")
    return arr


def json_model(path: str | None, flag: str = "--model") -> None:
    """Refuse a ``--model`` file that cannot be read as UTF-8 text (the model loader then
    names the TOML field)."""
    if path is not None:
        read_text(path, flag)


def _leaves(value: Any):
    stack = [value]
    while stack:
        v = stack.pop()
        if isinstance(v, list):
            stack += v
        else:
            yield v
