"""The grid convention: (ny, nx), row 0 at y_min, cell-centre samples."""

import numpy as np
import pytest

from raytrace import GridSpec


def test_cell_centres_and_axis_order():
    g = GridSpec(10.0, 20.0, 0.5, nx=4, ny=2)
    assert g.shape == (2, 4)
    np.testing.assert_allclose(g.x_centers_m, [10.25, 10.75, 11.25, 11.75])
    np.testing.assert_allclose(g.y_centers_m, [20.25, 20.75])
    x, y = g.cell_centers_m()
    assert x.shape == (2, 4) and y[0, 0] == 20.25 and y[1, 0] == 20.75  # row 0 at y_min
    assert GridSpec.from_attrs(g.to_attrs()) == g


def test_covering_a_room():
    g = GridSpec.covering(50, 50, 128)
    assert g.shape == (128, 128) and g.cell_size_m == pytest.approx(50 / 128)
    g = GridSpec.covering(50, 25, 64)
    assert g.shape == (32, 64)


@pytest.mark.parametrize(
    "kwargs", [{"cell_size_m": 0}, {"nx": 0}, {"ny": 1.5}, {"x_min_m": float("nan")}]
)
def test_invalid_grids_are_rejected(kwargs):
    base = dict(x_min_m=0.0, y_min_m=0.0, cell_size_m=1.0, nx=2, ny=2)
    with pytest.raises(ValueError, match="GridSpec"):
        GridSpec(**{**base, **kwargs})
