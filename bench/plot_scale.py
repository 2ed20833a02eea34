#!/usr/bin/env python3
"""Plot how gravifix scales with the input: peak RSS and wall time against input size.

Reads a CSV with the header

    size_faces,wall_s,cpu_s,peak_rss_mb,label

(one row per run; rows with the same label form one series, e.g. one per gravifix command and one
for a reference tool) and writes a PNG with two panels, both with a logarithmic size axis: peak
RSS (MB) and wall time (s; CPU time dotted in the same colour). Series named with --reference are
drawn dashed in grey.

    bench/plot_scale.py RESULTS.csv [-o OUT.png] [--title TEXT] [--reference LABEL ...]

Needs matplotlib (Debian package python3-matplotlib). When the interpreter running the script
lacks it and /usr/bin/python3 is another interpreter, the script runs itself again with that one
(Debian's packages are installed for it).
"""
import argparse
import csv
import os
import sys

COLUMNS = ["size_faces", "wall_s", "cpu_s", "peak_rss_mb", "label"]
REEXEC_MARK = "GRAVIFIX_PLOT_SCALE_REEXEC"


def fail(message):
    sys.exit(f"plot_scale.py: {message}")


def read_rows(path):
    try:
        handle = open(path, newline="", encoding="utf-8")
    except OSError as e:
        fail(f"{path}: cannot open: {e.strerror}")
    with handle:
        reader = csv.reader(handle)
        header = [h.strip() for h in next(reader, [])]
        if header != COLUMNS:
            fail(f"{path}: line 1: expected the header {','.join(COLUMNS)}, found {','.join(header) or 'nothing'}")
        series = {}
        for line, row in enumerate(reader, start=2):
            if not row or all(not cell.strip() for cell in row):
                continue
            if len(row) != len(COLUMNS):
                fail(f"{path}: line {line}: expected {len(COLUMNS)} fields, found {len(row)}")
            try:
                size, wall, cpu, rss = (float(cell) for cell in row[:4])
            except ValueError:
                fail(f"{path}: line {line}: size_faces, wall_s, cpu_s and peak_rss_mb must be numbers")
            if size <= 0:
                fail(f"{path}: line {line}: size_faces must be positive (the size axis is logarithmic)")
            series.setdefault(row[4].strip(), []).append((size, wall, cpu, rss))
    if not series:
        fail(f"{path}: no data rows")
    for points in series.values():
        points.sort()
    return series


def import_pyplot():
    try:
        import matplotlib
    except ImportError:
        debian = "/usr/bin/python3"
        if (os.path.exists(debian) and os.path.realpath(sys.executable) != os.path.realpath(debian)
                and not os.environ.get(REEXEC_MARK)):
            os.environ[REEXEC_MARK] = "1"
            os.execv(debian, [debian, os.path.abspath(__file__)] + sys.argv[1:])
        fail(f"matplotlib is not installed for {sys.executable}. Install the Debian package "
             "python3-matplotlib (apt-get install python3-matplotlib) and run this script with "
             "/usr/bin/python3, or install matplotlib for this interpreter.")
    matplotlib.use("Agg")  # files only, no display needed
    import matplotlib.pyplot as plt
    return plt


def size_label(x, _pos=None):
    for unit, name in ((1e9, "G"), (1e6, "M"), (1e3, "K")):
        if x >= unit:
            return f"{x / unit:g}{name}"
    return f"{x:g}"


def plot(series, out_path, title, references):
    plt = import_pyplot()
    from matplotlib.ticker import FuncFormatter

    fig, (ax_rss, ax_time) = plt.subplots(1, 2, figsize=(12, 4.8))
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    markers = "osD^v<>ph*"
    n = 0
    for label, points in series.items():
        sizes = [p[0] for p in points]
        if label in references:
            style = dict(color="0.45", linestyle="--", marker="x")
        else:
            style = dict(color=colours[n % len(colours)], linestyle="-", marker=markers[n % len(markers)])
            n += 1
        ax_rss.plot(sizes, [p[3] for p in points], label=label, **style)
        ax_time.plot(sizes, [p[1] for p in points], label=f"{label} (wall)", **style)
        ax_time.plot(sizes, [p[2] for p in points], label=f"{label} (cpu)", color=style["color"], linestyle=":",
                     marker=style["marker"], markersize=3, alpha=0.7)
    for ax, ylabel, heading in ((ax_rss, "peak RSS (MB)", "Peak memory"), (ax_time, "time (s)", "Time")):
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(size_label))
        ax.set_xlabel("input size (triangles)")
        ax.set_ylabel(ylabel)
        ax.set_title(heading)
        ax.set_ylim(bottom=0)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize="small")
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    try:
        fig.savefig(out_path, dpi=120)
    except OSError as e:
        fail(f"{out_path}: cannot write: {e.strerror}")
    print(f"wrote {out_path} ({sum(len(p) for p in series.values())} runs, {len(series)} series)")


def main():
    parser = argparse.ArgumentParser(description="Peak RSS and wall time against input size, from a CSV.")
    parser.add_argument("csv", help="CSV with the header " + ",".join(COLUMNS))
    parser.add_argument("-o", "--output", help="PNG to write (default: the CSV's name with .png)")
    parser.add_argument("--title", default="", help="a title over both panels")
    parser.add_argument("--reference", action="append", default=[], metavar="LABEL",
                        help="a label to draw as the reference (grey, dashed); may be repeated")
    args = parser.parse_args()
    series = read_rows(args.csv)
    unknown = [r for r in args.reference if r not in series]
    if unknown:
        fail(f"--reference {', '.join(unknown)}: no such label in {args.csv} (labels: {', '.join(series)})")
    out_path = args.output or os.path.splitext(args.csv)[0] + ".png"
    plot(series, out_path, args.title, set(args.reference))


if __name__ == "__main__":
    main()
