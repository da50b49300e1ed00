# %% [markdown]
# # A debris flow passing a geophone
#
# A seismologist's first look at a debris flow is a spectrogram over minutes: the
# ground noise rises as the front approaches, peaks while the flow runs past and
# fades as it leaves. This tutorial makes that record from the physics of the
# basal force:
#
# 1. **The basal force per area** at the flow's inertial number I and grain size,
#    from the regime table (DEM shear cells), scaled to the flow's basal normal
#    stress and to one square metre by the footprint model (seed Eq. P_sc: PSD
#    proportional to area, forces uncorrelated in space):
#    `seismic.flow_force_psd`.
# 2. **The path** from every metre of the flow to the station: Rayleigh waves
#    (Tsai et al. 2012) summed incoherently along the channel, each part of the
#    flow at its own distance and at the time its waves left it:
#    `seismic.passing_psd` (a model spectrogram) and `seismic.line_source_psd`.
# 3. **The record**: Gaussian noise with that evolving PSD through a 5 Hz geophone
#    and a 24-bit digitiser, an ObsPy Stream: `seismic.passing_flow`.
#
# The flow: 200 m long, 10 m wide, 5 m/s, in a straight channel whose nearest
# point is 100 m from the geophone; 2 m of debris (bulk density 2000 kg/m^3), so a
# basal normal stress of about 4e4 Pa; 5 mm grains (the table's). The table's
# shear cells are at 2000 Pa; the spectrum is scaled by the stress squared at the
# same I (Lambda held), an assumption. Below the table's lowest frequency bin
# (4.5 Hz for 5 mm grains, from 0.2 s records) the force spectrum is held flat.
#
# Run with `python tutorials/08_debris_flow_passing.py [--quick] [--table FILE.nc]`
# (`--quick`: 2 minutes of record instead of 5, and three inertial numbers).

# %%
import argparse
import pathlib
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from basalseis import seismic  # noqa: E402
from basalseis.analysis import upscale
from basalseis.seismic.green import RayleighGreen  # noqa: E402

parser = argparse.ArgumentParser(description="A debris flow passing a geophone")
parser.add_argument("--quick", action="store_true", help="a shorter record and fewer inertial numbers (tests)")
parser.add_argument("--table", help="regime table (default: the shipped one)")
args = parser.parse_args()
folder = pathlib.Path("tutorial_output")
folder.mkdir(exist_ok=True)

RATE = 250.0                                   # Hz, the node's sampling rate
DURATION = 120.0 if args.quick else 300.0      # s; the front passes the station half way
FLOW = dict(length=200.0, width=10.0, speed=5.0, distance=100.0)   # m, m, m/s, m
STRESS = 2000.0 * 9.81 * 2.0                   # Pa: 2 m of debris at 2000 kg/m^3
DIAMETER = 0.005                               # m
INERTIAL = (0.003, 0.03, 0.3) if args.quick else (0.001, 0.003, 0.01, 0.03, 0.1, 0.3)
BAND = (5.0, 50.0)                             # Hz: above the geophone's corner, below 0.8 Nyquist
STEP = 1.0                                     # s: the PSD's time step (0.5 Hz resolution)
f = np.fft.rfftfreq(int(2 * STEP * RATE), 1 / RATE)
times = np.arange(0.0, DURATION + STEP / 2, STEP)

# %% [markdown]
# ## The basal force of one flow state
#
# `flow_force_psd` interpolates the table's spectra in log I between the two rows
# that bracket the flow's I. Below I = 0.1 the seed finds force chains, and our plates
# measure correlated forces up to I = 0.26, so the area scaling that assumes independent
# forces underestimates the footprint's PSD there: an `UncorrelatedForcingWarning` says
# by how much (collected and reported once here).

# %%
with warnings.catch_warnings():
    warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
    force = seismic.flow_force_psd(f, 0.03, DIAMETER, normal_stress=STRESS, table=args.table)
