# %% [markdown]
# # A submerged shear cell
#
# Debris flows are grains in water. The seed runs its shear cells dry and in two
# liquids of 1000 kg/m^3, water (8.9e-4 Pa s) and a 1e-2 Pa s liquid, with grains of
# 1050 kg/m^3 (Methods: Eqs. FLUID to CD). basalseis couples such a liquid to the
# grains: the fluid is resolved in height on slabs of two diameters and averaged over
# x and z (the cell is periodic there), and each grain feels Gidaspow's drag on its
# slip relative to the local fluid, the buoyancy, and the pore-pressure gradient
# (`basalseis.dem.fluid` says what is resolved and what is averaged, and why).
#
# Run with `python tutorials/06_submerged_shear_cell.py [--quick]`. The full run
# (dry and water cells, 0.2 s records after up to three strain units) takes a few
# minutes on one core; `--quick` records 10 ms of each, with softer contacts, in
# about 20 s.

# %%
import argparse
import math
import pathlib
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import basalseis  # noqa: E402
from basalseis import scenes  # noqa: E402
from basalseis.analysis import spectra
from basalseis.dem import System  # noqa: E402
from basalseis.dem.fluid import Fluid, buoyant_weight, terminal_velocity  # noqa: E402

parser = argparse.ArgumentParser(description="A submerged shear cell")
parser.add_argument("--quick", action="store_true", help="10 ms records (tests)")
parser.add_argument("--out", default="tutorial_output", help="folder for the figure")
args = parser.parse_args()
out = pathlib.Path(args.out)
out.mkdir(parents=True, exist_ok=True)
water = Fluid.preset("water")          # 1000 kg/m^3, 8.9e-4 Pa s
d, rho_s = 0.005, 1050.0               # m, kg/m^3

# %% [markdown]
# ## One grain settling
#
# First the drag law alone: a 5 mm grain released in still water sinks until drag and
# buoyancy carry its weight, at the Schiller-Naumann terminal speed (seed Eq. CD,
# Re ~ 400 here). Contacts play no part, so a soft material (k_n = 1e4 N/m) allows a
# long DEM step.

# %%
sim = System(box=(16 * d, 200 * d, 16 * d), periodic=(True, False, True), dt_factor=20,
             material=basalseis.Material(d, rho_s, kn=1e4))
sim.add_particles([[8 * d, 190 * d, 8 * d]], d / 2)
sim.set_fluid(water)
sim.run(duration=1.0)
v_t = terminal_velocity(d, rho_s, water)
print(f"after 1 s: {-sim.velocities[0, 1] * 100:.3f} cm/s; Schiller-Naumann terminal speed "
      f"{v_t * 100:.3f} cm/s; Stokes' law would say "
      f"{(rho_s - water.density) * 9.81 * d**2 / (18 * water.viscosity) * 100:.0f} cm/s")

# %% [markdown]
# ## Dry and submerged cells at the same inertial number
#
# The same 8 d x 8 d x 10 d cell (same plates, same packing) is sheared dry and in
# water, at the same wall velocity and confining pressure, hence the same global
# inertial number. The confining pressure acts on the grains (an effective stress), so
# the plate carries P A plus the grains' *buoyant* weight. The seed's dimensionless
# numbers for the submerged run are in its attributes: Stokes St (Eq. St), viscous
# I_v (Eq. viscous_inert), modified I_m (Eq. modI, alpha = 1) and Bagnold N_Bag.

# %%
velocity = 4.0 if args.quick else 1.38     # m/s: global I = 0.29 or 0.1
duration, blocks = (0.01, 1) if args.quick else (0.2, 3)
# --quick (the tests) also softens the contacts tenfold, k_n = 1e5 N/m, for a
# three times longer time step: the grains are still rigid, k_n / (P d) = 1e4
material = basalseis.Material(d, rho_s, kn=1e5) if args.quick else None
runs = {}
for name, fluid in (("dry", None), ("water", water)):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # small cell; steady-state test may not pass
        cell = scenes.shear_cell(size=(8, 8), height=10, wall_velocity=velocity, seed=0,
                                 dt_factor=10, material=material, fluid=fluid)
        runs[name] = basalseis.simulate(cell, duration=duration, max_blocks=blocks)
    ds = runs[name]
    volume = ds.attrs["n_grains"] * math.pi * d**3 / 6
    weight = (rho_s * 9.81 * volume if fluid is None
              else buoyant_weight(volume, rho_s, fluid))   # N: (rho_s - rho_f) g V
    expected = cell.pressure * cell.plate_area + weight
    print(f"{name:>5}: <F_y> = {float(ds['force_y'].mean()):.4g} N (P A + buoyant weight "
          f"{expected:.4g} N), Lambda = {float(spectra.fluctuation(ds['force_y'])):.3g}, "
          f"f_mean = {float(spectra.mean_frequency(ds['force_y'])):.0f} Hz")
wet = runs["water"].attrs
print(f"water: St = {wet['global_stokes_number']:.3g}, I_v = {wet['global_viscous_number']:.3g}, "
      f"I_m = {wet['global_modified_inertial_number']:.3g}, N_Bag = "
      f"{wet['global_bagnold_number']:.3g}; {wet['fluid_substeps']} DEM steps per fluid step "
      f"of {wet['fluid_time_step'] * 1e6:.0f} us")

# %% [markdown]
# ## The fluid's profile and the spectra
#
# The top plate's grains drag the water of their slab along at the plate's speed;
# inside the bed the fluid follows the grains. The clear water above the plate is only
# reached by viscosity, over a diffusion time (10 d)^2 / nu ~ 40 min, so in a short run
# it stays at rest. St ~ 10^3 here: the grains' inertia dominates the drag, and the
# basal-force spectra of the dry and submerged cells are close.

# %%
fig, (a, b) = plt.subplots(1, 2, figsize=(9, 4), layout="constrained")
prof = runs["water"]
a.plot(prof["fluid_velocity"].sel(component="x"), prof["fluid_y"] / d, label="fluid u_x")
a.set_xlabel("fluid velocity u_x [m/s]")
a.set_ylabel("height [d]")
phi = a.twiny()
phi.plot(prof["fluid_solid_fraction"], prof["fluid_y"] / d, ls=":", color="C1")
phi.set_xlabel("solid fraction of the slabs (dotted) [-]")
for name, ds in runs.items():
    f, p = spectra.psd(ds["force_y"], method="welch")
    b.loglog(f[1:], p[1:], lw=0.8, label=name)
b.set_xlabel("frequency [Hz]")
b.set_ylabel("PSD of F_y [N^2/Hz]")
b.legend(fontsize="small")
figure = out / "submerged_shear_cell.png"
fig.savefig(figure, dpi=120)
print(f"figure: {figure}")
