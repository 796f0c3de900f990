"""Legged-gym-style configs: plain nested classes, one file per robot or task family, no logic."""
