"""PI's own PIPython drives `resodrive serve` as it would a C-867 (tests/tests/suite/serve_pipython.rs).

Usage: serve_pipython.py RESODRIVE STAGE VELOCITY_MM_S:DISTANCE_MM...

Starts `RESODRIVE serve STAGE --listen 127.0.0.1:0 --speed 0`, connects through PIPython's
pure-Python socket gateway, and checks: *IDN?, pitools.startup with FRF, a MOV of two axes
waited on with pitools.waitontarget and read back with qPOS within the settle window, a MOV
beyond travel refused with GCSError 7 (nothing moves), an unknown command refused with
GCSError 2, and PIPython's Datarecorder recording a move whose recorded positions match it.
Then, for each VELOCITY_MM_S:DISTANCE_MM and each drive scheme selected by SPA, it records
a slow MVR of DISTANCE_MM at VELOCITY_MM_S on axis 1 and prints the recorded following
error over the cruise as JSON (the Rust side compares it with `resodrive run`). Exit status 3: PIPython is missing.
"""

import json
import signal
import subprocess
import sys

try:
    from pipython import GCSDevice, GCSError, datarectools, pitools
    from pipython.pidevice.interfaces.pisocket import PISocket
except ImportError as e:  # the Rust test turns this into a failure, never a skip
    print(f"pipython is not installed: {e}", file=sys.stderr)
    sys.exit(3)

DRIVE_PARAM = 0x70000001  # resodrive-serve's drive-scheme parameter
SETTLE_WINDOW_PARAM = 0x36
SERVO_TIME_PARAM = 0x0E000200
ACCELERATION_PARAM = 0x0B
# Excluded from the cruise statistics after the acceleration phase [s], as `resodrive run`
# excludes 20 ms after its ramp's acceleration by default.
SETTLE_S = 0.02


def check(cond, what):
    if not cond:
        raise AssertionError(what)


def expect_gcs_error(code, what, fn, *args):
    try:
        fn(*args)
    except GCSError as e:
        check(e.val == code, f"{what}: GCSError {e.val}, expected {code}")
        return
    raise AssertionError(f"{what}: no GCSError {code}")


def record_move(dev, axis, distance, options, numvalues):
    """Records `numvalues` servo cycles of MVR `axis` `distance` with PIPython's Datarecorder."""
    drec = datarectools.Datarecorder(dev)
    drec.samplerate = 1  # RTR 1: every servo cycle
    drec.numvalues = numvalues
    drec.options = options
    drec.sources = [axis] * len(options)
    drec.trigsources = datarectools.TriggerSources.POSITION_CHANGING_COMMAND_1
    drec.arm()
    dev.MVR(axis, distance)
    pitools.waitontarget(dev, axes=[axis], timeout=120)
    header, data = drec.getdata(timeout=120)
    check(len(data) == len(options), f"{len(data)} columns for {len(options)} tables")
    check(all(len(c) == numvalues for c in data), "every table holds numvalues points")
    return header, data, drec.sampletime


