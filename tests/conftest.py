import numpy as np
import pytest

from arena import Scenario


def make_scenario(a=(100.0, 240.0, 0.0), b=(540.0, 240.0, np.pi), obstacles=(), colours=None):
    """A hand-built scenario for rule tests."""
    obstacles = np.array(obstacles, dtype=float).reshape(-1, 3)
    colours = colours or ("black",) * len(obstacles)
    return Scenario(obstacles, colours, {"A": np.array(a), "B": np.array(b)})


@pytest.fixture
def scenario_factory():
    return make_scenario
