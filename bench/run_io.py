#!/usr/bin/env python3
"""Bytes of I/O per input byte of one `gravifix run`, and how its stage lines add up.

usage: bench/run_io.py GRAVIFIX INPUT OUTDIR [run options...]

Runs `GRAVIFIX run INPUT --out OUTDIR [options]`, waits for it to exit without reaping it
(waitid WNOWAIT), so /proc/PID/io is read once, after the last byte: rchar/wchar are the bytes
through read/write-like syscalls (page-cache hits included), read_bytes/write_bytes what reached
the block layer. Mapped reads (the input, the clean file) are in neither rchar nor wchar. Then
sums the stage lines of OUTDIR/STEM.log.jsonl against its `run` line (wall time accounted).
"""
import json, os, pathlib, resource, subprocess, sys, time

STAGES = ["map", "partition", "clusters", "band", "stitch and write clean", "verify",
          "simplify in pieces", "simplify", "check and write levels", "measure error", "between stages"]


def main():
    if len(sys.argv) < 4:
        sys.exit(__doc__)
    exe, inp, out = sys.argv[1:4]
    size = os.path.getsize(inp)
    t0 = time.monotonic()
    p = subprocess.Popen([exe, "run", inp, "--out", out] + sys.argv[4:], stdout=subprocess.DEVNULL)
    os.waitid(os.P_PID, p.pid, os.WEXITED | os.WNOWAIT)
    wall = time.monotonic() - t0
    io = dict(l.split(": ") for l in pathlib.Path(f"/proc/{p.pid}/io").read_text().split("\n") if l)
    rc = p.wait()
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    print(f"input {inp}: {size} bytes; exit {rc}; {wall:.1f} s wall, {ru.ru_utime:.1f} s user, "
          f"{ru.ru_stime:.1f} s sys, load {os.getloadavg()[0]:.2f}")
    for k in ["rchar", "wchar", "read_bytes", "write_bytes"]:
        print(f"  {k:12s} {int(io[k]) / 1e9:8.3f} GB  {int(io[k]) / size:6.2f} per input byte")
    print(f"  {'rchar+wchar':12s} {(int(io['rchar']) + int(io['wchar'])) / 1e9:8.3f} GB  "
          f"{(int(io['rchar']) + int(io['wchar'])) / size:6.2f} per input byte")
    stem = pathlib.Path(inp).name
    stem = stem[: stem.rfind(".")] if "." in stem else stem
    lines = [json.loads(l) for l in (pathlib.Path(out) / f"{stem}.log.jsonl").read_text().splitlines()]
    run = next(l["seconds"] for l in lines if l["routine"] == "run")
    total = 0.0
    for l in lines:
        if l["routine"] in STAGES:
            total += l["seconds"]
            print(f"  {l['routine']:24s} {l['seconds']:8.2f} s")
    print(f"  stage lines {total:.2f} s of the run's {run:.2f} s: {100 * total / run:.1f} %")


if __name__ == "__main__":
    main()
