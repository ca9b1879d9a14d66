"""The tutorials run from start to end and write what they promise."""
import pathlib
import runpy

import pytest
import xarray as xr

TUTORIALS = pathlib.Path(__file__).resolve().parent.parent / "tutorials"


def test_dem_to_gis_tutorial(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    runpy.run_path(str(TUTORIALS / "dem_to_gis.py"), run_name="__main__")
    out = capsys.readouterr().out
    assert "runout" in out and "stopped after" in out
    for name in ("run.nc", "maps.png", "mass_log.png", "results/max_pressure_kpa.asc"):
        assert (tmp_path / name).exists(), name
    with xr.open_dataset(tmp_path / "run.nc") as ds:
        assert float(ds["volume"][-1] + ds["volume_out"][-1]) == pytest.approx(float(ds["volume"][0]), rel=1e-12)
