"""One name for the sampling rate: ``sampling_rate`` (issue #25, item 3; docs/glossary.md).

The old spelling ``sample_rate`` still works for one release: as a keyword (one
DeprecationWarning), as a key of scene and sweep files (a warning), as the
``--sample-rate`` flag of ``basalseis run`` (a warning on stderr), and as the
attribute of records and the variable of tables written by earlier releases
(read as they are).  What is hashed or stored keeps the old key, so that run ids,
checkpoints and store manifests of earlier runs still match.  No DEM runs here.
"""
import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from basalseis import _deprecation, cli, scenes, schemas
from basalseis.analysis import records, spectra, upscale
from basalseis.regimes import sweep as sweeps
from basalseis.regimes import table as regime_table
from basalseis.scenes import scenefile, simulation
from basalseis.seismic import synthesize
from basalseis.seismic.green import RayleighGreen

ROOT = Path(__file__).resolve().parent.parent
FS = 10e3


def _red_noise(n, tau=1e-3, seed=3):
    """10 N plus AR(1) noise of time scale tau [s]: a spectrum with a corner near 1 / (2 pi tau)."""
    a, x = np.exp(-1.0 / (FS * tau)), np.random.default_rng(seed).normal(size=n)
    for k in range(1, n):
        x[k] += a * x[k - 1]
    return 10.0 + x / x.std()


FORCE = _red_noise(4096)

pytestmark = pytest.mark.filterwarnings("ignore::basalseis.scenes.SmallDomainWarning")


@pytest.fixture(autouse=True)
def fresh_warnings():
    """Each old name warns once per process: forget the earlier warnings, so each test sees its own."""
    _deprecation._warned.clear()
    yield
    _deprecation._warned.clear()


def _cell(seed=0):
    return scenes.shear_cell(size=(8, 8), height=10, wall_velocity=1.0, pressure=500.0, seed=seed)


def _record(attr="sampling_rate", tiles=False):
    """A record as simulate writes it (no time coordinate: the rate must come from the attribute)."""
    data = {f"force_{c}": ("time", m + FORCE - 10.0, {"units": "N", "long_name": f"force {c}"})
            for c, m in (("x", 4.0), ("y", 10.0), ("z", 0.0))}
    if tiles:
        rng = np.random.default_rng(5)
        data["force_tiles"] = (("time", "component", "tile_x", "tile_z"), 1.0 + rng.normal(size=(FORCE.size, 3, 2, 2)))
    ds = xr.Dataset(data, attrs={attr: FS, "plate_area": 0.0016, "diameter": 0.005, "size": np.array([8, 8]),
                                 "tiles": np.array([2, 2])})
    return ds.assign_coords(component=("component", ["x", "y", "z"])) if tiles else ds


# --------------------------------------------------------------------------
# Keywords
# --------------------------------------------------------------------------
@pytest.mark.parametrize("function", [spectra.psd, spectra.fluctuation, spectra.mean_frequency,
                                      spectra.corner_frequency, spectra.spectral_slope, spectra.spectrogram,
                                      records.force_series])
