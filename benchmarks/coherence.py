"""Spatial coherence of the basal force and footprint upscaling (issue #24), from finished runs' tiles.

For each finished run of the given sweep stores (or run files)::

    python benchmarks/coherence.py STORE [STORE ...] [--segment 0.04] [--blocks 5]

prints, as the Markdown tables of ``docs/validation/upscaling.md``:

1. the coherence (:func:`basalseis.analysis.upscale.tile_coherence`, F_y) at the
   nearest streamwise and spanwise separations, the fitted model
   (:func:`basalseis.analysis.upscale.fit_coherence`: plate-wide c, bed amplitude a,
   l_x, l_z) and the effective correlation area A_c of a 4 m^2 field
   footprint (lid=False) in grain areas, in half-decade bands;
2. Lambda A / d^2 against sub-plate area (k x k tile blocks, open, and the
   whole periodic plate): measured (Welch of the block sums, the same
   segments, so from 1 / segment to Nyquist), the seed's Eq. P_sc (Lambda A
   constant: the one-tile value), the coherence sum
   (:func:`basalseis.analysis.upscale.footprint_psd`, lid=True, the run's own
   coherence), and :func:`basalseis.analysis.upscale.plate_size_effect`'s
   (periodogram from the seed's f_min = 1 Hz);
3. the whole plate's PSD predicted from its corner sub-plate of half the side
   (its own coherence, open; lid=True, periodic) over the measured one, in
   half-decade bands 10 Hz - 10 kHz, beside P_sc's prediction from the same
   sub-plate; and, on plates larger than 8 d, from its 8 d corner, in tenth-decade
   bins (issue #24's validation);
4. each plate's PSD predicted from a run of another seed or plate size over
   a bed of the same height at an inertial number within 1.5x (with the lid's plate-wide part, periodic; without it; P_sc);

and writes ``docs/validation/upscaling.png`` (Lambda A against A: measured,
P_sc and the model, with the field extrapolation; A_c(f) at 4 m^2).
Files ending ``.partial.nc`` (runs in progress) are never opened; with a
``sweep.json`` beside them only runs marked finished are read.

Each run's analysis (seconds for an 8 d plate, more for a 40 d one: the 48 runs of
2026-12-22 took about 8 minutes beside the DEM campaign) is kept in ``--cache`` (default
``~/.cache/basalseis/coherence``), keyed by the run file (path, size, modification time),
``--segment``, ``--blocks`` and the source of this script and of the library modules it calls, and written as soon as the run is done: a rerun after new runs
land, or after a stop, analyses only what is new. ``--no-cache`` analyses everything afresh.
"""
import argparse
import datetime
import functools
import hashlib
import json
import math
import os
import pickle
import platform
import sys
from pathlib import Path

import numpy as np
import scipy.signal
import xarray as xr

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from basalseis.analysis import records, rheology, upscale  # noqa: E402

FIGURE = ROOT / "docs/validation/upscaling.png"
BANDS = [(10 ** (k / 2), 10 ** ((k + 1) / 2)) for k in range(2, 8)]  # 10 Hz - 10 kHz, half decades
FIELD_AREA = 4.0  # m^2, the footprint
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "basalseis" / "coherence"


def finished_runs(paths):
    """Run files (Path) of the given stores or files, finished ones only."""
    out = []
    for p in map(Path, paths):
        if p.is_file():
            if not p.name.endswith(".partial.nc"):
                out.append(p)
            continue
        status = {}
        if (p / "sweep.json").exists():
            runs = json.loads((p / "sweep.json").read_text()).get("runs", {})
            status = {v["file"]: v.get("status") for v in runs.values()}
        for f in sorted(p.glob("*.nc")):
            if f.name.endswith(".partial.nc") or (status and status.get(f.name) != "finished"):
                continue
            out.append(f)
    return out


def band_sum(f, p, lo, hi):
    sel = (f >= lo) & (f < hi)
    return p[sel].sum() if sel.any() else np.nan


