"""Writes the `reported { … }` blocks of campaigns/mascot_2014.camp from the transcription of the
report's printed values (tests/fixtures/mascot_2014_reported.toml), keeping every number's
printed digits. Prints the blocks by step name; the campaign holds them as written here."""
import re
import sys
import tomllib

SRC = "tests/fixtures/mascot_2014_reported.toml"
text = open(SRC, encoding="utf-8").read()
data = tomllib.loads(text)

NUM = r"[-+]?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def chunks(header):
    """The raw text of every table under `header`, in order."""
    parts = re.split(r"^(\[\[?[a-z.]+\]\]?)\s*$", text, flags=re.M)
    out = []
    for i in range(1, len(parts), 2):
        if parts[i] == header:
            out.append(parts[i + 1])
    return out


def raw(chunk, key):
    """The literal tokens (numbers and angle strings) of `key = …` in a chunk, as printed."""
    m = re.search(rf"^{re.escape(key)}\s*=\s*(.*?)(?=^\w+\s*=|\Z)", chunk, flags=re.M | re.S)
    body = m.group(1)
    body = re.sub(r"#.*", "", body)
    angles = re.findall(r"\"([-+]?\d+°\d+'\d+)\\\"\"", body)
    if angles:
        return [a.replace("'", "′") + "″" for a in angles]
    return re.findall(NUM, body)


def signed6(x):
    return f"{x:+.6f}"


def matrix(name, m):
    rows = " ".join("[" + ", ".join(signed6(v) for v in row) + "]" for row in m)
    return f"{name} {rows}"


def sub(chunk, key, sub):
    m = re.search(rf"^{key}\s*=\s*\{{(.*)\}}", chunk, flags=re.M)
    inner = m.group(1)
    m2 = re.search(rf"{sub}\s*=\s*\[([^\]]*)\]", inner)
    return re.findall(NUM, m2.group(1))


blocks = {}
LINEAR = {"2.2.1": "dc_env_0110", "6.7.1": "dc_hot_turned_0114", "7.2.1": "dc_phase_0115", "7.4.1": "dc_env_0115"}
for table, chunk in zip(data["linear"], chunks("[[linear]]")):
    lines = [
        matrix("r_nom", table["r_nom"]),
        matrix("rho", table["rho"]),
        "rotation_angles_deg " + " ".join(raw(chunk, "rotation_angles")),
        "rho_det " + raw(chunk, "rho_det")[0],
        "field_duration_s " + raw(chunk, "field_duration_s")[0],
        "mean_sensor_temperature_c " + raw(chunk, "mean_sensor_temperature_c")[0],
        "offset_trend_order " + raw(chunk, "offset_trend_order")[0],
        "b_or_mean_nt " + " ".join(raw(chunk, "b_or_mean_nt")),
    ]
    for s in ("min", "mean", "max"):
        lines.append(f"raw_std_ent.{s} " + " ".join(sub(chunk, "raw_std_ent", s)))
    lines += [
        matrix("phi", table["phi"]),
        matrix("phi_reduced", table["phi_reduced"]),
        "sigma " + " ".join(raw(chunk, "sigma")),
        matrix("omega", table["omega"]),
    ]
    mis = re.search(r"^misalignment = \{(.*)\}", chunk, flags=re.M).group(1)
    angles = re.findall(r"\"([-+]?\d+°\d+'\d+)\\\"\"", mis)
    lines.append("misalignment_deg " + " ".join(a.replace("'", "′") + "″" for a in angles))
    for s in ("std", "max", "min"):
        lines.append(f"model_error_nt.{s} " + " ".join(sub(chunk, "model_error_nt", s)))
    blocks[LINEAR[table["section"]]] = lines

OFFSET = {"2.2.2": "off_env_0110", "7.4.2": "off_env_0115"}
for table, chunk in zip(data["offset"], chunks("[[offset]]")):
    blocks[OFFSET[table["section"]]] = [
        f"{k} " + " ".join(raw(chunk, k)) for k in ("offset_ent", "offset_std_ent", "residual_ent")
    ]