def test_the_old_keyword_warns_and_gives_the_same_result(function):
    new = function(FORCE, sampling_rate=FS)
    with pytest.warns(DeprecationWarning, match="'sample_rate' is now called 'sampling_rate'"):
        old = function(FORCE, sample_rate=FS)
    for a, b in zip(np.atleast_1d(np.asarray(old, dtype=object)), np.atleast_1d(np.asarray(new, dtype=object))):
        np.testing.assert_array_equal(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    with pytest.raises(TypeError, match="got both 'sample_rate' and 'sampling_rate'"):
        function(FORCE, sample_rate=FS, sampling_rate=FS)


def test_every_public_sample_rate_parameter_is_renamed():
    """No public function of these modules still takes ``sample_rate``; each that takes
    ``sampling_rate`` (the record's rate) accepts the old keyword."""
    import inspect

    from basalseis.analysis import rheology
    from basalseis.regimes import inverse
    from basalseis.seismic import synthesis

    for module in (spectra, records, upscale, rheology, simulation, scenefile, sweeps, regime_table, inverse,
                   synthesis):
        for name in module.__all__:
            thing = getattr(module, name)
            if inspect.isfunction(thing):
                assert "sample_rate" not in inspect.signature(thing).parameters, (module.__name__, name)
    for function in (simulation.simulate, simulation.steps_per_sample, sweeps.sweep, sweeps.plan, sweeps.run_id,
                     spectra.resonance, spectra.record_error):
        assert function.__renamed__ == {"sample_rate": "sampling_rate"}, function.__qualname__
    assert synthesize.__renamed__ == {"sample_rate": "force_sampling_rate"}


def test_steps_per_sample_and_run_ids_take_either_spelling():
    cell = _cell()
    assert simulation.steps_per_sample(cell, sampling_rate=FS) == simulation.steps_per_sample(cell, FS)
    with pytest.warns(DeprecationWarning):
        assert simulation.steps_per_sample(cell, sample_rate=FS) == simulation.steps_per_sample(cell, FS)
    rid = sweeps.run_id(cell, 0.002, sampling_rate=FS, max_blocks=1)
    assert rid == sweeps.run_id(cell, 0.002, FS, max_blocks=1)
    with pytest.warns(DeprecationWarning, match="run_id: 'sample_rate' is now called 'sampling_rate'"):
        assert sweeps.run_id(cell, 0.002, sample_rate=FS, max_blocks=1) == rid
    with pytest.raises(TypeError, match="got both"):
        sweeps.run_id(cell, 0.002, sample_rate=FS, sampling_rate=FS)
    with pytest.warns(DeprecationWarning):
        planned = sweeps.plan([cell], "unused-store", duration=0.002, sample_rate=FS, max_blocks=1)
    assert list(planned["run"].values) == [rid] and float(planned["sampling_rate"][0]) == FS


def test_stored_keys_keep_the_old_name():
    """What is hashed or stored keeps "sample_rate": the ids of earlier stores, the checkpoints
    of earlier runs and the manifests earlier releases read must still match."""
    cell = _cell()
    record = sweeps._record_options({"max_blocks": 1})
    assert "sampling_rate" not in record  # the rate is hashed on its own, not as a simulate option
    document = {"scene": {k: v for k, v in cell.to_dict().items() if k not in ("fluid", "plate_absorber")},
                "duration": 0.002, "sample_rate": FS, "options": record}
    assert sweeps.run_id(cell, 0.002, FS, max_blocks=1).endswith(sweeps._digest(document))
    (_, entry), = sweeps._plan([cell], 0.002, FS, {"max_blocks": 1}).values()
    assert entry["sample_rate"] == FS and "sampling_rate" not in entry
    key = json.loads(simulation._record_key(cell, FS, "instantaneous", 0.05, 20, 1, None))
    assert key["record"]["sample_rate"] == FS and "sampling_rate" not in key["record"]
    other = simulation._record_key(cell, 2 * FS, "instantaneous", 0.05, 20, 1, None)
    assert simulation._key_difference(simulation._record_key(cell, FS, "instantaneous", 0.05, 20, 1, None),
                                      other) == ["sampling_rate"]  # named as today


def test_the_shipped_cell_size_sweep_keeps_its_ids():
    """scenes/sweeps/cell_size.toml still says sample_rate (a running campaign reads it from a
    pinned clone): it reads with a warning, and its runs have the ids of the committed rows."""
    with pytest.warns(DeprecationWarning, match="cell_size.toml: 'sample_rate' is now called 'sampling_rate'"):
        settings = sweeps.read_sweep(ROOT / "scenes/sweeps/cell_size.toml")
    assert settings["sampling_rate"] == 100e3 and "sample_rate" not in settings
    cells = settings.pop("scenes")
    settings.pop("store")
    record = {k: v for k, v in settings.items() if k not in ("duration", "sampling_rate", "retries")}
    ids = {sweeps.run_id(c, settings["duration"], settings["sampling_rate"], **record) for c in cells}
    rows = xr.load_dataset(ROOT / "docs/validation/data/cell_size.nc")
    assert set(map(str, rows["run"].values)) <= ids


def test_synthesize_names_the_force_rate_and_the_trace_rate_apart():
    green = RayleighGreen(distance=100.0)
    new = synthesize(FORCE, FS, green, sampling_rate=250.0)
    assert new[0].stats.sampling_rate == 250.0
    assert new[0].stats.basalseis["force_sampling_rate"] == FS
    assert new[0].stats.basalseis["source_sample_rate"] == FS  # the old key, for one release
    with pytest.warns(DeprecationWarning, match="'sample_rate' is now called 'force_sampling_rate'"):
        old = synthesize(FORCE, green=green, sample_rate=FS, sampling_rate=250.0)
    np.testing.assert_array_equal(old[0].data, new[0].data)
    assert np.array_equal(synthesize(FORCE, force_sampling_rate=FS, green=green, sampling_rate=250.0)[0].data,
                          new[0].data)
    with pytest.raises(TypeError, match="got both 'sample_rate' and 'force_sampling_rate'"):
        synthesize(FORCE, green=green, sample_rate=FS, force_sampling_rate=FS)
    with pytest.raises(ValueError, match="force_sampling_rate is required"):
        synthesize(FORCE, None, green)
    with pytest.raises(ValueError, match="force_sampling_rate must be a finite number > 0 Hz"):
        synthesize(FORCE, -1.0, green)  # named apart from the trace's sampling_rate


# --------------------------------------------------------------------------
# Records of earlier releases
# --------------------------------------------------------------------------
def test_a_record_of_an_earlier_release_analyses_the_same(tmp_path):
    new, old = _record(), _record("sample_rate")
    path = tmp_path / "old.nc"
    old.to_netcdf(path)
    old = xr.load_dataset(path)
    assert "sampling_rate" not in old.attrs and old.attrs["sample_rate"] == FS
    assert records.sampling_rate_of(old.attrs) == records.sampling_rate_of(new.attrs) == FS
    assert records.force_series(old, None)[1] == FS
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)  # reading an old file: nothing for the reader to change
        for function in (spectra.fluctuation, spectra.mean_frequency, spectra.corner_frequency):
            assert function(old) == function(new)
        np.testing.assert_array_equal(spectra.psd(old)[1], spectra.psd(new)[1])
    green = RayleighGreen(distance=100.0)
    np.testing.assert_array_equal(synthesize(old, None, green)[0].data, synthesize(new, None, green)[0].data)
    field_old = upscale.field_force(old, 0.0064, seed=1)
    field_new = upscale.field_force(new, 0.0064, seed=1)
    np.testing.assert_array_equal(field_old.values, field_new.values)
    assert field_old.attrs["sampling_rate"] == FS and "sample_rate" not in field_old.attrs
    tiles_old, tiles_new = _record("sample_rate", tiles=True), _record(tiles=True)
    xr.testing.assert_identical(upscale.tile_coherence(tiles_old)["coherence"],
                                upscale.tile_coherence(tiles_new)["coherence"])
    assert spectra.spectrogram(old).attrs["sampling_rate"] == FS


