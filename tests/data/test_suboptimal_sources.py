"""Suboptimal sources: deterministic, bounded, and actually different from the expert."""

from __future__ import annotations

import numpy as np
import pytest

from lerobot_awac.data.sources import SOURCES, SUBOPTIMAL_DEFAULT, SourceParams, make_source
from lerobot_awac.envs.robosuite_env import RobosuiteEnv

STEPS = 40


@pytest.fixture(scope="module")
def lift_env():
    env = RobosuiteEnv(task="Lift")
    yield env
    env.close()


def actions_of(env: RobosuiteEnv, name: str, seed: int, params: SourceParams | None = None) -> np.ndarray:
    source = make_source(name, "Lift", env._max_episode_steps, params)
    source.reset(np.random.default_rng(seed))
    env.reset(seed=5)
    actions = []
    for _ in range(STEPS):
        action = source.act(env.robosuite_obs)
        actions.append(action)
        _, _, terminated, truncated, _ = env.step(action)
        if terminated or truncated:
            break
    return np.asarray(actions)


@pytest.mark.parametrize("name", sorted(SOURCES))
def test_source_is_deterministic_and_bounded(lift_env: RobosuiteEnv, name: str):
    first, second = actions_of(lift_env, name, seed=1), actions_of(lift_env, name, seed=1)
    np.testing.assert_array_equal(first, second)
    assert first.dtype == np.float32 and first.shape[1] == 7
    assert np.all(np.abs(first) <= 1.0)


@pytest.mark.parametrize("name", SUBOPTIMAL_DEFAULT)
def test_suboptimal_source_departs_from_the_expert(lift_env: RobosuiteEnv, name: str):
    expert = actions_of(lift_env, "expert", seed=0)
    other = actions_of(lift_env, name, seed=0, params=SourceParams(detour_prob=1.0, fail_prob=1.0, pause_prob=0.2))
    n = min(len(expert), len(other))
    assert np.abs(expert[:n] - other[:n]).max() > 0.2


def test_correlated_noise_is_biased_per_episode():
    """The drift is constant within an episode: the mean action error does not average out."""
    source = make_source("correlated", "Lift", 150, SourceParams(ou_sigma=0.0, drift=0.3))
    source.reset(np.random.default_rng(0))
    drift = source._drift[:3]
    assert np.linalg.norm(drift) == pytest.approx(0.3)


def test_unknown_source_names_the_choices():
    with pytest.raises(ValueError, match="choose from"):
        make_source("wobbly", "Lift", 150)


def test_recorded_params_are_only_the_knobs_a_source_reads():
    assert set(SOURCES["detour"].params_of(SourceParams())) == {
        "detours",
        "detour_prob",
        "detour_steps",
        "detour_abandon_prob",
    }
    assert SOURCES["expert"].params_of(SourceParams()) == {}
