"""JSON Schemas in data_schemas/ and basalseis.schemas.validate_dataset.

The datasets are built by hand with the variables and attributes of a
simulate() record; no simulation runs.
"""
import json

import numpy as np
import pytest
import xarray as xr
from jsonschema import Draft202012Validator

from basalseis import schemas
from basalseis.scenes.simulation import _VARIABLES

N, TILES = 5, (2, 3)


def _record(n=N, tiles=TILES):
    """A dataset shaped like a simulate() record (zeros)."""
    shapes = {"time": n, "component": 3, "tile_x": tiles[0], "tile_z": tiles[1]}
    variables = {}
    for name, (dims, units, long_name) in _VARIABLES.items():
        shape = tuple(shapes[d] for d in dims)
        variables[name] = (dims, np.zeros(shape), {"units": units, "long_name": long_name})
    coords = {"time": ("time", (1 + np.arange(n)) / 1e5,
                       {"units": "s", "long_name": "time since the start of the recording"}),
              "component": ("component", np.array(["x", "y", "z"])),
              "tile_x": ("tile_x", np.arange(tiles[0])),
              "tile_z": ("tile_z", np.arange(tiles[1]))}
    attrs = {"sampling_rate": 1e5, "plate_area": 0.0016, "diameter": 0.005, "kn": 1e6,
             "density": 1050.0, "scene": "shear_cell", "sampling": "instantaneous",
             "steps_per_sample": np.int64(3), "dt": 1.0 / 3e5, "size": np.array([8, 8]),
             "mu_w": 0.4}
    return xr.Dataset(variables, coords=coords, attrs=attrs)


@pytest.mark.parametrize("name", ["scene", "run_dataset"])
def test_schema_files_are_valid_2020_12(name):
    schema = schemas.load(name)
    assert schema["$schema"] == "https://json-schema.org/draft/2020-12/schema"
    Draft202012Validator.check_schema(schema)
    with open(schemas.SCHEMA_DIR / f"{name}.schema.json") as f:
        assert json.load(f) == schema


def test_scene_schema_closed_at_every_level():
    schema = schemas.load("scene")
    assert schema["additionalProperties"] is False
    for table in ("material", "run"):
        assert schema["properties"][table]["additionalProperties"] is False


def test_dataset_schema_units_match_the_registry():
    # the schema and simulate's variable table must not drift apart
    props = schemas.load("run_dataset")["properties"]["data_vars"]
    assert set(props["required"]) == set(_VARIABLES)
    for name, (dims, units, _) in _VARIABLES.items():
        spec = props["properties"][name]["properties"]
        assert spec["dims"]["const"] == list(dims)
        assert spec["attrs"]["properties"]["units"]["const"] == units


def test_accepts_a_record():
    ds = _record()
    assert schemas.validate_dataset(ds) is ds
    schemas.validate_dataset(_record(n=0))  # an empty record is still well formed


def test_accepts_a_record_read_back_from_netcdf(tmp_path):
    path = tmp_path / "rec.nc"
    _record().to_netcdf(path)
    with xr.open_dataset(path) as ds:
        schemas.validate_dataset(ds.load())


def test_rejects_missing_variable():
    with pytest.raises(ValueError, match="data_vars: missing key 'force_y'"):
        schemas.validate_dataset(_record().drop_vars("force_y"))


def test_rejects_missing_units():
    ds = _record()
    del ds["force_x"].attrs["units"]
    with pytest.raises(ValueError, match=r"data_vars\.force_x\.attrs: missing key 'units'"):
        schemas.validate_dataset(ds)


def test_rejects_wrong_units_dims_and_attrs():
    ds = _record()
    ds["force_z"].attrs["units"] = "kN"
    with pytest.raises(ValueError, match=r"data_vars\.force_z\.attrs\.units must be 'N'"):
        schemas.validate_dataset(ds)
    ds = _record()
    ds["extra"] = ("time", np.zeros(N), {"units": "1"})  # further variables need long_name
    with pytest.raises(ValueError, match=r"data_vars\.extra\.attrs: missing key 'long_name'"):
        schemas.validate_dataset(ds)
    ds = _record()
    ds["force_x"] = ("component", np.zeros(3), ds["force_x"].attrs)
    with pytest.raises(ValueError, match=r"data_vars\.force_x\.dims must be \['time'\]"):
        schemas.validate_dataset(ds)
    ds = _record()
    del ds.attrs["plate_area"]
    with pytest.raises(ValueError, match="attrs: missing key 'plate_area'"):
        schemas.validate_dataset(ds)
    ds = _record()
    ds.attrs["sampling"] = "median"
    with pytest.raises(ValueError, match="attrs.sampling = 'median' must be one of"):
        schemas.validate_dataset(ds)


def test_first_problem_comes_first():
    ds = _record().drop_vars(["force_y", "force_z"])
    with pytest.raises(ValueError, match="^dataset: data_vars: missing keys 'force_y', 'force_z'"):
        schemas.validate_dataset(ds)


def test_jsonable():
    out = schemas.jsonable({"a": (np.int64(1), np.float32(0.5)), "b": np.arange(2),
                            "c": np.dtype("f8")})
    assert out == {"a": [1, 0.5], "b": [0, 1], "c": "float64"}
    assert type(out["a"][0]) is int
