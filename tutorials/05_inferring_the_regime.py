# %% [markdown]
# # Inferring the regime of a record
#
# The seed's phase space (Figs. Lambda_I, F_TIME, PHSSPC) maps a flow's inertial number
# I to what its basal force looks like: the force fluctuation Lambda (dimensionless)
# and the scaled mean frequency f_mean tau_p (dimensionless) both change with I. The
# seed names four regimes by I: quasi-static (< 1e-3), intermediate (1e-3 to 1e-2),
# transitional (1e-2 to 0.1) and collisional (> 0.1).
#
# `basalseis.regimes.table` holds that map as a table of steady DEM runs, one row per
# run, with each run's coarse-grained I and its metrics. `basalseis.infer_regime`
# inverts it: each metric is a trend in log I with a scatter, and the posterior over
# log I (flat prior over the table's range) is the product of Gaussians. It returns the
# best I, a 68 % interval, the regime, and flags where the data cannot decide
# (`outside_table`, `ambiguous`, `undecidable`, `missing`) instead of raising.
# Lambda is compared per grain area of plate (Lambda A / d^2), since for uncorrelated
# forcing it falls as 1 / A.
#
# Run with `python tutorials/05_inferring_the_regime.py [--quick] [--record FILE.nc]
# [--table FILE.nc]`. It reads tutorial 02's record (run first if missing) and the
# regime table shipped with basalseis (`basalseis/data/regime_table.nc`); without a
# table it says so and stops after the observation.

# %%
import argparse
import pathlib
import subprocess
import sys
import warnings

import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

import basalseis  # noqa: E402
from basalseis import plot, seismic  # noqa: E402
from basalseis.regimes import table as regime_table
from basalseis.analysis import records, spectra, upscale
from basalseis.seismic.green import RayleighGreen  # noqa: E402

parser = argparse.ArgumentParser(description="Inferring the regime of a record")
parser.add_argument("--quick", action="store_true", help="quick mode (tests)")
parser.add_argument("--record", default="tutorial_output/shear_cell.nc", help="a run from basalseis.simulate")
parser.add_argument("--table", help="a regime table (default: the shipped one)")
args = parser.parse_args()
record = pathlib.Path(args.record)
if not record.exists():
    tutorial02 = pathlib.Path(__file__).with_name("02_shear_cell_and_force_plate.py")
    print(f"{record} not found: running {tutorial02.name} first")
    subprocess.run([sys.executable, str(tutorial02), "--out", str(record)]
                   + (["--quick"] if args.quick else []), check=True)
ds = xr.load_dataset(record)
d, kn, rho = ds.attrs["diameter"], ds.attrs["kn"], ds.attrs["density"]
length = ds.sizes["time"] / records.sampling_rate_of(ds.attrs)  # "sample_rate" in older records

# %% [markdown]
# ## The observation
#
# The record's Lambda (from the seed's size-dependent f_min) and f_mean, as tutorial
# 03 computes them, and tau_p. The flow's own I comes from coarse-graining the bed
# (`basalseis.analysis.rheology`, from the snapshots `simulate(..., rheology=True)` took):
# I = gamma_dot d / sqrt(P_s / rho_s) with the shear rate and the normal stress of
# the bed's bulk, away from the plates.

# %%
lam = spectra.fluctuation(ds, fmin=spectra.fmin_for_diameter(d))
fmean = spectra.mean_frequency(ds)
tau = spectra.particle_timescale(d, kn, rho)
grains = ds.attrs["plate_area"] / d**2
print(f"record {record}: {length:g} s, {d * 1e3:g} mm grains, plate {grains:.0f} grain areas")
print(f"Lambda = {lam:.4g} (Lambda A/d^2 = {lam * grains:.4g}), f_mean = {fmean:.5g} Hz, tau_p = {tau:.4g} s, "
      f"f_mean tau_p = {fmean * tau:.4g}")
global_i = ds.attrs["wall_velocity"] / (ds.attrs["height"] * d) * d / np.sqrt(ds.attrs["pressure"] / rho)
if "cg_density" in ds:
    rh = basalseis.analysis.rheology.rheology(ds)
    flow_i, flow_err = float(rh["inertial_number"]), float(rh["inertial_number_stderr"])
    print(f"coarse-grained I = {flow_i:.3g} +- {flow_err:.2g} ({rh.attrs['n_snapshots']} snapshots; "
          f"global V/H gives {global_i:.3g}): {regime_table.regime_of(flow_i)}")
else:
    flow_i = global_i
    print(f"no coarse-graining snapshots; global I = V d / (H sqrt(P/rho_s)) = {global_i:.3g}")
if not ds.attrs.get("steady", 1):
    print(f"(the record did not pass the stationarity test in {ds.attrs['steady_blocks']} strain unit(s))")

# %% [markdown]
# ## The table

