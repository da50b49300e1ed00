# %% [markdown]
# # From basal force to a seismogram
#
# What a seismometer at distance r records from a granular flow is the basal force
# convolved with the ground's Green's function and the instrument (seed Eq. conv):
#
#     u(t) = F(t) * G(t; r) * h(t).
#
# Three steps take a force plate to a station:
#
# 1. **Upscaling.** A DEM plate of area A_plate is much smaller than the flow's
#    footprint A_p [m^2]. If the forcing is uncorrelated in space, the footprint
#    holds M = A_p / A_plate independent plates, so the mean force scales by M and the
#    PSD of the fluctuation by M too (seed Eq. P_sc): Lambda falls as 1 / M. Below
#    I ~ 0.1 the seed observes basal forces correlated in space (force chains); our
#    plates measure them correlated at every I up to 0.26, the highest measured, and
#    there the scaling underestimates the footprint's PSD (an
#    `UncorrelatedForcingWarning` says by how much).
# 2. **The path.** Rayleigh waves of a vertical point force on the ground (Tsai et al.
#    2012): |G| [m/N] falls with distance as r^-1/2 and with attenuation as
#    exp(-pi f r / (v_u Q)), so high frequencies die within a few hundred metres.
# 3. **The instrument.** A 5 Hz geophone passes ground velocity above its natural
#    frequency at 76.7 V/(m/s), and a 24-bit digitiser turns volts into counts.
#
# Run with `python tutorials/04_force_to_seismogram.py [--quick] [--record FILE.nc]`.
# Without `--quick` it uses the record of tutorial 02 (`tutorial_output/shear_cell.nc`,
# run first if missing). A seismogram is only as long as its force record, and a
# 250 Hz trace needs a record of at least a quarter of a second; so `--quick`, whose
# DEM record lasts 10 ms, uses a **synthetic stand-in** instead: 2 s of Gaussian noise
# with a squared-Lorentzian PSD (corner 1 kHz), the mean load of tutorial 02's plate
# and an rms of 2 N. Its numbers show the machinery, not a flow.

# %%
import argparse
import pathlib
import subprocess
import sys
import warnings

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import obspy  # noqa: E402
import xarray as xr  # noqa: E402

from basalseis import plot, seismic  # noqa: E402
from basalseis.analysis import records, spectra, upscale
from basalseis.seismic.green import RayleighGreen  # noqa: E402
from basalseis.seismic.response import SENSORS, instrument_response  # noqa: E402

parser = argparse.ArgumentParser(description="From basal force to a seismogram")
parser.add_argument("--quick", action="store_true", help="a synthetic stand-in force record (tests)")
parser.add_argument("--record", help="a run from basalseis.simulate (default: tutorial 02's)")
args = parser.parse_args()
folder = pathlib.Path("tutorial_output")
folder.mkdir(exist_ok=True)
RATE = 250.0   # Hz, the geophone's sampling rate

ds = None
if args.record or not args.quick:
    record = pathlib.Path(args.record or folder / "shear_cell.nc")
    if not record.exists():
        tutorial02 = pathlib.Path(__file__).with_name("02_shear_cell_and_force_plate.py")
        print(f"{record} not found: running {tutorial02.name} first")
        subprocess.run([sys.executable, str(tutorial02), "--out", str(record)], check=True)
    ds = xr.load_dataset(record)
    fs = records.sampling_rate_of(ds.attrs)  # attrs["sampling_rate"]; "sample_rate" in older records
    length = ds.sizes["time"] / fs
    if length * RATE < 64:
        print(f"{record} holds {length:g} s: {length * RATE:.0f} samples at {RATE:g} Hz, too few; "
              f"using the synthetic stand-in")
        ds = None
    else:
        print(f"force record: {record}, {length:g} s at {fs / 1e3:g} kHz, "
              f"plate {ds.attrs['plate_area']:.3g} m^2")
