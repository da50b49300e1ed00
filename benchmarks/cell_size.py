"""The cell-size study of issue #23: which metrics converge with plate size and bed height.

Reads the finished runs of the study's sweep store (``scenes/sweeps/cell_size.toml``),
tabulates them with :func:`basalseis.regimes.table.build_table` (unsteady runs
kept and flagged), merges them into the committed rows file (rows of runs that
are no longer in the store, e.g. made on another machine, are kept), and
writes the figure and the Markdown table of ``docs/validation/cell_size.md``::

    basalseis sweep scenes/sweeps/cell_size.toml --store STORE     # the runs (resumable)
    python benchmarks/cell_size.py STORE                            # rows, figure, table
    python benchmarks/cell_size.py --run STORE     # both, leaving out runs whose rows are committed

The script must run under ``if __name__ == "__main__"`` (it does): ``--run`` starts a
LocalCluster.

Per run: the coarse-grained I, Lambda A / d^2 (Lambda from the seed's f_min to
Nyquist times the plate area in grain areas) with its random error from the
record's segments, f_mean tau_p, f_c tau_p, the PSD's log-log slope below
100 Hz, the strongest peak between 100 Hz and 10 kHz (the top plate's
compression mode on the bed: frequency, Q, prominence), mu, Phi, Theta, the
run-up strain and whether the run passed the stationarity test.  The
convergence summary gives, per target I, each geometry's seed mean against
the 40 d x 40 d x 20 d cell's, in units of the seed-to-seed scatter.
"""
import argparse
import math
import os
import sys
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
ROWS = ROOT / "docs/validation/data/cell_size.nc"
FIGURE = ROOT / "docs/validation/cell_size.png"
PAGE = ROOT / "docs/validation/cell_size.md"
SWEEP = ROOT / "scenes/sweeps/cell_size.toml"
#: The study's target global inertial numbers, V d / (H sqrt(P / rho_s)).
TARGETS = (0.3, 0.1, 0.03, 0.01, 0.003)
REFERENCE = (40, 20)   # the seed's cell: 40 d plate, 20 d bed
#: The geometry the regime table is rebuilt on (issue #23, item 3): 16 d plate, 20 d bed.
TABLE_GEOMETRY = (16, 20)


def global_inertial_number(rows):
    """V d / (H d sqrt(P / rho_s)) of each row (the sweep's target)."""
    return rows["wall_velocity"].values / (rows["height"].values
                                           * np.sqrt(rows["pressure"].values / rows["density"].values))


def target_of(inertial):
    """The study's target I nearest (in log) to each global I."""
    t = np.array(TARGETS)
    return t[np.argmin(np.abs(np.log(np.asarray(inertial)[:, None] / t[None, :])), axis=1)]


def merge(old, new):
    """Rows of ``new`` and those of ``old`` whose run is not in ``new``, on the union of frequency bins."""
    import xarray as xr

    if old is None:
        return new
    keep = [r for r in old["run"].values if r not in set(new["run"].values)]
    if not keep:
        return new
    old = old.sel(run=keep)
    for name in new.data_vars:  # variables added since the old rows were made: NaN there
        if name not in old.data_vars and new[name].dims == ("run",) and new[name].dtype.kind == "f":
            old[name] = ("run", np.full(old.sizes["run"], np.nan), new[name].attrs)
    common = [v for v in new.data_vars if v in old.data_vars]
    merged = xr.concat([new[common], old[common]], dim="run", join="outer", combine_attrs="override")
    merged.attrs["source"] = f"{new.attrs.get('source', '')} + earlier rows"
    return merged


