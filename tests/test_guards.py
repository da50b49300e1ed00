"""Nothing lost, nothing silently wrong (issue #27): one test per case of its table.

A tiny cheap cell (8 d x 8 d x 10 d, dt = t_col / 10, one stationarity block, 2 ms
of record in two chunks) is run once per module; every resume case works on copies
of its files, so most tests fail before any simulation starts.
"""
import os
import shutil
import signal
import subprocess
import sys
import textwrap
import threading
import time
import warnings

import numpy as np
import pytest

from basalseis import Material
from basalseis.analysis import spectra
from basalseis.dem.system import System
from basalseis.cli import main
from basalseis.errors import ResumeError
from basalseis.scenes.scenefile import write_scene
from basalseis.scenes import SmallDomainWarning, shear_cell
from basalseis.scenes.simulation import SteadyStateWarning, simulate

OPTIONS = dict(duration=0.002, sampling_rate=100e3, chunk_duration=0.001, max_blocks=1)


def _cell(**overrides):
    settings = dict(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
    settings.update(overrides)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SmallDomainWarning)
        return shear_cell(**settings)


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    """A finished run: its record and the record's checkpoint (simulate keeps it)."""
    folder = tmp_path_factory.mktemp("finished")
    out = folder / "run.nc"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        ds = simulate(_cell(), out=out, **OPTIONS)
    assert (folder / "run.nc.checkpoint.npz").exists()
    return out, ds


def _copy(finished, folder, record=True, checkpoint=True):
    out, _ = finished
    target = folder / "run.nc"
    if record:
        shutil.copy(out, target)
    if checkpoint:
        shutil.copy(str(out) + ".checkpoint.npz", str(target) + ".checkpoint.npz")
    return target


# --------------------------------------------------------------------------
# 1. No silent overwrite
# --------------------------------------------------------------------------
def test_a_new_run_refuses_an_existing_record(finished, tmp_path):
    out = _copy(finished, tmp_path)
    before = out.read_bytes()
    with pytest.raises(FileExistsError, match="resume=True.*overwrite=True"):
        simulate(_cell(), out=out, **OPTIONS)
    assert out.read_bytes() == before and os.path.exists(str(out) + ".checkpoint.npz")
    with pytest.raises(ValueError, match="not both"):
        simulate(_cell(), out=out, resume=True, overwrite=True, **OPTIONS)


def test_cli_run_refuses_an_existing_record_and_names_the_flags(finished, tmp_path, capsys):
    out = _copy(finished, tmp_path)
    scene = write_scene(_cell(), tmp_path / "cell.toml")
    before = out.read_bytes()
    with pytest.raises(SystemExit) as info:
        main(["run", str(scene), "-o", str(out), "--duration", "0.002", "--no-progress"])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert "--resume" in err and "--overwrite" in err and "Traceback" not in err
    assert out.read_bytes() == before
    with pytest.raises(SystemExit) as info:
        main(["run", str(scene), "-o", str(out), "--resume", "--overwrite"])
    assert info.value.code == 2  # argparse: the two are exclusive


def test_output_folder_checked_before_any_simulation(tmp_path):
    start = time.perf_counter()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        simulate(_cell(), out=tmp_path / "missing" / "run.nc", **OPTIONS)
    if os.path.isdir("/proc/self"):  # a folder nobody, root included, can create files in
        with pytest.raises(PermissionError, match="cannot write into the folder"):
            simulate(_cell(), out="/proc/self/run.nc", **OPTIONS)
    assert time.perf_counter() - start < 5  # no settling was run first


def test_synth_and_demo_refuse_existing_files(finished, tmp_path, capsys):
    out, _ = finished
    (tmp_path / "XX.BSL01.mseed").write_bytes(b"earlier")
    with pytest.raises(SystemExit) as info:
        main(["synth", str(out), "--distance", "100", "-o", str(tmp_path)])
    assert info.value.code == 2
    assert "--overwrite" in capsys.readouterr().err
    assert (tmp_path / "XX.BSL01.mseed").read_bytes() == b"earlier"
    with pytest.raises(SystemExit) as info:
        main(["demo", "--quick", "-o", str(tmp_path)])
    assert info.value.code == 2
    assert "--overwrite" in capsys.readouterr().err


