"""Tests of the command-line example (landlab_avalanche.cli) and its terrain (landlab_avalanche.examples)."""
import math
import re
import subprocess
import sys

import numpy as np
import pytest

from landlab_avalanche import analytic
from landlab_avalanche.cli import main
from landlab_avalanche.examples import inclined_plane_to_flat, plane_to_flat_profile

G = 9.81
SLOPE = 35.0  # deg, slope of the example plane
DENSITY = 2000.0  # kg/m3, AvalancheFlow's default


def parse_table(text):
    """{label: value} of the lines "label  value  unit" printed by ``landlab-avalanche example``."""
    table = {}
    for line in text.splitlines():
        parts = re.split(r"\s{2,}", line.strip())
        if len(parts) >= 2:
            try:
                table[parts[0]] = float(parts[1])
            except ValueError:
                table[parts[0]] = parts[1]
    return table


def run_cli(capsys, *args):
    status = main(["example", "--cell-size", "20", "--no-progress", *args])
    out = capsys.readouterr().out
    assert status == 0
    return out, parse_table(out)


# ---------------------------------------------------------------------------
# the example run
# ---------------------------------------------------------------------------
@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "savage_hutter", "hydrostatic", "none"])
def test_example_run_is_physical(capsys, earth_pressure):
    delta = 30.0
    out, t = run_cli(capsys, "--friction-angle", str(delta), "--earth-pressure", earth_pressure)

    # mass balance: everything released is in the domain or counted as out
    assert abs(t["volume balance error (relative)"]) < 1e-10
    assert t["released volume"] == pytest.approx(100.0 * 100.0 * 2.0, rel=1e-9)
    assert t["volume in domain"] + t["volume out (east edge)"] == pytest.approx(t["released volume"], rel=1e-9)
    # 500 m of flat ground are far more than the energy line needs: nothing leaves
    assert t["volume out (east edge)"] == 0.0

    # the flow stopped, on the flat ground, before the time limit
    assert "flow stopped: yes" in out
    assert 0.0 < t["simulated time"] < 120.0
    assert t["sub-steps"] > 10
    assert t["centre of mass z, end"] < 1.0

    # energy line (Coulomb friction dissipates g tan(delta) per metre of horizontal
    # travel, pressure only redistributes the small energy 1/2 K g h it stores):
    # the centre of mass cannot travel farther than tan(alpha) = tan(delta) allows.
    drop = t["centre of mass z, start"] - t["centre of mass z, end"]
    travel = t["centre of mass x, end"] - t["centre of mass x, start"]
    alpha = t["centre-of-mass travel angle"]
    assert alpha == pytest.approx(analytic.travel_angle(t["centre of mass z, start"],
                                                        t["centre of mass z, end"], travel), abs=0.02)
    assert alpha >= delta - 0.5
    assert travel <= analytic.energy_line_stop_distance(drop, delta - 0.5)
    # ... and spreading, the bend and numerical dissipation do not stop it much short of it: on
    # these 20 m cells the centre ends 0.15 deg (no pressure) to 0.42 deg (yield criterion) above
    # delta; 1 deg, about 27 m or 4 % of its travel short of the line, is twice the most of that
    assert alpha <= delta + 1.0

    # the front reaches the flat ground (which starts 657 m from the west edge,
    # the top of the release is 20 m from it) and the deposit lies within the
    # area reached by the flow
    bend_end = 600.0 + 100.0 * math.sin(math.radians(SLOPE))
    assert t["runout (peak depth > 0.01 m)"] > bend_end - 20.0
    assert t["deposit front (depth > 0.01 m)"] <= t["runout (peak depth > 0.01 m)"]
    assert t["travel angle"] <= t["deposit travel angle"] + 1e-9
    assert 20.0 < t["travel angle"] < SLOPE

    # peaks: the release itself is 2 m thick; a speed between the rigid block
    # sliding from the centre of the release to the foot of the plane and free
    # fall from the top (with 20 % allowance over the Coulomb energy line from
    # the top of the release for the thin, numerically diffused front)
    assert t["peak flow depth"] >= 2.0 - 1e-9
    s_plane = (600.0 - t["centre of mass x, start"]) / math.cos(math.radians(SLOPE))
    t_plane = math.sqrt(2.0 * s_plane / analytic.sliding_mass_acceleration(SLOPE, delta))
    v_block = analytic.sliding_mass_velocity(t_plane, SLOPE, delta)
    z_top = plane_to_flat_profile(20.0, SLOPE, 600.0, 100.0)
    x = np.linspace(20.0, 1200.0, 2361)
    v_energy_line = np.sqrt(2.0 * G * np.max(z_top - plane_to_flat_profile(x, SLOPE, 600.0, 100.0)
                                             - math.tan(math.radians(delta)) * (x - 20.0)))
    assert 0.8 * v_block < t["peak speed"] < min(1.2 * v_energy_line, math.sqrt(2.0 * G * z_top))
    # peak dynamic pressure rho |u|^2 (kPa), both peaks taken at the same node and time
    # (to the rounding of the printed speed, 0.005 m/s, and pressure, 0.05 kPa)
    u = t["peak speed"]
    rounding = DENSITY * (2.0 * u * 0.005 + 0.005**2) / 1000.0 + 0.05
    assert t["peak pressure"] == pytest.approx(DENSITY * u**2 / 1000.0, abs=rounding)