def with_other_components(table, runs):
    """Add the slope below 100 Hz of the shear force F_x and of |F| to each row.

    The table's spectra are of F_y, the plate-normal force. For a bed periodic in x
    and z the low-frequency fluctuation of F_y is the bed's mass times the
    acceleration of its centre of mass (and the lid's), which makes F_y's spectrum
    rise as f^2 or faster below the bed's modes; F_x carries no such constraint. The
    seed's "total force" names no component, so both are measured.
    """
    from basalseis.analysis import records, spectra

    slope_x, slope_mag = [], []
    for rid in table["run"].values:
        ds = runs[str(rid)]
        fs = float(records.sampling_rate_of(ds.attrs))
        fx, fy, fz = (ds[f"force_{c}"].values for c in "xyz")
        slope_x.append(spectra.spectral_slope(fx, fs, fmax=100.0)[0])
        slope_mag.append(spectra.spectral_slope(np.sqrt(fx ** 2 + fy ** 2 + fz ** 2), fs, fmax=100.0)[0])
    table["low_frequency_slope_x"] = ("run", np.array(slope_x), {
        "units": "1", "long_name": "log-log slope of the F_x PSD from the lowest bin to 100 Hz"})
    table["low_frequency_slope_magnitude"] = ("run", np.array(slope_mag), {
        "units": "1", "long_name": "log-log slope of the |F| PSD from the lowest bin to 100 Hz"})
    return table


def table_rows(rows):
    """One dict per row, the study's columns."""
    out = []
    glob = global_inertial_number(rows)
    for i in range(rows.sizes["run"]):
        r = {k: rows[k].values[i] for k in rows.data_vars if rows[k].dims == ("run",)}
        d = float(r["diameter"])
        r["run"] = str(rows["run"].values[i])
        r["global_inertial_number"] = glob[i]
        r["target"] = float(target_of([glob[i]])[0])
        r["lambda_area"] = float(r["fluctuation"]) * float(r["plate_area"]) / d ** 2
        r["geometry"] = (int(round(float(r["size_x"]))), int(round(float(r["height"]))))
        out.append(r)
    out.sort(key=lambda r: (-r["target"], float(r["dt_factor"]) != 10.0, r["geometry"], int(r["seed"])))
    return out