FREQUENCY = {"6.4.1": "ac_0114_40", "7.3.1": "ac_0115_20"}
for table, chunk in zip(data["frequency"], chunks("[[frequency]]")):
    lines = [f"{k} " + " ".join(raw(chunk, k)) for k in ("fs_hz", "fs_std_hz", "fs_mean_hz", "fs_mean_std_hz", "f3db_hz")]
    body = re.search(r"^amplitudes = \[(.*?)^\]", chunk, flags=re.M | re.S).group(1)
    for row in re.findall(r"\[([^\]]*)\]", body):
        f, x, y, z = re.findall(NUM, row)
        lines.append(f"amplitudes {f} Hz {x} {y} {z}")
    blocks[FREQUENCY[table["section"]]] = lines


def poly(chunk, key):
    body = re.search(rf"^{key} = \[(.*)\]\s*$", chunk, flags=re.M).group(1)
    return " ".join("[" + ", ".join(re.findall(NUM, r)) + "]" for r in re.findall(r"\[([^\]]*)\]", body))


th = chunks("[thermal.linear]")[0]
blocks["th_lin"] = [
    matrix("initial_rho", data["thermal"]["linear"]["initial_rho"]),
    "initial_rotation_angles_deg " + " ".join(raw(th, "initial_rotation_angles")),
    "sigma " + poly(th, "sigma"),
    "misalignment_deg " + poly(th, "misalignment_deg"),
    "b_or_ent " + poly(th, "b_or_ent"),
]
th = chunks("[thermal.offset]")[0]
blocks["th_off"] = ["b_off_ent " + poly(th, "b_off_ent")]
th = chunks("[thermal.frequency]")[0]
blocks["th_ac"] = [
    "f3db_hz " + poly(th, "f3db_hz"),
    "sample_rate_mean_hz " + raw(th, "sample_rate_mean_hz")[0],
    "sample_rate_std_hz " + raw(th, "sample_rate_std_hz")[0],
]



# Why a value the twin run reproduces lies outside its tolerance (half the printed digit plus 3σ
# of the reproduced value), one explanation per quantity, the numbers from `fluxcamp run
# campaigns/mascot_2014.camp` (seed 2014). An amplitude the frequency analysis itself excludes
# (near a multiple of f_s or Nyquist, too small against the scatter) carries the run's reason.
NO_SIGMA_MATRIX = ("fluxcamp gives this matrix no 1σ, so its tolerance is the printed digit (5·10⁻⁷); "
                   "the twin's noise moves its elements by up to 7·10⁻⁶, as it moves Φ")
ONE_RUN_SIGMA = ("the 1σ comes from one run's residuals, which the twin's correlated noise makes "
                 "4.5–6.7× smaller than the scatter of the value over seeds; the deviation is within that scatter")
REALISATION = ("a statistic of one noise realisation: the twin's noise model (docs/twin.md) gives its size, "
               "not the facility's samples")
