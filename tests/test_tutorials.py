"""Every tutorial runs, in its quick mode, and writes the figures it names.

Tutorials 03 and 05 read the force record that tutorial 02 saves, so 02 runs once (its
quick mode: a 10 ms record of the smallest shear cell, about 20 s) into a shared
folder, and the others run there. Tutorial 05 needs a regime table: the shipped one
when it exists, else a small synthetic one built here (squared-Lorentzian force records
whose corner and Lambda rise with I), which checks that the tutorial runs, not the
physics of the table.
"""
import math
import pathlib
import re
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from basalseis.regimes import table as regime_table

TUTORIALS = sorted((pathlib.Path(__file__).parent.parent / "tutorials").glob("*.py"))
RECORD_MAKER = "02_shear_cell_and_force_plate"
#: Tutorials that read tutorial 02's record (from tutorial_output/shear_cell.nc).
READ_RECORD = {"03_spectra_and_lambda", "05_inferring_the_regime"}
NEEDS_TABLE = {"05_inferring_the_regime", "08_debris_flow_passing"}


def _run(path, cwd, *extra):
    return subprocess.run([sys.executable, str(path), "--quick", *extra], capture_output=True, text=True,
                          timeout=600, cwd=cwd)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    return tmp_path_factory.mktemp("tutorials")


@pytest.fixture(scope="module")
def record_run(workdir):
    """Tutorial 02 in quick mode, once; its record is tutorial_output/shear_cell.nc in workdir."""
    path = next(p for p in TUTORIALS if p.stem == RECORD_MAKER)
    return _run(path, workdir)


def _synthetic_run(inertial, seed, d=0.005, n=2**14, fs=100e3):
    """A steady 'run' of 5 mm grains on an 8 d x 8 d plate at inertial number I."""
    rng = np.random.default_rng([seed, int(round(1e3 * math.log10(inertial) + 1e4))])
    fc = 5000.0 * inertial**0.8
    lam = 10 ** (-1.0 + 0.4 * math.log10(inertial) + 0.04 * rng.standard_normal())
    f = np.fft.rfftfreq(n, 1 / fs)
    x = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) / (1.0 + (f / fc) ** 2), n)
    area, pressure = (8 * d) ** 2, 2000.0
    mean = pressure * area
    x *= math.sqrt(lam) * mean / x.std()
    attrs = dict(sampling_rate=fs, diameter=d, kn=2e8 * d, density=1050.0, plate_area=area, scene="shear_cell",
                 wall_velocity=inertial * 10 * math.sqrt(pressure / 1050.0), pressure=pressure, height=10.0,
                 seed=seed, inertial_number=inertial, steady=1, material_restitution=0.6,
                 material_friction=0.53)
    return xr.Dataset({"force_y": ("time", mean + x, {"units": "N", "long_name": "basal normal force"})},
                      coords={"time": ("time", np.arange(n) / fs, {"units": "s"})}, attrs=attrs)


@pytest.fixture(scope="module")
def table_args(workdir):
    """[] with a shipped table, else ["--table", <a synthetic table>]."""
    try:
        regime_table.load_table()
        return []
    except FileNotFoundError:
        runs = {f"r{i}": _synthetic_run(inertial, seed)
                for i, (inertial, seed) in enumerate((x, s) for x in np.logspace(-3, 0, 10) for s in (0, 1))}
        path = workdir / "synthetic_regime_table.nc"
        regime_table.build_table(runs).to_netcdf(path)
        return ["--table", str(path)]


@pytest.mark.parametrize("path", TUTORIALS, ids=[p.stem for p in TUTORIALS])
def test_tutorial_runs(path, workdir, request):
    if path.stem == RECORD_MAKER:
        result = request.getfixturevalue("record_run")
    else:
        extra = []
        if path.stem in READ_RECORD:
            made = request.getfixturevalue("record_run")
            assert made.returncode == 0, f"tutorial 02 failed: {made.stderr[-2000:]}"
        if path.stem in NEEDS_TABLE:
            extra = request.getfixturevalue("table_args")
        result = _run(path, workdir, *extra)
    assert result.returncode == 0, result.stderr[-2000:]
    assert result.stdout.strip()
    for line in result.stdout.splitlines():
        match = re.match(r"figures?: (.*)", line)
        if match:
            for name in match.group(1).split(", "):
                assert (workdir / name).is_file(), f"{path.stem} names {name} but did not write it"
    if path.stem == RECORD_MAKER:
        assert (workdir / "tutorial_output" / "shear_cell.nc").is_file()
    if path.stem == "05_inferring_the_regime":
        assert "Lambda and f_mean: I =" in result.stdout
    if path.stem == "08_debris_flow_passing":
        assert "peaks at" in result.stdout and "I = 0.3" in result.stdout
    if path.stem == "07_long_runs_and_resume":
        # killed with only the run-up's checkpoint; resumed, the record holds every sample
        assert "left beside long_run.nc: ['long_run.nc.runup.npz']" in result.stdout
        assert "resumed in" in result.stdout and "run-up checkpoint left: False" in result.stdout
