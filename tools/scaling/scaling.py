#!/usr/bin/env python3
"""Scaling with work: wall time and peak memory of `resodrive run` against the simulated
duration and against the axis count. Writes tools/scaling/scaling.csv and draws
tools/scaling/scaling.svg (plain SVG from the standard library: nothing to install).

    tools/scaling/scaling.py [--binary target/release/resodrive] [--durations 1,10,60,600]
                             [--axes-duration 2] [--plot-only]

Duration sweep: stages/piline-single-axis.toml (the preset, DSDF drive, a 0.1 mm 1 Hz sine), each
duration run without and with `--mcap` (the recording streams: its memory must not grow with
the run either). Axis sweep: tools/scaling/axes-N.toml, N identical horizontal axes stacked
(the preset's axis by reference), the first axis on the sine, the others holding, for
`--axes-duration` seconds. Each point is one run (wall time by the clock around the process,
peak memory the run's own `peak_rss_mb` (VmHWM), CPU time user + system from wait4).
"""

import argparse
import csv
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
# A trajectory whose work per second does not change with the duration: a ramp runs into the
# 25 mm travel's stop after 4 min at 0.1 mm/s and then costs less, a 1 Hz sine of 0.1 mm
# repeats the same motion for any length.
TRAJECTORY = ["--trajectory", "sine", "--amplitude-mm", "0.1", "--frequency-hz", "1"]
FIELDS = ["sweep", "stage", "axes", "duration_s", "mcap", "wall_s", "cpu_s", "peak_rss_mb",
          "mcap_bytes", "realtime_factor"]


def run_once(binary, stage, duration_s, mcap_path):
    """One run: wall [s], CPU [s], peak RSS [MB], the run's realtime factor, MCAP bytes."""
    cmd = [binary, "run", stage, "--duration-s", str(duration_s), "--json"] + TRAJECTORY
    if mcap_path:
        cmd += ["--mcap", mcap_path, "--force"]
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL)
    out = proc.stdout.read()
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.monotonic() - start
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"{' '.join(cmd)}: exit {os.waitstatus_to_exitcode(status)}")
    summary = json.loads(out)
    size = os.path.getsize(mcap_path) if mcap_path else 0
    # Peak memory as the run reports it (its VmHWM): wait4's ru_maxrss would count the
    # Python process the child was forked from, before the exec.
    return wall, usage.ru_utime + usage.ru_stime, summary["peak_rss_mb"], \
        summary.get("realtime_factor", float("nan")), size


def measure(args):
    rows = []
    preset = os.path.join(ROOT, "stages", "piline-single-axis.toml")
    with tempfile.TemporaryDirectory() as tmp:
        mcap = os.path.join(tmp, "run.mcap")
        for d in args.durations:
            for with_mcap in (False, True):
                wall, cpu, rss, rtf, size = run_once(args.binary, preset, d,
                                                     mcap if with_mcap else None)
                rows.append(dict(sweep="duration", stage="stages/piline-single-axis.toml", axes=1,
                                 duration_s=d, mcap=int(with_mcap), wall_s=f"{wall:.3f}",
                                 cpu_s=f"{cpu:.3f}", peak_rss_mb=f"{rss:.1f}", mcap_bytes=size,
                                 realtime_factor=f"{rtf:.3f}"))
                print(rows[-1], file=sys.stderr, flush=True)
        for n in (1, 2, 3, 6):
            stage = os.path.join(HERE, f"axes-{n}.toml")
            wall, cpu, rss, rtf, size = run_once(args.binary, stage, args.axes_duration, None)
            rows.append(dict(sweep="axes", stage=f"tools/scaling/axes-{n}.toml", axes=n,
                             duration_s=args.axes_duration, mcap=0, wall_s=f"{wall:.3f}",
                             cpu_s=f"{cpu:.3f}", peak_rss_mb=f"{rss:.1f}", mcap_bytes=0,
                             realtime_factor=f"{rtf:.3f}"))
            print(rows[-1], file=sys.stderr, flush=True)
    with open(args.csv, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=FIELDS)
        w.writeheader()
        w.writerows(rows)


def load(path):
    with open(path) as f:
        return list(csv.DictReader(f))


# --- a small SVG plotter ---------------------------------------------------------------

import math

