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


# -- smoke-sized inputs of the replay and gait-analysis tests ---------------------------


@pytest.fixture(scope="session")
def smoke_physics(smoke_config_path):
    from snakebot.config import ExperimentConfig, load_config

    return load_config(ExperimentConfig, smoke_config_path).physics


@pytest.fixture(scope="session")
def smoke_reference_recording(smoke_physics) -> Recording:
    """The reference serpenoid on the smoke physics: a 61-step recording in milliseconds."""
    from snakebot.physics import REFERENCE_SERPENOID, serpenoid_tables

    return record(*serpenoid_tables(*REFERENCE_SERPENOID, smoke_physics), smoke_physics)


@pytest.fixture(scope="session")
def smoke_experiment(tmp_path_factory, smoke_config_path):
    """A finished smoke evolve experiment (2 runs, in process): read it, do not change it."""
    from click.testing import CliRunner
    from snakegp.main import main

    out = tmp_path_factory.mktemp("gait-evolve") / "smoke"
    result = CliRunner().invoke(
        main, ["evolve", "--config", str(smoke_config_path), "--out", str(out), "--quiet"]
    )
    assert result.exit_code == 0, result.output
    return out
