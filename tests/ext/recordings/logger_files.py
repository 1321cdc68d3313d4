"""Logger files for tests/ext/test_readers.py: WAV files written here byte by byte (RIFF WAVE,
WAVE_FORMAT_EXTENSIBLE, PCM 8/16/24/32-bit, IEEE float 32/64), and HDF5 files written by
build/railcm-test-hdf5 from raw values chosen here, so that every sample a file holds is known.
Each case is a dict: file, the manifest columns it needs, and either the little-endian float32
samples railcm-ingest must store (expected_hex) or a phrase its refusal must contain (error).
The mutants of fuzz_cases are damaged copies (bit flips, overwritten runs, truncations,
insertions) of valid files, whose samples are not known."""
import os
import struct
import subprocess

import numpy as np

STANDARD_GRAVITY = 9.80665
T0 = 1767225600  # 2026-01-01T00:00:00Z
# WAV sample kinds: (numpy dtype of the stored value, bytes, format tag, bits).
WAV_KINDS = {"i16": ("<i2", 2, 1, 16), "i24": ("<i4", 3, 1, 24), "i32": ("<i4", 4, 1, 32),
             "f32": ("<f4", 4, 3, 32), "f64": ("<f8", 8, 3, 64), "u8": ("<u1", 1, 1, 8)}
# HDF5 stored types: the numpy dtype of the raw values railcm-test-hdf5 reads.
H5_TYPES = {"i8": "<i1", "u8": "<u1", "i16": "<i2", "u16": "<u2", "i32": "<i4", "u32": "<u4", "i64": "<i8",
            "f32": "<f4", "f64": "<f8"}
GUID_TAIL = bytes.fromhex("000000001000800000aa00389b71")
RATE_NAMES = ["fs", "fs_hz", "sample_rate", "sampling_rate", "SampleRate", "SamplingRate"]


def expected_hex(stored, scale=1.0, offset=0.0, gravity=False):
    """What railcm-ingest stores: value * scale + offset (each step only when not neutral, as
    documented), in g times 9.80665, rounded to float32."""
    x = np.asarray(stored, dtype=np.float64)
    if scale != 1.0:
        x = x * scale
    if offset != 0.0:
        x = x + offset
    if gravity:
        x = x * STANDARD_GRAVITY
    return x.astype("<f4").tobytes().hex()


def wav_bytes(frames, kind, rate, extensible=False, extra_chunks=(), data_size=None, cut=None):
    """A WAV file of frames (samples x channels) of `kind`; data_size overrides the data
    chunk's declared size, cut keeps only the first bytes."""
    dtype, size, tag, bits = WAV_KINDS[kind]
    frames = np.asarray(frames)
    channels = frames.shape[1]
    if kind == "i24":
        raw = frames.astype("<i4").reshape(-1).view(np.uint8).reshape(-1, 4)[:, :3].tobytes()
    else:
        raw = frames.astype(dtype).tobytes()
    block = channels * size
    common = struct.pack("<HIIHH", channels, rate, rate * block, block, bits)
    if extensible:
        fmt = struct.pack("<H", 0xFFFE) + common + struct.pack("<HHI", 22, bits, 0) + \
            struct.pack("<H", tag) + GUID_TAIL
    else:
        fmt = struct.pack("<H", tag) + common + (struct.pack("<H", 0) if tag == 3 else b"")
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
    for chunk_id, payload in extra_chunks:
        body += chunk_id + struct.pack("<I", len(payload)) + payload + (b"\0" if len(payload) % 2 else b"")
    body += b"data" + struct.pack("<I", len(raw) if data_size is None else data_size) + raw
    data = b"RIFF" + struct.pack("<I", len(body)) + body
    return data if cut is None else data[:cut]


def write(folder, name, data):
    with open(os.path.join(folder, name), "wb") as f:
        f.write(data)


def hdf5(folder, name, tool, *commands):
    """Runs railcm-test-hdf5; a dataset command's values are given as a numpy array and written
    to a raw file first."""
    argv, k = [tool, os.path.join(folder, name)], 0
    for command in commands:
        if command[0] == "dataset":
            _, path, type_name, values = command[:4]
            values = np.asarray(values)
            raw = os.path.join(folder, "%s.%d.raw" % (name, k))
            k += 1
            values.astype(H5_TYPES[type_name.removesuffix("be")]).tofile(raw)
            columns = values.shape[1] if values.ndim == 2 else 0
            argv += ["dataset", path, type_name, str(values.shape[0]), str(columns), raw] + list(command[4:])
        else:
            argv += list(command)
    subprocess.run(argv, check=True, capture_output=True, timeout=60)


