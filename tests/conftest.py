"""Shared fixtures: the FMU is built once per test session into a temporary folder."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # tests/helpers.py, tests/reference


@pytest.fixture(scope="session")
def ship_pendulum_fmu(tmp_path_factory) -> Path:
    """Path of a freshly built ShipPendulum.fmu."""
    from shippendulum.build import build_fmu

    return build_fmu("ShipPendulum", tmp_path_factory.mktemp("fmus"))
