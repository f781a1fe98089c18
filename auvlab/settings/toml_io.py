"""Reading settings TOML files, and writing any settings dataclass as TOML.

[`read_toml()`][auvlab.settings.toml_io.read_toml] reads UTF-8 TOML into plain tables,
refusing with a ParameterError (naming the option that gave the file) what cannot be
settings: a missing or unreadable file, bytes that are not UTF-8, text that is not TOML,
a file larger or nested deeper than the budgets of auvlab.settings.budgets.
[`dumps()`][auvlab.settings.toml_io.dumps] writes every field of a settings dataclass,
each with its unit as a comment (from the schema), as TOML that reads back to the same
object.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

from auvlab.errors import ParameterError
from auvlab.settings.budgets import MAX_TOML_BYTES, MAX_TOML_DEPTH
from auvlab.settings.schema import field_specs, is_section


def read_toml(path: str | Path, field_name: str = "config") -> dict[str, Any]:
    """The tables of a TOML file; anything that is not a readable UTF-8 TOML file of at
    most MAX_TOML_BYTES bytes and MAX_TOML_DEPTH levels is a ParameterError naming
    ``field_name`` (the option that gave the path)."""
    try:
        with open(path, "rb") as fh:
            raw = fh.read(MAX_TOML_BYTES + 1)
    except OSError as exc:
        raise ParameterError(field_name, str(path),
                             f"a readable TOML file ({exc.strerror or exc})") from exc
    if len(raw) > MAX_TOML_BYTES:
        raise ParameterError(field_name, str(path),
                             f"a TOML file of at most {MAX_TOML_BYTES} bytes")
    return parse_toml(raw, field_name, str(path))


def parse_toml(raw: bytes | str, field_name: str = "config",
               shown: str = "<text>") -> dict[str, Any]:
    """The tables of TOML text (see [`read_toml()`][auvlab.settings.toml_io.read_toml])."""
    if isinstance(raw, bytes):
        try:
            text = raw.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise ParameterError(field_name, shown, f"a UTF-8 text file (byte "
                                 f"0x{raw[exc.start]:02x} at offset {exc.start} is not "
                                 "UTF-8)") from None
    else:
        text = raw
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(field_name, shown, f"valid TOML ({exc})") from None
    except RecursionError:
        raise ParameterError(field_name, shown, f"TOML nested at most {MAX_TOML_DEPTH} "
                             "levels deep") from None
    except (ValueError, TypeError) as exc:  # e.g. a float that overflows the parser
        raise ParameterError(field_name, shown, f"valid TOML ({exc})") from None
    depth = _depth(data)
    if depth > MAX_TOML_DEPTH:
        raise ParameterError(field_name, shown, f"TOML nested at most {MAX_TOML_DEPTH} "
                             f"levels deep (this file: {depth})")
    return data


def _depth(value: Any) -> int:
    """Nesting depth of tables and arrays, without recursion."""
    deepest, stack = 0, [(value, 1)]
    while stack:
        v, d = stack.pop()
        if isinstance(v, dict):
            items = list(v.values())
        elif isinstance(v, list):
            items = v
        else:
            continue
        deepest = max(deepest, d)
        if d <= MAX_TOML_DEPTH:
            stack.extend((x, d + 1) for x in items)
    return deepest


# --------------------------------------------------------------------------------------
# writing
# --------------------------------------------------------------------------------------
_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f",
            "\r": "\\r"}


def toml_string(s: str) -> str:
    """A TOML basic string holding exactly ``s`` (control characters escaped)."""
    out = []
    for ch in s:
        if ch in _ESCAPES:
            out.append(_ESCAPES[ch])
        elif ord(ch) < 0x20 or ord(ch) == 0x7F:
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    return '"' + "".join(out) + '"'


def toml_value(v: Any) -> str:
    """One TOML value."""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return toml_string(v)
    if isinstance(v, tuple | list):
        return "[" + ", ".join(toml_value(x) for x in v) + "]"
    raise ParameterError("toml", v, "a bool, number, string or list to write as TOML")


#: TOML lines of section objects already written, keyed by identity (frozen dataclasses
#: are immutable, and the sections a sweep's cases share are shared objects); the object
#: is kept in the value so its id cannot be reused while the entry lives.
_SECTIONS: dict[tuple[str, int], tuple[Any, tuple[str, ...]]] = {}
_SECTIONS_MAX = 4096


def _line(name: str, value: Any, unit: str) -> str:
    text = f"{name} = {toml_value(value)}"
    return f"{text}  # {unit}" if unit else text


def _scalars(obj: Any) -> tuple[list[str], list[tuple[str, Any]]]:
    lines, subs = [], []
    for name, spec in field_specs(type(obj)):
        v = getattr(obj, name)
        if is_section(v):
            subs.append((name, v))
        elif v is not None:
            lines.append(_line(name, v, spec.unit if spec is not None else ""))
    return lines, subs


def _table(prefix: str, obj: Any) -> tuple[str, ...]:
    """The lines of table ``[prefix]`` and its sub-tables (cached per object)."""
    key = (prefix, id(obj))
    hit = _SECTIONS.get(key)
    if hit is not None and hit[0] is obj:
        return hit[1]
    lines, subs = _scalars(obj)
    out = ["", f"[{prefix}]", *lines]
    for name, v in subs:
        out.extend(_table(f"{prefix}.{name}", v))
    result = tuple(out)
    if len(_SECTIONS) >= _SECTIONS_MAX:
        _SECTIONS.clear()
    _SECTIONS[key] = (obj, result)
    return result


def dumps(obj: Any) -> str:
    """Every field of the settings dataclass ``obj`` as TOML (top-level values first, then
    one table per section), units as comments; None values are left out (their default)."""
    lines, subs = _scalars(obj)
    for name, v in subs:
        lines.extend(_table(name, v))
    return "\n".join(lines) + "\n"
