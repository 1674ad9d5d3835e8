"""Shared test fixtures: where the shared motion-capture files are, a figure, and a private bus per test."""

import os

import pytest

from bus_helpers import SHARED_BVH, Processes, free_endpoint, json_line

IN_CI = os.environ.get("CI", "").lower() == "true"


def require(condition, reason):
    """Skip outside CI when a dependency is missing; under CI a missing dependency fails."""
    if not condition:
        if IN_CI:
            pytest.fail(f"missing under CI: {reason}")
        pytest.skip(reason)


@pytest.fixture(scope="session")
def bvh_dir():
    require(SHARED_BVH.is_dir(), f"shared BVH files not found at {SHARED_BVH}")
    return SHARED_BVH


@pytest.fixture(scope="session")
def humanoid():
    from trackcore.figure import humanoid
    return humanoid()


@pytest.fixture
def bus_config(monkeypatch):
    """Fresh loopback endpoints for this test, exported as TRACK_BUS_PUB / TRACK_BUS_SUB."""
    from trackcore.bus import config

    pub, sub = free_endpoint(), free_endpoint()
    monkeypatch.setenv("TRACK_BUS_PUB", pub)
    monkeypatch.setenv("TRACK_BUS_SUB", sub)
    return config.load()


@pytest.fixture
def processes(bus_config):
    """Start `track` verbs as processes on this test's bus; all are killed afterwards."""
    running = Processes({**os.environ, "PYTHONUNBUFFERED": "1"})
    yield running
    running.cleanup()


@pytest.fixture
def broker(processes):
    """A running `track bus` process on this test's endpoints."""
    process = processes.start("bus", "--json")
    assert json_line(process)["event"] == "ready"
    return process