W, H = 430, 300          # one panel [px]
ML, MR, MT, MB = 62, 16, 34, 46
COLOURS = ["#1f77b4", "#d62728", "#2ca02c"]


def ticks_log(lo, hi):
    out = []
    e = math.floor(math.log10(lo))
    while 10 ** e <= hi * 1.0001:
        for m in (1, 2, 5):
            v = m * 10 ** e
            if lo * 0.9999 <= v <= hi * 1.0001:
                out.append(v)
        e += 1
    return out


def ticks_lin(lo, hi, n=5):
    step = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(step))
    step = min((s * mag for s in (1, 2, 5, 10) if s * mag >= step))
    v = math.ceil(lo / step) * step
    out = []
    while v <= hi + 1e-9:
        out.append(round(v, 10))
        v += step
    return out


def fmt(v):
    return f"{v:g}"


def panel(x0, y0, title, xlabel, ylabel, series, xlog, ylog, xr, yr, xticks=None):
    """SVG of one panel at (x0, y0); series: (label, [(x, y)], colour, dashed)."""
    pw, ph = W - ML - MR, H - MT - MB

    def sx(x):
        if xlog:
            return x0 + ML + pw * (math.log10(x) - math.log10(xr[0])) / (math.log10(xr[1]) - math.log10(xr[0]))
        return x0 + ML + pw * (x - xr[0]) / (xr[1] - xr[0])

    def sy(y):
        if ylog:
            return y0 + MT + ph * (1 - (math.log10(y) - math.log10(yr[0])) / (math.log10(yr[1]) - math.log10(yr[0])))
        return y0 + MT + ph * (1 - (y - yr[0]) / (yr[1] - yr[0]))

    s = [f'<rect x="{x0 + ML}" y="{y0 + MT}" width="{pw}" height="{ph}" fill="none" stroke="#444"/>',
         f'<text x="{x0 + ML + pw / 2}" y="{y0 + 20}" text-anchor="middle" font-weight="bold">{title}</text>',
         f'<text x="{x0 + ML + pw / 2}" y="{y0 + H - 10}" text-anchor="middle">{xlabel}</text>',
         f'<text transform="translate({x0 + 16},{y0 + MT + ph / 2}) rotate(-90)" text-anchor="middle">{ylabel}</text>']
    for v in (xticks or (ticks_log(*xr) if xlog else ticks_lin(*xr))):
        x = sx(v)
        s.append(f'<line x1="{x:.1f}" y1="{y0 + MT}" x2="{x:.1f}" y2="{y0 + MT + ph}" stroke="#ddd"/>')
        s.append(f'<text x="{x:.1f}" y="{y0 + MT + ph + 16}" text-anchor="middle">{fmt(v)}</text>')
    for v in (ticks_log(*yr) if ylog else ticks_lin(*yr)):
        y = sy(v)
        s.append(f'<line x1="{x0 + ML}" y1="{y:.1f}" x2="{x0 + ML + pw}" y2="{y:.1f}" stroke="#ddd"/>')
        s.append(f'<text x="{x0 + ML - 5}" y="{y + 4:.1f}" text-anchor="end">{fmt(v)}</text>')
    for k, (label, pts, colour, dashed) in enumerate(series):
        path = " ".join(f"{'M' if i == 0 else 'L'}{sx(x):.1f},{sy(y):.1f}" for i, (x, y) in enumerate(pts))
        dash = ' stroke-dasharray="5,4"' if dashed else ""
        s.append(f'<path d="{path}" fill="none" stroke="{colour}" stroke-width="1.6"{dash}/>')
        if not dashed:
            for x, y in pts:
                s.append(f'<circle cx="{sx(x):.1f}" cy="{sy(y):.1f}" r="3" fill="{colour}"/>')
        ly = y0 + MT + 14 + 15 * k
        s.append(f'<line x1="{x0 + ML + 8}" y1="{ly - 4}" x2="{x0 + ML + 26}" y2="{ly - 4}" stroke="{colour}" stroke-width="1.6"{dash}/>')
        s.append(f'<text x="{x0 + ML + 30}" y="{ly}">{label}</text>')
    return s


