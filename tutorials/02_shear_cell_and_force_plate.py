# %% [markdown]
# # A shear cell and its force plate
#
# The seed's plane-shear cell (Simulation Setup, Fig. SETUP c): grains between two
# rough plates, periodic along x (streamwise) and z (spanwise). The bottom plate is
# frozen; it is the *force plate*, and every contact force the grains put on it is
# summed into the basal force F(t) [N], with F_y positive pressing into the plate.
# The top plate is rigid: it moves at the wall velocity V [m/s] along x and is pressed
# down with the confining pressure P [Pa]. The state of such a flow is set by the
# inertial number (seed Eq. I)
#
#     I = gamma_dot d / sqrt(P / rho_s),
#
# the ratio of the time a grain needs to rearrange under P to the time the shear takes
# to move it by one diameter. Globally gamma_dot = V / H with H the bed height; the
# coarse-grained shear rate in the bed's bulk is smaller, because shear concentrates
# next to the plates.
#
# Run with `python tutorials/02_shear_cell_and_force_plate.py [--quick] [--out FILE.nc]`.
# The record is saved (default `tutorial_output/shear_cell.nc`) for tutorials 03 to 05.
# The full run (a 0.5 s record after up to three strain units, 8 d x 8 d x 10 d) takes a
# minute or two on one core; `--quick` records 10 ms after one strain unit at a
# faster wall, in about 20 s.

# %%
import argparse
import math
import pathlib
import time
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import basalseis  # noqa: E402
from basalseis import scenes  # noqa: E402

parser = argparse.ArgumentParser(description="A shear cell and its force plate")
parser.add_argument("--quick", action="store_true", help="a 10 ms record of a faster cell (tests)")
parser.add_argument("--out", default="tutorial_output/shear_cell.nc", help="where to save the record")
args = parser.parse_args()
out = pathlib.Path(args.out)
out.parent.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## The scene
#
# 5 mm grains of the seed's material (Table 1: rho_s = 1050 kg/m^3, k_n = 2e8 Pa x d,
# e_n = 0.6, mu_p = 0.53) in a cell of 8 d x 8 d and 10 d high, under P = 2000 Pa.
# The seed's cell is 40 d x 40 d x 20 d; this one is the smallest the library accepts,
# so it warns (`SmallDomainWarning`): force chains may span it. dt = t_col / 10 (the
# seed's is t_col / 50) keeps the run short, at a cost of a few per cent on the
# restitution (docs/validation/dt_factor.md). `tiles=(2, 2)` also records the force on
# four quarters of the plate.

# %%
velocity = 4.0 if args.quick else 1.38          # m/s
with warnings.catch_warnings():
    warnings.simplefilter("ignore", scenes.SmallDomainWarning)
    cell = scenes.shear_cell(diameter=0.005, wall_velocity=velocity, pressure=2000.0, size=(8, 8),
                             height=10, dt_factor=10, tiles=(2, 2), seed=0)
mat = cell.material
global_i = cell.shear_rate * cell.diameter / math.sqrt(cell.pressure / mat.density)
print(f"grains: {cell.n_grains}, d = {cell.diameter * 1e3:g} mm, mass {mat.mass * 1e6:.1f} mg, "
      f"k_n = {mat.kn:.3g} N/m, t_col = {mat.collision_time * 1e6:.1f} us")
print(f"plate area A = {cell.plate_area:.4g} m^2; V = {cell.wall_velocity:g} m/s, "
      f"gamma_dot = V/H = {cell.shear_rate:.3g} 1/s, global I = {global_i:.3g} "
      f"({basalseis.regimes.table.regime_of(global_i)})")
print(f"one strain unit H/V = {1 / cell.shear_rate * 1e3:.1f} ms of simulated time")

# %% [markdown]
# ## Steady state, then the record
#
# `simulate` pours and settles the bed, adds the top plate and shears in blocks of one
# strain unit until two consecutive blocks agree (plate forces within 5 %, top-plate
# height within 0.01 d), or `max_blocks` is reached; it then records at 100 kHz
# (the seed's rate). The time step is shortened so that samples fall exactly at
# k / 100 kHz. `rheology=True` also takes coarse-graining snapshots of the bed (used in
# tutorial 05 for the bed's own inertial number); it does not change the force record.