def random_values(rng, type_name, shape, extremes):
    """Stored values of a type: integers over their whole range (the extremes first), floats
    with -0.0, a subnormal and the largest float32 when extremes allows."""
    base = type_name.removesuffix("be")
    dtype = np.dtype(H5_TYPES.get(base, WAV_KINDS.get(base, ("<i4",))[0]))
    if base == "i24":
        lo, hi = -(1 << 23), (1 << 23) - 1
    elif dtype.kind in "iu":
        lo, hi = np.iinfo(dtype).min, np.iinfo(dtype).max
    if dtype.kind in "iu":
        v = rng.integers(lo, hi, size=shape, endpoint=True)
        flat = v.reshape(-1)
        flat[:2] = (lo, hi)[: flat.size]
        return v
    v = (rng.standard_normal(shape) * 10.0 ** rng.integers(-3, 4)).astype(dtype)
    flat = v.reshape(-1)
    specials = [-0.0, 1e-45, -3.4028234e38, 3.4028234e38] if extremes else [-0.0, 1e-45]
    flat[: min(len(specials), flat.size)] = specials[: flat.size]
    return v


def accepted_cases(folder, tool, rng, n_wav=30, n_hdf5=30):
    cases = []
    for k in range(n_wav):
        kind = ["i16", "i24", "i32", "f32", "f64"][k % 5]
        channels = int(rng.integers(1, 5))
        n = int(rng.integers(1, 3000))
        rate = int(rng.choice([100, 1000, 2000, 2048, 44100, 48000, 100000]))
        neutral = rng.random() < 0.5
        scale, offset = (1.0, 0.0) if neutral else (float(rng.uniform(1e-4, 2.0)), float(rng.uniform(-5, 5)))
        frames = random_values(rng, kind, (n, channels), extremes=neutral)
        channel = int(rng.integers(1, channels + 1))
        extra = [(b"LIST", b"INFOISFT\x05\x00\x00\x00test\x00")] if rng.random() < 0.5 else []
        name = "w%02d_%s_%dch.wav" % (k, kind, channels)
        write(folder, name, wav_bytes(frames, kind, rate, extensible=rng.random() < 0.4, extra_chunks=extra))
        gravity = not neutral and rng.random() < 0.4  # the largest float32 times 9.80665 is no float32
        case = {"file": name, "channel": channel, "fs": "" if rng.random() < 0.5 else str(rate),
                "expected_hex": expected_hex(frames[:, channel - 1], scale, offset, gravity), "rate": rate,
                "units": "g" if gravity else ""}
        if not neutral:
            case.update(scale=repr(scale), offset=repr(offset))
        cases.append(case)
    for k in range(n_hdf5):
        type_name = ["i8", "u8", "i16", "u16", "i32", "u32", "f32", "f64"][k % 8] + ("be" if k % 3 == 0 else "")
        n = int(rng.integers(1, 3000))
        columns = int(rng.integers(1, 5)) if rng.random() < 0.5 else 0
        neutral = rng.random() < 0.5
        scale, offset = (1.0, 0.0) if neutral else (float(rng.uniform(1e-4, 2.0)), float(rng.uniform(-5, 5)))
        values = random_values(rng, type_name, (n, columns) if columns else (n,), extremes=neutral)
        channel = int(rng.integers(1, columns + 1)) if columns else 1
        path = ["/accel", "/logger/ch", "/a/b/c/sleeper"][k % 3]
        rate = float(rng.choice([100.0, 2000.0, 2500.5, 100000.0]))
        name = "h%02d_%s.h5" % (k, type_name)
        where = ["dataset", "group", "root", "none", "custom"][k % 5]
        commands = [("dataset", path, type_name, values) + (("deflate",) if rng.random() < 0.4 else ())]
        commands.append(("dataset", "/other", "f32", np.zeros(3)))  # so the dataset must be named
        attribute = RATE_NAMES[k % len(RATE_NAMES)] if where != "custom" else "LoggerRate"
        owner = {"dataset": path, "group": path.rsplit("/", 1)[0] or "/", "root": "/", "custom": path}.get(where)
        if owner:
            commands.append(("attr", owner, attribute, "f64" if k % 2 else "i32", repr(rate if k % 2 else int(rate))))
        hdf5(folder, name, tool, *commands)
        file_rate = (rate if k % 2 else float(int(rate))) if owner else None
        case = {"file": name, "dataset": path, "channel": channel if columns else "",
                "fs": str(file_rate) if file_rate and rng.random() < 0.5 else ("" if file_rate else "2000"),
                "rate_attribute": attribute if where == "custom" else "",
                "expected_hex": expected_hex(values[:, channel - 1] if columns else values, scale, offset),
                "rate": file_rate or 2000.0}
        if not neutral:
            case.update(scale=repr(scale), offset=repr(offset))
        cases.append(case)
    return cases


