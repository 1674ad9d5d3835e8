"""Shared test fixtures: where the shared motion-capture files are, and a figure or two."""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SHARED_BVH = ROOT.parent / "shared" / "data" / "bvh"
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
