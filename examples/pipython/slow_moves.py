#!/usr/bin/env python3
"""A slow move under each drive scheme, recorded with PI's data recorder, as on a C-867.

Start the virtual controller first (it listens on 127.0.0.1:50000 by default):

    resodrive serve stages/u781-xy.toml

then run this script with PIPython installed (`pip install pipython matplotlib`):

    python3 examples/pipython/slow_moves.py [--host 127.0.0.1] [--port 50000]
        [--axis 1] [--velocity 0.01] [--distance 0.004] [--plot following_error.png]

It references the stage (pitools.startup with FRF), then, for each drive scheme the
controller offers (parameter 0x70000001: single_source, dsdf), moves the axis by
--distance mm at --velocity mm/s while the data recorder records the commanded position,
the actual position and the position error every servo cycle, prints the following error
over the constant-velocity part of the move and plots it. Everything below is ordinary
PIPython; only the connection differs from hardware: PI's ConnectTCPIP needs PI's native
library, so the script hands PIPython its pure-Python socket gateway instead (PIPython 2.11
closes that socket twice on exit and prints a harmless "OSError: Bad file descriptor").
"""

import argparse

from pipython import GCSDevice, datarectools, pitools
from pipython.pidevice.interfaces.pisocket import PISocket

DRIVE_PARAM = 0x70000001  # the simulator's drive-scheme parameter (CHAR: scheme name)
ACCELERATION_PARAM = 0x0B  # closed-loop acceleration [mm/s²]
SERVO_TIME_PARAM = 0x0E000200  # servo update time [s]
MAX_POINTS = 8192  # points per record table (HDR? says so too)
SETTLE_S = 0.02  # left out of the statistics after the acceleration [s]


def record_slow_move(dev, axis, velocity, distance, servo_s):
    """MVR `distance` at `velocity`, recorded; (time [s], following error [nm]) of the cruise."""
    RO = datarectools.RecordOptions
    accel = dev.qSPA(axis, ACCELERATION_PARAM)[axis][ACCELERATION_PARAM]
    move_s = distance / velocity + velocity / accel
    # Record every servo cycle if the move fits in a table, else every n-th.
    rate = max(1, int((move_s / servo_s) // MAX_POINTS) + 1)
    drec = datarectools.Datarecorder(dev)
    drec.samplerate = rate  # RTR
    drec.numvalues = min(MAX_POINTS, int(move_s / (servo_s * rate)) + 1)
    drec.options = [RO.COMMANDED_POSITION_1, RO.ACTUAL_POSITION_2, RO.POSITION_ERROR_3]
    drec.sources = [axis] * 3
    drec.trigsources = datarectools.TriggerSources.POSITION_CHANGING_COMMAND_1
    dev.VEL(axis, velocity)
    drec.arm()
    dev.MVR(axis, distance)
    pitools.waitontarget(dev, axes=[axis], timeout=600)
    _, (commanded, actual, error) = drec.getdata(timeout=600)
    dt = drec.sampletime
    first = int((velocity / accel + SETTLE_S) / dt)  # after the acceleration
    last = int((distance / velocity) / dt)  # before the deceleration
    t = [i * dt for i in range(first, last)]
    return t, [e * 1e6 for e in error[first:last]]  # mm → nm


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--host", default="127.0.0.1")
    parser.add_argument("--port", type=int, default=50000)
    parser.add_argument("--axis", default="1")
    parser.add_argument("--velocity", type=float, default=0.01, help="mm/s")
    parser.add_argument("--distance", type=float, default=0.004, help="mm")
    parser.add_argument("--plot", default="following_error.png", help="'' for no plot")
    args = parser.parse_args()

    with GCSDevice(gateway=PISocket(args.host, args.port)) as pidevice:
        print("connected:", pidevice.qIDN().strip())
        print("axes:", pidevice.axes, "stages:", pidevice.qCST())
        pitools.startup(pidevice, refmodes=["FRF"])
        axis = args.axis
        servo_s = pidevice.qSPA(axis, SERVO_TIME_PARAM)[axis][SERVO_TIME_PARAM]
        drives = [line.split(":", 1)[1].strip()
                  for line in pidevice.qHPA().splitlines() if line.startswith("drive scheme")]
        own = pidevice.qSPA(axis, DRIVE_PARAM)[axis][DRIVE_PARAM]
        curves = {}
        for drive in drives:
            pidevice.SPA(axis, DRIVE_PARAM, drive)
            t, err_nm = record_slow_move(pidevice, axis, args.velocity, args.distance, servo_s)
            rms = (sum(e * e for e in err_nm) / len(err_nm)) ** 0.5
            peak = max(abs(e) for e in err_nm)
            print(f"{drive:>14}: {args.velocity} mm/s, following error RMS {rms:.3f} nm, "
                  f"max {peak:.3f} nm over {t[-1] - t[0]:.3f} s")
            curves[drive] = (t, err_nm)
        pidevice.SPA(axis, DRIVE_PARAM, own)

    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: no plot")
            return
        fig, ax = plt.subplots(figsize=(8, 4))
        for drive, (t, err_nm) in curves.items():
            ax.plot(t, err_nm, label=drive, linewidth=0.8)
        ax.set_xlabel("time since the move started [s]")
        ax.set_ylabel("following error [nm]")
        ax.set_title(f"axis {args.axis} at {args.velocity} mm/s (C-867 data recorder)")
        ax.legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=120)
        print("plot:", args.plot)


if __name__ == "__main__":
    main()
