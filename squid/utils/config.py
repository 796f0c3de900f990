"""Turn legged-gym-style nested config classes into dicts and back, and apply ``key.path=value`` overrides."""

from __future__ import annotations

import ast
import inspect
from typing import Any


def class_to_dict(obj: Any) -> Any:
    """Return a plain nested dict of a config object's public, non-callable attributes."""
    if isinstance(obj, (int, float, str, bool, type(None))):
        return obj
    if isinstance(obj, (list, tuple)):
        return [class_to_dict(v) for v in obj]
    if isinstance(obj, dict):
        return {k: class_to_dict(v) for k, v in obj.items()}
    out = {}
    for key in dir(obj):
        if key.startswith("_"):
            continue
        val = getattr(obj, key)
        if callable(val) and not inspect.isclass(val):
            continue
        out[key] = class_to_dict(val)
    return out


def update_class_from_dict(obj: Any, values: dict) -> None:
    """Write the entries of a nested dict into a config object, recursing into nested config classes."""
    for key, val in values.items():
        attr = getattr(obj, key, None)
        if isinstance(val, dict) and attr is not None and not isinstance(attr, dict):
            update_class_from_dict(attr, val)
        else:
            setattr(obj, key, val)


def _parse_value(text: str) -> Any:
    """Parse a CLI value as a Python literal, falling back to the raw string."""
    try:
        return ast.literal_eval(text)
    except (ValueError, SyntaxError):
        return text


def _typed(path: str, old: Any, new: Any, text: str) -> Any:
    """Return ``new`` if it fits the type of the field's current value ``old``, else raise ``ValueError`` naming both.

    An int field takes ints, a float field ints or floats, a bool field True/False, a str field strings, a list
    field lists; a field that is None takes anything, and an int field at -1 ("latest", e.g. runner.load_run)
    also takes a name.
    """
    def fail(kind: str):
        raise ValueError(f"config key '{path}' takes {kind} (default {old!r}), got {text!r}")

    if old is None:
        return new
    if isinstance(old, bool):
        return new if isinstance(new, bool) else fail("True or False")
    if isinstance(old, int):
        if isinstance(new, int) and not isinstance(new, bool):
            return new
        return new if old == -1 and isinstance(new, str) else fail("an integer")
    if isinstance(old, float):
        return float(new) if isinstance(new, (int, float)) and not isinstance(new, bool) else fail("a number")
    if isinstance(old, str):
        return new if isinstance(new, str) else fail("a string (quote it: key='\"value\"')")
    if isinstance(old, (list, tuple)):
        return list(new) if isinstance(new, (list, tuple)) else fail("a list, e.g. key='[1, 2]'")
    if isinstance(old, dict):
        return new if isinstance(new, dict) else fail("a dict")
    return new


def apply_overrides(cfg: Any, overrides: list[str], root_name: str = "cfg") -> None:
    """Apply ``a.b.c=value`` overrides to a config object; an unknown key raises ``KeyError`` naming it.

    Each value must fit the type of the field it replaces (``ValueError`` naming the key, the default and the
    value otherwise): ``env.tunnel.num_rows=abc`` fails here, not 20 s later inside the env build.
    """
    for item in overrides:
        if "=" not in item:
            raise ValueError(f"override '{item}' is not of the form key.path=value")
        path, text = item.split("=", 1)
        keys = path.strip().split(".")
        node = cfg
        for depth, key in enumerate(keys):
            is_last = depth == len(keys) - 1
            if isinstance(node, dict):
                if key not in node:
                    raise KeyError(f"unknown config key '{path}' ({root_name}: '{key}' not in {sorted(node)})")
                if is_last:
                    node[key] = _typed(path, node[key], _parse_value(text), text)
                else:
                    node = node[key]
                continue
            if not hasattr(node, key):
                known = sorted(k for k in dir(node) if not k.startswith("_"))
                raise KeyError(f"unknown config key '{path}' ({root_name}: '{key}' not in {known})")
            if is_last:
                setattr(node, key, _typed(path, getattr(node, key), _parse_value(text), text))
            else:
                node = getattr(node, key)
