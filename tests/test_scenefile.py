"""Scenes as files (basalseis.scenes.scenefile) and the ``basalseis run`` command line.

No DEM simulation runs here: the command line is only driven to its error
exits, which happen before anything is built.
"""
import re
import subprocess
import sys
import tomllib
import warnings
from pathlib import Path

import pytest

from basalseis import Material, scenes
from basalseis.scenes import scenefile
from basalseis.cli import main
from basalseis.scenes import SmallDomainWarning

SCENES = Path(__file__).resolve().parent.parent / "scenes"
EXAMPLES = sorted(SCENES.glob("*.toml"))

pytestmark = pytest.mark.filterwarnings("ignore::basalseis.scenes.SmallDomainWarning")


def _write(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(text)
    return path


def _cell(**extra):
    lines = ['kind = "shear_cell"', "size = [8, 8]", "height = 10"]
    lines += [f"{k} = {v}" for k, v in extra.items()]
    return "\n".join(lines) + "\n"


def _chute(**extra):
    lines = ['kind = "inclined_chute"', "size = [8, 8]", "height = 20"]
    lines += [f"{k} = {v}" for k, v in extra.items()]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------
# Round trip
# --------------------------------------------------------------------------
def test_round_trip_shear_cell(tmp_path):
    mat = Material(0.0005, 2500.0, kn=3.3e4, restitution=0.85, friction=0.3,
                   kt_ratio=2 / 7, etat_ratio=0.5)
    cell = scenes.shear_cell(diameter=0.0005, wall_velocity=0.37, pressure=1234.5,
                             size=(12, 9), height=11.5, material=mat, seed=42,
                             plate_relief=0.3, tiles=(3, 2), dt_factor=60.0,
                             detached_fraction=0.25, plate_damping=0.7,
                             plate_absorber=0.15)
    path = scenefile.write_scene(cell, tmp_path / "cell.toml")
    back = scenefile.read_scene(path)
    assert back == cell  # dataclass equality, material included
    assert back.material.kn == mat.kn and back.material.etat_ratio == 0.5


def test_round_trip_chute_with_run(tmp_path):
    chute = scenes.inclined_chute(diameter=0.005, angle=22.25, size=(8, 10), height=21,
                                  seed=7, destabilise_angle=33.0)
    run = {"duration": 0.25, "sampling_rate": 50e3, "out": "chute.nc", "sampling": "mean"}
    path = scenefile.write_scene(chute, tmp_path / "chute.toml", run=run)
    back, options = scenefile.read_run(path)
    assert back == chute
    assert options == {**run, "out": str(tmp_path / "chute.nc")}  # out: beside the file


def test_written_file_is_commented_toml(tmp_path):
    path = scenefile.write_scene(scenes.shear_cell(size=(8, 8), height=10), tmp_path / "c.toml")
    text = path.read_text()
    assert "pressure = 2000.0  # confining pressure on the top plate [Pa]" in text
    assert tomllib.loads(text)["material"]["kn"] == 1e6


def test_dumps_values():
    text = scenefile.dumps({"a": 1, "b": 2.5e-7, "c": "x\"y", "d": [1, 2], "e": True,
                            "t": {"f": 3.0}})
    assert tomllib.loads(text) == {"a": 1, "b": 2.5e-7, "c": "x\"y", "d": [1, 2], "e": True,
                                   "t": {"f": 3.0}}


# --------------------------------------------------------------------------
# Example files
# --------------------------------------------------------------------------
def test_examples_exist():
    names = {p.name for p in EXAMPLES}
    assert {"seed_shear_cell_5mm.toml", "seed_shear_cell_0.5mm.toml", "seed_chute_5mm.toml",
            "small_shear_cell.toml", "small_chute.toml"} <= names


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.name)
def test_example_validates_and_loads(path):
    document = scenefile.load_document(path)  # schema check
    scene, run = scenefile.read_run(path)
    assert scene.kind == document["kind"]
    assert set(run) <= set(scenefile.RUN_KEYS)