def refused_cases(folder, tool, rng):
    """Damaged or unsupported files and misused columns, each with its refusal's phrase."""
    stereo = rng.integers(-32768, 32768, size=(400, 2))
    good = wav_bytes(stereo, "i16", 2000)
    cases = []

    def wav(name, data, error, **columns):
        write(folder, name, data)
        cases.append(dict({"file": name, "fs": "", "error": error}, **columns))

    wav("truncated.wav", good[: len(good) - 301], "is truncated")
    wav("partial_frame.wav", wav_bytes(stereo, "i16", 2000, data_size=len(stereo) * 4 - 2, cut=len(good) - 2),
        "not a whole number of 4-byte frames")
    wav("no_data.wav", good[:44 - 8], "has no data chunk")
    wav("not_riff.wav", b"RIFX" + good[4:], "is not a WAV file")
    wav("aiff.wav", b"FORM\0\0\0\x04AIFF", "is not a WAV file")
    wav("unsigned8.wav", wav_bytes(rng.integers(0, 256, size=(50, 1)), "u8", 2000), "of a kind other than")
    wav("channel3.wav", good, "channel 3 is not among them", channel="3")
    wav("rate50.wav", wav_bytes(stereo, "i16", 50), "outside [100, 100000] Hz")
    wav("rate_disagrees.wav", good, "disagrees with the file's 2000 Hz", fs="1000")
    wav("dataset_on_wav.wav", good, "does not apply to wav files", dataset="/accel")
    wav("empty.wav", b"", "is empty")
    wav("nan.wav", wav_bytes(np.array([[1.0], [np.nan], [2.0]]), "f32", 2000), "sample 2 of channel 1 is nan")
    wav("overflow.wav", wav_bytes(np.array([[1.0], [3e38]]), "f32", 2000), "not a finite float32",
        scale="10")

    def h5(name, commands, error, **columns):
        hdf5(folder, name, tool, *commands)
        cases.append(dict({"file": name, "fs": "2000", "error": error}, **columns))

    one = ("dataset", "/accel", "i16", rng.integers(-100, 100, size=500))
    h5("two_roots.h5", [one, ("dataset", "/temperature", "f32", np.zeros(5))], "has 2 datasets at its root")
    h5("missing.h5", [one], "has no '/nope'", dataset="/nope")
    h5("int64.h5", [("dataset", "/accel", "i64", np.arange(5))], "a type other than")
    h5("external.h5", [one, ("elink", "/ext", "other.h5", "/accel")], "to another file", dataset="/ext")
    h5("soft.h5", [one, ("slink", "/alias", "/accel")], "by name", dataset="/alias")
    h5("channel.h5", [("dataset", "/accel", "f32", np.zeros((10, 2)))], "channel 3 is not among them",
       channel="3")
    h5("string_rate.h5", [one, ("attr", "/accel", "fs", "str", "2000")], "is not one number", fs="")
    h5("no_rate.h5", [one], "states no sampling rate", fs="")
    h5("named_rate.h5", [one, ("attr", "/accel", "fs", "f64", "2000")], "has no attribute 'Fs_custom'",
       rate_attribute="Fs_custom")
    h5("rate_high.h5", [one, ("attr", "/", "SamplingRate", "f64", "1e6")], "outside [100, 100000] Hz")
    h5("channels_column.h5", [one], "does not apply to hdf5 files", channels="2")
    h5("relative.h5", [one], "column dataset = accel is not a path from the file's root", dataset="accel")
    h5("channel65.h5", [one], "column channel = 65 is more than the 64 channels", channel="65")
    h5("unwritten.h5", [("unwritten", "/accel", "i16", "100")], "stores /accel without data, or only in part")
    h5("too_long.h5", [("dataset", "/accel", "i8", np.zeros((1 << 22) + 1, dtype=np.int8), "deflate")],
       "above the maximum recording length of 4194304")
    with open(os.path.join(folder, "channel.h5"), "rb") as f:
        whole = f.read()
    write(folder, "truncated.h5", whole[:len(whole) // 2])
    cases.append({"file": "truncated.h5", "fs": "2000", "error": "is not a readable HDF5 file"})
    write(folder, "random.h5", rng.integers(0, 256, size=3000, dtype=np.uint8).tobytes())
    cases.append({"file": "random.h5", "fs": "2000", "error": "is not an HDF5 file"})
    return cases


def mutate(data, rng):
    data = bytearray(data)
    how = int(rng.integers(0, 4))
    if how == 0:  # a few bits flipped
        for _ in range(int(rng.integers(1, 9))):
            i = int(rng.integers(0, len(data)))
            data[i] ^= 1 << int(rng.integers(0, 8))
    elif how == 1:  # a run overwritten with random bytes
        i = int(rng.integers(0, len(data)))
        n = int(rng.integers(1, 64))
        data[i:i + n] = rng.integers(0, 256, size=len(data[i:i + n]), dtype=np.uint8).tobytes()
    elif how == 2:  # truncated
        del data[int(rng.integers(0, len(data))):]
    else:  # bytes inserted
        i = int(rng.integers(0, len(data)))
        data[i:i] = rng.integers(0, 256, size=int(rng.integers(1, 32)), dtype=np.uint8).tobytes()
    return bytes(data)


def fuzz_cases(folder, tool, rng, n=300):
    """n mutants of six valid files (three WAV, three HDF5): what they hold is unknown."""
    seeds = [("wav", wav_bytes(rng.integers(-32768, 32768, size=(300, 2)), "i16", 2000)),
             ("wav", wav_bytes(rng.integers(-(1 << 23), 1 << 23, size=(200, 1)), "i24", 2000, extensible=True,
                               extra_chunks=[(b"LIST", b"INFOx")])),
             ("wav", wav_bytes(rng.standard_normal((200, 3)), "f32", 2000))]
    for k, commands in enumerate([
            [("dataset", "/accel", "i16", rng.integers(-999, 999, size=300)), ("attr", "/accel", "fs", "f64", "2000")],
            [("dataset", "/logger/ch", "f32be", rng.standard_normal((200, 3)), "deflate"),
             ("attr", "/logger", "sample_rate", "i32", "2000")],
            [("dataset", "/accel", "i32", rng.integers(-99999, 99999, size=(100, 2))),
             ("attr", "/", "SamplingRate", "f64", "2000"), ("dataset", "/x/y", "u8", np.arange(7))]]):
        hdf5(folder, "seed%d.h5" % k, tool, *commands)
        with open(os.path.join(folder, "seed%d.h5" % k), "rb") as f:
            seeds.append(("h5", f.read()))
    cases = []
    for k in range(n):
        ext, data = seeds[k % len(seeds)]
        name = "mutant%03d.%s" % (k, ext)
        write(folder, name, mutate(data, rng))
        cases.append({"file": name, "fs": "2000", "dataset": "/accel" if k % len(seeds) in (3, 5) else
                      "/logger/ch" if ext == "h5" else ""})
    return cases


MANIFEST_COLUMNS = ["file", "crossing_id", "t_start", "fs", "dataset", "channel", "channels", "scale", "offset",
                    "units", "rate_attribute"]


def write_manifest(path, cases):
    import csv
    with open(path, "w", newline="", encoding="utf-8") as f:
        out = csv.DictWriter(f, MANIFEST_COLUMNS, extrasaction="ignore")
        out.writeheader()
        for i, case in enumerate(cases):
            out.writerow(dict(case, crossing_id="X 1", t_start=T0 + 600 * i))
