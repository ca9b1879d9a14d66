"""Plots: maps over a hillshade, the mass log, the profile, the energy line and the animation, rendered with Agg."""
import matplotlib

matplotlib.use("Agg")

import shutil  # noqa: E402

import numpy as np  # noqa: E402
import pytest  # noqa: E402
from builders import inclined_strip, set_release  # noqa: E402

from landlab_avalanche import AvalancheFlow, examples  # noqa: E402
from landlab_avalanche.io import Recorder  # noqa: E402
from landlab_avalanche import plot  # noqa: E402
from landlab_avalanche.plot import plot_mass_log, plot_maps  # noqa: E402

PNG = b"\x89PNG\r\n\x1a\n"


def _run():
    grid, s = inclined_strip(2.0, 30.0, -20.0, 40.0, rows=9)
    set_release(grid, np.where(s < 0.0, 1.0, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=25.0)
    recorder = Recorder(flow, interval=1.0)
    recorder.run(4.0)
    return grid, recorder


def test_maps_show_one_panel_per_field_with_the_blank_where_no_flow(tmp_path):
    grid, _ = _run()
    fields = ("avalanche__flow_depth", "avalanche__max_pressure", "avalanche__arrival_time")
    fig = plot_maps(grid, fields=fields)
    maps = [ax for ax in fig.axes if ax.get_title()]
    assert [ax.get_title() for ax in maps] == ["Deposit (bed-normal thickness)", "Peak pressure", "First arrival"]
    shown = maps[1].images[-1].get_array()  # over the hillshade (and the nodata layer)
    p = grid.at_node["avalanche__max_pressure"].reshape(grid.shape) / 1e3
    reached = grid.at_node["avalanche__max_flow_depth"].reshape(grid.shape) >= 0.01
    np.testing.assert_allclose(shown[~shown.mask], p[reached & (grid.status_at_node.reshape(grid.shape) != 4)])
    assert plot_maps(grid, path=tmp_path / "maps.png") is None
    assert (tmp_path / "maps.png").read_bytes()[:8] == PNG
    with pytest.raises(ValueError, match="fields"):
        plot_maps(grid, fields=("no_such_field",))


def test_mass_log_plot(tmp_path):
    _, recorder = _run()
    assert plot_mass_log(recorder.to_dataset(), path=tmp_path / "log.png") is None
    assert (tmp_path / "log.png").read_bytes()[:8] == PNG


def _png(path):
    """The image as an (h, w, 3) float array in [0, 1]."""
    from PIL import Image

    assert path.read_bytes()[:8] == PNG
    return np.asarray(Image.open(path).convert("RGB"), dtype=float) / 255.0


def test_hillshade_lights_the_slope_facing_the_light():
    """Light from the north-west: a slope facing north (rising to the south) is lit, one facing south is not."""
    rows = np.arange(20.0)[:, None] * np.ones((1, 30))  # rows run south to north
    facing_south = plot.hillshade(rows * 0.5, 1.0, 1.0)  # rises to the north
    facing_north = plot.hillshade(-rows * 0.5, 1.0, 1.0)
    assert facing_north[5:15, 5:25].mean() > facing_south[5:15, 5:25].mean() + 0.3
    closed = np.zeros(rows.shape, bool)
    closed[:, :4] = True
    shade = plot.hillshade(rows * 0.5, 1.0, 1.0, closed)
    assert np.all(np.isnan(shade[closed]))
    # the gap is filled with the terrain next to it: no shadow cast along its edge
    np.testing.assert_allclose(shade[2:-2, 4], facing_south[2:-2, 4], atol=1e-9)


def _walled_run():
    """A tilted box with a closed block of nodata in one corner, a release outlined, flow stopped before the block."""
    from landlab import RasterModelGrid

    grid = RasterModelGrid((40, 60), xy_spacing=2.0)
    x, y = grid.x_of_node, grid.y_of_node
    grid.add_field("topographic__elevation", np.where(x < 60.0, (60.0 - x) * np.tan(np.radians(32.0)), 0.0)
                   + 0.01 * y, at="node")
    nodata = (x > 90.0) & (y > 50.0)
    grid.status_at_node[nodata] = grid.BC_NODE_IS_CLOSED
    release = (np.abs(x - 20.0) < 8.0) & (np.abs(y - 30.0) < 8.0)
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, np.where(release, 1.5, 0.0))
    flow = AvalancheFlow(grid, basal_friction_angle=28.0)
    recorder = Recorder(flow, interval=2.0)
    recorder.run(30.0, until_stopped=True)
    return grid, recorder.to_dataset(), release, nodata


def test_maps_sit_side_by_side_over_a_hillshade_with_nodata_and_release_shown(tmp_path):
    grid, _, release, nodata = _walled_run()
    fig = plot_maps(grid)
    maps = [ax for ax in fig.axes if ax.get_title()]
    assert len(maps) == 4
    rows = {round(ax.get_position().y0, 3) for ax in maps}
    assert len(rows) < 4  # not stacked in one column
    for ax in maps:
        shade, nodata_layer, field = ax.images
        assert np.all(shade.get_array().mask.reshape(-1) == nodata)  # terrain everywhere there are data
        assert np.all(~nodata_layer.get_array().mask.reshape(-1) == nodata)  # nodata drawn as such
        outline = [c for c in ax.collections if hasattr(c, "get_edgecolor")
                   and np.allclose(c.get_edgecolor()[:1, :3], matplotlib.colors.to_rgb(plot.RELEASE_COLOUR))]
        assert outline, "the release is outlined"
    released = grid.at_node["avalanche__arrival_time"] == 0.0
    assert np.array_equal(released, release)  # the default outline: where the flow was at t = 0
    path = tmp_path / "maps.png"
    plot_maps(grid, path=path)
    image = _png(path)
    height, width, _ = image.shape
    assert width > height  # a landscape page, not a 1080 x 3875 strip
    assert image.std() > 0.1  # not blank
    nodata_rgb = np.array(matplotlib.colors.to_rgb(plot.NODATA_COLOUR))
    grey = (np.ptp(image, axis=2) < 0.02) & (image[..., 0] > 0.15) & (image[..., 0] < 0.95)
    is_nodata = np.all(np.abs(image - nodata_rgb) < 0.02, axis=2)
    assert is_nodata.sum() > 1000 and grey.sum() > 1000  # nodata and the terrain not reached look different
    with pytest.raises(ValueError, match="release"):
        plot_maps(grid, release=np.ones(3, bool))