EXPLAIN = {
    "linear": {
        "rho": NO_SIGMA_MATRIX,
        "omega": NO_SIGMA_MATRIX,
        "phi_reduced": NO_SIGMA_MATRIX,
        "phi": ONE_RUN_SIGMA,
        "sigma": ONE_RUN_SIGMA,
        "b_or_mean_nt": "fluxcamp gives the mean B^or no 1σ; the twin's noise and the drift of its coil residual move it by up to 0.015 nT",
        "raw_std_ent.min": REALISATION,
        "raw_std_ent.mean": REALISATION,
        "raw_std_ent.max": REALISATION,
        "model_error_nt.std": "the twin's nonlinearity is built to give this std (docs/twin.md) and does within 5 %, not to the printed digit",
        "model_error_nt.max": "the extremes of the residuals depend on the noise realisation and on the shape of the nonlinearity, which the report does not print; the twin reproduces their std, not their extremes",
        "model_error_nt.min": "the extremes of the residuals depend on the noise realisation and on the shape of the nonlinearity, which the report does not print; the twin reproduces their std, not their extremes",
    },
    "offset": {
        "offset_ent": "the drift of the coil residual field during the 800 s run moves the pair means by a few hundredths of enT; the 1σ is that of the noise alone",
        "offset_std_ent": "the spread of the samples at one position, " + REALISATION,
        "residual_ent": "fluxcamp gives the residual field no 1σ; the drift of the coil residual moves it by a few thousandths of enT",
    },
    "frequency": {
        "fs_hz": "one clock samples all three axes: the twin has one true rate, and the report's axes differ by the scatter of the fit (fs_std_hz)",
        "fs_std_hz": "the spread of the rate over the segments, " + REALISATION,
        "fs_mean_hz": "fluxcamp gives the mean rate no 1σ; it lies within the spread of the segments' rates (fs_std_hz)",
        "fs_mean_std_hz": "the spread of the axes' rates, which one clock makes nearly zero in the twin",
        "f3db_hz": "the printed corners do not follow from the printed amplitude table, whose −3 dB crossing lies near 4.4 Hz; fluxcamp gives that crossing (docs/frequency-response.md)",
        "amplitudes": "fluxcamp gives an amplitude no 1σ, so its tolerance is the printed digit (0.005 enT); the twin's noise and drift move an amplitude by up to 0.06 enT above 1 Hz and 0.8 enT (0.03 %) below",
    },
    "thermal linear": {
        "initial_rho": NO_SIGMA_MATRIX,
        "initial_rotation_angles_deg": "the rotation of the first input (17-07-01), for which fluxcamp gives no 1σ; the twin's noise moves its angles by about 1″",
    },
    "thermal frequency": {
        "f3db_hz": "fitted to the corners of its inputs, which fluxcamp takes as the −3 dB crossing of each amplitude table (near 4.4 Hz), not as the report prints them (docs/frequency-response.md)",
        "sample_rate_mean_hz": "fluxcamp gives the mean rate of the inputs no 1σ; it lies within their spread (sample_rate_std_hz)",
        "sample_rate_std_hz": "the spread of the inputs' rates, " + REALISATION,
    },
}
KIND_OF = {}
for name in LINEAR.values():
    KIND_OF[name] = "linear"
for name in OFFSET.values():
    KIND_OF[name] = "offset"
for name in FREQUENCY.values():
    KIND_OF[name] = "frequency"
KIND_OF.update({"th_lin": "thermal linear", "th_off": "thermal offset", "th_ac": "thermal frequency"})
for name, lines in blocks.items():
    reported = {line.split(" ")[0] for line in lines}
    for quantity, why in EXPLAIN.get(KIND_OF[name], {}).items():
        if quantity in reported:
            lines.append(f'explain {quantity} "{why}"')


def insert(camp_path):
    """Puts each step's block before the closing brace of its declaration, replacing one that is
    there."""
    lines = open(camp_path, encoding="utf-8").read().split("\n")
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^(linear|offset|frequency|thermal \w+) (\w+) .*\{\s*$", line)
        out.append(line)
        i += 1
        if not m or m.group(2) not in blocks:
            continue
        while lines[i] != "}":
            if lines[i].strip() == "reported {":
                while lines[i].strip() != "}":
                    i += 1
                i += 1
                continue
            out.append(lines[i])
            i += 1
        out.append("    reported {")
        out += ["        " + b for b in blocks[m.group(2)]]
        out.append("    }")
    open(camp_path, "w", encoding="utf-8").write("\n".join(out))


if __name__ == "__main__":
    insert(sys.argv[1] if len(sys.argv) > 1 else "campaigns/mascot_2014.camp")