def markdown(rows):
    """The per-run table of docs/validation/cell_size.md."""
    head = ("| I target | plate x bed (d) | dt_factor | seed | I (cg) | steady | run-up strain | Lambda A/d^2 "
            "| +- | f_mean tau_p | f_c tau_p | slope < 100 Hz | F_x slope < 100 Hz | peak (Hz) | Q | prominence | mu "
            "| Phi | Theta |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for r in table_rows(rows):
        lines.append(
            f"| {r['target']:g} | {r['geometry'][0]} x {r['geometry'][1]} | {float(r['dt_factor']):g} | "
            f"{int(r['seed'])} | {float(r['inertial_number']):.3g} | {'yes' if int(r['steady']) else 'no'} | "
            f"{float(r['runup_strain']):.1f} | {r['lambda_area']:.3g} | {100 * float(r['fluctuation_error']):.0f} % | "
            f"{float(r['scaled_mean_frequency']):.3g} | {float(r['scaled_corner_frequency']):.3g} | "
            f"{float(r['low_frequency_slope']):+.2f} | {float(r.get('low_frequency_slope_x', math.nan)):+.2f} | "
            f"{float(r['plate_mode_frequency']):.0f} | "
            f"{float(r['plate_mode_q']):.1f} | {float(r['plate_mode_prominence']):.0f} | "
            f"{float(r['effective_friction']):.3f} | {float(r['solid_fraction']):.3f} | "
            f"{float(r['dimensionless_temperature']):.2e} |")
    return "\n".join(lines)


METRICS = (("lambda_area", "Lambda A/d^2"), ("scaled_mean_frequency", "f_mean tau_p"),
           ("scaled_corner_frequency", "f_c tau_p"), ("low_frequency_slope", "slope < 100 Hz"),
           ("low_frequency_slope_x", "F_x slope < 100 Hz"),
           ("plate_mode_frequency", "peak (Hz)"), ("effective_friction", "mu"))


def convergence(rows):
    """Per target I and geometry: seed mean of each metric over the reference cell's, and the scatter.

    Only dt_factor-10 rows (the study's). ``ratio`` is mean / reference mean; ``sigma`` the
    difference of the means over the combined standard error of the two means (seed-to-seed
    standard deviation / sqrt(n); NaN with one seed on either side).
    """
    groups = {}
    for r in table_rows(rows):
        if float(r["dt_factor"]) != 10.0:
            continue
        groups.setdefault((r["target"], r["geometry"]), []).append(r)
    out = []
    for (target, geometry), members in sorted(groups.items(), key=lambda kv: (-kv[0][0], kv[0][1])):
        ref = groups.get((target, REFERENCE))
        line = {"target": target, "geometry": geometry, "n": len(members)}
        for key, _ in METRICS:
            values = np.array([float(m[key]) for m in members])
            mean = float(np.mean(values))
            sem = float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size > 1 else math.nan
            line[key] = mean
            if ref is None or geometry == REFERENCE:
                line[key + "_ratio"], line[key + "_sigma"] = math.nan, math.nan
                continue
            rv = np.array([float(m[key]) for m in ref])
            rmean = float(np.mean(rv))
            rsem = float(np.std(rv, ddof=1) / math.sqrt(rv.size)) if rv.size > 1 else math.nan
            line[key + "_ratio"] = mean / rmean if rmean else math.nan
            line[key + "_sigma"] = (mean - rmean) / math.hypot(sem, rsem)
        out.append(line)
    return out


def is_table_geometry(r):
    """Whether a row is of the geometry the table is rebuilt on (:data:`TABLE_GEOMETRY`, t_col/10)."""
    return r["geometry"] == TABLE_GEOMETRY and float(r["dt_factor"]) == 10.0


def provisional_table(rows, leave_out_seed=None):
    """The study's rows of :data:`TABLE_GEOMETRY` as a regime table (all of them: the rows
    at the I = 0.3 target are late start-up states, as in the shipped table), without the
    rows of seed ``leave_out_seed``."""
    keep = [i for i, r in enumerate(table_rows_unsorted(rows))
            if is_table_geometry(r) and (leave_out_seed is None or int(r["seed"]) != leave_out_seed)]
    return rows.isel(run=keep)


def table_rows_unsorted(rows):
    """:func:`table_rows` in the rows file's order."""
    order = {str(v): i for i, v in enumerate(rows["run"].values)}
    return sorted(table_rows(rows), key=lambda r: order[r["run"]])


def holdout(rows, provisional=False):
    """The inverse on each run held out of the table: I from Lambda and f_mean with the run's
    plate area (Lambda compared as Lambda A / d^2, seed Eq. P_sc), against the run's
    coarse-grained I.  The table is the shipped one (every run of the study differs from its
    rows in plate, bed, seed or time step), or with ``provisional`` the study's own
    :data:`TABLE_GEOMETRY` rows (:func:`provisional_table`): a run of another geometry is
    inferred from all of them, a run of that geometry from the other seed's rows only."""
    import basalseis
    from basalseis.analysis.upscale import UncorrelatedForcingWarning

    out = []
    tables = {}
    for r in table_rows(rows):
        table = None
        if provisional:
            seed = int(r["seed"]) if is_table_geometry(r) else None
            if seed not in tables:
                tables[seed] = provisional_table(rows, leave_out_seed=seed)
            table = tables[seed]
            if table.sizes["run"] < 2:
                continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", UncorrelatedForcingWarning)
            est = basalseis.infer_regime(fluctuation=float(r["fluctuation"]),
                                         mean_frequency=float(r["mean_frequency"]),
                                         diameter=float(r["diameter"]), kn=float(r["kn"]),
                                         density=float(r["density"]), footprint_area=float(r["plate_area"]),
                                         table=table)
        measured = float(r["inertial_number"])
        flags = [n for n in ("outside_table", "ambiguous", "undecidable") if getattr(est, n)]
        out.append({**r, "inferred": float(est.inertial_number), "ratio": float(est.inertial_number) / measured,
                    "regime_inferred": str(est.regime),
                    "regime_measured": basalseis.regimes.table.regime_of(measured), "flags": flags})
    return out


def holdout_markdown(rows, provisional=False):
    head = ("| I target | plate x bed (d) | dt_factor | seed | steady | I (cg) | I inferred | inferred / cg "
            "| regime (cg) | regime inferred | flags |")
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for h in holdout(rows, provisional):
        lines.append(f"| {h['target']:g} | {h['geometry'][0]} x {h['geometry'][1]} | {float(h['dt_factor']):g} | "
                     f"{int(h['seed'])} | {'yes' if int(h['steady']) else 'no'} | {float(h['inertial_number']):.3g} "
                     f"| {h['inferred']:.3g} | {h['ratio']:.2f} | {h['regime_measured']} | {h['regime_inferred']} | "
                     f"{', '.join(h['flags']) or '-'} |")
    if provisional:
        lines += ["", holdout_summary(holdout(rows, provisional))]
    return "\n".join(lines)


def holdout_summary(held):
    """One line per bed height: how many held-out runs are within a factor 2 and in the right regime."""
    out = []
    for bed in sorted({h["geometry"][1] for h in held}):
        sel = [h for h in held if h["geometry"][1] == bed]
        within = [h for h in sel if 0.5 <= h["ratio"] <= 2.0]
        right = [h for h in sel if h["regime_inferred"] == h["regime_measured"]]
        ratios = [h["ratio"] for h in sel]
        out.append(f"{bed} d beds: {len(within)} of {len(sel)} runs within a factor 2 "
                   f"(inferred / cg {min(ratios):.2f}-{max(ratios):.2f}), {len(right)} of {len(sel)} in the "
                   f"right regime.")
    return " ".join(out)


def convergence_markdown(rows):
    head = "| I target | plate x bed (d) | seeds | " + " | ".join(
        f"{label} (x ref, sigma)" for _, label in METRICS) + " |"
    lines = [head, "|" + "---|" * (head.count("|") - 1)]
    for line in convergence(rows):
        cells = []
        for key, _ in METRICS:
            ratio, sigma = line[key + "_ratio"], line[key + "_sigma"]
            value = f"{line[key]:.3g}"
            if math.isfinite(ratio):
                value += f" ({ratio:.2f}x" + (f", {sigma:+.1f}" if math.isfinite(sigma) else "") + ")"
            cells.append(value)
        lines.append(f"| {line['target']:g} | {line['geometry'][0]} x {line['geometry'][1]} | {line['n']} | "
                     + " | ".join(cells) + " |")
    return "\n".join(lines)


def figure(rows, path):
    """Metrics against the coarse-grained I, one marker per geometry."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    items = table_rows(rows)
    geometries = sorted({r["geometry"] for r in items})
    markers = dict(zip(geometries, "osD^v<>ph"))
    colours = dict(zip(geometries, plt.cm.viridis(np.linspace(0, 0.9, max(len(geometries), 1)))))
    fig, axes = plt.subplots(2, 4, figsize=(16, 7), constrained_layout=True)
    for ax in axes.flat[len(METRICS):]:
        ax.set_visible(False)
    for ax, (key, label) in zip(axes.flat, METRICS):
        for g in geometries:
            for dt in (10.0, 50.0):
                sel = [r for r in items if r["geometry"] == g and float(r["dt_factor"]) == dt]
                if not sel:
                    continue
                x = [float(r["inertial_number"]) for r in sel]
                y = [float(r[key]) for r in sel]
                steady = [bool(int(r["steady"])) for r in sel]
                name = f"{g[0]} d plate, {g[1]} d bed" + ("" if dt == 10.0 else ", dt t_col/50")
                face = [colours[g] if s else "none" for s in steady]
                ax.scatter(x, y, marker=markers[g], facecolors=face, edgecolors=colours[g],
                           s=40 if dt == 10.0 else 90, label=name, linewidths=1.2 if dt == 10.0 else 0.6)
        ax.set_xscale("log")
        if key in ("lambda_area", "scaled_mean_frequency", "scaled_corner_frequency", "plate_mode_frequency"):
            ax.set_yscale("log")
        ax.set_xlabel("coarse-grained I")
        ax.set_ylabel(label)
        ax.grid(True, which="both", alpha=0.3)
    handles, labels = axes.flat[0].get_legend_handles_labels()
    unique = dict(zip(labels, handles))
    fig.legend(unique.values(), unique.keys(), loc="outside lower center", ncol=4, fontsize=8)
    fig.suptitle("Cell-size study: dry 5 mm shear cells, P = 2000 Pa (open markers: not steady)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("stores", nargs="*", help="sweep stores of the study (finished runs are tabulated)")
    parser.add_argument("--rows", default=str(ROWS), help="rows file (netCDF), merged into and rewritten")
    parser.add_argument("--figure", default=str(FIGURE), help="figure (PNG)")
    parser.add_argument("--run", metavar="STORE",
                        help="run the study's sweep into STORE first (LocalCluster, --workers), leaving out the "
                             "runs whose rows are already in --rows (made on another machine)")
    parser.add_argument("--workers", type=int, default=2, help="LocalCluster workers for --run (default 2)")
    parser.add_argument("--sweep", default=str(SWEEP), help="the study's sweep file (for --run)")
    parser.add_argument("--page", default=str(PAGE),
                        help="Markdown page whose marked tables are rewritten ('' leaves it alone)")
    args = parser.parse_args(argv)

    import xarray as xr

    from basalseis.regimes import table as regime_table, sweep

    rows_path = Path(args.rows)
    # rows of earlier releases hold sample_rate: current_names makes it sampling_rate, so that merge keeps it
    old = regime_table.current_names(xr.load_dataset(rows_path)) if rows_path.exists() else None
    if args.run:
        run_missing(args.sweep, args.run, set() if old is None else set(map(str, old["run"].values)),
                    args.workers)
        args.stores = list(args.stores) + [args.run]
    rows = old
    for store in args.stores:
        finished = sweep.open_runs(store)
        if not finished:
            print(f"{store}: no finished run yet", file=sys.stderr)
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            new = regime_table.build_table(finished, include_unsteady=True, source=str(store))
            new = with_other_components(new, finished)
        rows = merge(rows, new)
    if rows is None:
        parser.error("no rows: give a store with finished runs, or an existing --rows file")
    if rows is not old:
        rows_path.parent.mkdir(parents=True, exist_ok=True)
        tmp = rows_path.with_suffix(".tmp.nc")
        rows.to_netcdf(tmp)
        tmp.replace(rows_path)
    figure(rows, Path(args.figure))
    tables = {"rows": markdown(rows), "convergence": convergence_markdown(rows), "holdout": holdout_markdown(rows),
              "holdout_16x20": holdout_markdown(rows, provisional=True)}
    if args.page:
        update_page(Path(args.page), tables, rows)
    for table in tables.values():
        print(table)
        print()


def run_missing(sweep_file, store, done, workers):
    """Run the sweep file's runs into ``store``, except those whose ids are in ``done``."""
    from basalseis.regimes import sweep

    settings = sweep.read_sweep(sweep_file)
    scenes = settings.pop("scenes")
    settings.pop("store")
    record = {k: v for k, v in settings.items() if k not in ("duration", "sampling_rate", "retries")}
    todo = [c for c in scenes if sweep.run_id(c, settings.get("duration", 1.0), settings.get("sampling_rate", 100e3),
                                              **record) not in done]
    print(f"{len(scenes) - len(todo)} of {len(scenes)} runs have rows already; running {len(todo)} into {store}",
          file=sys.stderr)
    if todo:
        sweep.sweep(todo, store, n_workers=workers, errors="warn", **settings)


def update_page(path, tables, rows):
    """Rewrite the text between ``<!-- BEGIN name -->`` and ``<!-- END name -->`` of each table."""
    import datetime
    import platform

    text = path.read_text()
    stamp = (f"*{rows.sizes['run']} runs; rebuilt {datetime.date.today().isoformat()} on "
             f"{platform.node() or 'this machine'} ({os.cpu_count()} cores) by "
             f"`python benchmarks/cell_size.py STORE`.*")
    for name, table in tables.items():
        begin, end = f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"
        if begin not in text or end not in text:
            continue
        head, rest = text.split(begin, 1)
        _, tail = rest.split(end, 1)
        text = f"{head}{begin}\n{stamp}\n\n{table}\n{end}{tail}"
    path.write_text(text)


if __name__ == "__main__":
    main()
