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


def apply_overrides(cfg: Any, overrides: list[str], root_name: str = "cfg") -> None:
    """Apply ``a.b.c=value`` overrides to a config object; an unknown key raises ``KeyError`` naming it."""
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
                    node[key] = _parse_value(text)
                else:
                    node = node[key]
                continue
            if not hasattr(node, key):
                known = sorted(k for k in dir(node) if not k.startswith("_"))
                raise KeyError(f"unknown config key '{path}' ({root_name}: '{key}' not in {known})")
            if is_last:
                setattr(node, key, _parse_value(text))
            else:
                node = getattr(node, key)