def test_a_record_without_any_rate_names_the_new_attribute():
    ds = _record()
    del ds.attrs["sampling_rate"]
    with pytest.raises(ValueError, match=r"attrs\['sampling_rate'\] \(or the old attrs\['sample_rate'\]\)"):
        spectra.psd(ds)
    with pytest.raises(ValueError, match="sampling_rate: the run Dataset lacks"):
        upscale.field_force(ds, 0.0064)


def test_the_run_schema_requires_one_of_the_two_attributes():
    from test_schemas import _record as schema_record  # a record's metadata, as simulate writes it

    ds = schema_record()
    assert ds.attrs["sampling_rate"] == 1e5
    schemas.validate_dataset(ds)
    old = ds.copy()
    old.attrs["sample_rate"] = old.attrs.pop("sampling_rate")
    schemas.validate_dataset(old)
    del old.attrs["sample_rate"]
    with pytest.raises(ValueError, match=r"attrs: missing key 'sampling_rate' \(or 'sample_rate'\)"):
        schemas.validate_dataset(old)
    about = schemas.load("run_dataset")["properties"]["attrs"]["properties"]["sample_rate"]["description"]
    assert "old name of sampling_rate" in about


def test_a_store_of_an_earlier_release_opens_with_the_new_names(tmp_path):
    """A manifest entry and a record as the old code wrote them (the campaign's store)."""
    cell = _cell()
    rid = sweeps.run_id(cell, 0.002, FS, max_blocks=1)
    store = tmp_path / "store"
    store.mkdir()
    (_, entry), = sweeps._plan([cell], 0.002, FS, {"max_blocks": 1}).values()
    manifest = {"format": "basalseis sweep store", "version": 1, "runs": {rid: {**entry, "status": "finished"}}}
    (store / sweeps.MANIFEST).write_text(json.dumps(manifest))
    n = 8
    xr.Dataset({"force_x": ("time", np.full(n, 1.0)), "force_y": ("time", np.full(n, 4.0)),
                "wall_contacts": ("time", np.zeros(n))},
               attrs={"sample_rate": FS, "steady": 1}).to_netcdf(store / f"{rid}.nc")
    table = sweeps.index(store)
    assert float(table["sampling_rate"].sel(run=rid)) == FS and "sample_rate" not in table
    assert table["sampling_rate"].attrs["units"] == "Hz"
    run = sweeps.open_runs(store)[rid]
    assert run.attrs["sampling_rate"] == FS and "sample_rate" not in run.attrs


# --------------------------------------------------------------------------
# Scene and sweep files
# --------------------------------------------------------------------------
SCENE = 'kind = "shear_cell"\nsize = [8, 8]\nheight = 10\n'


