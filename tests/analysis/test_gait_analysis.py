"""Fig. 3 analysis: the central segment's loop and the contact tracks, on known answers."""

from __future__ import annotations

import json
import math
import shutil

import numpy as np
import pytest

from snakebot.analysis.central_loop import MIN_LOOP_RADIUS_M, central_loop
from snakebot.analysis.gait import analyze_recording
from snakebot.analysis.gait_class import trial_gait
from snakebot.errors import StoreError
from snakebot.physics import REFERENCE_SERPENOID
from snakebot.report.gait import ANALYSIS_NAME, analyze_experiment
from snakebot.store.directory import ExperimentDir

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def circling(turns: float, steps: int, radius: float, segments: int = 15) -> np.ndarray:
    """A straight body at rest, its segment 7 going ``turns`` times round a vertical circle."""
    traj = np.zeros((steps, segments, 3))
    traj[:, :, 0] = 0.1 * np.arange(segments)
    angle = np.linspace(0.0, 2.0 * math.pi * turns, steps)
    traj[:, 7, 0] += radius * np.cos(angle)
    traj[:, 7, 2] += radius * np.sin(angle)
    return traj


def analyze_trial(recording, tables, *, physics, out_dir, name):
    """Fig. 3 of one heading-0 trial, classified by the rule every command uses."""
    r = recording.result
    gait = trial_gait(
        *tables, recording.trajectory, recording.ground_contacts, r.direction_deg, r.displacement_m
    )
    return analyze_recording(
        recording.trajectory,
        recording.ground_contacts,
        physics=physics,
        fitness=r.fitness,
        displacement_m=r.displacement_m,
        direction_deg=r.direction_deg,
        gait=gait,
        out_dir=out_dir,
        name=name,
    )


def test_a_circle_around_the_centre_of_mass_is_a_closed_loop():
    steps, turns, radius = 201, 4.0, 0.1
    loop = central_loop(circling(turns, steps, radius), dt=0.05)
    # the centre of mass follows segment 7 by 1/15: the relative circle is 14/15 as big
    expected = radius * 14 / 15
    assert loop.segment == 7
    assert loop.radius_m == pytest.approx(expected, rel=0.02)
    assert loop.major_m == pytest.approx(expected, rel=0.03)
    assert loop.minor_m == pytest.approx(expected, rel=0.03)
    assert loop.turns == pytest.approx(turns, abs=0.01)
    assert loop.period_s == pytest.approx((steps - 1) * 0.05 / turns, rel=0.02)
    assert loop.closure < 0.05
    assert abs(loop.normal[1]) == pytest.approx(1.0, abs=1e-6)  # the loop is in the x-z plane


def test_a_still_body_has_no_loop():
    loop = central_loop(circling(0.0, 50, 0.1), dt=0.05)
    assert loop.radius_m < MIN_LOOP_RADIUS_M
    assert loop.turns == 0.0
    assert math.isnan(loop.period_s) and math.isnan(loop.closure)


def test_reference_sidewinding_loops_and_lays_diagonal_tracks(
    tmp_path, reference_recording, reference_tables, physics
):
    metrics = analyze_trial(
        reference_recording, reference_tables, physics=physics, out_dir=tmp_path, name="ref"
    )
    assert metrics["gait"] == "sidewinding"
    assert metrics["fitness"] == reference_recording.result.fitness
    # Fig. 3b: several parallel tracks laid by the whole body, diagonal to the travel
    assert metrics["tracks"] >= 5 and metrics["full_body_tracks"] >= 5
    assert 45.0 < metrics["track_angle_deg"] < 65.0  # ~55 degrees for this gait
    assert metrics["track_length_m"] > 0.7 * physics.body_length
    # Fig. 3a: the central segment goes round the centre of mass once per gait period
    omega = REFERENCE_SERPENOID[2]
    period_s = 2 * math.pi / omega * physics.control_dt
    trial_s = physics.control_steps * physics.control_dt
    assert metrics["loop_turns"] == pytest.approx(trial_s / period_s, rel=0.15)
    assert metrics["loop_period_s"] == pytest.approx(period_s, rel=0.15)
    assert physics.radius / 2 < metrics["loop_radius_m"] < 3 * physics.radius
    assert metrics["loop_minor_m"] > 0.25 * metrics["loop_major_m"]  # a loop, not a line
    assert metrics["loop_closure"] < 0.5  # closed-ish: each turn ends near where it began
    names = sorted(p.rsplit("/", 1)[-1] for p in metrics["figures"])
    assert names == ["ref-contacts.png", "ref-contacts.svg", "ref-loop.png", "ref-loop.svg"]
    for path in (tmp_path / "ref-loop.png", tmp_path / "ref-contacts.png"):
        assert path.read_bytes()[:8] == PNG_SIGNATURE
    json.dumps(metrics, allow_nan=False)  # plain JSON


