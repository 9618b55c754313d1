"""Real recordings for the analysis tests: the reference sidewinding gait and a zero gait."""

from __future__ import annotations

import numpy as np
import pytest

from snakebot.physics import Recording, record


@pytest.fixture(scope="session")
def reference_recording(physics, reference_tables) -> Recording:
    pitch, yaw = reference_tables
    return record(pitch, yaw, physics)


@pytest.fixture(scope="session")
def zero_recording(physics) -> Recording:
    zeros = np.zeros((physics.control_steps, physics.joints))
    return record(zeros, zeros, physics)