def test_profile_follows_the_terrain_and_shows_deposit_and_peaks(tmp_path):
    grid, ds, _, _ = _walled_run()
    line = [(2.0, 30.0), (110.0, 30.0)]
    fig = plot.plot_profile(ds, line=line, spacing=1.0)
    top, middle, bottom = fig.axes
    s, z = top.lines[0].get_data()
    expected = np.where(2.0 + s < 60.0, (58.0 - s) * np.tan(np.radians(32.0)), 0.0) + 0.3
    np.testing.assert_allclose(z, expected, atol=0.02 * np.tan(np.radians(32.0)) * 2.0 + 1e-9)
    s_peak, h_peak = middle.lines[0].get_data()
    on_line = grid.at_node["avalanche__max_flow_depth"].reshape(grid.shape)[15]
    assert np.nanmax(h_peak) == pytest.approx(on_line.max(), rel=1e-9)  # the line runs through row y = 30 m
    assert np.nanmax(bottom.lines[0].get_ydata()) > 1.0  # it moved
    assert plot.plot_profile(ds, path=tmp_path / "p.png") is None  # the default path: release, centre of mass, front
    assert _png(tmp_path / "p.png").std() > 0.05
    with pytest.raises(ValueError, match="line"):
        plot.plot_profile(ds, line=[(0.0, 0.0)])


def test_energy_head_follows_the_energy_line_under_coulomb_friction(tmp_path):
    """K = 1 is not pressure-free, but on a wide plane to flat the energy head stays close to the delta line."""
    grid = examples.inclined_plane_to_flat(cell_size=10.0)
    flow = AvalancheFlow(grid, basal_friction_angle=30.0, earth_pressure="hydrostatic")
    recorder = Recorder(flow, interval=2.0)
    recorder.run(120.0, until_stopped=True)
    fig = plot.plot_energy_line(recorder.to_dataset(), friction_angle=30.0)
    (ax,) = fig.axes
    _, head = ax.lines[1].get_data()
    _, line = ax.lines[2].get_data()
    drop = line[0] - line[-1]
    assert drop > 300.0
    assert np.max(np.abs(head - line)) < 0.02 * drop
    assert plot.plot_energy_line(recorder.to_dataset(), path=tmp_path / "e.png") is None
    assert _png(tmp_path / "e.png").std() > 0.05


def test_animation_has_one_frame_per_snapshot(tmp_path):
    from PIL import Image

    _, ds, _, _ = _walled_run()
    gif = plot.animate(ds, tmp_path / "flow.gif", field="avalanche__speed")
    with Image.open(gif) as image:
        assert image.n_frames == ds.sizes["time"]
        image.seek(image.n_frames // 2)
        frame = np.asarray(image.convert("RGB"), dtype=float)
        assert frame.std() > 10.0
    with pytest.raises(ValueError, match="gif or .mp4"):
        plot.animate(ds, tmp_path / "flow.avi")
    with pytest.raises(ValueError, match="field"):
        plot.animate(ds, tmp_path / "flow.gif", field="avalanche__max_speed")
    if shutil.which("ffmpeg") is None:
        with pytest.raises(RuntimeError, match="ffmpeg"):
            plot.animate(ds, tmp_path / "flow.mp4")
    else:
        assert plot.animate(ds, tmp_path / "flow.mp4").stat().st_size > 1000


def test_maps_draw_the_dams_as_lines_in_their_colour():
    grid, _ = _run()
    flow = AvalancheFlow(grid)
    flow.add_dam([(30.0, -1.0), (30.0, 17.0)], crest_height=2.0, name="wall")
    line = [(10.0, 2.0), (20.0, 8.0), (25.0, 3.0)]
    fig = plot_maps(grid, fields=("avalanche__max_speed", "avalanche__flow_depth"), dams=[flow.dams[0], line])
    dam_rgb = matplotlib.colors.to_rgb(plot.DAM_COLOUR)
    for ax in (ax for ax in fig.axes if ax.get_title()):
        drawn = [artist.get_xydata() for artist in ax.lines if matplotlib.colors.to_rgb(artist.get_color()) == dam_rgb]
        assert len(drawn) == 2
        np.testing.assert_array_equal(drawn[0], flow.dams[0].xy)
        np.testing.assert_array_equal(drawn[1], line)
    assert "dam / wall" in [text.get_text() for legend in fig.legends for text in legend.get_texts()]
    with pytest.raises(ValueError, match=r"^dams: each must be a line's \(n, 2\) vertices with n >= 2 \(got shape \(1, 2\)\)$"):
        plot_maps(grid, dams=[[(1.0, 2.0)]])