# %%
try:
    table = regime_table.load_table(args.table)
except FileNotFoundError as exc:
    print(f"no regime table: {exc}")
    sys.exit(0)
rows_i = table["inertial_number"].values
print(f"table: {table.sizes['run']} runs, I from {rows_i.min():.3g} to {rows_i.max():.3g} "
      f"(from {', '.join(sorted(set(table['inertial_number_source'].values.astype(str))))}), "
      f"grains {', '.join(f'{x * 1e3:g} mm' for x in np.unique(table['diameter'].values))}, "
      f"plate {table.attrs['plate_grains']:g} grain areas, records of "
      f"{', '.join(f'{x:g}' for x in np.unique(table['record_duration'].values))} s")

# %% [markdown]
# ## Inference from the force plate
#
# Both metrics, then each alone. The seed finds Lambda plateauing and dipping just
# above I = 0.1, where one Lambda would fit several I (flagged `ambiguous`); the
# shipped table (8 d cells) does not show the dip: its Lambda rises through the
# transitional decade (docs/validation/cell_size.md follows this up on larger cells).
# f_mean tau_p rises with I in both, so together the two metrics pick one branch.

# %%
def show(label, est):
    lo, hi = est.interval
    flags = [n for n in ("outside_table", "ambiguous", "undecidable", "missing") if getattr(est, n)]
    probability = ", ".join(f"{r} {p:.2f}" for r, p in zip(regime_table.REGIMES, est.regime_probability))
    print(f"{label:>22}: I = {est.inertial_number:.3g} (68 %: {lo:.3g} to {hi:.3g}), {est.regime}; "
          f"flags: {', '.join(flags) or 'none'}")
    print(f"{'':>24}P(regime): {probability}")
    for note in est.notes:
        print(f"{'':>24}{note}")


common = dict(diameter=d, kn=kn, density=rho, footprint_area=ds.attrs["plate_area"], table=table)
both = basalseis.infer_regime(fluctuation=lam, mean_frequency=fmean, **common)
show("Lambda and f_mean", both)
show("Lambda alone", basalseis.infer_regime(fluctuation=lam, **common))
show("f_mean alone", basalseis.infer_regime(mean_frequency=fmean, **common))
inside = both.interval[0] <= flow_i <= both.interval[1]
print(f"the flow's I = {flow_i:.3g} is {'inside' if inside else 'outside'} the 68 % interval of the "
      f"estimate from both metrics (a factor {max(both.inertial_number / flow_i, flow_i / both.inertial_number):.2f} "
      f"from it)")

# %% [markdown]
# ## Inference from a seismogram
#
# A seismometer sees neither the plate nor the mean force. `inverse.from_trace`
# removes the instrument and the Rayleigh path (a water-level deconvolution), scales
# the footprint's PSD back to the table's plate by area, and compares f_mean (and,
# given the basal normal stress, Lambda) over the band the station records with the
# table's over the same band. Here the record is carried to a 5 Hz geophone at 100 m
# from a 4 m^2 footprint as in tutorial 04. Its band (2 / T to 100 Hz) lies far below the
# corner of the force spectrum of these cells (f_c, tutorial 03: of order a kHz), where
# the spectrum's shape changes little with I; then the estimate says `undecidable`
# rather than guess. The seismogram needs a record of 0.25 s or more (64 samples at
# 250 Hz); the quick mode's 10 ms record is too short and skips this step.

# %%
rate = 250.0
if length * rate < 64:
    print(f"seismogram step skipped: the record is {length:g} s, {length * rate:.0f} samples at {rate:g} Hz")
else:
    green = RayleighGreen(distance=100.0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)  # from_trace's notes say it
        field = upscale.field_force(ds, 4.0, seed=0)
        response = seismic.response.instrument_response("geophone-5hz", digitizer_gain=2**23 / 2.5,
                                                        sampling_rate=rate)
        st = seismic.synthesize(field, None, green, response=response, output="COUNTS", sampling_rate=rate)
        # the mean basal normal stress (the field's rho g h cos(slope)): the cell's confining
        # pressure plus its bed's weight per area, the plate's mean load per area
        stress = float(ds["force_y"].mean()) / ds.attrs["plate_area"]
        trace = basalseis.regimes.inverse.from_trace(st, seismic.inventory(st), green, footprint_area=4.0, diameter=d,
                                             kn=kn, density=rho, normal_stress=stress,
                                             table=table)
    show("from the seismogram", trace)

# %% [markdown]
# ## The figure
#
# The table's phase space with the estimate from both metrics: each run a point, the
# trend and scatter that the inversion uses, the regime boundaries dashed, and the
# estimate as a star with its interval.

# %%
figure = record.with_name("regime.png")
plot.phase_space_table(table, both).savefig(figure, dpi=120)
print(f"figure: {figure}")