def test_seed_examples_match_the_seed():
    cell = scenefile.read_scene(SCENES / "seed_shear_cell_5mm.toml")
    assert cell == scenes.shear_cell(diameter=0.005, wall_velocity=1.0, pressure=2000.0,
                                     size=(40, 40), height=20)
    fine = scenefile.read_scene(SCENES / "seed_shear_cell_0.5mm.toml")
    assert fine.diameter == 0.0005 and fine.material.kn == pytest.approx(1e5)
    chute = scenefile.read_scene(SCENES / "seed_chute_5mm.toml")
    assert chute == scenes.inclined_chute(diameter=0.005, angle=25.0, size=(40, 40), height=20)
    small, run = scenefile.read_run(SCENES / "small_shear_cell.toml")
    assert (small.size, small.height, small.wall_velocity) == ((8, 8), 10.0, 2.0)
    assert run["duration"] == 0.01 and run["sampling_rate"] == 100e3
    small_chute = scenefile.read_scene(SCENES / "small_chute.toml")
    assert (small_chute.size, small_chute.height, small_chute.angle) == ((8, 8), 20.0, 25.0)


def test_small_scene_warns(tmp_path):
    with pytest.warns(SmallDomainWarning):
        warnings.simplefilter("always")
        scenefile.read_scene(_write(tmp_path, _cell()))


# --------------------------------------------------------------------------
# Errors name the file and the key
# --------------------------------------------------------------------------
def test_unknown_top_level_key(tmp_path):
    path = _write(tmp_path, _cell(presure=2000.0))
    with pytest.raises(ValueError, match="unknown key 'presure'") as info:
        scenefile.read_scene(path)
    assert str(path) in str(info.value)


def test_unknown_material_key(tmp_path):
    path = _write(tmp_path, _cell() + "[material]\ndensity = 2500.0\nyoung = 1e9\n")
    with pytest.raises(ValueError, match=r"unknown key 'young' in \[material\]") as info:
        scenefile.read_scene(path)
    assert str(path) in str(info.value)


def test_unknown_run_key_and_table(tmp_path):
    with pytest.raises(ValueError, match=r"unknown key 'steps' in \[run\]"):
        scenefile.read_run(_write(tmp_path, _cell() + "[run]\nsteps = 10\n"))
    with pytest.raises(ValueError, match="unknown key 'output'"):
        scenefile.read_run(_write(tmp_path, _cell() + "[output]\nfile = 'x.nc'\n"))


def test_key_of_the_other_kind(tmp_path):
    with pytest.raises(ValueError, match="'angle' does not apply to kind = 'shear_cell'"):
        scenefile.read_scene(_write(tmp_path, _cell(angle=25.0)))
    with pytest.raises(ValueError, match="'pressure' does not apply to kind = 'inclined_chute'"):
        scenefile.read_scene(_write(tmp_path, _chute(pressure=2000.0)))


@pytest.mark.parametrize("text, key", [
    (_cell(pressure=-5.0), "pressure"),
    (_chute(angle=95.0), "angle"),
    (_chute().replace("height = 20", "height = 10"), "height"),
    (_cell().replace("height = 10", "height = 9"), "height"),
    (_cell().replace("[8, 8]", "[8, 4]"), r"size\[1\]"),
    (_cell(wall_velocity='"fast"'), "wall_velocity"),
    (_cell() + "[material]\nrestitution = 1.5\n", r"material\.restitution"),
    (_cell() + "[run]\nsampling_rate = 0.0\n", r"run\.sampling_rate"),
    (_cell() + "[run]\nsampling = 'median'\n", r"run\.sampling"),
])
def test_out_of_range_names_the_parameter(tmp_path, text, key):
    path = _write(tmp_path, text)
    with pytest.raises(ValueError, match=rf"^{re.escape(str(path))}: {key} ="):
        scenefile.read_run(path)


