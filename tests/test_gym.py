"""The Gymnasium environment lateval/LateralControl-v0 over the co-simulation."""

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import evaluator.gym as lateval_gym
from evaluator.errors import ConfigError

DT = 0.01


@pytest.fixture
def straight():
    env = gymnasium.make(lateval_gym.ENV_ID, scenario="straight", duration=1.0).unwrapped
    yield env
    env.close()


def test_check_env_passes_with_preview():
    env = gymnasium.make(lateval_gym.ENV_ID, scenario="paper_circuit", duration=1.0, preview=(5.0, 20.0)).unwrapped
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=0)
    assert obs.shape == (7 + 2 * 3,) and env.observation_space.contains(obs)
    assert env.action_space.high[0] == np.float32(env.vehicle.steer_max)
    env.close()


def test_an_episode_lasts_the_duration_and_its_return_is_the_documented_sum(straight):
    obs, info = straight.reset(seed=0)
    assert info["t"] == 0.0 and obs[0] == pytest.approx(20.0) and not np.any(obs[1:])  # straight, on the path
    steps, total, rewards, errors = 0, 0.0, [], []
    action = np.array([0.002], dtype=np.float32)  # a constant small left steer from t = 0
    while True:
        obs, reward, terminated, truncated, info = straight.step(action)
        steps += 1
        total += reward
        rewards.append(reward)
        errors.append(float(obs[3]))
        if terminated or truncated:
            break
    assert (steps, terminated, truncated, info["status"]) == (int(1.0 / DT) + 1, False, True, "ok")
    rate_penalty = lateral_gym_rate = lateval_gym.STEER_RATE_WEIGHT * (float(action[0]) / DT) ** 2
    assert rewards[0] == pytest.approx(-errors[0] ** 2 - rate_penalty, rel=1e-6)  # the only step with a rate
    assert rewards[1:-1] == pytest.approx([-e**2 for e in errors[1:-1]], rel=1e-6)
    assert errors[-1] > 0.01  # steering left moves the car left of the path
    assert total == pytest.approx(sum(rewards))
    assert lateral_gym_rate > 0


def test_reset_with_a_seed_is_deterministic_and_the_seed_matters():
    env = gymnasium.make(lateval_gym.ENV_ID, scenario="straight", duration=0.3, sensing="noisy").unwrapped

    def episode(seed):
        obs, _ = env.reset(seed=seed)
        seen = [obs]
        for k in range(20):
            obs, *_ = env.step(np.array([0.001 * np.sin(k)], dtype=np.float32))
            seen.append(obs)
        return np.array(seen)

    first, again, other = episode(3), episode(3), episode(4)
    np.testing.assert_array_equal(first, again)
    assert not np.array_equal(first, other)
    env.close()


def test_a_failed_run_terminates_with_its_status_and_the_penalty(straight):
    straight.reset(seed=0, options={"speed": 15.0, "duration": 10.0})
    while True:
        obs, reward, terminated, truncated, info = straight.step(np.array([0.3], dtype=np.float32))
        if terminated or truncated:
            break
    assert terminated and not truncated and info["status"] in lateval_gym.FAILURES
    assert reward < -lateval_gym.FAILURE_PENALTY


def test_options_and_their_errors(straight):
    obs, _ = straight.reset(seed=0, options={"speed": 15.0})
    assert obs[0] == pytest.approx(15.0)
    with pytest.raises(ConfigError, match="reset option 'wind' is not known; options: scenario, speed"):
        straight.reset(options={"wind": 3})
