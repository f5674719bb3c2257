"""The frames kernel of a run read by the SPICE toolkit (spiceypy, from PyPI).

    spice_check.py KERNEL CALIBRATION FRAME=PART...
        furnishes KERNEL (with a stand-in kernel for each frame's RELATIVE frame, which a
        mission's kernels define), and for each FRAME: its NAIF id and class as declared, the
        matrix pxform gives from the frame to its relative frame equal to the calibration's
        R_nom rho0 (PART of CALIBRATION, `` for a file of one calibration), and every known
        answer of that calibration reproduced as pxform(frame -> relative) applied to
        omega sigma (B^r - B_off), the field in the frame, from scripts/calibration_loader.py.
"""

import os
import sys
import tempfile
import tomllib

import numpy as np
import spiceypy as spice

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "scripts"))
import calibration_loader as loader  # noqa: E402


def main(kernel, calibration_path, *pairs):
    with open(calibration_path, "rb") as f:
        document = tomllib.load(f)
    text = open(kernel, encoding="ascii").read()
    frames = dict(pair.split("=", 1) for pair in pairs)
    # Each relative frame as a stand-in: identity to J2000, as a mission kernel would define it.
    stand_in = ["KPL/FK", "", "\\begindata"]
    relatives = {}
    for k, line in enumerate(l for l in text.splitlines() if "_RELATIVE" in l):
        name = line.split("=")[1].strip().strip("'")
        if name in relatives:
            continue
        code = -900000 - k
        relatives[name] = code
        stand_in += [
            f"FRAME_{name} = {code}", f"FRAME_{code}_NAME = '{name}'", f"FRAME_{code}_CLASS = 4",
            f"FRAME_{code}_CLASS_ID = {code}", f"FRAME_{code}_CENTER = -900",
            f"TKFRAME_{code}_RELATIVE = 'J2000'", f"TKFRAME_{code}_SPEC = 'MATRIX'",
            f"TKFRAME_{code}_MATRIX = ( 1 0 0 0 1 0 0 0 1 )",
        ]
    stand_in.append("\\begintext")
    with tempfile.NamedTemporaryFile("w", suffix=".tf", delete=False) as f:
        f.write("\n".join(stand_in) + "\n")
    spice.furnsh(f.name)
    spice.furnsh(kernel)
    kernel_id = spice.gcpool("TEXT_KERNEL_ID", 0, 1)[0]
    assert kernel_id.strip(), "TEXT_KERNEL_ID is empty"
    worst = 0.0
    for frame, part in frames.items():
        calibration = document["parts"][part] if part else document
        code = spice.namfrm(frame)
        assert code != 0, f"SPICE does not know frame {frame}"
        center, frame_class, class_id = spice.frinfo(code)
        assert frame_class == 4 and class_id == code, (frame, frame_class, class_id)
        relative = spice.gcpool(f"TKFRAME_{code}_RELATIVE", 0, 1)[0]
        m = np.array(spice.pxform(frame, relative, 0.0))
        rotation = calibration["rotation"]
        mounting = np.array(rotation["r_nom"]) @ np.array(rotation["rho"])
        difference = np.abs(m - mounting).max()
        assert difference < 1e-15, f"{frame}: pxform differs from R_nom rho0 by {difference}"
        vectors = calibration.get("test_vectors", [])
        assert vectors, f"{part or 'the calibration'} has no known answers"
        for v in vectors:
            t_c = v["temperature_c"]
            at = lambda table: np.array(  # noqa: E731
                [loader.polynomial(c, t_c) for c in calibration[table]["coefficients"]]
            )
            b_r = np.array(v["raw"]) * loader.conversions(calibration, calibration.get("part"))
            in_frame = loader.omega(at("misalignment_deg")) @ np.diag(at("sensitivity")) @ (
                b_r - at("offset_ent"))
            b = m @ in_frame
            answer = np.array(v["b_nt"])
            error = np.abs(b - answer).max() / max(np.linalg.norm(answer), 1.0)
            worst = max(worst, error)
            assert error < 1e-12, f"{frame}: {b} against the known answer {answer}"
        print(f"{frame} ({code}, centre {center}) relative to {relative}: matrix to "
              f"{difference:.1e}, {len(vectors)} known answers")
    print(f"ok {len(frames)} frames of '{kernel_id}', known answers within {worst:.1e}")


if __name__ == "__main__":
    main(*sys.argv[1:])