# --------------------------------------------------------------------------
# 2. A resume is of the same run or it is refused
# --------------------------------------------------------------------------
@pytest.mark.parametrize("change, named", [
    (dict(pressure=3000.0), "pressure"),
    (dict(seed=2), "seed"),
    (dict(tiles=(2, 2)), "tiles"),
])
def test_resume_with_another_scene_is_refused(finished, tmp_path, change, named):
    out = _copy(finished, tmp_path)
    with pytest.raises(ValueError, match=f"another run .*{named}"):
        simulate(_cell(**change), out=out, resume=True, **OPTIONS)


def test_resume_with_another_sampling_rate_is_refused(finished, tmp_path):
    out = _copy(finished, tmp_path)
    with pytest.raises(ValueError, match="sampling_rate"):
        simulate(_cell(), out=out, resume=True, **{**OPTIONS, "sampling_rate": 50e3})
    with pytest.raises(ValueError, match="sampling"):
        simulate(_cell(), out=out, resume=True, sampling="mean", **OPTIONS)


def test_resume_without_record_or_checkpoint_says_what_to_delete(finished, tmp_path):
    only_checkpoint = _copy(finished, tmp_path, record=False)
    with pytest.raises(ResumeError, match="has no record"):
        simulate(_cell(), out=only_checkpoint, resume=True, **OPTIONS)
    (tmp_path / "b").mkdir()
    only_record = _copy(finished, tmp_path / "b", checkpoint=False)
    with pytest.raises(ResumeError, match="no checkpoint"):
        simulate(_cell(), out=only_record, resume=True, **OPTIONS)


