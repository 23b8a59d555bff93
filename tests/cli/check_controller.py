#!/usr/bin/python3
"""check-controller on the example plug-in (passes, exit 0) and on one broken variant per
class of fault (tests/plugins/faulty.c: fails, exit 1, naming the check and why).

usage: check_controller.py DOBIBS_SIM_BINARY PLUGIN_DIR
"""

import os
import subprocess
import sys

# library -> (failing check, text its line must contain)
BROKEN = {
    "crash": ("determinism", "the plug-in crashed: signal 11"),
    "step_error": ("flight", "step returned an error at t = 1"),
    "nan": ("flight", "returned a non-finite thrust"),
    "shared_state": ("determinism", "gave other outputs for the same inputs"),
    "hover_bias": ("hover", "expected m g = 15.696"),
    "nan_input_ok": ("non-finite", "gave DOBIBS_OK with non-finite outputs"),
    "log_short": ("sizes", "left log channel 'e_R' value 3 of 4 unwritten"),
    "log_overflow": ("sizes", "wrote beyond its log (11 values declared)"),
    "refuse_version": ("load", "refused plug-in ABI version 1"),
    "abi": ("load", "built for plug-in ABI version 99"),
    "bad_table": ("load", "logs[2] ('a_cmd') declares 0 values"),
    "nosym": ("load", "not a dobibs-sim plug-in"),
}


def check(binary, lib, *extra):
    p = subprocess.run([binary, "check-controller", lib, "--duration", "5", *extra],
                       capture_output=True, text=True, timeout=600)
    return p.returncode, p.stdout + p.stderr


def main():
    binary, plugins = sys.argv[1], sys.argv[2]
    failures = 0
    code, out = check(binary, os.path.join(plugins, "libplugin_pd.so"))
    print(out)
    if code != 0 or "result: PASS (10 checks)" not in out:
        print(f"FAIL the example plug-in: exit {code}")
        failures += 1
    code, out = check(binary, os.path.join(plugins, "libplugin_pd.so"), "--params", "{k_R: 0}")
    if code != 3 or "k_R and k_omega must be positive" not in out:
        print(f"FAIL parameters the plug-in refuses: exit {code}\n{out}")
        failures += 1
    code, out = check(binary, os.path.join(plugins, "libplugin_pd.so"), "--params", "{k_pp: 1}")
    if code != 3 or "did you mean 'k_p'" not in out:
        print(f"FAIL an unknown parameter: exit {code}\n{out}")
        failures += 1
    for name, (failing, why) in BROKEN.items():
        code, out = check(binary, os.path.join(plugins, f"libplugin_{name}.so"))
        lines = [l for l in out.splitlines() if l.startswith(f"FAIL  {failing}")]
        ok = code == 3 and lines and why in lines[0] and "result: FAIL" in out
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {lines[0] if lines else out.strip()[-300:]}")
        failures += 0 if ok else 1
    print(f"{failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