def main():
    binary, stage = sys.argv[1], sys.argv[2]
    moves = [tuple(float(x) for x in arg.split(":")) for arg in sys.argv[3:]]
    server = subprocess.Popen(
        [binary, "serve", stage, "--listen", "127.0.0.1:0", "--speed", "0"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = server.stdout.readline()
        check(line.startswith("listening on "), f"first line {line!r}")
        host, port = line.split()[-1].rsplit(":", 1)
        result = session(host, int(port), moves)
    finally:
        server.send_signal(signal.SIGTERM)
        try:
            _, err = server.communicate(timeout=30)
        except subprocess.TimeoutExpired:
            server.kill()
            raise
    check(server.returncode == 0, f"serve exit status {server.returncode} after SIGTERM: {err}")
    check("stopped after" in err, f"serve said on SIGTERM: {err}")
    print(json.dumps(result))


def session(host, port, moves):
    RO = datarectools.RecordOptions
    with GCSDevice(gateway=PISocket(host, port)) as dev:
        idn = dev.qIDN()
        check(", C-867" in idn, f"*IDN? {idn!r}")
        check(dev.axes == ["1", "2"], f"axes {dev.axes}")
        check(dev.qCST() == {"1": "x", "2": "y"}, f"CST? {dev.qCST()}")
        pitools.startup(dev, refmodes="FRF")
        check(all(dev.qFRF().values()), f"FRF? {dev.qFRF()}")
        check(all(dev.qSVO().values()), f"SVO? {dev.qSVO()}")

        # A move of both axes, waited on as a PI user does, within the settle window.
        targets = {"1": 1.0, "2": -0.5}
        dev.MOV(targets)
        pitools.waitontarget(dev, axes=list(targets), timeout=120)
        window = dev.qSPA(["1", "2"], [SETTLE_WINDOW_PARAM] * 2)
        pos = dev.qPOS()
        for axis, target in targets.items():
            tol = window[axis][SETTLE_WINDOW_PARAM]
            check(0 < tol <= 1e-3, f"settle window {tol} mm")
            check(abs(pos[axis] - target) <= tol, f"axis {axis} at {pos[axis]} for {target} (±{tol})")
        check(all(dev.qONT().values()), "on target")

        # Beyond travel: error 7 and nothing moves.
        tmx = dev.qTMX()["1"]
        before = dev.qMOV()
        expect_gcs_error(7, "MOV beyond TMX", dev.MOV, {"1": 0.5, "2": tmx + 1.0})
        check(dev.qMOV() == before, f"targets changed by a refused MOV: {dev.qMOV()} from {before}")
        check(not any(dev.IsMoving().values()), "an axis moves after a refused MOV")
        # Unknown commands: error 2, as a set command and as a query.
        expect_gcs_error(2, "unknown command", dev.send, "XYZ 1 2")
        expect_gcs_error(2, "unknown query", dev.read, "XYZ?")
        check(dev.qERR() == 0, "errors are cleared by reading them")

        # The data recorder records a move and its positions match it.
        servo_s = dev.qSPA("1", SERVO_TIME_PARAM)["1"][SERVO_TIME_PARAM]
        check(abs(servo_s - 5e-5) < 1e-12, f"servo time {servo_s}")
        start = dev.qMOV()["1"]  # MVR counts from the target
        dev.VEL("1", 1.0)
        _, data, dt = record_move(dev, "1", 0.2, [RO.COMMANDED_POSITION_1, RO.ACTUAL_POSITION_2], 8192)
        commanded, actual = data
        tol = window["1"][SETTLE_WINDOW_PARAM]
        check(abs(dt - servo_s) < 1e-12, f"sample time {dt}")
        # The first sample is the first servo cycle of the move (a·T²/2 = 0.125 nm on).
        check(abs(commanded[0] - start) < 1e-6, f"recording starts at {commanded[0]}, target was {start}")
        check(abs(actual[0] - start) <= tol, f"recording starts at {actual[0]}, target was {start}")
        check(abs(commanded[-1] - (start + 0.2)) < 1e-9, f"command ends at {commanded[-1]}")
        check(all(b >= a for a, b in zip(commanded, commanded[1:])), "the command runs backwards")
        check(abs(actual[-1] - (start + 0.2)) <= tol, f"axis ends at {actual[-1]}")
        # 0.2 mm at 1 mm/s: the command is at 1 mm/s in the middle of the move.
        mid = int(round(0.1 / dt))  # the move takes 0.2 s
        v_mid = (commanded[mid + 100] - commanded[mid - 100]) / (200 * dt)
        check(abs(v_mid - 1.0) < 1e-6, f"commanded velocity {v_mid} mm/s mid-move")
        lag = max(abs(c - a) for c, a in zip(commanded, actual))
        check(lag < 0.01, f"the axis lags the command by {lag} mm")

        # Slow moves under each drive, selected through SPA, the following error recorded.
        slow = []
        for velocity, distance in moves:
            slow.append(slow_moves(dev, servo_s, velocity, distance))
        dev.SPA("1", DRIVE_PARAM, "dsdf")
    return {"pipython": __import__("pipython").__version__, "moves": slow}


def slow_moves(dev, servo_s, velocity, distance):
    """MVR `distance` at `velocity` on axis 1 under each drive; the recorded cruise error."""
    RO = datarectools.RecordOptions
    dev.VEL("1", velocity)
    accel = dev.qSPA("1", ACCELERATION_PARAM)["1"][ACCELERATION_PARAM]
    move_s = distance / velocity + velocity / accel
    numvalues = min(8192, int(round((move_s + 0.02) / servo_s)))
    first = int(round((velocity / accel + SETTLE_S) / servo_s))
    last = int((distance / velocity) / servo_s)  # the deceleration starts here
    check(last - first > 1000, f"cruise of {last - first} samples")
    drives = {}
    for drive in ["single_source", "dsdf"]:
        dev.SPA("1", DRIVE_PARAM, drive)
        check(dev.qSPA("1", DRIVE_PARAM)["1"][DRIVE_PARAM] == drive, f"SPA drive {drive}")
        options = [RO.POSITION_ERROR_3, RO.COMMANDED_POSITION_1, RO.ACTUAL_POSITION_2]
        _, data, _ = record_move(dev, "1", distance, options, numvalues)
        error, commanded, actual = data
        check(
            all(abs(e - (c - a)) < 1e-12 for e, c, a in zip(error, commanded, actual)),
            "position error = commanded − actual",
        )
        v = (commanded[last - 10] - commanded[first]) / ((last - 10 - first) * servo_s)
        check(abs(v - velocity) < 1e-9, f"cruise at {v} mm/s")
        cruise = [e * 1e6 for e in error[first:last]]  # mm → nm
        drives[drive] = {
            "max_abs_error_nm": max(abs(e) for e in cruise),
            "rms_error_nm": (sum(e * e for e in cruise) / len(cruise)) ** 0.5,
            "samples": len(cruise),
        }
    return {
        "velocity_mm_s": velocity,
        "distance_mm": distance,
        "acceleration_mm_s2": accel,
        "cruise_start_s": first * servo_s,
        "cruise_end_s": last * servo_s,
        "drives": drives,
    }


if __name__ == "__main__":
    main()
