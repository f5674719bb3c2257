"""The linear calibration of one measurement file as a scientist would script it, for
comparing fluxcamp's speed with the tools people use: read the CSV (pandas or polars), find
the blocks of constant field, drop the settle time, fit B^c = Φ B^r − Σ b_k τ^k by least
squares (numpy), and print Φ and the residual extremes.

    python3 scripts/peers/linear_fit.py pandas FILE
    python3 scripts/peers/linear_fit.py polars FILE

Position 1 (R_nom = I), trend order 2, settle 2 s, step tolerance 0.5 nT: what
`fluxcamp analyse linear FILE --mapping X_m=X_c,Y_m=Y_c,Z_m=Z_c` computes.
"""

import sys

import numpy as np

COLUMNS = ["t", "fld_x", "fld_y", "fld_z", "raw_x", "raw_y", "raw_z"]


def read(reader, path):
    if reader == "pandas":
        import pandas as pd

        frame = pd.read_csv(path, comment="#", usecols=COLUMNS)
        return [frame[c].to_numpy() for c in COLUMNS]
    import polars as pl

    frame = pl.read_csv(path, comment_prefix="#", columns=COLUMNS)
    return [frame[c].to_numpy() for c in COLUMNS]


def main():
    reader, path = sys.argv[1], sys.argv[2]
    t, fx, fy, fz, rx, ry, rz = read(reader, path)
    field = np.column_stack([fx, fy, fz])
    raw = np.column_stack([rx, ry, rz])
    change = np.r_[True, np.any(np.abs(np.diff(field, axis=0)) > 0.5, axis=1)]
    starts = np.flatnonzero(change)
    block = np.cumsum(change) - 1
    used = t >= t[starts][block] + 2.0
    t, field, raw = t[used], field[used], raw[used]
    centre, half = 0.5 * (t[0] + t[-1]), 0.5 * (t[-1] - t[0])
    tau = (t - centre) / half
    design = np.column_stack([raw, np.ones_like(tau), tau, tau * tau])
    solution, *_ = np.linalg.lstsq(design, field, rcond=None)
    residual = field - design @ solution
    print("Phi^T rows:", solution[:3])
    print("residual std", residual.std(axis=0, ddof=1))
    print("residual max", residual.max(axis=0), "min", residual.min(axis=0))


main()
