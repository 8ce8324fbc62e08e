#!/usr/bin/env python3
"""Fit the adaptive PID of stages/piline-single-axis.toml to the paper's SINGLE-SOURCE data.

Usage:
    cargo build --release -p resodrive
    python3 tools/fit_controller.py [--stage FILE] [--set KEY=VALUE ...] [--sweeps N]
                                    [--start JSON] [--out FILE.json]

What is fitted: one gain set and schedule (kp, ki, kd at rest, speed_ref, exponent, floor of
`adaptive_pid`), the same for both drives as on a real C-867. Only single-source runs enter
the objective; DSDF, the sines and the noise levels are then predictions (docs/reproduction.md).

The data (paper, MODEL.md §7):
    ω0 ≈ 150 rad/s at 0.2 mm/s and ≈ 350 rad/s at 0.6 mm/s   (Sec. II-D, eq. 15)
    single-source max error ≈ 20 nm at 0.001 mm/s             (Fig. 18)
                            ≈ 500 nm at 0.025 mm/s            (Fig. 19)
                            > 1000 nm at 0.1 mm/s             (Fig. 20)

The objective, on the steady state (settle 0.5 s of a 2 s run: past the ramp and at least five
stick-slip periods at ω ≥ 63 rad/s; ≥ 10 periods measured):
    J = ln²(ω0(0.2)/150) + ln²(ω0(0.6)/350)
      + ln²(e(0.001)/20) + ln²(e(0.025)/500) + min(0, ln(e(0.1)/1000))²
with ω0 the run's stick→slip rate (`stick_slip_rad_s`) and e its max |error| [nm]. A run
without stick-slip counts ω0 as 1 rad/s (heavily penalized). Every term is a log ratio, so a
factor 2 off costs the same anywhere.

The search: coordinate (pattern) search in log space over the six parameters from --start
(default: the schedule of the issue's findings, kp 1e7, ki 4e8, kd 1e4,
speed_ref 1e-6 m/s, exponent 1.1, floor 0.003), factor 2 then √2 then 2^¼; each evaluation runs five
`resodrive run`s (two at a time). Deterministic: same binary, stage and start give the same
result. It prints every improvement and, at the end, the best parameters as --set lines and
as a TOML table, and writes them with the per-target numbers to --out (JSON).
"""
import argparse
import json
import math
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BIN = os.path.join(ROOT, "target/release/resodrive")

# (velocity mm/s, what, paper value): the single-source data the fit uses.
OMEGA0 = [(0.2, 150.0), (0.6, 350.0)]  # Sec. II-D: ω0 ≈ 150 and ≈ 350 rad/s
ERRORS = [(0.001, 20.0), (0.025, 500.0)]  # Figs. 18, 19: ≈ 20 nm, ≈ 500 nm
LOWER = [(0.1, 1000.0)]  # Fig. 20: > 1000 nm
DURATION_S = 2.0
SETTLE_S = 0.5

PARAMS = [
    ("kp_per_m", 1e7),
    ("ki_per_m_s", 4e8),
    ("kd_s_per_m", 1e4),
    ("speed_ref_m_s", 1e-6),
    ("speed_exponent", 1.1),
    ("min_gain_scale", 0.003),
]
# The exponent moves additively (it is already a log-slope); the rest multiplicatively.
ADDITIVE = {"speed_exponent"}


def run(stage, sets, axis, velocity, seed):
    cmd = [BIN, "run", stage, "--drive", "single_source", "--velocity-mm-s", str(velocity),
           "--duration-s", str(DURATION_S), "--settle-s", str(SETTLE_S), "--seed", str(seed),
           "--json"]
    for s in sets:
        cmd += ["--set", s]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if out.returncode != 0:
        raise SystemExit(f"resodrive run failed ({out.returncode}): {out.stderr.strip()}")
    return json.loads(out.stdout)["axes"][axis]


def evaluate(args, params):
    sets = list(args.set) + [f"{args.axis}.controller.{k}={v:.6g}" for k, v in params.items()]
    velocities = sorted({v for v, _ in OMEGA0 + ERRORS + LOWER})
    with ThreadPoolExecutor(2) as ex:
        rows = dict(zip(velocities, ex.map(
            lambda v: run(args.stage, sets, args.axis, v, args.seed), velocities)))
    terms = {}
    for v, p in OMEGA0:
        w = rows[v]["stick_slip_rad_s"] or 1.0
        terms[f"omega0_{v}mm_s"] = (w, p, math.log(w / p) ** 2)
    for v, p in ERRORS:
        e = max(rows[v]["max_abs_error_nm"], 1e-3)
        terms[f"error_{v}mm_s"] = (e, p, math.log(e / p) ** 2)
    for v, p in LOWER:
        e = max(rows[v]["max_abs_error_nm"], 1e-3)
        terms[f"error_{v}mm_s"] = (e, p, min(0.0, math.log(e / p)) ** 2)
    return sum(t[2] for t in terms.values()), terms


def step(params, key, factor, sign):
    p = dict(params)
    if key in ADDITIVE:
        p[key] = max(0.1, p[key] + sign * math.log2(factor))
    else:
        p[key] = p[key] * factor ** sign
        if key == "min_gain_scale":
            p[key] = min(p[key], 1.0)
    return p


def show(j, terms):
    return f"J={j:.4f} " + " ".join(f"{k}:{t[0]:.1f}/{t[1]:g}" for k, t in terms.items())


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--stage", default=os.path.join(ROOT, "stages/piline-single-axis.toml"))
    ap.add_argument("--axis", default="x")
    ap.add_argument("--set", action="append", default=[], help="physics override (repeatable)")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--sweeps", type=int, default=6, help="sweeps per step size")
    ap.add_argument("--start", help="JSON object of starting parameters")
    ap.add_argument("--out", help="write the result here (JSON)")
    args = ap.parse_args()
    if not os.path.exists(BIN):
        raise SystemExit(f"{BIN} not found: run `cargo build --release -p resodrive` first")
    params = dict(PARAMS)
    if args.start:
        params.update(json.loads(args.start))
    best, terms = evaluate(args, params)
    print("start", params, show(best, terms), flush=True)
    evaluations = 1
    for factor in (2.0, math.sqrt(2.0), 2.0 ** 0.25):
        for _ in range(args.sweeps):
            improved = False
            for key, _ in PARAMS:
                for sign in (1, -1):
                    trial = step(params, key, factor, sign)
                    j, t = evaluate(args, trial)
                    evaluations += 1
                    if j < best - 1e-9:
                        best, terms, params, improved = j, t, trial, True
                        print(f"×{factor:.3f} {key} {'+' if sign > 0 else '-'}", show(j, t),
                              flush=True)
                        break
            if not improved:
                break
    print(f"best after {evaluations} evaluations:", show(best, terms))
    for k, v in params.items():
        print(f"--set {args.axis}.controller.{k}={v:.6g}")
    print("[axis.controller]")
    for k, v in params.items():
        print(f"{k} = {v:.4g}")
    if args.out:
        with open(args.out, "w") as f:
            json.dump({"objective": best, "parameters": params, "evaluations": evaluations,
                       "terms": {k: {"simulated": t[0], "paper": t[1], "cost": t[2]}
                                 for k, t in terms.items()},
                       "sets": args.set, "seed": args.seed}, f, indent=2)


if __name__ == "__main__":
    sys.exit(main())
