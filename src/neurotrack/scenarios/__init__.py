"""Bundled scenarios (TOML) and the loader that resolves them with dotted overrides."""

from neurotrack.scenarios.loader import Scenario, list_scenarios, load_scenario

__all__ = ["Scenario", "list_scenarios", "load_scenario"]