def test_lower_friction_runs_farther(capsys):
    _, high = run_cli(capsys, "--friction-angle", "32")
    _, low = run_cli(capsys, "--friction-angle", "28")
    assert low["centre of mass x, end"] > high["centre of mass x, end"]
    assert low["runout (peak depth > 0.01 m)"] >= high["runout (peak depth > 0.01 m)"]
    for t, delta in ((high, 32.0), (low, 28.0)):
        assert abs(t["volume balance error (relative)"]) < 1e-10
        assert delta - 0.5 <= t["centre-of-mass travel angle"] <= delta + 1.0  # as in the example run


def test_mass_running_off_is_counted(capsys):
    # with delta = 20 deg the energy line reaches far beyond the east edge
    out, t = run_cli(capsys, "--friction-angle", "20")
    assert t["volume out (east edge)"] > 0.0
    assert abs(t["volume balance error (relative)"]) < 1e-10
    assert "left through the open east edge" in out


def test_table_is_aligned_with_units(capsys):
    out, _ = run_cli(capsys, "--max-time", "5")
    rows = [line for line in out.splitlines() if re.search(r"\S\s{2,}\S", line)]
    assert len(rows) >= 19
    # values end in the same column, units follow
    ends = {re.match(r"^(.*?\S)\s{2}(\S*)$", line).group(1).__len__() for line in rows}
    assert len(ends) == 1
    units = {re.split(r"\s{2,}", line.strip())[-1] for line in rows}
    assert {"s", "m3", "m", "m/s", "kPa", "deg", "-"} <= units
    assert "flow stopped: no (max time reached)" in out


def test_plot_writes_png(capsys, tmp_path):
    path = tmp_path / "example.png"
    run_cli(capsys, "--cell-size", "40", "--plot", str(path))
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_input_is_rejected(capsys):
    with pytest.raises(SystemExit) as info:
        main(["example", "--cell-size", "-1"])
    assert info.value.code == 1
    assert "--cell-size" in capsys.readouterr().err
    # savage_hutter needs delta <= phi (35 deg): the component's message is shown
    status = main(["example", "--cell-size", "40", "--friction-angle", "40", "--earth-pressure", "savage_hutter"])
    assert status == 1
    assert "basal_friction_angle" in capsys.readouterr().err


