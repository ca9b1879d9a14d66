"""Runout analysis against the energy line (V5) and against a recording built by hand."""
import math

import numpy as np
import pytest
import xarray as xr
from builders import set_release
from test_verification import _plane_bend_flat

from landlab_avalanche import AvalancheFlow
from landlab_avalanche.io import Recorder
from landlab_avalanche.runout import runout


def _pressureless_run():
    """A 1 m cap released on the plane-bend-flat path, delta = 20 deg, K = 0, recorded every 0.5 s to rest."""
    grid = _plane_bend_flat(ds=2.0)
    x = grid.x_of_node
    set_release(grid, np.clip(1.0 - ((x - 60.0) / 6.0) ** 2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=20.0, earth_pressure="none")
    recorder = Recorder(flow, interval=0.5)
    recorder.run(200.0, until_stopped=True)
    return grid, recorder.to_dataset()


def test_centre_of_mass_travel_angle_is_the_friction_angle_without_pressure():
    """V5: with no internal pressure the centre of mass stops on the energy line, alpha_com = delta."""
    _, ds = _pressureless_run()
    summary = runout(ds, thickness_threshold=0.01, pressure_threshold=1.0)
    assert summary.com_travel_angle == pytest.approx(20.0, abs=0.15)
    # the farthest point lies beyond the centre of mass, so its alpha angle is smaller
    assert summary.travel_angle < summary.com_travel_angle
    assert summary.runout_length > summary.com_path_length
    assert summary.deposited_volume == pytest.approx(summary.released_volume, rel=1e-12)
    assert 0.0 < summary.pressure_area <= summary.reached_area
    assert summary.volume_out == 0.0 and not summary.reached_open_boundary  # walls all round


def _synthetic(com, depth0, max_depth, max_pressure, z, dx=2.0):
    ny, nx = z.shape
    n = len(com)
    return xr.Dataset(
        {
            "centre_of_mass_x": ("log_time", [c[0] for c in com]),
            "centre_of_mass_y": ("log_time", [c[1] for c in com]),
            "centre_of_mass_z": ("log_time", [c[2] for c in com]),
            "volume": ("log_time", np.full(n, 8.0)),
            "avalanche__flow_depth": (("time", "y", "x"), np.stack([depth0, np.zeros_like(depth0)])),
            "topographic__elevation": (("y", "x"), z),
            "avalanche__max_flow_depth": (("y", "x"), max_depth),
            "avalanche__max_pressure": (("y", "x"), max_pressure),
        },
        coords={"x": dx * np.arange(nx), "y": dx * np.arange(ny)},
        attrs={"dx": dx, "dy": dx},
    )


def test_figures_of_a_hand_built_record():
    z = np.tile(np.array([30.0, 20.0, 10.0, 0.0, 0.0]), (3, 1))
    depth0 = np.zeros((3, 5))
    depth0[1, 0:2] = 1.0
    max_depth = np.zeros((3, 5))
    max_depth[1, :4] = 0.5
    max_depth[2, 1] = 0.05  # below the threshold: not reached
    max_pressure = np.zeros((3, 5))
    max_pressure[1, 1:3] = 2e3
    com = [(1.0, 2.0, 25.0), (4.0, 6.0, 12.0), (7.0, 6.0, 5.0)]  # legs of 5 m and 3 m
    s = runout(_synthetic(com, depth0, max_depth, max_pressure, z), thickness_threshold=0.1, pressure_threshold=1.5)
    assert s.com_path_length == pytest.approx(8.0)
    assert s.com_drop == pytest.approx(20.0)
    assert s.com_travel_angle == pytest.approx(math.degrees(math.atan(20.0 / 8.0)))
    assert s.top_of_release == (0.0, 2.0, 30.0)
    assert s.farthest_point == (6.0, 2.0, 0.0)
    assert s.runout_length == pytest.approx(6.0) and s.drop_to_farthest == pytest.approx(30.0)
    assert s.travel_angle == pytest.approx(math.degrees(math.atan(5.0)))
    assert s.reached_area == pytest.approx(4 * 4.0)
    assert s.pressure_area == pytest.approx(2 * 4.0)
    assert set(s.as_dict()) >= {"runout_length", "travel_angle", "reached_area"}


def test_bad_runout_inputs_are_named():
    z = np.zeros((3, 5))
    ds = _synthetic([(0.0, 0.0, 0.0)], np.zeros((3, 5)), z, z, z)
    with pytest.raises(ValueError, match="thickness_threshold"):
        runout(ds, thickness_threshold=0.0)
    with pytest.raises(ValueError, match="thickness_threshold: no node"):
        runout(ds)
    with pytest.raises(ValueError, match="dataset: has no variable"):
        runout(ds.drop_vars("volume"))


def test_mass_leaving_the_domain_is_reported_and_warned_about():
    from landlab import RasterModelGrid

    grid = RasterModelGrid((7, 30), xy_spacing=2.0)  # open edges all round
    grid.add_field("topographic__elevation", -np.tan(np.radians(35.0)) * grid.x_of_node, at="node")
    h = grid.add_zeros("avalanche__flow_depth", at="node")
    h[(grid.x_of_node < 10.0) & (grid.status_at_node == 0)] = 1.0
    flow = AvalancheFlow(grid, basal_friction_angle=20.0)
    recorder = Recorder(flow, interval=1.0)
    recorder.run(20.0)
    with pytest.warns(UserWarning, match="left the domain"):
        summary = runout(recorder.to_dataset(), thickness_threshold=0.01)
    assert summary.volume_out == pytest.approx(flow.volume_out, rel=1e-12)
    assert summary.volume_out + summary.deposited_volume == pytest.approx(summary.released_volume, rel=1e-12)
    assert summary.reached_open_boundary


def test_pressure_area_lies_within_the_reached_area():
    """A film (peak thickness below the threshold) with a high peak pressure does not count as pressure area."""
    grid, ds = _pressureless_run()
    thin = 0.3  # m: above the thickness of much of the flow, so part of the pressure map lies outside
    pressure = ds["avalanche__max_pressure"].values
    reached = ds["avalanche__max_flow_depth"].values >= thin
    assert np.count_nonzero((pressure >= 1e3) & ~reached) > 0  # the case has films above 1 kPa
    summary = runout(ds, thickness_threshold=thin, pressure_threshold=1.0)
    cell = grid.dx * grid.dy
    assert summary.pressure_area == np.count_nonzero((pressure >= 1e3) & reached) * cell
    assert summary.pressure_area <= summary.reached_area == np.count_nonzero(reached) * cell
