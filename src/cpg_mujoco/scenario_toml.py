"""Scenario data written as short TOML, and what a scenario changes against its base.

A scenario file with a ``base`` holds only what differs (scenario._merge merges tables per entry
and replaces lists whole), so it is written compactly: a list of numbers on one line, a matrix one
row per line, a table of scalars as an inline table when it fits a line. ``dumps`` checks that the
text reads back to the same data.
"""

from __future__ import annotations

import tomllib

import tomli_w

WIDTH = 100  # longest inline table written on one line


def _scalar(v) -> str:
    return tomli_w.dumps({"v": v})[4:-1]  # tomli_w's own formatting of one value


def _value(v) -> str:
    if isinstance(v, list):
        if v and all(isinstance(x, list) for x in v):
            return "[\n" + "".join(f"    {_value(x)},\n" for x in v) + "]"
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    return _scalar(v)


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else _scalar(k)


def _flat(d: dict) -> bool:
    return all(not isinstance(x, dict) for x in d.values())


def _table(name: str, d: dict) -> list[str]:
    lines, subs = [], []
    for k, v in d.items():
        line = f"{_key(k)} = {_value(v)}" if not isinstance(v, dict) or _flat(v) else None
        if line is None or (isinstance(v, dict) and len(line) > WIDTH):
            subs.append((k, v))
        else:
            lines.append(line)
    out = ([f"[{name}]"] if name and (lines or not subs) else []) + lines
    for k, v in subs:
        out += ([""] if out else []) + _table(f"{name}.{_key(k)}" if name else _key(k), v)
    return out


def dumps(data: dict) -> str:
    """TOML text of scenario data (or of a part of it), top-level values first."""
    top = {k: v for k, v in data.items() if not isinstance(v, dict)}
    text = "\n".join(_table("", top) + [""] if top else [])
    for k, v in data.items():
        if isinstance(v, dict):
            text += ("\n" if text else "") + "\n".join(_table(_key(k), v)) + "\n"
    if tomllib.loads(text) != data:
        raise AssertionError("scenario_toml.dumps: the text does not read back to the data")
    return text


def _same(a, b) -> bool:
    """Equal value and type at every level (1 and 1.0 differ: a file keeps what it was given)."""
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def changes(data: dict, base: dict) -> dict:
    """The entries of ``data`` that differ from ``base``: merged onto base, they give data."""
    out = {}
    for k, v in data.items():
        if isinstance(v, dict) and isinstance(base.get(k), dict):
            sub = changes(v, base[k])
            if sub:
                out[k] = sub
        elif k not in base or not _same(v, base[k]):
            out[k] = v
    return out
