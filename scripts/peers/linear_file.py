"""Writes a long linear-calibration file for timing `fluxcamp analyse linear` against the
peers of linear_fit.py: ROWS rows at 10 Hz, blocks of constant field of 30 s, a raw output
of a known Φ with an offset, a slow trend and 0.05 enT of white noise, every value with 17
significant digits (about 170 bytes a row).

    python3 scripts/peers/linear_file.py OUT.csv [ROWS]    # ROWS defaults to 3 500 000
"""

import sys

import numpy as np


def main():
    path = sys.argv[1]
    n = int(sys.argv[2]) if len(sys.argv) > 2 else 3_500_000
    rng = np.random.default_rng(1)
    t = np.arange(n) * 0.1
    block = (t // 30).astype(int)
    levels = rng.uniform(-40000, 40000, size=(block.max() + 1, 3))
    field = levels[block]
    phi = np.array([[1.01, 0.002, -0.001], [0.001, 0.99, 0.003], [-0.002, 0.001, 1.02]])
    raw = np.linalg.solve(phi, field.T).T + 50 + 1e-4 * t[:, None] + rng.normal(0, 0.05, (n, 3))
    temperatures = np.column_stack([np.full(n, 20.123456789012345), np.full(n, 18.98765432101234)])
    with open(path, "w") as f:
        f.write("t,fld_x,fld_y,fld_z,raw_x,raw_y,raw_z,t_sensor,t_coil\n")
        np.savetxt(f, np.column_stack([t, field, raw, temperatures]), fmt="%.17g", delimiter=",")


if __name__ == "__main__":
    main()