def test_zero_gait_is_stationary_without_tracks(tmp_path, zero_recording, physics):
    zeros = np.zeros((physics.control_steps, physics.joints))
    metrics = analyze_trial(
        zero_recording, (zeros, zeros), physics=physics, out_dir=tmp_path, name="zero"
    )
    assert metrics["gait"] == "stationary"
    assert metrics["tracks"] == 0 and metrics["full_body_tracks"] == 0
    assert metrics["track_angle_deg"] is None and metrics["track_length_m"] is None
    assert metrics["loop_turns"] == 0.0 and metrics["loop_period_s"] is None
    json.dumps(metrics, allow_nan=False)
    assert (tmp_path / "zero-loop.svg").is_file() and (tmp_path / "zero-contacts.svg").is_file()


@pytest.fixture
def experiment_copy(smoke_experiment, tmp_path):
    """A copy of the smoke experiment that a test may change."""
    copy = tmp_path / "smoke"
    shutil.copytree(smoke_experiment, copy)
    return copy


def test_analyze_experiment_covers_every_run(experiment_copy):
    exp = ExperimentDir.open(experiment_copy)
    analysis = analyze_experiment(exp)
    runs = exp.store.finished_runs()
    assert [r["run"] for r in analysis["runs"]] == [r.key for r in runs]
    assert analysis["kind"] == "evolve" and analysis["unfinished_runs"] == []
    for row, run in zip(analysis["runs"], runs, strict=True):
        assert row["fitness"] == run.best_fitness and row["re_recorded"] is False
        assert row["gait"] == run.result["gait"]
        key = run.key
        for suffix in ("loop.png", "loop.svg", "contacts.png", "contacts.svg"):
            assert f"figures/gait/{key}-{suffix}" in row["figures"]
            assert (experiment_copy / "figures" / "gait" / f"{key}-{suffix}").is_file()
    written = json.loads((experiment_copy / ANALYSIS_NAME).read_text())
    assert written == json.loads(json.dumps(analysis))
    assert not list(experiment_copy.glob(".*.tmp"))


def test_a_missing_recording_is_simulated_again(experiment_copy):
    exp = ExperimentDir.open(experiment_copy)
    before = {r["run"]: r for r in analyze_experiment(exp)["runs"]}
    (experiment_copy / "best" / "run-00.npz").unlink()
    after = {r["run"]: r for r in analyze_experiment(exp)["runs"]}
    assert after["run-00"]["re_recorded"] is True and after["run-01"]["re_recorded"] is False
    # the same trial: a trial depends on nothing but genotype, damage and physics
    assert after["run-00"]["fitness"] == pytest.approx(before["run-00"]["fitness"], rel=1e-12)
    for key in ("tracks", "loop_turns", "loop_radius_m", "track_angle_deg", "displacement_m"):
        was, now = before["run-00"][key], after["run-00"][key]
        assert now == was if was is None else now == pytest.approx(was, rel=1e-9)
    assert not (experiment_copy / "best" / "run-00.npz").exists()  # the experiment is read only


def test_a_recording_of_another_damage_is_simulated_again(experiment_copy):
    """The store says what each run's damage is; a recording that says otherwise is not
    that run's trial (a foreign recording), so it is simulated again."""
    path = experiment_copy / "best" / "run-01.npz"
    with np.load(path) as saved:
        arrays = {k: saved[k] for k in saved.files}
    arrays["damaged"] = np.array([3, 7])
    with open(path, "wb") as fh:
        np.savez_compressed(fh, **arrays)
    runs = {r["run"]: r for r in analyze_experiment(ExperimentDir.open(experiment_copy))["runs"]}
    assert runs["run-01"]["damaged"] == [] and runs["run-01"]["re_recorded"] is True
    assert runs["run-00"]["re_recorded"] is False


def test_an_experiment_without_finished_runs_is_an_error(tmp_path, smoke_config_path):
    exp = ExperimentDir.create(
        tmp_path / "empty", "evolve", smoke_config_path.read_text(), resume=False, force=False
    )
    with pytest.raises(StoreError, match="no finished run"):
        analyze_experiment(exp)
    assert not (tmp_path / "empty" / ANALYSIS_NAME).exists()
