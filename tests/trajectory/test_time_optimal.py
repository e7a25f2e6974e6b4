"""Time-optimal and uniform timings of a joint path within torque and joint-rate limits.

The time-optimal timing keeps the rows (so the attitude and the end effector: zero momentum)
and changes their times; its torques, recomputed from the rows by finite differences, stay
within the limits, and it is faster than the uniform timing within the same limits. A closed
form: with only rate limits binding, the fastest duration is ∫ max_j |dθ_j/dσ| / v_j dσ.
"""

from __future__ import annotations

import numpy as np
import pytest

from ffplan._types import FloatArray
from ffplan.dynamics.inverse import joint_torques
from ffplan.robot.chaser import ChaserModel
from ffplan.simulation.replay import replay_joint_path
from ffplan.trajectory import TimingOptions, time_parametrize


def wavy_path(chaser: ChaserModel, n_knots: int = 60) -> tuple[FloatArray, FloatArray]:
    """(times, joints) of a curved path between two configurations inside the limits."""
    rng = np.random.default_rng(3)
    n = chaser.n_joints
    lo, hi = np.maximum(chaser.lower_limits, -2.0), np.minimum(chaser.upper_limits, 2.0)
    a, b = lo + 0.3 * (hi - lo), lo + 0.6 * (hi - lo)
    s = np.linspace(0.0, 1.0, n_knots)[:, None]
    wiggle = 0.2 * np.sin(np.pi * s) * np.sin(3 * np.pi * s + rng.uniform(0, np.pi, n))
    return np.linspace(0.0, 10.0, n_knots), a + (b - a) * s + wiggle


def limits(chaser: ChaserModel) -> tuple[FloatArray, FloatArray]:
    nvb = chaser.nv_base
    return (np.asarray(chaser.model.effortLimit[nvb:], dtype=float),
            np.asarray(chaser.model.velocityLimit[nvb:], dtype=float))


def finite_difference_torques(chaser: ChaserModel, t: FloatArray, theta: FloatArray
                              ) -> tuple[FloatArray, FloatArray]:
    """Rates and torques at the interior rows from the rows and times alone (3-point rules)."""
    h0, h1 = np.diff(t)[:-1, None], np.diff(t)[1:, None]
    back, fwd = theta[1:-1] - theta[:-2], theta[2:] - theta[1:-1]
    rate = (back * h1 / h0 + fwd * h0 / h1) / (h0 + h1)
    accel = 2.0 * (fwd / h1 - back / h0) / (h0 + h1)
    return rate, joint_torques(chaser, theta[1:-1], rate, accel)


@pytest.mark.parametrize("arm", ["planar", "ur5"])
def test_time_optimal_is_faster_within_the_limits(arm: str,
                                                  request: pytest.FixtureRequest) -> None:
    chaser: ChaserModel = request.getfixturevalue(arm)
    t_path, theta_path = wavy_path(chaser)
    torque, rate = limits(chaser)
    uniform = time_parametrize(chaser, t_path, theta_path,
                               TimingOptions(torque_limits=torque, velocity_limits=rate))
    optimal = time_parametrize(chaser, t_path, theta_path,
                               TimingOptions(timing="time-optimal", torque_limits=torque,
                                             velocity_limits=rate))
    assert optimal.timing == "time-optimal"
    assert optimal.duration < 0.95 * uniform.duration
    assert np.array_equal(optimal.theta, uniform.theta)  # the same rows, other times
    assert np.all(np.diff(optimal.t) > 0)
    # what the rows and their times do, by finite differences, is what was written, and it
    # stays within the limits (the written torques within them up to rounding)
    fd_rate, fd_tau = finite_difference_torques(chaser, optimal.t, optimal.theta)
    scale = np.max(np.abs(optimal.dtheta))
    assert np.max(np.abs(fd_rate - optimal.dtheta[1:-1])) < 2e-3 * scale
    assert np.max(np.abs(fd_tau) / torque) < 1.01
    assert np.max(np.abs(optimal.tau) / torque) <= 1.0 + 1e-9
    assert np.max(np.abs(optimal.dtheta) / rate) <= 1.0 + 1e-9
    # it is the fastest: some limit is reached (the uniform one touches only one)
    assert max(np.max(np.abs(optimal.tau) / torque), np.max(np.abs(optimal.dtheta) / rate)) \
        > 0.999
    assert np.array_equal(optimal.tau, joint_torques(chaser, optimal.theta, optimal.dtheta,
                                                     optimal.ddtheta))
    # the same rows replay to the same final attitude, whatever their times
    kind = chaser.kind
    att0 = kind.element(kind.coords(kind.io.from_interface(np.zeros(kind.io.n_interface))))
    end = [kind.element(kind.coords(replay_joint_path(chaser, tr.theta, att0,
                                                      np.zeros(3)).att[-1]))
           for tr in (uniform, optimal)]
    assert kind.error_deg(end[0], end[1]) < 1e-9


def test_rate_limits_alone_give_the_closed_form_duration(planar: ChaserModel) -> None:
    t_path, theta_path = wavy_path(planar)
    torque = np.full(2, 1e6)  # never binding
    rate = np.array([0.05, 0.08])
    optimal = time_parametrize(planar, t_path, theta_path,
                               TimingOptions(timing="time-optimal", torque_limits=torque,
                                             velocity_limits=rate))
    uniform = time_parametrize(planar, t_path, theta_path, TimingOptions(velocity_limits=rate))
    # the rows' own rates at the nominal timing give dθ/dσ; σ̇ = min_j v_j / |dθ_j/dσ|
    sigma = np.linspace(0.0, 1.0, uniform.t.size)
    d_sigma = uniform.dtheta * uniform.duration
    need = np.max(np.abs(d_sigma) / rate, axis=1)
    closed_form = float(np.sum(0.5 * (need[1:] + need[:-1]) * np.diff(sigma)))
    assert optimal.duration == pytest.approx(closed_form, rel=0.01)
    assert uniform.duration == pytest.approx(float(np.max(need)), rel=1e-12)
    assert np.max(np.abs(uniform.dtheta) / rate) == pytest.approx(1.0, abs=1e-12)


def test_uniform_rate_limits_change_nothing_when_kept(planar: ChaserModel) -> None:
    """Limits the uniform timing already keeps leave it bit for bit as without them."""
    t_path, theta_path = wavy_path(planar)
    plain = time_parametrize(planar, t_path, theta_path)
    kept = time_parametrize(planar, t_path, theta_path,
                            TimingOptions(velocity_limits=np.array([10.0, 10.0])))
    for name in ("t", "dtheta", "ddtheta", "tau"):
        assert np.array_equal(getattr(plain, name), getattr(kept, name)), name


def test_time_optimal_is_deterministic(ur5: ChaserModel) -> None:
    t_path, theta_path = wavy_path(ur5)
    torque, rate = limits(ur5)
    optimal = TimingOptions(timing="time-optimal", torque_limits=torque, velocity_limits=rate)
    runs = [time_parametrize(ur5, t_path, theta_path, optimal) for _ in range(2)]
    for name in ("t", "dtheta", "tau"):
        assert np.array_equal(getattr(runs[0], name), getattr(runs[1], name)), name


def test_misuse_raises(planar: ChaserModel) -> None:
    t_path, theta_path = wavy_path(planar)
    with pytest.raises(ValueError, match="unknown timing 'fast'"):
        time_parametrize(planar, t_path, theta_path, TimingOptions(timing="fast"))
    with pytest.raises(ValueError, match="torque limits and no duration"):
        time_parametrize(planar, t_path, theta_path, TimingOptions(timing="time-optimal"))
