"""Scenes as files: a scene and its run options in a small TOML file.

The format (checked against ``data_schemas/scene.schema.json``)::

    kind = "shear_cell"        # or "inclined_chute"
    diameter = 0.005           # grain diameter d [m]
    size = [40, 40]            # domain size along x and z [diameters]
    height = 20                # bed height [diameters]
    pressure = 2000.0          # confining pressure on the top plate [Pa]
    wall_velocity = 1.0        # top-plate velocity along x [m s-1]

    [material]                 # optional: any basalseis.Material field
    density = 1050.0           # [kg m-3]; diameter defaults to the scene's

    [fluid]                    # optional, shear cells only: any basalseis.Fluid field
    density = 1000.0           # [kg m-3]
    viscosity = 8.9e-4         # [Pa s]

    [run]                      # optional: defaults for basalseis.simulate
    duration = 0.01            # length of the record [s]
    sampling_rate = 100e3      # [Hz] (sample_rate, the old name, still works, with a warning)
    out = "cell.nc"            # relative to this file's folder
    sampling = "instantaneous" # or "mean"

Scene parameters sit at the top level, under the names of
:func:`basalseis.scenes.shear_cell` and :func:`~basalseis.scenes.inclined_chute`
(sizes in particle diameters, everything else in SI units); a parameter left
out takes that function's default.  Unknown keys, keys of the other kind
(``angle`` in a shear cell) and values out of the schema's ranges are a
``ValueError`` naming the file and the key.  The scene is then built by the
function of its kind, whose own checks apply as well.

:func:`write_scene` writes every parameter, the material's included (with
``kn`` resolved), so a file read back gives a scene equal to the one written
and does not change meaning when a library default changes.
"""
import inspect
import json
import math
import os
from pathlib import Path

import numpy as np

from .. import schemas
from .._deprecation import OLD_SAMPLING_RATE, rename_key
from ..dem.material import Material
from .geometry import InclinedChute, ShearCell, inclined_chute, shear_cell

__all__ = ["FACTORIES", "DEFAULT_DENSITY", "RUN_KEYS", "load_document", "scene_from_dict",
           "read_run", "read_scene", "check_run", "scene_to_dict", "write_scene", "dumps"]

#: Scene constructors by ``kind``.
FACTORIES = {"shear_cell": shear_cell, "inclined_chute": inclined_chute}
#: Density of the default material (the seed's, Table 1) [kg m^-3].
DEFAULT_DENSITY = 1050.0
#: Keys of the ``[run]`` table, as keyword arguments of :func:`basalseis.simulate`.
RUN_KEYS = ("duration", "sampling_rate", "out", "sampling")


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------
def load_document(path):
    """The TOML content of a scene file, validated against the scene schema.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If it is not TOML or breaks the schema; the message starts with the
        file name and names the key.
    """
    path = os.fspath(path)
    document = schemas.read_toml(path, "scene")
    return document


def scene_from_dict(document, source=None):
    """Build a scene from the (validated) content of a scene file.

    Parameters
    ----------
    document : dict
        As from :func:`load_document`; the ``run`` table, if any, is ignored.
    source : str, optional
        File name put in front of error messages.

    Returns
    -------
    ShearCell or InclinedChute
    """
    params = {k: v for k, v in document.items() if k not in ("kind", "run")}
    factory = FACTORIES[document["kind"]]
    head = f"{source}: " if source else ""
    try:
        if "material" in params:
            fields = dict(params["material"])
            default_d = inspect.signature(factory).parameters["diameter"].default
            fields.setdefault("diameter", params.get("diameter", default_d))
            fields.setdefault("density", DEFAULT_DENSITY)
            params["material"] = Material(**fields)
        if "fluid" in params:
            from ..dem.fluid import Fluid

            params["fluid"] = Fluid(**params["fluid"])
        return factory(**params)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{head}{exc}") from exc


def read_run(path):
    """Read a scene file and its ``[run]`` table.

    Parameters
    ----------
    path : str or path
        A scene TOML file.

    Returns
    -------
    scene : ShearCell or InclinedChute
    run : dict
        The ``[run]`` table (empty without one): ``duration`` [s],
        ``sampling_rate`` [Hz] (a file's ``sample_rate``, the old name, is
        renamed, with a ``DeprecationWarning``), ``out`` (resolved against the
        file's folder), ``sampling``; keyword arguments of :func:`basalseis.simulate`.

    Raises
    ------
    ValueError
        Naming the file and the offending key.
    """
    path = os.fspath(path)
    document = load_document(path)
    scene = scene_from_dict(document, source=path)
    run = _current_keys(dict(document.get("run", {})), f"{path} [run]")
    check_run(run, source=path)
    if "out" in run:
        run["out"] = os.fspath(Path(path).parent / run["out"])
    return scene, run


def read_scene(path):
    """Read a scene from a TOML file (see the module doc for the format).

    Returns
    -------
    ShearCell or InclinedChute
    """
    return read_run(path)[0]


def _current_keys(run, where):
    """Run options with the old ``sample_rate`` spelled ``sampling_rate`` (one DeprecationWarning)."""
    return rename_key(run, OLD_SAMPLING_RATE, "sampling_rate", where, stacklevel=3)


