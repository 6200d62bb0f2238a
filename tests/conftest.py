import pathlib

import numpy as np
import pytest

DATA = pathlib.Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def golden():
    comp = np.genfromtxt(DATA / "turn60_components.csv", delimiter=",", names=True)
    traj = np.genfromtxt(DATA / "turn60_trajectory.csv", delimiter=",", names=True)
    return comp, traj
