"""How far the shipped table's 0.5 mm rows sit from its 5 mm rows at equal I.

Usage::

    python benchmarks/table_size_offset.py [--table path/to/regime_table.nc]

The shear-cell rows of the regime table (``basalseis/data/regime_table.nc``
unless ``--table``) are fitted by least squares, in log10, with a quadratic
trend in log10 I shared by both grain sizes plus an offset for the 0.5 mm
rows (so the trend is the 5 mm rows' and the offset is the 0.5 mm rows'
distance from it):

    log10 y = a + b log10 I + c (log10 I)^2 + s [d = 0.5 mm]

for y = Lambda (``fluctuation``) and y = f_mean tau_p
(``scaled_mean_frequency``).  It prints 10^s (the factor by which the small
grains' rows sit above the 5 mm rows' trend) with its one-standard-error
range (from the residual scatter), the residual scatter, and the
ratio of the bed's weight to the confining pressure for each size (from the
plate's mean force, ``mean_force / plate_area - pressure``), a candidate
cause of the offset in Lambda: the plate's mean force, which normalises
Lambda, holds the bed's weight, which is 15 % of the confining pressure for
5 mm grains and 1.5 % for 0.5 mm.
"""
import argparse

import numpy as np
import xarray as xr


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--table", default=None)
    args = ap.parse_args(argv)
    if args.table is None:
        from importlib import resources
        args.table = str(resources.files("basalseis") / "data" / "regime_table.nc")
    with xr.open_dataset(args.table) as ds:
        cells = ds.where(ds.scene == "shear_cell", drop=True).load()
    inertial = cells.inertial_number.values
    small = cells.diameter.values < 1e-3
    x = np.log10(inertial)
    design = np.c_[np.ones_like(x), x, x * x, small.astype(float)]
    print(f"{len(x)} shear-cell rows ({small.sum()} of 0.5 mm grains), I = "
          f"{inertial.min():.2g} to {inertial.max():.2g}\n")
    print("| quantity | 0.5 mm rows / 5 mm trend | its 1-sigma range | residual scatter "
          "(decade) |")
    print("|---|---:|---:|---:|")
    for name, var in (("Lambda", "fluctuation"), ("f_mean tau_p", "scaled_mean_frequency")):
        y = np.log10(cells[var].values)
        coef, *_ = np.linalg.lstsq(design, y, rcond=None)
        resid = y - design @ coef
        scatter = resid.std(ddof=design.shape[1])
        se = scatter * np.sqrt(np.linalg.inv(design.T @ design)[3, 3])
        print(f"| {name} | {10 ** coef[3]:.3f} | {10 ** (coef[3] - se):.3f} to "
              f"{10 ** (coef[3] + se):.3f} | {scatter:.3f} |")
    weight = cells.mean_force.values / cells.plate_area.values - cells.pressure.values
    for label, mask in (("5 mm", ~small), ("0.5 mm", small)):
        ratio = weight[mask] / cells.pressure.values[mask]
        print(f"\nbed weight / confining pressure, {label}: {np.median(ratio):.3f} "
              f"(rows {ratio.min():.3f} to {ratio.max():.3f})", end="")
    print()


if __name__ == "__main__":
    main()
