"""Shared fixtures: hypothesis profiles and the SMAC authors' blueprints (when ../shared exists)."""

from __future__ import annotations

import json
import os
from pathlib import Path

import matplotlib
import pytest
from hypothesis import settings

matplotlib.use("Agg")

# CI: derandomized so a run is reproducible; no deadline on a shared 2-core machine.
settings.register_profile("ci", derandomize=True, deadline=None, print_blob=True)
settings.register_profile("dev", deadline=None)
settings.load_profile("ci" if os.environ.get("CI") else "dev")

BLUEPRINTS = Path(__file__).resolve().parents[1].parent / "shared" / "blueprints"


def blueprint_entries() -> list[dict]:
    """The manifest's entries, or [] when ../shared/blueprints is absent."""
    manifest = BLUEPRINTS / "manifest.json"
    if not manifest.is_file():
        return []
    return json.loads(manifest.read_text())["blueprints"]


@pytest.fixture
def blueprint_dir() -> Path:
    if not (BLUEPRINTS / "manifest.json").is_file():
        pytest.skip("../shared/blueprints not present")
    return BLUEPRINTS


@pytest.fixture(autouse=True)
def replay_every_simulation(monkeypatch):
    """Every simulation a test runs is replayed from its event log alone (`smac_opt.sim.replay`):
    a run that says success must replay clean, and a failed run must break no rule before it stops."""
    from smac_opt.sim import executor
    from smac_opt.sim.replay import replay

    run = executor.Simulation.run

    def checked(self, *args, **kwargs):
        result = run(self, *args, **kwargs)
        report = replay(result.events)
        during = [v for v in report.violations if "at the end" not in v]
        assert not during, f"replay of the event log: {during[0]}"
        if result.success:
            assert report.ok and report.placed == report.required == result.blocks_required, report.first()
        return result

    monkeypatch.setattr(executor.Simulation, "run", checked)
