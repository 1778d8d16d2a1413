"""The system order from the Hankel matrices' singular values (core.bottle.system_order)."""
import numpy as np
import pytest

from tactile_servo.core.bottle.system_order import estimate_order


def simulate(order: int, samples: int, noise: float, seed: int):
    """A stable SISO-input, two-output system of ``order`` states under a held PRBS, its outputs
    with white noise of ``noise`` times their std; returns (u, y, noise std)."""
    rng = np.random.default_rng(seed)
    a = np.diag(np.linspace(0.9, 0.6, order))
    if order >= 2:
        a[0, 1] = 0.3
    b = np.ones(order)
    c = rng.standard_normal((2, order))
    u = np.repeat(rng.choice([-1.0, 1.0], samples // 5 + 1), 5)[:samples, None]
    x = np.zeros(order)
    y = np.empty((samples, 2))
    for k in range(samples):
        y[k] = c @ x
        x = a @ x + b * u[k, 0]
    std = noise * y.std(axis=0)
    return u, y + std * rng.standard_normal(y.shape), std


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_noise_free_data_give_the_true_order(order):
    u, y, _ = simulate(order, 600, 0.0, seed=order)
    assert estimate_order(u, y, noise_std=np.zeros(2)).order == order


@pytest.mark.parametrize("order", [1, 2])
def test_with_noise_the_order_is_found_when_the_modes_stand_out(order):
    u, y, std = simulate(order, 600, 0.05, seed=1)
    est = estimate_order(u, y, noise_std=std)
    assert est.order == order, est


def test_coloured_noise_lifts_the_floor_bound_and_the_gap_still_finds_the_order():
    """Order 2 with noise low-passed by a 15-tap moving average (a filtered velocity): the white
    floor lets more singular values through, the gap rule from min_order = 2 picks 2."""
    u, y, std = simulate(2, 1500, 0.0, seed=3)
    rng = np.random.default_rng(4)
    coloured = np.stack([np.convolve(rng.standard_normal(len(y) + 14), np.ones(15) / 15,
                                     mode="valid") for _ in range(2)], axis=1)
    y = y + 0.05 * y.std(axis=0) * coloured / coloured.std(axis=0)
    white_std = np.diff(y, 2, axis=0).std(axis=0) / np.sqrt(6.0)  # as the dataset cut measures
    est = estimate_order(u, y, noise_std=white_std, min_order=2)
    assert est.order == 2, est


def test_a_mode_buried_in_noise_is_not_claimed():
    """Order 3 with 20 % noise: the third mode's singular value is within the noise floor, so
    the data support fewer states (and never more than the truth)."""
    u, y, std = simulate(3, 600, 0.2, seed=1)
    est = estimate_order(u, y, noise_std=std)
    assert 1 <= est.order < 3, est


def test_too_few_samples_or_block_rows_are_refused():
    u, y, std = simulate(2, 100, 0.0, seed=1)
    with pytest.raises(ValueError, match="too few"):
        estimate_order(u, y, noise_std=std, block_rows=10)
    with pytest.raises(ValueError, match="block rows"):
        estimate_order(u, y, noise_std=std, block_rows=4, max_order=10)