def check_run(run, source=None):
    """Check run options (the ``[run]`` table, maybe with overrides).

    Raises
    ------
    ValueError
        Naming the option: unknown key, wrong type or range, a non-finite
        ``duration`` or ``sampling_rate``, a record holding no sample, or both
        ``sampling_rate`` and its old name ``sample_rate``.
    """
    schemas.check({"kind": "shear_cell", "run": run}, "scene", source=source)
    head = f"{source}: " if source else ""
    if OLD_SAMPLING_RATE in run and "sampling_rate" in run:
        raise ValueError(f"{head}run: give 'sampling_rate' only, not also its old name 'sample_rate'")
    rate = "sampling_rate" if "sampling_rate" in run else OLD_SAMPLING_RATE
    for key in ("duration", rate):
        if key in run and not math.isfinite(run[key]):
            raise ValueError(f"{head}run.{key} = {run[key]!r} must be finite")
    if "duration" in run and rate in run \
            and round(run["duration"] * run[rate]) < 1:
        raise ValueError(f"{head}run.duration = {run['duration']!r} s holds no sample at "
                         f"run.{rate} = {run[rate]!r} Hz")


# --------------------------------------------------------------------------
# Writing
# --------------------------------------------------------------------------
def scene_to_dict(scene, run=None):
    """The content of a scene file for ``scene`` (every parameter) and ``run``.

    Parameters
    ----------
    scene : ShearCell or InclinedChute
    run : dict, optional
        Run options (keys :data:`RUN_KEYS`; ``sample_rate``, the old name of
        ``sampling_rate``, is written as ``sampling_rate``, with a
        ``DeprecationWarning``); ``None`` values are left out.
    """
    if not isinstance(scene, (ShearCell, InclinedChute)):
        raise TypeError(f"scene must be a ShearCell or InclinedChute, got "
                        f"{type(scene).__name__}")
    params = scene.to_dict()
    document = {"kind": params.pop("kind")}
    material = params.pop("material")
    fluid = params.pop("fluid", None)
    document.update({k: v for k, v in params.items() if v is not None})
    document["material"] = {k: v for k, v in material.items() if v is not None}
    if fluid is not None:
        document["fluid"] = {k: v for k, v in fluid.items() if v is not None}
    if run:
        run = _current_keys(dict(run), "run")
        unknown = sorted(set(run) - set(RUN_KEYS))
        if unknown:
            raise ValueError(f"run: unknown option {unknown[0]!r} (allowed: "
                             f"{', '.join(RUN_KEYS)})")
        document["run"] = {k: os.fspath(v) if k == "out" else v
                           for k, v in run.items() if v is not None}
    return document


def write_scene(scene, path, run=None):
    """Write a scene (and optionally run options) to a TOML file.

    Every parameter is written, with its unit in a comment; reading the file
    back with :func:`read_scene` gives a scene equal to ``scene``.

    Parameters
    ----------
    scene : ShearCell or InclinedChute
    path : str or path
        The file to write (overwritten).
    run : dict, optional
        ``duration`` [s], ``sampling_rate`` [Hz], ``out`` (relative to the
        file's folder when read back), ``sampling``.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    document = scene_to_dict(scene, run)
    schemas.check(schemas.jsonable(document), "scene", source="write_scene")
    text = dumps(document, schemas.load("scene"),
                 header="basalseis scene file: sizes in particle diameters, everything else "
                        "in SI units\n(read with basalseis.scenes.scenefile.read_scene or `basalseis "
                        "run FILE`)")
    path = Path(path)
    path.write_text(text, encoding="utf-8")
    return path


def _value(value):
    """One TOML value: bool, int, float, string or a flat array of these."""
    if isinstance(value, (np.generic, np.ndarray)):
        value = value.tolist()
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        return repr(value)  # shortest text that reads back to the same float
    if isinstance(value, str):
        return json.dumps(value, ensure_ascii=False)  # JSON escapes are valid TOML
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    raise TypeError(f"cannot write {type(value).__name__} {value!r} to a scene file")


def _comment(schema, table, key):
    props = schema.get("properties", {})
    if table is not None:
        props = props.get(table, {}).get("properties", {})
    about = props.get(key, {}).get("description", "")
    return f"  # {about}" if about else ""


def dumps(document, schema=None, header=None):
    """TOML text of a flat document with scalar/array values and one level of tables.

    Parameters
    ----------
    document : dict
        Keys are bare TOML keys; values are scalars, flat arrays or (one
        level of) dicts of these, written as ``[table]`` sections after the
        top-level keys.
    schema : dict, optional
        A JSON Schema whose ``description`` of each key is written as a
        trailing comment.
    header : str, optional
        Comment lines written first.
    """
    schema = schema or {}
    lines = [f"# {line}" if line else "#" for line in (header or "").splitlines()]
    if lines:
        lines.append("")
    tables = {k: v for k, v in document.items() if isinstance(v, dict)}
    for key, value in document.items():
        if key not in tables:
            lines.append(f"{key} = {_value(value)}{_comment(schema, None, key)}")
    for name, table in tables.items():
        about = schema.get("properties", {}).get(name, {}).get("description", "")
        lines += ["", f"[{name}]" + (f"  # {about}" if about else "")]
        for key, value in table.items():
            if isinstance(value, dict):
                raise TypeError(f"nested table {name}.{key} is not supported")
            lines.append(f"{key} = {_value(value)}{_comment(schema, name, key)}")
    return "\n".join(lines) + "\n"
