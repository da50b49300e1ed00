# %% [markdown]
# # Long runs: checkpoints and resuming
#
# A shear cell at low inertial number takes hours: at a global shear rate of 0.03 Hz
# (I ~ 1e-4 in an 8 d cell of 5 mm grains) one strain unit is 36 s of simulated time,
# and the run-up to a steady state (README, "Scenes and the force plate") is several of
# them. Nothing of that is lost when the run is killed. With `out=...`,
# `basalseis.simulate` keeps checkpoints beside the netCDF file:
#
# * during the run-up, `out + ".runup.npz"`: written once the grains have settled, then
#   at most once a minute of wall-clock time at the end of a sub-block (a tenth of a
#   strain unit);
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
# The small cell of tutorial 02 (8 d x 8 d x 10 d, 5 mm grains, 2000 Pa, dt = t_col/10).
# The run goes to another Python process, as a long run would, and this script kills it
# (SIGKILL: no clean-up) soon after its run-up checkpoint appears, i.e. after the
# settling, in the first stationarity block.

# %%
velocity = 4.0 if args.quick else 1.38   # wall velocity [m/s]
duration = 0.01 if args.quick else 0.05  # record [s]
max_blocks = 2 if args.quick else 3      # strain units at most before recording
seed = 5
out = folder / "long_run.nc"
runup = pathlib.Path(str(out) + ".runup.npz")
record_checkpoint = pathlib.Path(str(out) + ".checkpoint.npz")
for old in (out, runup, record_checkpoint):
    old.unlink(missing_ok=True)

run = f"""
import warnings
import basalseis
from basalseis import scenes
warnings.simplefilter("ignore")
cell = scenes.shear_cell(0.005, wall_velocity={velocity}, size=(8, 8), height=10,
                         dt_factor=10, seed={seed})
basalseis.simulate(cell, duration={duration}, out={str(out)!r}, max_blocks={max_blocks})
"""
child = subprocess.Popen([sys.executable, "-c", run])
start = time.time()
while not runup.exists():
    if child.poll() is not None:
        raise RuntimeError(f"the run ended (status {child.returncode}) before its run-up checkpoint")
    if time.time() - start > 600:
        child.kill()
        raise RuntimeError("no run-up checkpoint after 10 minutes")
    time.sleep(0.2)
time.sleep(1.0)  # a moment into the first block
child.kill()
child.wait()
print(f"killed after {time.time() - start:.1f} s; left beside {out.name}: "
      f"{sorted(p.name for p in folder.glob(out.name + '*'))}")

# %% [markdown]
# ## Resumed
#
# The same scene and options, `resume=True`. The run-up file holds the settled bed (and
# any finished sub-blocks), so the settling is not done again: the resumed run starts
# from the simulated time the file was written at. The record's attributes say how the
# run-up ended (`steady`, `steady_blocks`) and when the record started (`record_start`).
# Once the record has its own checkpoint, the run-up's file is deleted.

# %%
with warnings.catch_warnings():
    warnings.simplefilter("ignore", scenes.SmallDomainWarning)
    warnings.simplefilter("ignore", basalseis.simulation.SteadyStateWarning)
    cell = scenes.shear_cell(0.005, wall_velocity=velocity, size=(8, 8), height=10, dt_factor=10,
                             seed=seed)
    begun = time.time()
    ds = basalseis.simulate(cell, duration=duration, out=out, max_blocks=max_blocks, resume=True)
print(f"resumed in {time.time() - begun:.1f} s: {ds.sizes['time']} samples at "
      f"{ds.attrs['sample_rate']:g} Hz, record started at t = {ds.attrs['record_start']:.4g} s "
      f"after {ds.attrs['steady_blocks']} blocks (steady: {bool(ds.attrs['steady'])})")
print(f"mean basal normal force {float(ds['force_y'].mean()):.4g} N; "
      f"run-up checkpoint left: {runup.exists()}")

# %% [markdown]
# ## Many runs
#
# A sweep (`basalseis sweep FILE.toml`, README "Sweeps") runs each scene of a grid as a
# Dask task with this same `resume=True`, so running a killed sweep again skips the
# finished runs and resumes the others from their checkpoints. `--dry-run` lists the
# runs and what state each is in, without running anything:

# %%
sweep_file = pathlib.Path(__file__).resolve().parent.parent / "scenes" / "sweeps" / "sweep_small.toml"
if sweep_file.exists():
    listing = subprocess.run([sys.executable, "-m", "basalseis.cli", "sweep", str(sweep_file), "--dry-run"],
                             capture_output=True, text=True)
    print(listing.stdout.strip())
