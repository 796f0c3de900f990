"""The tunnel classes, one module each: cross-section, Table I and II rows, hooks (listed in ../registry.py)."""
