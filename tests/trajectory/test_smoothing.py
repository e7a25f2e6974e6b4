import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from ffplan.trajectory.smoothing import moving_average


@settings(max_examples=60, deadline=None)
@given(arrays(np.float64, st.tuples(st.integers(3, 200), st.integers(1, 7)),
              elements=st.floats(-3, 3)), st.integers(1, 51))
def test_smoothing_keeps_end_points_and_bounds(theta, window):
    out = moving_average(theta, window)
    assert out.shape == theta.shape
    assert np.allclose(out[0], theta[0]) and np.allclose(out[-1], theta[-1])
    # an average of point reflections stays within [2·min − max, 2·max − min]
    lo, hi = theta.min(axis=0), theta.max(axis=0)
    assert np.all(out >= 2 * lo - hi - 1e-9) and np.all(out <= 2 * hi - lo + 1e-9)


def test_smoothing_preserves_lines_and_removes_a_kink():
    t = np.linspace(0, 1, 101)[:, None]
    line = 2.0 * t - 1.0
    assert np.allclose(moving_average(line, 11), line)
    kink = np.abs(t - 0.5)
    smooth = moving_average(kink, 11)
    assert smooth[50, 0] > kink[50, 0] + 1e-3  # the corner is rounded off
    assert np.allclose(smooth[:40], kink[:40])