print(f"force PSD per area at I = 0.03: {force.attrs['source']}")
lo, hi = force.attrs["table_frequency_range"]
print(f"  tabulated {lo:.3g}-{hi:.3g} Hz (held flat outside); at 10 Hz "
      f"{float(force.interp(frequency=10.0)):.3g} N^2/(Hz m^2), at 50 Hz {float(force.interp(frequency=50.0)):.3g}")

# %% [markdown]
# ## The model spectrogram and the record
#
# `passing_psd` integrates the point response over the part of the channel the flow
# covered when the waves now arriving left it (Rayleigh group velocity 0.2-0.5 km/s
# in 5-50 Hz here: 0.2-0.5 s from 100 m, small but not zero). `passing_flow` draws the record.

# %%
model = seismic.passing_psd(force, f, times, **FLOW)
st = seismic.passing_flow(force, duration=DURATION, sampling_rate=RATE, response="geophone-5hz", output="COUNTS",
                          time_step=STEP, seed=1, **FLOW)
tr = st[0]
band = (f >= BAND[0]) & (f <= BAND[1])
df = f[1] - f[0]
power = 10 * np.log10(model.values[band].sum(axis=0) * df)
peak = int(np.argmax(power))
print(f"{tr.id}: {tr.stats.npts} samples of {tr.stats.basalseis['units']}; ground velocity power "
      f"{BAND[0]:g}-{BAND[1]:g} Hz peaks at {power[peak]:.1f} dB re 1 (m/s)^2 at t = {times[peak]:.0f} s, "
      f"front at {float(model['front_position'][peak]):.0f} m; {power[0]:.1f} dB at the start")
# the flow seen as an infinitely long channel and as a point source of the same area at 100 m, for comparison
line = seismic.line_source_psd(f, FLOW["width"] * force.values, FLOW["distance"])
point = seismic.ground_psd(f, force.values * FLOW["length"] * FLOW["width"], RayleighGreen(FLOW["distance"]))
print(f"  at the peak: {10 * np.log10(model.values[band, peak].sum() / line[band].sum()):+.1f} dB against an "
      f"infinite flow, {10 * np.log10(model.values[band, peak].sum() / point[band].sum()):+.1f} dB against its "
      f"area as a point at 100 m")

# %% [markdown]
# ## How the band power changes with I
#
# The same flow at other inertial numbers: the peak band power of the ground
# velocity while it passes. The table's spectra rise with I both in level and in
# frequency, so the node's band sees the fast, collisional flows far better.

# %%
peaks = []
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always", upscale.UncorrelatedForcingWarning)
    for inertial in INERTIAL:
        s = seismic.flow_force_psd(f, inertial, DIAMETER, normal_stress=STRESS, table=args.table)
        p = seismic.passing_psd(s, f, times[peak:peak + 1], front_start=model.attrs["front_start"], **FLOW)
        peaks.append(10 * np.log10(p.values[band, 0].sum() * df))
        print(f"  I = {inertial:<6g} peak ground velocity power {BAND[0]:g}-{BAND[1]:g} Hz: {peaks[-1]:7.1f} dB "
              f"re 1 (m/s)^2 ({s.attrs['uncorrelated_forcing_assumption']} uncorrelated forcing)")
print(f"  ({len(caught)} UncorrelatedForcingWarning: the area scaling underestimates the PSD at I <= 0.26)")

# %% [markdown]
# ## Figures

# %%
seismic.plot_passing(model, st, band=BAND).savefig(folder / "passing_spectrogram.png", dpi=120)
fig, ax = plt.subplots(figsize=(6, 4.2), layout="constrained")
ax.semilogx(INERTIAL, peaks, "o-")
ax.set_xlabel("inertial number I [1]")
ax.set_ylabel(f"peak velocity power {BAND[0]:g}-{BAND[1]:g} Hz [dB re 1 (m/s)^2]")
ax.set_title(f"flow {FLOW['length']:g} m x {FLOW['width']:g} m at {FLOW['speed']:g} m/s, station at "
             f"{FLOW['distance']:g} m", fontsize="medium")
fig.savefig(folder / "passing_band_power.png", dpi=120)
print(f"figures: {folder / 'passing_spectrogram.png'}, {folder / 'passing_band_power.png'}")
