#!/usr/bin/python3
"""Animate a flight: a trace file (from `dobibs-sim run`) or a scenario flown in process.

usage: scripts/animate.py TRACE.h5 [-o flight.gif|flight.mp4] [--fps 15] [--speed S]
       scripts/animate.py --run CONFIG.yaml [--seed N] [--set key=value ...] [-o ...]

Draws the vehicle's body frame and rotors in 3-D over the reference and the flown path, with
the time and panels of the position error and (for a law with an observer) d_hat against the
true disturbance d_f. GIF through Pillow (Debian python3-pil), MP4 through ffmpeg.
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "python"))
sys.dont_write_bytecode = True

import dobibs  # noqa: E402
from dobibs.scripting import run_main  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("trace", nargs="?", help="trace file written by dobibs-sim run")
    ap.add_argument("--run", metavar="CONFIG", help="fly this scenario in process instead")
    ap.add_argument("--seed", type=int)
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("-o", "--output", default="flight.gif", help=".gif or .mp4 (default flight.gif)")
    ap.add_argument("--fps", type=float, default=15)
    ap.add_argument("--speed", type=float, help="simulated seconds per video second")
    ap.add_argument("--panels", default="error,disturbance",
                    help="comma-separated: error, disturbance (or 'none')")
    a = ap.parse_args()
    if (a.trace is None) == (a.run is None):
        ap.error("give a trace file or --run CONFIG")
    tr = dobibs.run(a.run, seed=a.seed, set=a.set) if a.run else dobibs.load_trace(a.trace)
    panels = [] if a.panels == "none" else [p for p in a.panels.split(",") if p]
    out = dobibs.animate(tr, a.output, fps=a.fps, speed=a.speed, panels=panels)
    print(f"wrote {out} ({tr.controller}, status {tr.status}, {tr.time[-1]:.2f} s)")
    return 0


if __name__ == "__main__":
    run_main(main)
