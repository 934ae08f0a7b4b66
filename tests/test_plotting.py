"""The experiment plots' colours and density."""

import numpy as np
import pytest
from steingrasp.experiment.plotting import (
    PALETTE,
    bounded_kde,
    canonical_methods,
    method_colors,
)


def test_every_registered_method_has_its_own_colour():
    methods = canonical_methods()
    colors = method_colors(methods)
    assert len(set(colors.values())) == len(methods)
    assert colors["as-icp"] != colors["hybrid"]  # they once shared matplotlib's C0 blue


def test_a_method_keeps_its_colour_in_every_figure():
    everything = method_colors(canonical_methods())
    subset = method_colors(["hybrid", "naive"])
    assert subset == {"hybrid": everything["hybrid"], "naive": everything["naive"]}


def test_unregistered_methods_take_free_colours():
    colors = method_colors(["as-icp", "hybrid:frozen_group", "hybrid:other"])
    assert len(set(colors.values())) == 3
    assert colors["as-icp"] == method_colors(["as-icp"])["as-icp"]


def test_more_methods_than_colours_is_an_error():
    with pytest.raises(ValueError, match="distinct colours"):
        method_colors([f"m{i}" for i in range(len(PALETTE) + 1)])


@pytest.mark.parametrize("values", [[0.0] * 30 + [1.0] * 30, [0.0, 0.1, 0.05], [1.0], [0.5]])
def test_the_kde_keeps_its_mass_on_the_unit_interval(values):
    grid = np.linspace(0.0, 1.0, 2001)
    density = bounded_kde(values, grid)
    assert np.all(density >= 0)
    integral = float(np.sum((density[1:] + density[:-1]) * np.diff(grid)) / 2)
    assert integral == pytest.approx(1.0, abs=1e-3)
    outside = bounded_kde(values, np.array([-0.2, 1.2]))
    np.testing.assert_array_equal(outside, 0.0)


def test_the_kde_needs_values():
    with pytest.raises(ValueError, match="at least one"):
        bounded_kde([], np.linspace(0, 1, 5))