if ds is None:
    fs, n, area = 10e3, 20000, 0.0016                   # Hz, samples (2 s), m^2 (8 d x 8 d of 5 mm)
    rng = np.random.default_rng(4)
    f = np.fft.rfftfreq(n, 1 / fs)
    noise = np.fft.irfft(np.fft.rfft(rng.standard_normal(n)) / (1 + (f / 1000.0) ** 2), n)
    mean_load = 2000.0 * area + 0.494                  # N: P A + the weight of tutorial 02's grains
    force = mean_load + 2.0 * noise / noise.std()
    ds = xr.Dataset({"force_y": ("time", force, {"units": "N"})},
                    coords={"time": ("time", np.arange(n) / fs, {"units": "s"})},
                    attrs={"sampling_rate": fs, "plate_area": area, "diameter": 0.005})
    print(f"synthetic stand-in: {n / fs:g} s at {fs / 1e3:g} kHz, <F> = {mean_load:.4g} N, "
          f"rms {float(ds['force_y'].std()):.3g} N, plate {area:.3g} m^2")

# %% [markdown]
# ## 1. Upscaling to a 4 m^2 footprint
#
# `upscale.field_force` builds the footprint's force: its mean is M <F>; its
# fluctuation has M times the plate's PSD, from summing independent pieces of the
# record or, with one record, by random-phase synthesis. The PSD of the result equals
# `upscale.scale_psd` of the plate's.

# %%
footprint = 4.0                                        # m^2
with warnings.catch_warnings():
    warnings.simplefilter("ignore", upscale.UncorrelatedForcingWarning)
    field = upscale.field_force(ds, footprint, seed=0)
m = field.attrs["area_ratio"]
f_plate, p_plate = spectra.psd(ds)
f_field, p_field = spectra.psd(field)
ratio = p_field[1:].sum() / upscale.scale_psd(p_plate[1:], ds.attrs["plate_area"], footprint).sum()
lam_plate = spectra.fluctuation(ds, fmin=spectra.fmin_for_diameter(ds.attrs["diameter"]))
lam_field = spectra.fluctuation(field, fmin=spectra.fmin_for_diameter(ds.attrs["diameter"]))
print(f"M = {m:.5g} plates ({field.attrs['method']}): <F> = {float(field.mean()):.5g} N "
      f"(M <F_plate> = {m * float(ds['force_y'].mean()):.5g} N)")
print(f"fluctuation power, field / (M x plate) = {ratio:.4f}; "
      f"Lambda: plate {lam_plate:.3g}, field {lam_field:.3g}, plate / M = {lam_plate / m:.3g}")

# %% [markdown]
# ## 2. The path: Rayleigh waves to 100 m
#
# Phase velocity v_c = 1295 m/s (f / 1 Hz)^-0.374, Q = 20, ground density 2650 kg/m^3
# (Tsai et al. 2012's values, the defaults).

# %%
green = RayleighGreen(distance=100.0)
probe = np.array([5.0, 10.0, 30.0, 100.0])             # Hz
g = np.abs(green.transfer(probe, motion="Z"))[1]       # m/N, vertical force -> vertical motion
quality = green.q0 * (probe / green.f0) ** green.eta
attenuation = np.exp(-np.pi * probe * green.distance / (green.group_velocity(probe) * quality))
for fk, gk, vk, ak in zip(probe, g, green.phase_velocity(probe), attenuation):
    print(f"  {fk:5.0f} Hz: v_c = {vk:6.0f} m/s, |G_zz| = {gk:.3g} m/N, attenuation factor {ak:.3g}")

# %% [markdown]
# ## 3. Ground motion, and the PSD forward model
#
# `seismic.synthesize` with `output="VEL"` gives the true ground velocity [m/s]
# (channel CXZ: generated, no instrument). Its PSD agrees with the forward model
# (2 pi f)^2 |G|^2 S_F of `seismic.ground_psd`, computed from the force PSD alone.

# %%
vel = seismic.synthesize(field, None, green, output="VEL", sampling_rate=RATE)
tr = vel[0]
fv, pv = spectra.psd(tr.data, RATE)
model = seismic.ground_psd(f_field, p_field, green, output="VEL")
band = (fv >= 5.0) & (fv <= 0.8 * RATE / 2)
model_on_trace = np.interp(fv[band], f_field, model)
print(f"{tr.id}: {tr.stats.npts} samples, rms ground velocity {np.sqrt(np.mean(tr.data ** 2)):.3g} m/s")
print(f"  band power 5-{0.8 * RATE / 2:g} Hz: trace {pv[band].sum() * fv[1]:.4g}, forward model "
      f"{model_on_trace.sum() * fv[1]:.4g} (m/s)^2")