def test_python_m_runs_the_cli():
    result = subprocess.run(
        [sys.executable, "-m", "landlab_avalanche", "example", "--help"],
        capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0
    assert "--friction-angle" in result.stdout


# ---------------------------------------------------------------------------
# the terrain and release
# ---------------------------------------------------------------------------
def profile_of(grid):
    z = grid.at_node["topographic__elevation"].reshape(grid.shape)
    return grid.x_of_node.reshape(grid.shape)[0], z


def test_terrain_fields_and_boundaries():
    grid = inclined_plane_to_flat(cell_size=10.0)
    assert grid.at_node["topographic__elevation"].dtype == np.float64
    assert grid.at_node["avalanche__flow_depth"].dtype == np.float64
    assert float(grid.dx) == float(grid.dy) == 10.0
    status = grid.status_at_node.reshape(grid.shape)
    closed = grid.BC_NODE_IS_CLOSED
    assert np.all(status[:, 0] == closed)  # west
    assert np.all(status[0] == closed) and np.all(status[-1] == closed)  # south, north
    assert np.all((status[1:-1, -1] != closed) & (status[1:-1, -1] != grid.BC_NODE_IS_CORE))  # open east
    z = grid.at_node["topographic__elevation"].reshape(grid.shape)
    assert np.all(z == z[0])  # uniform across the slope
    # the domain covers plane, bend and at least 500 m of flat ground, 300 m wide
    assert grid.x_of_node.max() >= 600.0 + 100.0 * math.sin(math.radians(SLOPE)) + 500.0
    assert grid.y_of_node.max() == pytest.approx(300.0)


@pytest.mark.parametrize("cell_size", [1.0, 5.0, 10.0])
def test_profile_is_plane_bend_flat(cell_size):
    slope, length, radius = 35.0, 600.0, 100.0
    theta = math.radians(slope)
    grid = inclined_plane_to_flat(cell_size=cell_size, slope_angle=slope, slope_length=length, bend_radius=radius)
    x, z = profile_of(grid)
    z = z[grid.shape[0] // 2]
    gradient = np.diff(z) / cell_size  # dz/dx between consecutive nodes
    mid = 0.5 * (x[1:] + x[:-1])

    # the angle at the top (and over the whole plane) is the slope angle
    assert math.degrees(math.atan(-gradient[0])) == pytest.approx(slope, abs=1e-9)
    on_plane = x[1:] <= length
    np.testing.assert_allclose(-gradient[on_plane], math.tan(theta), rtol=1e-9)
    # elevation: zero on the flat, plane-plus-bend drop at the top
    bend_end = length + radius * math.sin(theta)
    assert np.all(z[x >= bend_end] == 0.0)
    assert z[0] == pytest.approx(length * math.tan(theta) + radius * (1.0 - math.cos(theta)), rel=1e-12)
    assert np.all(gradient <= 0.0)
    # slope continuous: between neighbouring intervals it changes by at most
    # dx * max curvature of the circle, dx / (R cos^3(theta)), never jumps
    jumps = np.abs(np.diff(gradient))
    assert jumps.max() <= cell_size / (radius * math.cos(theta) ** 3) * (1.0 + 1e-9)
    # and the bend follows the circle tangent to plane and flat ground
    in_bend = (mid > length) & (mid < bend_end)
    s = bend_end - x[(x > length) & (x < bend_end)]
    np.testing.assert_allclose(z[(x > length) & (x < bend_end)], radius - np.sqrt(radius**2 - s**2), atol=1e-9)
    assert np.all(-gradient[in_bend] <= math.tan(theta) + 1e-12)


def test_sharp_kink_is_detected_by_the_continuity_check():
    grid = inclined_plane_to_flat(cell_size=1.0, bend_radius=0.0)
    _, z = profile_of(grid)
    jumps = np.abs(np.diff(np.diff(z[grid.shape[0] // 2]) / 1.0))
    assert jumps.max() > 0.5 * math.tan(math.radians(SLOPE))


@pytest.mark.parametrize("cell_size", [5.0, 7.3, 10.0, 20.0])
@pytest.mark.parametrize("size, thickness", [((100.0, 100.0), 2.0), ((60.0, 150.0), 1.5)])
def test_release_volume_and_position(cell_size, size, thickness):
    grid = inclined_plane_to_flat(cell_size=cell_size, release_size=size, release_thickness=thickness)
    h = grid.at_node["avalanche__flow_depth"]
    # bed-normal thickness on the bed area dx dy / cos(slope) of the plane
    volume = h.sum() * cell_size * cell_size / math.cos(math.radians(SLOPE))
    assert volume == pytest.approx(size[0] * size[1] * thickness, rel=1e-9)
    assert h.max() == pytest.approx(thickness)
    assert h.min() == 0.0
    assert np.all(h[grid.status_at_node != grid.BC_NODE_IS_CORE] == 0.0)
    # centred across the slope, near the top, wholly on the plane
    wet = h > 0.0
    y_centre = (h * grid.y_of_node).sum() / h.sum()
    assert y_centre == pytest.approx(0.5 * grid.y_of_node.max(), abs=1e-9)
    assert grid.x_of_node[wet].min() <= max(cell_size, 20.0) + cell_size
    assert grid.x_of_node[wet].max() < 600.0
    x_extent = (h * cell_size).reshape(grid.shape).sum(axis=1).max() / thickness
    assert x_extent == pytest.approx(size[0] * math.cos(math.radians(SLOPE)), rel=1e-9)


def test_release_must_fit_on_the_plane():
    with pytest.raises(ValueError, match="release_size"):
        inclined_plane_to_flat(release_size=(800.0, 100.0))
    with pytest.raises(ValueError, match="release_size"):
        inclined_plane_to_flat(release_size=(100.0, 400.0))
    with pytest.raises(ValueError, match="cell_size"):
        inclined_plane_to_flat(cell_size=-1.0)


def test_example_records_why_it_ended():
    from landlab_avalanche.runs import STOP_FRACTION, run_example

    assert STOP_FRACTION == 0.01  # AvaFrame's default, the same for example and run
    results, grid = run_example(cell_size=20.0, max_time=5.0)
    assert results["stop_reason"] == "max_time" and results["stopped"] == "no (max time reached)"
    # still speeding up on the plane: a block would be at g (sin 35 - tan 30 cos 35) x 5 s = 4.9 m/s
    a = analytic.sliding_mass_acceleration(SLOPE, 30.0)
    assert results["simulated_time"] == 5.0 and grid.at_node["avalanche__speed"].max() > 0.8 * a * 5.0
    results, _ = run_example(cell_size=20.0)
    assert results["stop_reason"] == "kinetic_energy" and results["simulated_time"] < 120.0
    assert results["stopped"] == "yes (kinetic energy below 0.01 of its peak)"
