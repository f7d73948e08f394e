"""Scenarios: the initial group, parameters and leader course of a run, from a built-in name or a
TOML file (format: docs/scenarios.md), validated so that every run starts from a connected group."""

from tether.scenario.builtins import BUILTINS, builtin, resolve
from tether.scenario.generators import lattice, scatter
from tether.scenario.model import Scenario
from tether.scenario.parse import from_dict, load

__all__ = ["BUILTINS", "Scenario", "builtin", "from_dict", "lattice", "load", "resolve", "scatter"]