# %% [markdown]
# ## 4. The geophone, miniSEED and StationXML
#
# With `output="COUNTS"` the response is applied; `seismic.inventory` writes it, with
# the synthetic's provenance, to StationXML. ObsPy reads both back, and
# `remove_response` returns the ground velocity.

# %%
sensor = SENSORS["geophone-5hz"]
response = instrument_response("geophone-5hz", digitizer_gain=2**23 / 2.5, sampling_rate=RATE)
st = seismic.synthesize(field, None, green, response=response, output="COUNTS", sampling_rate=RATE)
inv = seismic.inventory(st)
print(f"{sensor.description}: {sensor.sensitivity:g} V/(m/s), f0 = {sensor.natural_frequency:g} Hz, "
      f"h = {sensor.damping:g}; overall {response.instrument_sensitivity.value:.4g} counts/(m/s)")
stem = f"{st[0].stats.network}.{st[0].stats.station}.{st[0].stats.channel}"
mseed, xml = folder / f"{stem}.mseed", folder / f"{stem}.xml"
st.write(str(mseed), format="MSEED")
inv.write(str(xml), format="STATIONXML")
back, back_inv = obspy.read(str(mseed)), obspy.read_inventory(str(xml))
print(f"wrote {mseed} and {xml}; read back equal: {bool(np.array_equal(back[0].data, st[0].data))}")
restored = back.copy()
restored.remove_response(inventory=back_inv, output="VEL", water_level=None,
                         pre_filt=[2.0, 4.0, 0.8 * RATE / 2, 0.95 * RATE / 2], zero_mean=True, taper=False)
fr, pr = spectra.psd(restored[0].data, RATE)
inside = (fr >= 10.0) & (fr <= 0.7 * RATE / 2)
truth = pv[(fv >= 10.0) & (fv <= 0.7 * RATE / 2)].sum() * fv[1]
print(f"  remove_response: band power 10-{0.7 * RATE / 2:g} Hz {pr[inside].sum() * fr[1]:.4g} (m/s)^2, "
      f"the ground velocity's {truth:.4g} (m/s)^2")

# %% [markdown]
# ## 5. Would a real station see it?
#
# Against Peterson's (1993) noise models (held flat above 10 Hz, an assumption), in
# the geophone's band (5 Hz to 0.8 Nyquist).

# %%
det = seismic.detectability(f_field, p_field, green, sensor="geophone-5hz", sampling_rate=RATE)
in_band = det["in_band"].values.astype(bool)
print(f"band {det.attrs['band_low']:.3g}-{det.attrs['band_high']:.3g} Hz: above the NLNM at "
      f"{det['above_nlnm'].values[in_band].mean():.0%} and above the NHNM at "
      f"{det['above_nhnm'].values[in_band].mean():.0%} of its frequencies; best SNR against the NHNM "
      f"{det.attrs['max_snr_nhnm_db']:.1f} dB")

# %% [markdown]
# ## Figures

# %%
fig, (a, b) = plt.subplots(2, 1, figsize=(7, 5), layout="constrained")
a.plot(tr.times(), tr.data * 1e6, lw=0.8)
a.set_xlabel("time [s]")
a.set_ylabel("ground velocity [um/s]")
a.set_title(f"{tr.id}, {green.distance:g} m from a {footprint:g} m^2 footprint", fontsize="medium")
top = 0.8 * RATE / 2                                   # Hz: above it the anti-alias taper
shown, shown_model = (fv > 0) & (fv <= top), (f_field > 0) & (f_field <= top)
b.loglog(fv[shown], pv[shown], lw=0.8, label="PSD of the trace")
b.loglog(f_field[shown_model], model[shown_model], lw=0.8, label="forward model")
b.set_xlabel("frequency [Hz]")
b.set_ylabel("ground velocity PSD [(m/s)^2/Hz]")
b.legend(fontsize="small")
fig.savefig(folder / "seismogram.png", dpi=120)
plot.trace_spectrogram(st, segment_duration=32 / RATE).savefig(folder / "seismogram_spectrogram.png", dpi=120)
plot.detectability(det).savefig(folder / "detectability.png", dpi=120)
print(f"figures: {folder / 'seismogram.png'}, {folder / 'seismogram_spectrogram.png'}, "
      f"{folder / 'detectability.png'}")
