# %% [markdown]
# # Long runs: checkpoints and resuming
#
# A shear cell at low inertial number takes hours: with the wall at V = 1.38 mm/s over a
# bed 10 d high of 5 mm grains (a global shear rate V / H = 0.028 s^-1, I ~ 1e-4) one
# strain unit is 36 s of simulated time, and the run-up to a steady state
# (docs/scenes.md, "The run-up and the stationarity test"), in blocks of one strain unit,
# is several of them. Nothing of that is lost when the run is killed. With `out=...`,
# `basalseis.simulate` keeps checkpoints beside the netCDF file:
#
# * during the run-up, `out + ".runup.npz"`: written once the set-up is done (the grains
#   settled, the top plate placed), then at most once a minute of wall-clock time at the
#   end of a sub-block (a tenth of a strain unit);
# * during the record, `out + ".checkpoint.npz"`, after every chunk appended to `out`.
#
# `simulate(..., resume=True)` continues from whichever exists, and gives the same
# record, bit for bit on the same number of threads, as a run that was never killed
# (`tests/test_scenes.py` checks both). Here a run is started in another process,
# killed during its run-up, and resumed.
#
# Run with `python tutorials/07_long_runs_and_resume.py [--quick]` (about a minute;
# `--quick`, a faster wall and fewer blocks, about 40 s). It writes under
# `tutorial_output/`.

# %%
import argparse
import pathlib
import subprocess
import sys
import time
import warnings

import basalseis
from basalseis import scenes

parser = argparse.ArgumentParser(description="Long runs: checkpoints and resuming")
parser.add_argument("--quick", action="store_true", help="a faster wall and fewer blocks (tests)")
args = parser.parse_args()
folder = pathlib.Path("tutorial_output")
folder.mkdir(exist_ok=True)

# %% [markdown]
# ## A run, killed
#
# A cell the size of tutorial 02's (8 d x 8 d x 10 d, 5 mm grains, 2000 Pa, dt =
# t_col/10). The run goes to another Python process, as a long run would, and this
# script kills it (SIGKILL on Linux and macOS: no clean-up) as soon as its run-up
# checkpoint appears, i.e. after the set-up, at the start of the first strain unit.

# %%
velocity = 4.0 if args.quick else 1.38   # wall velocity [m/s]
duration = 0.01 if args.quick else 0.05  # record [s]
max_blocks = 2 if args.quick else 3      # strain units at most before recording
seed = 5
out = (folder / "long_run.nc").resolve()
runup = pathlib.Path(str(out) + ".runup.npz")
record_checkpoint = pathlib.Path(str(out) + ".checkpoint.npz")
for old in (out, runup, record_checkpoint, pathlib.Path(str(runup) + ".tmp.npz"),
            pathlib.Path(str(record_checkpoint) + ".tmp.npz")):
    old.unlink(missing_ok=True)  # an earlier run's files

run = f"""
import warnings
import basalseis
from basalseis import scenes
warnings.simplefilter("ignore")
cell = scenes.shear_cell(0.005, wall_velocity={velocity}, size=(8, 8), height=10,
                         dt_factor=10, seed={seed})
basalseis.simulate(cell, duration={duration}, out={str(out)!r}, max_blocks={max_blocks})
"""
# -P: the child imports the installed basalseis, as this script does, not a source tree
# in the working directory (a resumed run must be the same scene in the same code)
child = subprocess.Popen([sys.executable, "-P", "-c", run])
start = time.perf_counter()
try:
    while not runup.exists():
        if child.poll() is not None:
            raise RuntimeError(f"the run ended (status {child.returncode}) before its run-up "
                               f"checkpoint")
        if time.perf_counter() - start > 600:
            raise RuntimeError("no run-up checkpoint after 10 minutes")
        time.sleep(0.05)
finally:
    child.kill()
    child.wait()
if out.exists() or not runup.exists():
    raise RuntimeError("the run was not killed in its run-up")
print(f"killed after {time.perf_counter() - start:.1f} s; left beside {out.name}: "
      f"{sorted(p.name for p in out.parent.glob(out.name + '*'))}")

# %% [markdown]
# ## Resumed
#
# The same scene and options, `resume=True`. The run-up file holds the settled bed (and
# the sub-blocks finished by its last save: none here), so the settling is not done
# again: the resumed run starts
# from the simulated time the file was written at. The record's attributes say how the
# run-up ended (`steady`, `steady_blocks`) and when the record started (`record_start`).
# Once the record has its own checkpoint, the run-up's file is deleted.

# %%
with warnings.catch_warnings():
    warnings.simplefilter("ignore", scenes.SmallDomainWarning)
    warnings.simplefilter("ignore", basalseis.scenes.simulation.SteadyStateWarning)
    cell = scenes.shear_cell(0.005, wall_velocity=velocity, size=(8, 8), height=10, dt_factor=10,
                             seed=seed)
    begun = time.perf_counter()
    ds = basalseis.simulate(cell, duration=duration, out=out, max_blocks=max_blocks, resume=True)
print(f"resumed in {time.perf_counter() - begun:.1f} s: {ds.sizes['time']} samples at "
      f"{ds.attrs['sampling_rate']:g} Hz, record started at t = {ds.attrs['record_start']:.4g} s "
      f"after {ds.attrs['steady_blocks']} blocks (steady: {bool(ds.attrs['steady'])})")
print(f"mean basal normal force {float(ds['force_y'].mean()):.4g} N; "
      f"run-up checkpoint left: {runup.exists()}")

# %% [markdown]
# ## Many runs
#
# A sweep (`basalseis sweep FILE.toml`, docs/sweeps.md) runs each scene of a grid as a
# Dask task with this same `resume=True`, so running a killed sweep again skips the
# finished runs and resumes the others from their checkpoints. `--dry-run` lists the
# runs of a sweep file and what state each is in, without running anything; here the
# repository's small example, `scenes/sweeps/sweep_small.toml`, whose store
# (`scenes/sweeps/sweep_small/`) has nothing to do with the run above:

# %%
sweep_file = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "sweeps" / "sweep_small.toml"
if sweep_file.exists():
    listing = subprocess.run([sys.executable, "-m", "basalseis.cli", "sweep", str(sweep_file), "--dry-run"],
                             capture_output=True, text=True)
    print(listing.stdout.strip() if listing.returncode == 0 else listing.stderr.strip())
else:
    print(f"{sweep_file} is not here (an installed package without the repository)")
