"""Cross-checks of fluxcamp's CDF with an independent implementation (cdflib, from PyPI).

    cdf_check.py product OUT.cdf OUT.csv START_UTC
        reads a CDF `fluxcamp apply` wrote and holds it to ISTP and to the CSV `apply` wrote
        of the same input: every required global and variable attribute present, the field, its
        1 sigma and the time bit for bit the CSV's, Epoch the file's start plus t in TT2000,
        and the quality flag the CSV's outside_validity.
    cdf_check.py to-cdf IN.csv OUT.cdf
        writes a measurement file as CDF with cdflib (one CDF_DOUBLE per column, position as
        CDF_INT4, metadata as global attributes), for fluxcamp to read.
"""

import sys

import cdflib
import numpy as np
from cdflib.cdfwrite import CDF

GLOBALS = [
    "Project", "Source_name", "Discipline", "Data_type", "Descriptor", "Data_version",
    "Logical_file_id", "Logical_source", "PI_name", "Parents", "Generation_date",
]
RECORD_VARYING = ["CATDESC", "FIELDNAM", "FILLVAL", "FORMAT", "UNITS", "VALIDMIN", "VALIDMAX",
                  "VAR_TYPE"]


def read_csv(path):
    """The metadata, header and columns (as float64, parsed from the shortest form)."""
    meta, lines = {}, []
    for line in open(path, encoding="utf-8"):
        if line.startswith("#"):
            key, _, value = line[1:].partition(":")
            meta[key.strip()] = value.strip()
        else:
            lines.append(line.rstrip("\n"))
    header = lines[0].split(",")
    rows = np.array([[float(x) for x in l.split(",")] for l in lines[1:] if l], dtype=np.float64)
    return meta, header, rows


def same_bits(a, b, what):
    a, b = np.ascontiguousarray(a, dtype=np.float64), np.ascontiguousarray(b, dtype=np.float64)
    assert a.shape == b.shape, f"{what}: shape {a.shape} against {b.shape}"
    differ = np.count_nonzero(a.view(np.uint64) != b.view(np.uint64))
    assert differ == 0, f"{what}: {differ} values differ in their bits"


def product(cdf_path, csv_path, start):
    c = cdflib.CDF(cdf_path)
    g = c.globalattsget()
    missing = [k for k in GLOBALS if k not in g or not all(str(x).strip() for x in g[k])]
    assert not missing, f"global attributes missing or empty: {missing}"
    names = c.cdf_info().zVariables
    for v in names:
        attrs, inq = c.varattsget(v), c.varinq(v)
        need = ["CATDESC", "FIELDNAM", "VAR_TYPE"]
        if inq.Rec_Vary:
            need += RECORD_VARYING + ([] if v == "Epoch" else ["DEPEND_0"])
        lacking = [a for a in need if a not in attrs]
        assert not lacking, f"variable {v} lacks {lacking}"
        if "DEPEND_0" in attrs:
            assert attrs["DEPEND_0"] in names, f"{v}: DEPEND_0 {attrs['DEPEND_0']} is no variable"
        for pointer in ("LABL_PTR_1", "DELTA_PLUS_VAR", "DELTA_MINUS_VAR"):
            if pointer in attrs:
                assert attrs[pointer] in names, f"{v}: {pointer} names no variable"
    assert c.varinq("Epoch").Data_Type_Description == "CDF_TIME_TT2000"
    _, header, rows = read_csv(csv_path)
    col = {h: i for i, h in enumerate(header)}
    t = c.varget("t")
    same_bits(t, rows[:, col["t"]], "t")
    b = c.varget("b")
    same_bits(b, rows[:, [col["b_x"], col["b_y"], col["b_z"]]], "b")
    checked = ["t", "b"]
    if "b_x_std" in col:
        attrs = c.varattsget("b")
        assert attrs["DELTA_PLUS_VAR"] == "b_std" and attrs["DELTA_MINUS_VAR"] == "b_std", attrs
        same_bits(c.varget("b_std"), rows[:, [col["b_x_std"], col["b_y_std"], col["b_z_std"]]],
                  "b_std")
        same_bits(c.varget("b_std_facility"),
                  rows[:, [col["b_x_std_facility"], col["b_y_std_facility"],
                           col["b_z_std_facility"]]], "b_std_facility")
        quality = c.varget("quality")
        assert np.array_equal(quality & 1, rows[:, col["outside_validity"]].astype(np.uint8)), \
            "quality bit 0 is not the CSV's outside_validity"
        checked += ["b_std", "b_std_facility", "quality"]
    else:
        assert "b_std" not in names and "DELTA_PLUS_VAR" not in c.varattsget("b")
    epoch = c.varget("Epoch").astype(np.int64)
    y, mo, d = (int(x) for x in start[:10].split("-"))
    h, mi, s = (int(x) for x in start[11:19].split(":"))
    start_tt2000 = int(cdflib.cdfepoch.compute_tt2000([y, mo, d, h, mi, s, 0, 0, 0]))
    offsets = np.rint(t * 1e9).astype(np.int64)
    assert np.array_equal(epoch - start_tt2000, offsets), "Epoch is not the start plus t"
    first = cdflib.cdfepoch.encode_tt2000(int(epoch[0]))
    print(f"ok {len(t)} records: {', '.join(checked)} bit for bit, Epoch from {first}, "
          f"{len(names)} variables, {len(g)} global attributes")


def to_cdf(csv_path, cdf_path):
    meta, header, rows = read_csv(csv_path)
    c = CDF(cdf_path, delete=True)
    c.write_globalattrs({k: {0: v} for k, v in meta.items()})
    for i, name in enumerate(header):
        integer = name == "position"
        spec = {"Variable": name, "Num_Elements": 1, "Rec_Vary": True, "Dim_Sizes": [],
                "Data_Type": CDF.CDF_INT4 if integer else CDF.CDF_DOUBLE, "Compress": 0}
        data = rows[:, i].astype(np.int32 if integer else np.float64)
        c.write_var(spec, var_attrs={"FIELDNAM": name}, var_data=data)
    c.close()
    print(f"wrote {len(rows)} records of {len(header)} columns")


if __name__ == "__main__":
    command, *args = sys.argv[1:]
    {"product": product, "to-cdf": to_cdf}[command](*args)