def test_resume_of_truncated_files_is_a_clear_error(finished, tmp_path):
    out = _copy(finished, tmp_path)
    data = out.read_bytes()
    out.write_bytes(data[: len(data) // 3])
    with pytest.raises(ResumeError, match="record .* truncated or unreadable.*delete it"):
        simulate(_cell(), out=out, resume=True, **OPTIONS)
    (tmp_path / "b").mkdir()
    out = _copy(finished, tmp_path / "b")
    checkpoint = str(out) + ".checkpoint.npz"
    with open(checkpoint, "r+b") as f:
        f.truncate(os.path.getsize(checkpoint) // 2)
    with pytest.raises(ResumeError, match="checkpoint .* truncated or unreadable"):
        simulate(_cell(), out=out, resume=True, **OPTIONS)


def test_resume_of_the_same_run_continues_it(finished, tmp_path):
    """The finished run resumed with a longer duration is the same run, continued, and
    shorter than recorded is refused."""
    out = _copy(finished, tmp_path)
    with pytest.raises(ValueError, match="more than duration"):
        simulate(_cell(), out=out, resume=True, **{**OPTIONS, "duration": 0.001})
    longer = simulate(_cell(), out=out, resume=True, **{**OPTIONS, "duration": 0.003})
    _, ds = finished
    assert longer.sizes["time"] == 300
    np.testing.assert_array_equal(longer["force_y"].values[:200], ds["force_y"].values)
    assert np.all(np.abs(longer["force_y"].values) < 1e6)  # no fill values


# --------------------------------------------------------------------------
# A kill in the middle of a netCDF chunk write resumes to the same bits
# --------------------------------------------------------------------------
@pytest.mark.slow  # a child process: CI runs it (.ci/run)
def test_kill_inside_a_chunk_write_resumes_to_the_same_bits(finished, tmp_path):
    """A child process records the cell and SIGKILLs itself inside the second chunk's
    write, after the time coordinate and force_x are written and before force_y: the file
    then holds part of a chunk that its checkpoint (of the first chunk) does not cover.
    The resume rewrites that chunk from the checkpoint and the record equals the
    uninterrupted one bit for bit (same thread count)."""
    out = tmp_path / "run.nc"
    child = textwrap.dedent(f"""
        import os, signal, warnings
        import basalseis.scenes.simulation as simulation
        from basalseis.scenes import shear_cell
        calls = {{"n": 0}}
        write = simulation._append

        def dying_append(nc, start, arrays, times):
            calls["n"] += 1
            if calls["n"] == 2:
                stop = start + len(times)
                nc["time"][start:stop] = times
                nc["force_x"][start:stop] = arrays["force_x"]
                os.kill(os.getpid(), signal.SIGKILL)
            write(nc, start, arrays, times)

        simulation._append = dying_append
        warnings.simplefilter("ignore")
        cell = shear_cell(size=(8, 8), height=10, wall_velocity=5.0, seed=1, dt_factor=10)
        simulation.simulate(cell, out={str(out)!r}, duration=0.002, sampling_rate=100e3,
                            chunk_duration=0.001, max_blocks=1)
    """)
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True, timeout=900)
    assert done.returncode == -signal.SIGKILL, done.stderr
    assert out.exists() and os.path.exists(str(out) + ".checkpoint.npz")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SteadyStateWarning)
        resumed = simulate(_cell(), out=out, resume=True, **OPTIONS)
    _, full = finished
    for name in ("force_x", "force_y", "force_tiles", "time"):
        np.testing.assert_array_equal(resumed[name].values, full[name].values)


# --------------------------------------------------------------------------
# 3. Interrupts are clean
# --------------------------------------------------------------------------
def _gas(n_side=10):
    sim = System(box=(n_side * 0.01,) * 3, periodic=(True, True, True), gravity=(0.0, 0.0, 0.0),
                 material=Material(0.005, 2500.0))
    rng = np.random.default_rng(0)
    grid = (np.stack(np.meshgrid(*[np.arange(n_side)] * 3, indexing="ij"), -1).reshape(-1, 3) + 0.5) * 0.01
    sim.add_particles(grid, 0.0025, velocity=rng.normal(0, 0.5, grid.shape))
    return sim


def test_ctrl_c_in_system_run_returns_within_a_second_at_a_consistent_step():
    # with Python's own handler, as in a terminal: a process that a non-interactive shell
    # starts in the background (``pytest &``) inherits SIGINT ignored, and Python keeps that
    # (this test then ran all 1e7 steps and failed)
    saved = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        _ctrl_c_in_system_run()
    finally:
        signal.signal(signal.SIGINT, saved)


def _ctrl_c_in_system_run():
    sim = _gas()
    sim.run(steps=10)  # compiled before the clock starts
    twin = _gas()
    twin.run(steps=10)
    steps = 10_000_000  # minutes of work: only the interrupt can end it in time
    timer = threading.Timer(1.0, os.kill, (os.getpid(), signal.SIGINT))
    start = time.perf_counter()
    timer.start()
    with pytest.raises(KeyboardInterrupt):
        sim.run(steps=steps)
    elapsed = time.perf_counter() - start
    timer.join()
    assert elapsed < 4.0  # 1 s until the signal, a block of <= 5e6 particle-steps after it
    assert 10 < sim.step < steps
    assert sim.time == pytest.approx(sim.step * sim.dt, rel=1e-12)
    # consistent: the twin run to the same step without interruption has the same state
    twin.run(steps=sim.step - twin.step)
    np.testing.assert_array_equal(sim.positions, twin.positions)
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


@pytest.mark.slow  # a child process: CI runs it (.ci/run)
def test_ctrl_c_in_cli_run_ends_with_the_resume_command(tmp_path):
    scene = write_scene(_cell(), tmp_path / "cell.toml")
    out = tmp_path / "cell.nc"
    # the child gets SIGINT's default disposition, as from a terminal (a shell's background
    # job, and so a child of pytest run as one, inherits it ignored; Python then keeps it)
    proc = subprocess.Popen([sys.executable, "-m", "basalseis.cli", "run", str(scene), "-o", str(out),
                             "--duration", "5", "--no-progress"], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 600
    while not os.path.exists(str(out) + ".checkpoint.npz") and time.monotonic() < deadline:
        if proc.poll() is not None:
            break
        time.sleep(0.2)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert f"basalseis run {scene} --resume -o {out}" in err
    assert "Traceback" not in err and "SystemError" not in err


# --------------------------------------------------------------------------
# 4. No silent wrong answer
# --------------------------------------------------------------------------
def test_dt_factor_has_an_upper_bound():
    with pytest.raises(ValueError, match="dt_factor must be <= 1000"):
        Material(0.005, 1050.0).timestep(1e9)
    with pytest.raises(ValueError, match="dt_factor must be <= 1000"):
        System(box=(0.1, 0.1, 0.1), material=Material(0.005, 1050.0), dt_factor=1e9)
    with pytest.raises(ValueError, match="dt_factor"):
        _cell(dt_factor=1e9)
    assert Material(0.005, 1050.0).timestep(1000.0) > 0  # the bound itself is accepted


def test_zero_mean_noise_into_fluctuation_warns():
    rng = np.random.default_rng(1)
    noise = rng.standard_normal(4096) + 0.01
    with pytest.warns(RuntimeWarning, match="mean removed"):
        lam = spectra.fluctuation(noise, 1000.0, fmin=1.0)
    assert lam > 100  # what the warning is about
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a basal load with 10 % fluctuations: no warning
        spectra.fluctuation(100.0 + 10.0 * rng.standard_normal(4096), 1000.0, fmin=1.0)


def test_explicit_sampling_rate_must_match_the_time_coordinate():
    import xarray as xr

    da = xr.DataArray(np.random.default_rng(0).standard_normal(1000) + 10, dims="time",
                      coords={"time": np.arange(1000) / 1000.0})
    with pytest.raises(ValueError, match="contradicts the record's time coordinate"):
        spectra.psd(da, 2000.0)
    f, _ = spectra.psd(da, 1000.0)  # agreeing: fine
    assert f[-1] == pytest.approx(500.0)


def test_add_particles_without_rows_and_binary_scene_file(tmp_path, capsys):
    sim = System(box=(0.1, 0.1, 0.1), material=Material(0.005, 1050.0))
    with pytest.raises(ValueError, match="no particle"):
        sim.add_particles(np.zeros((0, 3)), 0.0025)
    binary = tmp_path / "scene.toml"
    binary.write_bytes(b"\x89PNG\r\n\x1a\n" + bytes(range(256)))
    with pytest.raises(SystemExit) as info:
        main(["run", str(binary)])
    assert info.value.code == 2
    err = capsys.readouterr().err
    assert str(binary) in err and "not a TOML file" in err and "Traceback" not in err


# --------------------------------------------------------------------------
# 5. The first compile says so
# --------------------------------------------------------------------------
def test_first_compile_prints_a_notice_and_its_time():
    import io

    import numba

    from basalseis import _numba

    @numba.njit(cache=False)
    def fresh(x):
        return x + 1

    stream = io.StringIO()
    with _numba.compile_notice(fresh, "a test kernel", stream=stream, interval=0.05):
        fresh(1)
        time.sleep(0.2)  # a long compile: the ticker speaks
    text = stream.getvalue()
    assert text.startswith("basalseis: compiling a test kernel")
    assert "still compiling" in text and "ready after" in text
    quiet = io.StringIO()
    with _numba.compile_notice(fresh, "a test kernel", stream=quiet):
        fresh(2)  # compiled: nothing to say
    assert quiet.getvalue() == ""


def test_empirical_green_below_the_synthesis_band_warns():
    """A Green's function measured at 100 Hz is known to 50 Hz; a 250 Hz synthesis of a
    10 kHz force reaches 100 Hz, and its 50-100 Hz would be zeros, not the ground's."""
    from obspy import Trace, UTCDateTime

    from basalseis.seismic import EmpiricalGreen, synthesize

    pulse = np.zeros(400)
    pulse[50] = 1e-9
    green = EmpiricalGreen(Trace(pulse, header={"sampling_rate": 100.0, "channel": "HHZ",
                                                "starttime": UTCDateTime(0)}), origin=UTCDateTime(0))
    force = 100.0 + np.random.default_rng(0).standard_normal(20000)
    with pytest.warns(UserWarning, match="known to 50 Hz only.*reaches 100 Hz"):
        synthesize(force, 10e3, green, sampling_rate=250.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", UserWarning)
        synthesize(force, 10e3, green, sampling_rate=100.0)  # pass band to 40 Hz: inside
