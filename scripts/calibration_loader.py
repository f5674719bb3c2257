#!/usr/bin/env python3
"""A loader of fluxcamp's calibration files, written from docs/calibration-files.md alone, with
numpy and the standard library's tomllib: what a mission's ground software would write to load
them. It applies a linear step's file (`fluxcamp-linear/1`) or the instrument calibration
(`fluxcamp-calibration/1`, or one part of a `fluxcamp-calibration-set/1`) to raw samples, and
checks the known answers (`test_vectors`) every such file carries.

    calibration_loader.py check FILE...
        every test vector of every file that has them, to 1e-12 relative to the field;
        prints one line per file and exits 1 if any fails
    calibration_loader.py apply CALIBRATION MEASUREMENT.csv [--part SENSOR/RANGE]
        the calibrated field of every sample, as `t,b_x,b_y,b_z` on standard output

It holds no logic of fluxcamp's own: every formula below is the one the document states.
"""

import csv
import sys
import tomllib

import numpy as np

# A known answer holds when each component is within this of the answer, relative to the
# answer's magnitude (the answers are fields of about 10 000 nT).
TOLERANCE = 1e-12


def polynomial(coefficients, x):
    """Σ_k c_k x^k, coefficients ascending."""
    return sum(c * x**k for k, c in enumerate(coefficients))


def conversions(document, part):
    """nT per count of each raw axis: the part's own, else the file's provenance."""
    if part is not None and "conversion_nt_per_count" in part:
        return np.array(part["conversion_nt_per_count"], dtype=float)
    return np.full(3, float(document["provenance"]["conversion_nt_per_count"]))


def linear_field(document, t_s, raw):
    """B^c = Φ (B^r − B^or(t)), B^r = counts × conversion, B^or(t) = Σ_k b_k τ^k with
    τ = (t − time_centre_s) / time_half_span_s."""
    parameters = document["parameters"]
    phi = np.array(parameters["phi"], dtype=float)
    trend = parameters["b_or_trend"]
    tau = (t_s - trend["time_centre_s"]) / trend["time_half_span_s"]
    b_or = sum(
        np.array(b, dtype=float) * tau**k for k, b in enumerate(trend["coefficients_ent"])
    )
    b_r = np.asarray(raw, dtype=float) * conversions(document, document.get("part"))
    return phi @ (b_r - b_or)


def omega(xi_deg):
    """ω = (Qᵀ)⁻¹, Q = [[1, cos ξ_xy, cos ξ_xz], [0, sin ξ_xy, q23], [0, 0, √(sin² ξ_xz − q23²)]]
    with q23 = (cos ξ_yz − cos ξ_xy cos ξ_xz) / sin ξ_xy."""
    xy, xz, yz = np.radians(xi_deg)
    q23 = (np.cos(yz) - np.cos(xy) * np.cos(xz)) / np.sin(xy)
    q = np.array(
        [
            [1.0, np.cos(xy), np.cos(xz)],
            [0.0, np.sin(xy), q23],
            [0.0, 0.0, np.sqrt(np.sin(xz) ** 2 - q23**2)],
        ]
    )
    return np.linalg.inv(q.T)


def instrument_field(calibration, t_c, raw):
    """B = R_nom ρ₀ ω(ξ(T)) σ(T) (B^r − B_off(T)), each polynomial per axis in T."""
    at = lambda table: np.array(  # noqa: E731
        [polynomial(c, t_c) for c in calibration[table]["coefficients"]]
    )
    sigma, xi, offset = at("sensitivity"), at("misalignment_deg"), at("offset_ent")
    rotation = calibration["rotation"]
    mounting = np.array(rotation["r_nom"], dtype=float) @ np.array(rotation["rho"], dtype=float)
    b_r = np.asarray(raw, dtype=float) * conversions(calibration, calibration.get("part"))
    return mounting @ omega(xi) @ np.diag(sigma) @ (b_r - offset)


def calibrations(document):
    """(label, calibration, kind) of every calibration a file holds that calibrates samples."""
    kind = document.get("format", "")
    if kind.startswith("fluxcamp-linear/"):
        return [("", document, "linear")]
    if kind.startswith("fluxcamp-calibration-set/"):
        return [(name, part, "instrument") for name, part in document["parts"].items()]
    if kind.startswith("fluxcamp-calibration/"):
        return [("", document, "instrument")]
    return []


def field(calibration, kind, vector_or_sample):
    if kind == "linear":
        return linear_field(calibration, vector_or_sample["t_s"], vector_or_sample["raw"])
    return instrument_field(
        calibration, vector_or_sample["temperature_c"], vector_or_sample["raw"]
    )


def check(paths):
    failed = 0
    for path in paths:
        with open(path, "rb") as f:
            document = tomllib.load(f)
        held = 0
        for label, calibration, kind in calibrations(document):
            vectors = calibration.get("test_vectors", [])
            if not vectors:
                print(f"{path} {label}: FAIL: no test vectors")
                failed += 1
            for vector in vectors:
                got = field(calibration, kind, vector)
                want = np.array(vector["b_nt"], dtype=float)
                scale = max(np.linalg.norm(want), 1.0)
                if np.max(np.abs(got - want)) > TOLERANCE * scale:
                    print(f"{path} {label}: FAIL: {vector} gives {got.tolist()}")
                    failed += 1
                else:
                    held += 1
        print(f"{path}: {held} test vectors hold")
    return 1 if failed else 0


def apply(calibration_path, measurement_path, part_name):
    with open(calibration_path, "rb") as f:
        document = tomllib.load(f)
    found = calibrations(document)
    if part_name is not None:
        found = [c for c in found if c[0] == part_name]
    if len(found) != 1:
        sys.exit(f"{calibration_path}: choose one calibration of {[c[0] for c in found]}")
    _, calibration, kind = found[0]
    # A part of several names its columns: `raw` x, y, z and the sensor `temperature`.
    named = (calibration.get("part") or {}).get("columns") or {}
    columns = named.get("raw", ["raw_x", "raw_y", "raw_z"])
    temperature = named.get("temperature", "t_sensor")
    with open(measurement_path, newline="") as f:
        rows = csv.DictReader(line for line in f if not line.startswith("#"))
        out = csv.writer(sys.stdout, lineterminator="\n")
        out.writerow(["t", "b_x", "b_y", "b_z"])
        for row in rows:
            sample = {
                "t_s": float(row["t"]),
                "temperature_c": float(row[temperature]),
                "raw": [float(row[c]) for c in columns],
            }
            b = field(calibration, kind, sample)
            out.writerow([row["t"], *(repr(float(x)) for x in b)])
    return 0


def main(argv):
    if len(argv) >= 2 and argv[0] == "check":
        return check(argv[1:])
    if len(argv) in (3, 5) and argv[0] == "apply":
        part = argv[4] if len(argv) == 5 and argv[3] == "--part" else None
        return apply(argv[1], argv[2], part)
    sys.exit(__doc__)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
