#!/usr/bin/python3
"""generate.py FOLDER [--seed N]

Writes random recording files of every layout railcm reads into FOLDER, with a manifest.csv for
scripts/railcm-ingest and cases.json saying what each file must give: delimited text with every
delimiter (',', ';', tab, blanks), decimal point and comma, with and without a header, units and
time columns, CRLF and a byte order mark; raw binary i16, i32, f32 and f64 in both byte orders,
interleaved channels, scale and offset. Some files are corrupted on purpose (a bad field, a
missing field, a gap in the times, a truncated or non-finite binary file), each with the line
(or sample) the error must name. tests/ext/test_recordings.py runs it; numpy is needed.
"""
import argparse
import csv
import json
import os
import struct
import sys

import numpy as np

STANDARD_GRAVITY = 9.80665
T0 = 1767225600  # 2026-01-01T00:00:00Z
ACCEL_UNITS = ["m/s2", "m/s^2", "m/s²", "M/S2", "m s-2", "m s^-2", "m*s^-2", "m·s⁻²"]
G_UNITS = ["g", "G", "gn", "g0"]
DELIMITER_NAMES = {",": ",", ";": ";", "\t": "tab", " ": "space"}
BINARY = {"i16": ("<i2", 2), "i32": ("<i4", 4), "f32": ("<f4", 4), "f64": ("<f8", 8)}


def decimal_text(rng):
    """A random number written as a logger might: fixed or scientific, 1 to 12 significant
    digits, always with a '.', within float32's range."""
    sign = rng.choice(["", "-", "+"], p=[0.55, 0.4, 0.05])
    digits = "".join(rng.choice(list("0123456789"), int(rng.integers(1, 13))))
    if rng.random() < 0.6:
        point = int(rng.integers(0, len(digits)))
        whole = digits[:point] or "0"
        fraction = digits[point:] or "0"
        return "%s%s.%s" % (sign, whole, fraction)
    exponent = int(rng.integers(-35, 36))
    mantissa = digits[0] + "." + (digits[1:] or "0")
    return "%s%se%+03d" % (sign, mantissa, exponent)


def time_texts(n, fs, rng):
    style = rng.choice(["%.6f", "repr", "%.9g"])
    times = np.arange(n) / fs
    return [repr(float(t)) if style == "repr" else style % t for t in times]


# Every delimiter, decimal separator and header-or-not: the first cases take each in turn.
LAYOUTS = [(d, p, h) for d in (",", ";", "\t", " ") for p in (".", ",") for h in (True, False) if (d, p) != (",", ",")]


