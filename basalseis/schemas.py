"""JSON Schemas of the files basalseis reads and writes (``data_schemas/``).

``data_schemas/scene.schema.json`` describes a scene file (see
:mod:`basalseis.scenes.scenefile`); ``data_schemas/run_dataset.schema.json`` the
metadata of a :func:`basalseis.simulate` record, ``ds.to_dict(data=False)``.
:func:`check` validates a plain-data document against one of them and turns
the schema violations into one ``ValueError`` whose lines name the offending
key, its value and the allowed range (with the unit from the schema's
``description``).  :func:`validate_dataset` does this for an
``xarray.Dataset``.
"""
import json
import os
import tomllib
from functools import lru_cache
from pathlib import Path

import numpy as np

__all__ = ["SCHEMA_DIR", "load", "jsonable", "errors", "check", "validate_dataset", "read_toml"]

def _schema_dir():
    """The repository's ``data_schemas/`` (source tree, editable install), or
    the copy a wheel installs as ``basalseis/data_schemas/`` (pyproject's
    package-dir mapping)."""
    here = Path(__file__).resolve().parent
    repo = here.parent / "data_schemas"
    return repo if repo.is_dir() else here / "data_schemas"


#: Folder of the schema files.
SCHEMA_DIR = _schema_dir()


@lru_cache(maxsize=None)
def load(name):
    """The schema ``data_schemas/<name>.schema.json`` as a dict (cached).

    Parameters
    ----------
    name : {"scene", "run_dataset", "sweep", ...}
        A file stem in ``data_schemas/``.
    """
    path = SCHEMA_DIR / f"{name}.schema.json"
    with open(path, encoding="utf-8") as f:
        return json.load(f)


@lru_cache(maxsize=None)
def _validator(name):
    from jsonschema import Draft202012Validator

    schema = load(name)
    Draft202012Validator.check_schema(schema)
    return Draft202012Validator(schema)