def plot(rows, path):
    dur = [r for r in rows if r["sweep"] == "duration"]
    axes = [r for r in rows if r["sweep"] == "axes"]
    f = float
    plain = [(f(r["duration_s"]), f(r["wall_s"]), f(r["peak_rss_mb"]), f(r["cpu_s"])) for r in dur if r["mcap"] == "0"]
    rec = [(f(r["duration_s"]), f(r["wall_s"]), f(r["peak_rss_mb"]), f(r["cpu_s"])) for r in dur if r["mcap"] == "1"]
    ds = [p[0] for p in plain + rec]
    times = [p[1] for p in plain + rec] + [p[3] for p in plain + rec]
    xr = (min(ds) / 1.5, max(ds) * 1.5)
    yr = (min(times) / 2, max(times) * 2)
    # Linear reference through the longest plain run's CPU time: time ∝ duration.
    d_last, _, _, c_last = max(plain)
    ref = [(x, c_last * x / d_last) for x in xr]
    s = panel(0, 0, "Time against simulated duration", "simulated duration [s]", "time [s]",
              [("run, CPU", [(p[0], p[3]) for p in plain], COLOURS[0], False),
               ("run --mcap, CPU", [(p[0], p[3]) for p in rec], COLOURS[1], False),
               ("run, wall (shared host)", [(p[0], p[1]) for p in plain], COLOURS[2], False),
               ("∝ duration", ref, "#888", True)], True, True, xr, yr)
    plain = [p[:3] for p in plain]
    rec = [p[:3] for p in rec]
    mem = [m for _, _, m in plain + rec] + [f(r["peak_rss_mb"]) for r in axes]
    mr = (0, max(mem) * 1.3)
    s += panel(W, 0, "Peak memory against simulated duration", "simulated duration [s]", "peak RSS [MB]",
               [("run", [(d, m) for d, _, m in plain], COLOURS[0], False),
                ("run --mcap", [(d, m) for d, _, m in rec], COLOURS[1], False)], True, False, xr, mr)
    na = [(f(r["axes"]), f(r["wall_s"]), f(r["peak_rss_mb"]), f(r["cpu_s"])) for r in axes]
    ar = (0, 6.5)
    wr = (0, max(max(w, c) for _, w, _, c in na) * 1.25)
    # Least-squares line of the CPU time: a constant (start-up, the stack) plus a cost per axis.
    xs, cs = [p[0] for p in na], [p[3] for p in na]
    xm, cm = sum(xs) / len(xs), sum(cs) / len(cs)
    slope = sum((x - xm) * (c - cm) for x, c in zip(xs, cs)) / sum((x - xm) ** 2 for x in xs)
    fit = [(x, cm + slope * (x - xm)) for x in (0.5, 6.5)]
    s += panel(0, H, f"Time against axis count ({fmt(f(axes[0]['duration_s']))} s simulated)",
               "axes", "time [s]",
               [("run, CPU", [(n, c) for n, _, _, c in na], COLOURS[0], False),
                ("run, wall (shared host)", [(n, w) for n, w, _, _ in na], COLOURS[2], False),
                (f"CPU fit: {cm - slope * xm:.2f} s + {slope:.3f} s an axis", fit, "#888", True)],
               False, False, ar, wr, xticks=[1, 2, 3, 4, 5, 6])
    s += panel(W, H, "Peak memory against axis count", "axes", "peak RSS [MB]",
               [("run", [(n, m) for n, _, m, _ in na], COLOURS[0], False)],
               False, False, ar, mr, xticks=[1, 2, 3, 4, 5, 6])
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{2 * W}" height="{2 * H}" '
           f'viewBox="0 0 {2 * W} {2 * H}" font-family="sans-serif" font-size="11">',
           f'<rect width="{2 * W}" height="{2 * H}" fill="white"/>'] + s + ["</svg>"]
    with open(path, "w") as fh:
        fh.write("\n".join(svg) + "\n")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--binary", default=os.path.join(ROOT, "target", "release", "resodrive"))
    p.add_argument("--durations", default="1,10,60,600",
                   type=lambda s: [float(x) for x in s.split(",")])
    p.add_argument("--axes-duration", type=float, default=2.0)
    p.add_argument("--csv", default=os.path.join(HERE, "scaling.csv"))
    p.add_argument("--svg", default=os.path.join(HERE, "scaling.svg"))
    p.add_argument("--plot-only", action="store_true", help="redraw the SVG from the CSV")
    args = p.parse_args()
    if not args.plot_only:
        measure(args)
    plot(load(args.csv), args.svg)


if __name__ == "__main__":
    main()
