"""Shared fixtures: the G1 model is built once per test session."""

from __future__ import annotations

import pytest

from ceer_robots.g1 import compile_g1


@pytest.fixture(scope="session")
def g1_model():
    return compile_g1()