def jsonable(value):
    """Plain JSON data from numpy scalars and arrays, tuples and dtypes (recursively)."""
    if isinstance(value, dict):
        return {str(k): jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return jsonable(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, np.dtype):
        return str(value)
    return value


def _location(path):
    out = ""
    for part in path:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _description(schema, path):
    """The ``description`` of the property at ``path`` in the root schema, or ''."""
    node = schema
    for part in path:
        if not isinstance(node, dict):
            return ""
        if isinstance(part, int):
            node = node.get("items", {})
        else:
            node = node.get("properties", {}).get(part, {})
    return node.get("description", "") if isinstance(node, dict) else ""


_BOUNDS = {"minimum": ">=", "exclusiveMinimum": ">", "maximum": "<=", "exclusiveMaximum": "<"}


def _message(error, root_schema, root):
    """One line for one jsonschema error, naming the key."""
    path = list(error.absolute_path)
    loc = _location(path)
    where = f" in [{loc}]" if loc else ""
    kind = error.validator
    if kind == "not" and error.validator_value == {}:
        # ``{"not": {}}`` marks a key of the other kind (a False schema would lose the path)
        parent = root
        for part in path[:-1]:
            parent = parent[part]
        context = f" = {parent['kind']!r}" if isinstance(parent, dict) and "kind" in parent else ""
        return f"key {loc!r} does not apply to kind{context}"
    if kind == "additionalProperties":
        allowed = error.schema.get("properties", {})
        extra = [k for k in error.instance if k not in allowed]
        keys = ", ".join(repr(k) for k in extra)
        return (f"unknown key{'s' if len(extra) > 1 else ''} {keys}{where} "
                f"(allowed: {', '.join(allowed)})")
    if kind == "anyOf" and all(set(b) == {"required"} for b in error.validator_value):
        # one of several keys, e.g. a name and its old spelling: name the first, then the others
        keys = [", ".join(repr(k) for k in b["required"]) for b in error.validator_value]
        return f"{loc + ': ' if loc else ''}missing key {keys[0]} (or {' or '.join(keys[1:])})"
    if kind == "required":
        missing = [k for k in error.validator_value if k not in error.instance]
        keys = ", ".join(repr(k) for k in missing)
        return f"{loc + ': ' if loc else ''}missing key{'s' if len(missing) > 1 else ''} {keys}"
    about = _description(root_schema, path)
    about = f"; {loc} is the {about}" if about else ""
    if kind in _BOUNDS:
        return f"{loc} = {error.instance!r} must be {_BOUNDS[kind]} {error.validator_value:g}" \
               f"{about}"
    if kind == "type":
        return f"{loc} = {error.instance!r} must be of type {error.validator_value}{about}"
    if kind == "enum":
        choices = ", ".join(repr(v) for v in error.validator_value)
        return f"{loc} = {error.instance!r} must be one of {choices}{about}"
    if kind == "const":
        return f"{loc} must be {error.validator_value!r}, got {error.instance!r}{about}"
    if kind in ("minItems", "maxItems"):
        return f"{loc} = {error.instance!r} must have {error.validator_value} items" \
               f"{' or more' if kind == 'minItems' else ' or fewer'}{about}"
    return f"{loc or '(document)'}: {error.message}"


def _order(error):
    return [str(p) for p in error.absolute_path]


def errors(document, name):
    """All problems of ``document`` against schema ``name``, one line each, in key order.

    Parameters
    ----------
    document : dict
        Plain data (see :func:`jsonable`).
    name : {"scene", "run_dataset", "sweep", ...}
        A file stem in ``data_schemas/``.

    Returns
    -------
    list of str
        Empty when the document is valid.
    """
    validator = _validator(name)
    found = sorted(validator.iter_errors(document), key=_order)
    # dict.fromkeys: one line per problem ("required" reports each missing key alike)
    return list(dict.fromkeys(_message(e, validator.schema, document) for e in found))


def check(document, name, source=None):
    """Validate ``document`` against schema ``name``.

    Parameters
    ----------
    document : dict
        Plain data.
    name : {"scene", "run_dataset", "sweep", ...}
        A file stem in ``data_schemas/``.
    source : str, optional
        What the document came from (a file name), put in front of the message.

    Raises
    ------
    ValueError
        Naming the first problem (and listing any further ones on the
        following lines).
    """
    problems = errors(document, name)
    if not problems:
        return
    head = f"{source}: " if source else ""
    if len(problems) == 1:
        raise ValueError(head + problems[0])
    raise ValueError(head + problems[0] + "\n" + "\n".join(f"  also: {p}" for p in problems[1:]))


def validate_dataset(ds):
    """Check a force-plate record against ``data_schemas/run_dataset.schema.json``.

    Checks the variables, their dimensions, ``units`` and ``long_name``, and
    the global attributes a record must carry (``sampling_rate`` [Hz], or
    ``sample_rate``, its old name, in records of earlier releases,
    ``plate_area`` [m^2], ``diameter`` [m], ``kn`` [N m^-1], ``density``
    [kg m^-3], ``scene``, ``sampling``, ``steps_per_sample``, ``dt`` [s]).
    The data themselves are not read.

    Parameters
    ----------
    ds : xarray.Dataset
        As returned by :func:`basalseis.simulate` or read back from its netCDF file.

    Returns
    -------
    xarray.Dataset
        ``ds``, unchanged, so that the call chains.

    Raises
    ------
    ValueError
        Naming the first problem, e.g. ``data_vars: missing key 'force_y'`` or
        ``data_vars.force_x.attrs: missing key 'units'``.
    """
    check(jsonable(ds.to_dict(data=False)), "run_dataset", source="dataset")
    return ds



def read_toml(path, name):
    """Read a TOML file and check it against the schema ``name`` (``"scene"``, ``"sweep"``).

    Returns
    -------
    dict
        The document.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If it is not TOML or breaks the schema; the message starts with the
        file name and names the key.
    """
    path = os.fspath(path)
    with open(path, "rb") as f:
        try:
            document = tomllib.load(f)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"{path}: not a valid TOML file: {exc}") from None
        except UnicodeDecodeError as exc:
            raise ValueError(f"{path}: not a TOML file (a binary file? byte {exc.start} is not UTF-8 text)") \
                from None
    check(document, name, source=path)
    return document