def text_case(rng, k, folder):
    if k < len(LAYOUTS):
        delimiter, decimal, header = LAYOUTS[k]
    else:
        delimiter = str(rng.choice([",", ";", "\t", " "]))
        decimal = "." if delimiter == "," else str(rng.choice([".", ","]))
        header = bool(rng.random() < 0.7)
    timed = bool(rng.random() < 0.6)
    fs = float(rng.choice([1000, 2000, 2048, 3000, 4096, 10000]))
    n = int(rng.integers(3, 120))
    units = str(rng.choice(["none", "header m/s2", "header g", "option g"]))
    if not header and units.startswith("header"):
        units = "none"
    extra = int(rng.integers(0, 3))  # other numeric columns
    columns = ["extra"] * extra + (["time"] if timed else []) + ["accel"]
    order = list(rng.permutation(len(columns)))
    columns = [columns[i] for i in order]
    value_column = columns.index("accel") + 1
    time_column = columns.index("time") + 1 if timed else None
    values = [decimal_text(rng) for _ in range(n)]
    times = time_texts(n, fs, rng) if timed else None
    cells = []
    for i in range(n):
        row = []
        for c in columns:
            text = values[i] if c == "accel" else times[i] if c == "time" else decimal_text(rng)
            row.append(text.replace(".", ",") if decimal == "," else text)
        cells.append(row)
    gap = " "  # between blank-separated fields (two blanks), a name may hold one
    accel_units = ACCEL_UNITS
    names = []
    for c in columns:
        if c == "accel" and units == "header m/s2":
            names.append("accel%s[%s]" % (gap, rng.choice(accel_units)))
        elif c == "accel" and units == "header g":
            names.append("accel%s(%s)" % (gap, rng.choice(G_UNITS)))
        else:
            names.append({"time": "time%s[s]" % gap, "accel": "accel", "extra": "x"}[c])
    joiner = "  " if delimiter == " " else delimiter
    lines = ([joiner.join(names)] if header else []) + [joiner.join(r) for r in cells]
    # Blank lines here and there count as lines in messages.
    physical = []
    line_of_sample = []
    for j, line in enumerate(lines):
        if rng.random() < 0.05:
            physical.append("")
        physical.append(line)
        if not header or j > 0:
            line_of_sample.append(len(physical))
    options = {}
    if value_column != len(columns):
        options["column"] = value_column
    if timed:
        options["time_column"] = time_column
    if units == "option g":
        options["units"] = "g"
    # Blanks between fields with a decimal comma and no header: the file must say so (a ','
    # alone could be the delimiter).
    if (not header and delimiter == " " and decimal == ",") or rng.random() < 0.3:
        options["delimiter"] = delimiter
        options["decimal"] = decimal
    gravity = units in ("header g", "option g")
    case = {"file": "text%03d.csv" % k, "kind": "text", "options": options, "fs": fs if timed else None,
            "error": None, "line": None,
            "layout": {"delimiter": delimiter, "decimal": decimal, "header": header, "timed": timed}}
    corruption = "none" if k < len(LAYOUTS) else str(rng.choice(["none", "none", "none", "field", "missing", "gap"]))
    data_lines = line_of_sample[1:] if not header else line_of_sample  # a headerless first line would be a header
    if corruption == "gap" and (not timed or n < 8):
        corruption = "field"
    if corruption == "missing" and len(columns) < 2:
        corruption = "field"
    if corruption != "none" and data_lines:
        s = int(rng.integers(1 if not header else 0, n)) if corruption != "gap" else int(rng.integers(3, n - 2))
        line = line_of_sample[s]
        target = physical[line - 1].split(joiner)
        if corruption == "field":
            target[value_column - 1] = "x" + target[value_column - 1]
            case["error"] = "line %d, column %d" % (line, value_column)
        elif corruption == "missing":
            target.pop()
            case["error"] = "line %d has %d fields" % (line, len(columns) - 1)
        physical[line - 1] = joiner.join(target)
        if corruption == "gap":
            case["error"] = "a gap: line %d" % line
            for i in range(s, n):
                t = (i + 2) / fs
                text = repr(t)
                physical[line_of_sample[i] - 1] = joiner.join(
                    (text.replace(".", ",") if decimal == "," else text) if c == "time" else
                    physical[line_of_sample[i] - 1].split(joiner)[m] for m, c in enumerate(columns))
        case["line"] = line
    end = "\r\n" if rng.random() < 0.3 else "\n"
    body = end.join(physical) + end
    if rng.random() < 0.2:
        body = "\ufeff" + body
    with open(os.path.join(folder, case["file"]), "w", encoding="utf-8", newline="") as f:
        f.write(body)
    if case["error"] is None:
        case["values"] = values
        case["gravity"] = gravity
    return case