def test_constructor_checks_still_apply(tmp_path):
    # the schema cannot see these; basalseis.scenes does, and names the parameter
    path = _write(tmp_path, _chute(angle=35.0, destabilise_angle=30.0))
    with pytest.raises(ValueError, match="destabilise_angle") as info:
        scenefile.read_scene(path)
    assert str(path) in str(info.value)
    with pytest.raises(ValueError, match="dt_factor"):
        scenefile.read_scene(_write(tmp_path, _cell(dt_factor=1.0)))
    with pytest.raises(ValueError, match="material.diameter"):
        scenefile.read_scene(_write(tmp_path, _cell() + "[material]\ndiameter = 0.001\n"))


def test_missing_kind_and_bad_toml(tmp_path):
    with pytest.raises(ValueError, match="missing key 'kind'"):
        scenefile.read_scene(_write(tmp_path, "size = [8, 8]\n"))
    with pytest.raises(ValueError, match="kind = 'box' must be one of"):
        scenefile.read_scene(_write(tmp_path, 'kind = "box"\n'))
    path = _write(tmp_path, "kind = shear_cell\n")
    with pytest.raises(ValueError, match="not a valid TOML file") as info:
        scenefile.read_scene(path)
    assert str(path) in str(info.value)


def test_material_defaults_to_scene_diameter(tmp_path):
    scene = scenefile.read_scene(_write(tmp_path, _cell(diameter=0.001)
                                        + "[material]\nfriction = 0.2\n"))
    assert scene.material == Material(0.001, scenefile.DEFAULT_DENSITY, friction=0.2)


# --------------------------------------------------------------------------
# Command line
# --------------------------------------------------------------------------
def test_cli_bad_file_exits_2(tmp_path, capsys):
    path = _write(tmp_path, _cell(pressure=-5.0))
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "--no-progress"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "basalseis run: error:" in err and str(path) in err and "pressure = -5.0" in err
    assert "Traceback" not in err


def test_cli_bad_flag_and_missing_file_exit_2(tmp_path, capsys):
    path = _write(tmp_path, _cell())
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "--duration", "-1"])
    assert info.value.code == 2
    assert "run.duration = -1.0 must be > 0" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["run", str(path), "--duration", "1e-9"])
    assert info.value.code == 2
    assert "holds no sample" in capsys.readouterr().err
    with pytest.raises(SystemExit) as info:
        main(["run", str(tmp_path / "nope.toml")])
    assert info.value.code == 2
    assert "nope.toml" in capsys.readouterr().err


def test_console_script_bad_file(tmp_path):
    path = _write(tmp_path, _cell() + "[material]\nyoung = 1e9\n")
    done = subprocess.run([sys.executable, "-m", "basalseis.cli", "run", str(path)],
                          capture_output=True, text=True, timeout=60)
    assert done.returncode == 2
    assert "unknown key 'young' in [material]" in done.stderr
    assert "Traceback" not in done.stderr


# --------------------------------------------------------------------------
# Submerged scenes
# --------------------------------------------------------------------------
def test_round_trip_submerged_cell(tmp_path):
    from basalseis.dem.fluid import Fluid

    fluid = Fluid(density=998.0, viscosity=1.3e-3, cell_size=3.0, time_step=5e-5)
    cell = scenes.shear_cell(size=(8, 8), height=10, fluid=fluid)
    back = scenefile.read_scene(scenefile.write_scene(cell, tmp_path / "wet.toml"))
    assert back == cell and back.fluid == fluid


def test_fluid_table_is_checked(tmp_path):
    path = _write(tmp_path, _cell() + "[fluid]\ndensity = 1000.0\nviscosity = 1e-3\ncolour = 1\n")
    with pytest.raises(ValueError, match="colour"):
        scenefile.read_scene(path)
    path = _write(tmp_path, _cell() + "[fluid]\ndensity = 1000.0\nviscosity = -1.0\n")
    with pytest.raises(ValueError, match="viscosity"):
        scenefile.read_scene(path)
    path = _write(tmp_path, _chute() + "[fluid]\ndensity = 1000.0\nviscosity = 1e-3\n")
    with pytest.raises(ValueError, match="chute"):
        scenefile.read_scene(path)