# %%
duration, max_blocks = (0.01, 1) if args.quick else (0.5, 3)   # s, strain units
start = time.perf_counter()
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always", basalseis.scenes.simulation.SteadyStateWarning)
    ds = basalseis.simulate(cell, duration=duration, sampling_rate=100e3, max_blocks=max_blocks,
                            rheology=True)
wall = time.perf_counter() - start
steady = "steady" if ds.attrs["steady"] else "not steady by the 5 % test"
print(f"recorded {ds.sizes['time']} samples ({duration:g} s) after {ds.attrs['steady_blocks']} strain "
      f"unit(s), {steady}; dt = {ds.attrs['dt'] * 1e6:.3f} us, {ds.attrs['steps_per_sample']} steps per "
      f"sample; {wall:.0f} s wall")
for w in caught:
    print(f"  ({type(w.message).__name__}: {w.message})")
ds.to_netcdf(out)
print(f"saved {out}")

# %% [markdown]
# ## What the plate carries
#
# On average the plate holds up the top plate's load P A and the grains' weight
# N m g (the top plate's own weight is not applied: gravity does not act on it). The
# wall friction is mu_w = <F_x> / <F_y> (seed Eq. MU_W). The tiles sum to the total.

# %%
mean_fy = float(ds["force_y"].mean())
weight = ds.attrs["n_grains"] * mat.mass * 9.81
expected = cell.pressure * cell.plate_area + weight
print(f"<F_y> = {mean_fy:.4g} N; P A + N m g = {cell.pressure * cell.plate_area:.4g} + {weight:.4g} = "
      f"{expected:.4g} N (ratio {mean_fy / expected:.4f})")
print(f"<F_x> = {float(ds['force_x'].mean()):.4g} N, mu_w = {ds.attrs['mu_w']:.3f}; "
      f"rms of F_y about its mean: {float(ds['force_y'].std()):.3g} N "
      f"({float(ds['force_y'].std()) / mean_fy * 100:.1f} % of <F_y>)")
tiles = ds["force_tiles"].sel(component="y")
gap = float(np.abs(tiles.sum(("tile_x", "tile_z")) - ds["force_y"]).max())
print(f"tiles: mean F_y per tile {np.round(tiles.mean('time').values, 3).tolist()} N; "
      f"largest |sum of tiles - F_y| = {gap:.2g} N")
print(f"grains touching the plate: {float(ds['wall_contacts'].mean()):.1f} on average; wall granular "
      f"temperature T_w = {ds.attrs['wall_granular_temperature']:.3g} m^2/s^2 (seed Eq. WALLGT)")

# %% [markdown]
# ## The record
#
# The normal force fluctuates about its mean by the rms printed above, and the shear
# force follows it at about mu_w times its size; tutorial 03 takes the time scales of
# these fluctuations from their spectrum.

# %%
fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), sharex=True, layout="constrained")
t_ms = ds["time"].values * 1e3
a.plot(t_ms, ds["force_y"], lw=0.5, label="F_y (normal)")
a.plot(t_ms, ds["force_x"], lw=0.5, label="F_x (shear)")
a.axhline(expected, color="k", ls="--", lw=0.8, label="P A + N m g")
a.set_ylabel("force on the plate [N]")
a.legend(fontsize="small")
for i in range(tiles.sizes["tile_x"]):
    for j in range(tiles.sizes["tile_z"]):
        b.plot(t_ms, tiles.isel(tile_x=i, tile_z=j), lw=0.4, label=f"tile ({i}, {j})")
b.set_xlabel("time [ms]")
b.set_ylabel("F_y per tile [N]")
b.legend(fontsize="small", ncol=4)
figure = out.with_name("shear_cell_force.png")
fig.savefig(figure, dpi=120)
print(f"figure: {figure}")