def binary_case(rng, k, folder, kind, big_endian):
    dtype, size = BINARY[kind]
    channels = int(rng.integers(1, 4))
    channel = int(rng.integers(1, channels + 1))
    n = int(rng.integers(1, 300))
    if kind in ("i16", "i32"):
        info = np.iinfo(dtype)
        raw = rng.integers(info.min, info.max, (n, channels), endpoint=True, dtype=np.int64).astype(dtype)
        raw[0, :] = info.min
    elif kind == "f32":
        bits = rng.integers(0, 1 << 32, (n, channels), dtype=np.uint64).astype(np.uint32)
        raw = bits.view(np.float32)
        raw[~np.isfinite(raw)] = -0.0
    else:
        raw = rng.standard_normal((n, channels)) * 10.0 ** rng.uniform(-30, 30, (n, channels))
    plain = rng.random() < 0.4
    scale = 1.0 if plain else float(rng.choice([9.80665 / 32768, -0.001, 3.0, 1e-6, 0.5]))
    offset = 0.0 if plain or rng.random() < 0.5 else float(rng.uniform(-5, 5))
    gravity = bool(rng.random() < 0.25)
    if kind in ("f32", "f64") and not plain:
        raw = raw.astype(np.float64)
        raw = np.clip(raw, -1e30, 1e30).astype(dtype)
    x = raw[:, channel - 1].astype(np.float64)
    if scale != 1.0:
        x = x * scale
    if offset:
        x = x + offset
    if gravity:
        x = x * STANDARD_GRAVITY
    with np.errstate(over="ignore"):  # beyond float32: inf, a refusal expected below
        expected = x.astype(np.float32)
    fmt = kind + ("be" if big_endian else "")
    data = raw.astype(np.dtype(dtype).newbyteorder(">" if big_endian else "<")).tobytes()
    case = {"file": "bin%03d.%s" % (k, fmt), "kind": "binary", "format": fmt, "channels": channels,
            "channel": channel, "scale": scale, "offset": offset, "gravity": gravity, "error": None, "line": None}
    corruption = str(rng.choice(["none", "none", "none", "truncated", "nan"]))
    if corruption == "nan" and kind not in ("f32", "f64"):
        corruption = "truncated"
    if corruption == "truncated":
        data = data[:-1]
        case["error"] = "must be divisible by %d, found %d" % (size * channels, len(data))
    elif corruption == "nan":
        s = int(rng.integers(0, n))
        position = (s * channels + channel - 1) * size
        nan = struct.pack((">" if big_endian else "<") + ("d" if size == 8 else "f"), float("nan"))
        data = data[:position] + nan + data[position + size:]
        case["error"] = "sample %d (channel %d, byte %d)" % (s + 1, channel, position)
    elif not np.all(np.isfinite(expected)):
        case["error"] = "not a finite float32"
    if case["error"] is None:
        case["expected_hex"] = expected.astype("<f4").tobytes().hex()
    with open(os.path.join(folder, case["file"]), "wb") as f:
        f.write(data)
    return case


def manifest_row(case, t_start):
    row = {"file": case["file"], "crossing_id": "X 1", "t_start": str(t_start), "fs": "%r" % (case.get("fs") or 2000.0)}
    if case["kind"] == "text":
        o = case["options"]
        row["format"] = "csv"
        for key in ("column", "time_column"):
            if key in o:
                row[key] = str(o[key])
        if "delimiter" in o:
            row["delimiter"] = DELIMITER_NAMES[o["delimiter"]]
        if "decimal" in o:
            row["decimal"] = "comma" if o["decimal"] == "," else "."
        if "units" in o:
            row["units"] = o["units"]
        if "header" in o:
            row["header"] = {True: "yes", False: "no"}.get(o["header"], str(o["header"]))
    else:
        row.update(format=case["format"], channels=str(case["channels"]), channel=str(case["channel"]),
                   scale=repr(case["scale"]), offset=repr(case["offset"]), units="g" if case["gravity"] else "")
    return row


MANIFEST_COLUMNS = ["file", "crossing_id", "t_start", "fs", "format", "column", "time_column", "delimiter",
                    "decimal", "header", "units", "channels", "channel", "scale", "offset"]


def write_manifest(path, rows):
    with open(path, "w", newline="", encoding="utf-8") as f:
        writer = csv.DictWriter(f, MANIFEST_COLUMNS, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(rows)


def generate(folder, seed=1, n_text=120):
    """Writes the files and manifest.csv; returns the cases (also written to cases.json)."""
    rng = np.random.default_rng(seed)
    cases = [text_case(rng, k, folder) for k in range(n_text)]
    k = 0
    for kind in BINARY:
        for big_endian in (False, True):
            for _ in range(6):
                cases.append(binary_case(rng, k, folder, kind, big_endian))
                k += 1
    for i, case in enumerate(cases):
        case["t_start"] = T0 + 600 * i
    write_manifest(os.path.join(folder, "manifest.csv"), [manifest_row(c, c["t_start"]) for c in cases])
    with open(os.path.join(folder, "cases.json"), "w") as f:
        json.dump(cases, f, indent=1)
    return cases


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n", 1)[1],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     usage="%(prog)s FOLDER [--seed N]")
    parser.add_argument("folder", help="where to write the files (made if missing)")
    parser.add_argument("--seed", type=int, default=1, help="random seed (default 1)")
    args = parser.parse_args()
    try:
        os.makedirs(args.folder, exist_ok=True)
        cases = generate(args.folder, args.seed)
    except OSError as error:
        print("generate.py: %s" % error, file=sys.stderr)
        return 2
    print("generate.py: %d files in %s" % (len(cases), args.folder))
    return 0


if __name__ == "__main__":
    sys.exit(main())
