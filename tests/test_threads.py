"""The compiled kernels give bit-identical results whatever the number of OpenMP threads."""
import hashlib
import os
import pathlib
import subprocess
import sys

import numpy as np
import pytest
from builders import set_release
from landlab import RasterModelGrid

from landlab_avalanche import AvalancheFlow


def _run(earth_pressure):
    """Four seconds of a release on a tilted gully: every field at the end, and the number of sub-steps."""
    grid = RasterModelGrid((40, 60), xy_spacing=2.0)
    x, y = grid.x_of_node, grid.y_of_node
    grid.add_field("topographic__elevation", 0.7 * np.maximum(80.0 - x, 0.0) + 0.05 * (y - 40.0) ** 2 / 40, at="node")
    grid.add_zeros("avalanche__flow_depth", at="node")
    set_release(grid, 2.0 * np.clip(1.0 - ((x - 30.0) ** 2 + (y - 40.0) ** 2) / 12.0**2, 0.0, None))
    flow = AvalancheFlow(grid, basal_friction_angle=24.0, earth_pressure=earth_pressure)
    for _ in range(4):
        flow.run_one_step(1.0)
    return {name: grid.at_node[name].copy() for name in grid.at_node.keys()}, flow.number_of_substeps


def _digest(fields):
    digest = hashlib.sha256()
    for name in sorted(fields):
        digest.update(np.ascontiguousarray(fields[name]).tobytes())
    return digest.hexdigest()


_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
import test_threads
fields, steps = test_threads._run({law!r})
print(steps, test_threads._digest(fields))
"""


@pytest.mark.parametrize("earth_pressure", ["yield_criterion", "savage_hutter", "hydrostatic"])
def test_compiled_kernels_agree_bit_for_bit_on_one_and_two_openmp_threads(earth_pressure):
    """The kernels' rows run on OpenMP threads (OMP_NUM_THREADS, read at process start): the same bits."""
    tests = str(pathlib.Path(__file__).resolve().parent)
    out = []
    for threads in (1, 2):
        env = dict(os.environ, OMP_NUM_THREADS=str(threads))
        done = subprocess.run([sys.executable, "-c", _SCRIPT.format(tests=tests, law=earth_pressure)], env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-2000:]
        out.append(done.stdout.split()[-2:])
    assert out[0] == out[1] and int(out[0][0]) > 4