def welch(x, fs, nperseg):
    """Welch PSD (N^2/Hz) along the last axis, Hann, half-overlapping, 0 Hz dropped."""
    f, p = scipy.signal.welch(x, fs=fs, nperseg=nperseg, noverlap=nperseg // 2, axis=-1)
    return f[1:], p[..., 1:]


def analyse(path, segment, blocks):
    ds = xr.open_dataset(path)
    d = float(ds.attrs["diameter"])
    fs = float(records.sampling_rate_of(ds.attrs))  # either name: records of earlier releases
    size = int(np.atleast_1d(ds.attrs["size"])[0])
    nx = int(ds.sizes["tile_x"])
    nperseg = int(round(segment * fs))
    tiles = ds["force_tiles"].sel(component="y").transpose("time", "tile_x", "tile_z").values
    inertial = float(rheology.rheology(ds)["inertial_number"])
    coh = upscale.tile_coherence(ds, segment_duration=segment, blocks=blocks)
    model = upscale.fit_coherence(coh, bins_per_decade=2, fmin=10.0)
    f = coh["frequency"].values
    df = f[1] - f[0]
    tile_area = coh.attrs["tile_area"]
    mean_tile = tiles.mean()
    row = {"run": path.stem, "size": size, "height": float(ds.attrs["height"]), "seed": int(ds.attrs["seed"]),
           "I": inertial,
           # a chute has no wall velocity: its angle names it (scenes/sweeps/chute_coherence.toml)
           "V": float(ds.attrs.get("wall_velocity", np.nan)), "angle": float(ds.attrs.get("angle", np.nan)),
           "tiles": nx, "d": d, "coh": coh, "model": model}
    # 1. coherence and A_c in bands
    field = upscale.footprint_psd(coh, FIELD_AREA, model=model, lid=False)
    bands = []
    for lo, hi in BANDS:
        sel = (f >= lo) & (f < hi)
        msel = (model["frequency"].values >= lo) & (model["frequency"].values < hi)
        if not sel.any():
            continue
        m = model.isel(frequency=np.flatnonzero(msel)[0])
        bands.append(dict(lo=lo, hi=hi, rho_x=coh["coherence"].values[1, 0, sel].mean(),
                          rho_z=coh["coherence"].values[0, 1, sel].mean(),
                          err=coh["coherence_error"].values[1, 0, sel].mean() / math.sqrt(sel.sum()),
                          c=float(m["plate_coherence"]), a=float(m["bed_coherence"]),
                          lx=float(m["correlation_length_x_diameters"]),
                          lz=float(m["correlation_length_z_diameters"]),
                          ac=(field["power"].values[sel].sum() / field["power_uncorrelated"].values[sel].sum()
                              * tile_area / d ** 2)))
    row["bands"] = bands
    row["field_ac"] = field["correlation_area_grains"].values
    # 2. Lambda A / d^2 against sub-plate area
    sizes = []
    for k in range(1, nx + 1):
        nb = nx // k
        block = tiles[:, : nb * k, : nb * k].reshape(-1, nb, k, nb, k).sum(axis=(2, 4))
        fb, pb = welch(np.moveaxis(block, 0, -1), fs, nperseg)
        area = k * k * tile_area
        n_tiles = k * k
        lam_measured = np.mean(pb.sum(axis=-1) * (fb[1] - fb[0]) / block.mean(axis=0) ** 2)
        periodic = k == nx
        model_psd = upscale.footprint_psd(coh, area, model=model, lid=True, periodic=periodic)["power"].values
        lam_model = model_psd.sum() * df / (n_tiles * mean_tile) ** 2
        sizes.append(dict(k=k, area=area / d ** 2, measured=lam_measured * area / d ** 2,
                          model=lam_model * area / d ** 2))
    lam_tile = coh["tile_psd"].values.sum() * df / mean_tile ** 2
    seed_way = upscale.plate_size_effect(ds)  # periodogram, f_min = 1 Hz to Nyquist
    seed_lam_area = seed_way["fluctuation"].values * seed_way["area"].values / d ** 2
    for s in sizes:
        s["psc"] = lam_tile * tile_area / d ** 2
        s["seed_way"] = seed_lam_area[s["k"] - 1]
    row["sizes"] = sizes
    row["mean_tile"] = mean_tile
    # model / field extrapolation of Lambda A beyond the plate
    areas = np.logspace(np.log10(tile_area), np.log10(FIELD_AREA), 40)
    row["extrapolation"] = {
        lid: np.array([upscale.footprint_psd(coh, a, model=model, lid=lid)["power"].values.sum() * df
                       / (a / tile_area * mean_tile) ** 2 * a / d ** 2 for a in areas])
        for lid in (True, False)}
    row["extrapolation_area"] = areas / d ** 2
    # 3. whole plate from its corner sub-plate of half the side
    half = nx // 2
    sub = ds.isel(tile_x=slice(0, half), tile_z=slice(0, half))
    sub_coh = upscale.tile_coherence(sub, segment_duration=segment, blocks=blocks)
    plate_area = nx * nx * tile_area
    pred = upscale.footprint_psd(sub_coh, plate_area, lid=True, periodic=True)
    pred_open = upscale.footprint_psd(sub_coh, plate_area, lid=True)
    fw, p_plate = welch(tiles.sum(axis=(1, 2)), fs, nperseg)
    _, p_sub = welch(tiles[:, :half, :half].sum(axis=(1, 2)), fs, nperseg)
    ratio = plate_area / (half * half * tile_area)
    row["validation"] = [dict(lo=lo, hi=hi,
                              model=band_sum(f, pred["power"].values, lo, hi) / band_sum(fw, p_plate, lo, hi),
                              model_open=band_sum(f, pred_open["power"].values, lo, hi)
                              / band_sum(fw, p_plate, lo, hi),
                              psc=ratio * band_sum(fw, p_sub, lo, hi) / band_sum(fw, p_plate, lo, hi))
                         for lo, hi in BANDS if ((f >= lo) & (f < hi)).any()]
    row["sub_size"] = size // 2
    # 3b. whole plate from an 8 d corner sub-plate (4 x 4 tiles of 2 d), per tenth-decade bin
    row["corner8"] = None
    k8 = int(round(8 * d / math.sqrt(tile_area)))
    if nx > k8 >= 2:
        sub8 = ds.isel(tile_x=slice(0, k8), tile_z=slice(0, k8))
        coh8 = upscale.tile_coherence(sub8, segment_duration=segment, blocks=blocks)
        pred8 = upscale.footprint_psd(coh8, plate_area, lid=True, periodic=True)["power"].values
        edges = 10 ** (1 + np.arange(31) / 10)  # 10 Hz - 10 kHz, 10 bins a decade
        ratios = []
        for lo, hi in zip(edges[:-1], edges[1:]):
            n_bins = int(((f >= lo) & (f < hi)).sum())
            if n_bins:
                ratios.append((lo, hi, n_bins, band_sum(f, pred8, lo, hi) / band_sum(fw, p_plate, lo, hi)))
        row["corner8"] = dict(side=k8 * math.sqrt(tile_area) / d, ratios=ratios,
                              segments=int(coh8.attrs.get("segments", 0)))
    row["plate_psd"] = (fw, p_plate)
    row["plate_area"] = plate_area
    ds.close()
    return row


def _cache_key(path, segment, blocks):
    """Hex digest naming one run's analysis: the file's identity and the code that analyses it."""
    st = Path(path).stat()
    h = hashlib.sha256()
    h.update(f"{Path(path).resolve()}|{st.st_size}|{st.st_mtime_ns}|{segment!r}|{blocks!r}".encode())
    h.update(_code_digest())
    return h.hexdigest()[:32]


@functools.lru_cache(maxsize=None)
def _code_digest():
    """Digest of this script (``analyse`` and its helpers) and of the library modules it
    calls, read once per process (a file edited while a rerun goes on does not change that
    rerun's keys)."""
    h = hashlib.sha256(Path(__file__).read_bytes())
    for module in (records, rheology, upscale):
        h.update(Path(module.__file__).read_bytes())
    return h.digest()


def analyse_cached(path, segment, blocks, cache=CACHE):
    """:func:`analyse` through the cache folder ``cache`` (None: no cache)."""
    if cache is None:
        return analyse(path, segment, blocks)
    file = Path(cache) / f"{Path(path).stem}-{_cache_key(path, segment, blocks)}.pickle"
    if file.exists():
        with open(file, "rb") as fh:
            return pickle.load(fh)
    row = analyse(path, segment, blocks)
    file.parent.mkdir(parents=True, exist_ok=True)
    tmp = file.with_suffix(".tmp")
    with open(tmp, "wb") as fh:
        pickle.dump(row, fh, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(tmp, file)
    return row


def cross_plate(rows):
    """Each plate's PSD predicted from another seed or plate size, same bed, I within 1.5x (predicted / measured).

    ``big`` is the plate predicted, ``small`` the run whose coherence predicts it (either may be larger).
    """
    out = []
    for big in rows:
        for small in rows:
            if (small["run"] == big["run"] or small["height"] != big["height"]
                    or (small["size"] == big["size"] and small["seed"] == big["seed"])
                    or abs(math.log(small["I"] / big["I"])) > math.log(1.5)):
                continue
            f = small["coh"]["frequency"].values
            fw, p_plate = big["plate_psd"]
            for lid in (True, False):
                pred = upscale.footprint_psd(small["coh"], big["plate_area"], model=small["model"], lid=lid,
                                             periodic=lid)
                out.append(dict(big=big, small=small, lid=lid, values={
                    (lo, hi): band_sum(f, pred["power"].values, lo, hi) / band_sum(fw, p_plate, lo, hi)
                    for lo, hi in BANDS if ((f >= lo) & (f < hi)).any()}))
            psc = upscale.footprint_psd(small["coh"], big["plate_area"], method="uncorrelated")
            out.append(dict(big=big, small=small, lid=None, values={
                (lo, hi): band_sum(f, psc["power"].values, lo, hi) / band_sum(fw, p_plate, lo, hi)
                for lo, hi in BANDS if ((f >= lo) & (f < hi)).any()}))
    return out


def band_label(lo, hi):
    def fmt(x):
        return f"{x / 1000:.3g} kHz" if x >= 1000 else f"{x:.3g} Hz"
    return f"{fmt(lo)}-{fmt(hi)}"


def tables(rows):
    out = ["### Coherence, model and A_c(4 m^2) per half-decade band", "",
           "| run | plate (d) | seed | I | band | rho(2 d, 0) | rho(0, 2 d) | +- | c | a | l_x (d) | l_z (d) "
           "| A_c field (d^2) |", "|" + "---|" * 13]
    for r in rows:
        for b in r["bands"]:
            out.append(f"| {r['run']} | {r['size']} | {r['seed']} | {r['I']:.3f} | {band_label(b['lo'], b['hi'])} "
                       f"| {b['rho_x']:+.3f} | {b['rho_z']:+.3f} | {b['err']:.3f} | {b['c']:+.3f} | {b['a']:.3f} "
                       f"| {b['lx']:.2f} | {b['lz']:.2f} | {b['ac']:.2f} |")
    out += ["", "### Lambda A / d^2 against (sub-)plate area A / d^2", "",
            "| run | plate (d) | seed | I | A / d^2 | measured | P_sc | model (lid) | measured / P_sc "
            "| from 1 Hz (plate_size_effect) |",
            "|" + "---|" * 10]
    for r in rows:
        for s in r["sizes"]:
            out.append(f"| {r['run']} | {r['size']} | {r['seed']} | {r['I']:.3f} | {s['area']:.0f} "
                       f"| {s['measured']:.4f} | {s['psc']:.4f} | {s['model']:.4f} "
                       f"| {s['measured'] / s['psc']:.2f} | {s['seed_way']:.4f} |")
    out += ["", "### Whole plate predicted from its corner sub-plate of half the side (predicted / measured)", "",
            "| run | plate (d) | sub-plate (d) | seed | I | method | " + " | ".join(
                band_label(*b) for b in BANDS) + " |", "|" + "---|" * (6 + len(BANDS))]
    for r in rows:
        for key, name in (("model", "coherence"), ("psc", "P_sc")):
            values = {(v["lo"], v["hi"]): v[key] for v in r["validation"]}
            cells = " | ".join(f"{values[b]:.2f}" if b in values else "-" for b in BANDS)
            out.append(f"| {r['run']} | {r['size']} | {r['sub_size']} | {r['seed']} | {r['I']:.3f} | {name} "
                       f"| {cells} |")
    corner = [r for r in rows if r["corner8"]]
    if corner:
        out += ["", "### Whole plate predicted from an 8 d corner sub-plate, per tenth-decade bin (predicted / measured)",
                "", "Bins of 10 Hz-10 kHz that hold at least one Welch frequency; \"within 20 %\" counts them.", "",
                "| run | plate (d) | seed | I | bins | within 20 % | 10-100 Hz | 100 Hz-1 kHz | 1-10 kHz |",
                "|" + "---|" * 9]
        for r in corner:
            ratios = r["corner8"]["ratios"]
            within = sum(abs(q - 1.0) <= 0.2 for *_, q in ratios)

            def span(lo, hi):
                q = [v for a, b, _, v in ratios if a >= lo * 0.999 and b <= hi * 1.001]
                return f"{min(q):.2f}-{max(q):.2f} ({len(q)})" if q else "-"
            out.append(f"| {r['run']} | {r['size']} | {r['seed']} | {r['I']:.3f} | {len(ratios)} | {within} "
                       f"| {span(10, 100)} | {span(100, 1000)} | {span(1000, 10000)} |")
    pairs = cross_plate(rows)
    if pairs:
        out += ["", "### A plate predicted from another run's coherence (another seed or plate size, same bed, "
                "I within 1.5x; predicted / measured)", "",
                "| plate x bed (d), run | from plate x bed (d), run | I | I (from) | method | " + " | ".join(
                    band_label(*b) for b in BANDS) + " |", "|" + "---|" * (5 + len(BANDS))]
        for c in pairs:
            name = {True: "coherence, lid", False: "coherence, field (no lid)", None: "P_sc"}[c["lid"]]
            cells = " | ".join(f"{c['values'][b]:.2f}" if b in c["values"] else "-" for b in BANDS)
            out.append(f"| {c['big']['size']} x {c['big']['height']:g}, {c['big']['run']} "
                       f"| {c['small']['size']} x {c['small']['height']:g}, {c['small']['run']} "
                       f"| {c['big']['I']:.3f} | {c['small']['I']:.3f} | {name} | {cells} |")
    return "\n".join(out)


def figure(rows, path):
    """Two panels, coloured by I (one colour bar): Lambda A / d^2 against A on the
    largest plates (one legend entry per run), and A_c(f) of a 4 m^2 field
    footprint on every plate (line style by plate size)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 5.0))
    order = sorted(rows, key=lambda r: r["I"])
    # plasma without its palest yellow, which vanishes on white
    shown = matplotlib.colors.ListedColormap(plt.get_cmap("plasma")(np.linspace(0.0, 0.85, 256)))
    logs = np.log10([r["I"] for r in order])
    norm = matplotlib.colors.Normalize(logs.min(), max(logs.max(), logs.min() + 1e-9))

    def colour(r):
        return shown(norm(np.log10(r["I"])))

    biggest = max(r["size"] for r in rows)
    for r in (r for r in order if r["size"] == biggest):
        area = [s["area"] for s in r["sizes"]]
        ax.plot(area, [s["measured"] for s in r["sizes"]], "o", color=colour(r), ls="none",
                label=f"seed {r['seed']}, I = {r['I']:.3f}")
        ax.plot(area, [s["model"] for s in r["sizes"]], "-", color=colour(r), lw=1.2)
        ax.axhline(r["sizes"][0]["psc"], color=colour(r), ls=":", lw=0.9)
        ax.plot(r["extrapolation_area"], r["extrapolation"][False], "--", color=colour(r), lw=0.9)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("footprint area A / d^2 [1]")
    ax.set_ylabel("Lambda A / d^2 [1]")
    ax.set_title(f"{biggest} d plates. markers: measured; solid: coherence sum (lid);\n"
                 "dotted: P_sc; dashed: field model (no lid), extrapolated", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", title="run", title_fontsize=7)
    styles = {8: (":", 0.8), 16: ("-", 1.4), 24: ("-.", 1.4), 40: ("-", 2.6)}
    for r in order:
        ls, lw = styles.get(r["size"], ("--", 1.0))
        bx.semilogx(r["coh"]["frequency"].values, r["field_ac"], color=colour(r), ls=ls, lw=lw)
    bx.axhline(4.0, color="k", lw=0.6, ls=":")
    bx.set_xlim(10, 5e4)
    bx.set_yscale("log")
    bx.set_xlabel("frequency [Hz]")
    bx.set_ylabel("A_c of a 4 m^2 field footprint / d^2 [1]")
    bx.set_title("effective correlation area, lid removed\n(black dotted: one 2 d tile, P_sc)", fontsize=9)
    sizes = sorted({r["size"] for r in rows})
    handles = [Line2D([], [], color="0.3", ls=ls, lw=lw) for ls, lw in (styles.get(s, ("--", 1.0)) for s in sizes)]
    bx.legend(handles, [f"{s} d plate" for s in sizes], fontsize=7, loc="upper right")
    bar = fig.colorbar(matplotlib.cm.ScalarMappable(norm=norm, cmap=shown), ax=[ax, bx], pad=0.01,
                       fraction=0.03)
    bar.set_label("log10 I (coarse-grained) [1]")
    fig.savefig(path, dpi=110, bbox_inches="tight")


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stores", nargs="+", help="sweep store folders or run .nc files")
    parser.add_argument("--segment", type=float, default=0.04, help="Welch segment (s); default 0.04")
    parser.add_argument("--blocks", type=int, default=5, help="record blocks for the errors; default 5")
    parser.add_argument("--figure", type=Path, default=FIGURE)
    parser.add_argument("--cache", type=Path, default=CACHE,
                        help=f"folder of the per-run analyses; default {CACHE}")
    parser.add_argument("--no-cache", action="store_true", help="analyse every run afresh, keep nothing")
    args = parser.parse_args(argv)
    paths = finished_runs(args.stores)
    if not paths:
        parser.error("no finished run in the given stores")
    cache = None if args.no_cache else args.cache
    rows = []
    for k, p in enumerate(paths, 1):
        rows.append(analyse_cached(p, args.segment, args.blocks, cache))
        print(f"coherence: {k} of {len(paths)} runs analysed ({p.name})", file=sys.stderr, flush=True)
    rows.sort(key=lambda r: (r["size"], r["I"], r["seed"]))
    print(tables(rows))
    figure(rows, args.figure)
    stamp = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    print(f"\n{len(rows)} runs; {platform.node()} ({platform.processor() or platform.machine()}), {stamp}; "
          f"figure {args.figure.relative_to(ROOT) if args.figure.is_relative_to(ROOT) else args.figure}")


if __name__ == "__main__":
    main()
