# %% [markdown]
# # Spectra of the basal force, and Lambda
#
# The seed describes a basal-force record F(t) [N] by its power spectral density and
# three numbers drawn from it (section Wall Analyses):
#
# * the PSD P(f) [N^2/Hz], one-sided and normalised so that its integral from 0 to the
#   Nyquist frequency is the variance of F (Parseval; seed Eq. PSD);
# * the force fluctuation Lambda = (integral of P from f_min to Nyquist) / <F>^2
#   (Eq. Lambda, dimensionless), with f_min = 1 Hz for 5 mm grains and proportional to
#   1/d for others (`spectra.fmin_for_diameter`);
# * the amplitude-weighted mean frequency f_mean = sum sqrt(P) f / sum sqrt(P) [Hz]
#   (Eq. FMEAN), and the corner frequency f_c [Hz], where the PSD falls below half its
#   plateau;
# * the grains' deformation time tau_p = sqrt(rho_s d^3 / k_n) [s] (Eq. tau_p), which
#   makes frequencies dimensionless: f_mean tau_p collapses grain sizes at equal I.
#
# Run with `python tutorials/03_spectra_and_lambda.py [--quick] [--record FILE.nc]`.
# It reads the record of tutorial 02 (`tutorial_output/shear_cell.nc`), and runs
# tutorial 02 first if that file is missing.

# %%
import argparse
import pathlib
import subprocess
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import xarray as xr  # noqa: E402

from basalseis.analysis import records, spectra  # noqa: E402

parser = argparse.ArgumentParser(description="Spectra of the basal force, and Lambda")
parser.add_argument("--quick", action="store_true", help="quick mode (tests)")
parser.add_argument("--record", default="tutorial_output/shear_cell.nc", help="a run from basalseis.simulate")
args = parser.parse_args()
record = pathlib.Path(args.record)
if not record.exists():
    tutorial02 = pathlib.Path(__file__).with_name("02_shear_cell_and_force_plate.py")
    print(f"{record} not found: running {tutorial02.name} first")
    subprocess.run([sys.executable, str(tutorial02), "--out", str(record)]
                   + (["--quick"] if args.quick else []), check=True)
ds = xr.load_dataset(record)
fs = records.sampling_rate_of(ds.attrs)  # attrs["sampling_rate"]; "sample_rate" in older records
d = ds.attrs["diameter"]
print(f"record: {record}, {ds.sizes['time']} samples at {fs / 1e3:g} kHz "
      f"({ds.sizes['time'] / fs:g} s), {d * 1e3:g} mm grains, wall velocity {ds.attrs['wall_velocity']:g} m/s")

# %% [markdown]
# ## The PSD and Parseval
#
# `spectra.psd` gives one periodogram of the whole record by default (the seed's
# estimate) and Welch's average of windowed segments with `method="welch"` (less
# scatter, coarser resolution). Their sum times the bin width is the variance.

# %%
f, p = spectra.psd(ds)
fw, pw = spectra.psd(ds, method="welch")
variance = float(ds["force_y"].var())
print(f"periodogram: {f.size} bins of {f[1]:.3g} Hz; sum P df = {p.sum() * f[1]:.6g} N^2, "
      f"var(F_y) = {variance:.6g} N^2")
print(f"Welch: {fw.size} bins of {fw[1]:.3g} Hz; sum P df = {pw.sum() * fw[1]:.4g} N^2 (equal in expectation)")

# %% [markdown]
# ## Lambda, f_mean, f_c and tau_p
#
# Lambda from the definition, as a sum over the periodogram, and from
# `spectra.fluctuation`; f_mean by Eq. FMEAN and from `spectra.mean_frequency`.
# With f_min = 0, Lambda is var(F) / <F>^2 exactly.

# %%
fmin = spectra.fmin_for_diameter(d)
mean = float(ds["force_y"].mean())
inside = (f >= fmin) & (f > 0)
by_hand = p[inside].sum() * f[1] / mean**2
lam = spectra.fluctuation(ds, fmin=fmin)
print(f"Lambda from {fmin:g} Hz: by hand {by_hand:.6g}, spectra.fluctuation {lam:.6g}; "
      f"var/<F>^2 = {variance / mean**2:.6g}")
amplitude = np.sqrt(p[f > 0])
fmean_hand = float(np.dot(amplitude, f[f > 0]) / amplitude.sum())
fmean = spectra.mean_frequency(ds)
fc = spectra.corner_frequency(ds)
tau = spectra.particle_timescale(ds)
print(f"f_mean: by hand {fmean_hand:.6g} Hz, spectra.mean_frequency {fmean:.6g} Hz")
print(f"f_c = {fc:.4g} Hz (Welch PSD of 1/32-long segments, log-binned, half of its plateau)")
print(f"tau_p = sqrt(rho_s d^3 / k_n) = {tau:.4g} s: f_mean tau_p = {fmean * tau:.4g}, f_c tau_p = {fc * tau:.4g}")
print(f"for comparison, the contact duration t_col = {ds.attrs['collision_time']:.4g} s")

# %% [markdown]
# ## How long a record?
#
# A record of duration T gives each metric with a random error (the spread between
# independent T-long pieces) and, for Lambda, a bias: it cannot see the power below
# 1/T. `spectra.record_error` cuts the record into pieces and measures both;
# `required_duration` extrapolates the spread as T^-1/2 to a 10 % error. The whole
# record is the reference, so the errors are underestimated for pieces not much
# shorter than it; in the quick mode's 10 ms record every piece is a few ms long.
# docs/validation/record_length.md gives the numbers measured on 2 s records.

# %%
total = ds.sizes["time"] / fs
durations = [total / 8, total / 4] if args.quick else None
err = spectra.record_error(ds, durations=durations, fmin=fmin)
print(f"{'T [s]':>8} {'pieces':>6} {'Lambda err':>10} {'f_mean err':>10} {'f_c err':>8}")
for k in range(err.sizes["duration"]):
    row = err.isel(duration=k)
    print(f"{float(row['duration']):8.4g} {int(row['n_segments']):6d} "
          f"{float(row['fluctuation_relative_error']):10.1%} {float(row['mean_frequency_relative_error']):10.1%} "
          f"{float(row['corner_frequency_relative_error']):8.1%}")
for metric in ("fluctuation", "mean_frequency"):
    print(f"record for a 10 % random error on {metric}: "
          f"{spectra.required_duration(err, metric, 0.1):.3g} s (extrapolated from the spread)")

# %% [markdown]
# ## The figure
#
# A shear cell's plate gives a band-pass spectrum: the top plate holds the load at
# P A on long time scales, so the power falls at low frequencies; above the corner
# f_c it falls again.

# %%
fig, ax = plt.subplots(figsize=(6.5, 4.5), layout="constrained")
ax.loglog(f[1:], p[1:], lw=0.4, color="0.7", label="periodogram")
ax.loglog(fw[1:], pw[1:], lw=1.2, label="Welch")
ax.axvline(fc, color="C1", ls="--", label=f"f_c = {fc:.3g} Hz")
ax.axvline(fmean, color="C2", ls=":", label=f"f_mean = {fmean:.3g} Hz")
ax.set_xlabel("frequency [Hz]")
ax.set_ylabel(f"PSD of F_y [{spectra.PSD_UNITS}]")
ax.set_title(f"Lambda = {lam:.3g} (from {fmin:g} Hz)", fontsize="medium")
ax.legend(fontsize="small")
figure = record.with_name("spectra.png")
fig.savefig(figure, dpi=120)
print(f"figure: {figure}")