def test_an_old_scene_file_loads_with_a_warning(tmp_path):
    path = tmp_path / "old.toml"
    path.write_text(SCENE + "[run]\nduration = 0.01\nsample_rate = 50e3\n")
    with pytest.warns(DeprecationWarning, match=r"old.toml \[run\]: 'sample_rate' is now called 'sampling_rate'"):
        scene, run = scenefile.read_run(path)
    assert run == {"duration": 0.01, "sampling_rate": 50e3}
    new = tmp_path / "new.toml"
    new.write_text(SCENE + "[run]\nduration = 0.01\nsampling_rate = 50e3\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecationWarning)
        assert scenefile.read_run(new) == (scene, run)
    both = tmp_path / "both.toml"
    both.write_text(SCENE + "[run]\nsampling_rate = 50e3\nsample_rate = 50e3\n")
    with pytest.raises(ValueError, match="give 'sampling_rate' only, not also its old name 'sample_rate'"):
        scenefile.read_run(both)
    with pytest.raises(ValueError, match="no sample at run.sample_rate"):
        scenefile.check_run({"duration": 1e-6, "sample_rate": 1e3})


def test_scene_files_are_written_with_the_new_key(tmp_path):
    path = scenefile.write_scene(_cell(), tmp_path / "cell.toml", run={"duration": 0.01, "sampling_rate": 5e4})
    text = path.read_text()
    assert "sampling_rate = 50000.0" in text and "sample_rate" not in text
    with pytest.warns(DeprecationWarning):
        document = scenefile.scene_to_dict(_cell(), run={"sample_rate": 5e4})
    assert document["run"] == {"sampling_rate": 5e4}


def test_an_old_sweep_file_reads_with_a_warning(tmp_path):
    (tmp_path / "c.toml").write_text(SCENE)
    path = tmp_path / "old.toml"
    path.write_text('store = "s"\nduration = 0.002\nsample_rate = 10e3\nscenes = ["c.toml"]\n')
    with pytest.warns(DeprecationWarning, match="old.toml: 'sample_rate' is now called 'sampling_rate'"):
        old = sweeps.read_sweep(path)
    assert old["sampling_rate"] == 10e3 and "sample_rate" not in old
    path.write_text('store = "s"\nduration = 0.002\nsampling_rate = 10e3\nscenes = ["c.toml"]\n')
    assert sweeps.read_sweep(path) == old
    path.write_text('store = "s"\nsampling_rate = 10e3\nsample_rate = 10e3\nscenes = ["c.toml"]\n')
    with pytest.raises(ValueError, match="not also its old name"):
        sweeps.read_sweep(path)


def test_the_shipped_files_use_the_new_key():
    """Every shipped scene and sweep file but the campaign's (issue #23: read by its pinned clone,
    whose engine knows only the old key): the cell-size study's two, the table rebuild's and the
    chute coherence's sweeps."""
    kept = {ROOT / "scenes/sweeps/cell_size.toml", ROOT / "scenes/cell_size_base.toml",
            ROOT / "scenes/sweeps/chute_coherence.toml",
            *(ROOT / "scenes/sweeps").glob("regime_table_16x20_*.toml")}
    for path in sorted((ROOT / "scenes").rglob("*.toml")):
        if path not in kept:
            assert "sample_rate" not in path.read_text(), path


# --------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------
def test_the_old_cli_flag_still_works_with_a_warning(capsys):
    parser = cli._parser()
    assert parser.parse_args(["run", "x.toml", "--sampling-rate", "5e4"]).sampling_rate == 5e4
    assert "DeprecationWarning" not in capsys.readouterr().err
    assert parser.parse_args(["run", "x.toml", "--sample-rate", "5e4"]).sampling_rate == 5e4
    err = capsys.readouterr().err
    assert "DeprecationWarning: --sample-rate is now called --sampling-rate" in err
    assert parser.parse_args(["run", "x.toml"]).sampling_rate is None
    with pytest.raises(SystemExit):
        parser.parse_args(["run", "--help"])
    shown = capsys.readouterr().out
    assert "--sampling-rate" in shown and "--sample-rate" not in shown


# --------------------------------------------------------------------------
# The regime table
# --------------------------------------------------------------------------
def _shipped():
    try:
        return regime_table.load_table()
    except FileNotFoundError:
        pytest.skip("no regime table ships with this installation")


def test_a_table_with_the_old_variable_loads(tmp_path):
    table = _shipped()
    assert "sampling_rate" in table and "sample_rate" not in table
    old = table.rename({"sampling_rate": "sample_rate"})
    with pytest.raises(ValueError, match="missing key 'sampling_rate'"):
        regime_table.validate_table(old)
    path = tmp_path / "old_table.nc"
    old.to_netcdf(path)
    for loaded in (regime_table.load_table(path), regime_table.load_table(old)):
        assert "sample_rate" not in loaded
        np.testing.assert_array_equal(loaded["sampling_rate"].values, table["sampling_rate"].values)
    assert regime_table.current_names(table) is table
    rows = regime_table.current_names(xr.load_dataset(ROOT / "docs/validation/data/cell_size.nc"))
    assert "sampling_rate" in rows and "sample_rate" not in rows
    assert set(regime_table.VARIABLES) - set(rows.data_vars) == set()
