"""The attitude filter's 2nd-order Butterworth (250 Hz, 30 Hz cut-off) against scipy.signal.butter."""
import os
import subprocess
import sys
import tempfile

import numpy as np
from scipy.signal import butter


def main():
    tests = sys.argv[1]
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "butter.txt")
        env = dict(os.environ, DOBIBS_SITL_BUTTER_OUT=path)
        subprocess.run([tests, "--gtest_filter=SitlButterworth.DesignMatches*"], check=True,
                       env=env, stdout=subprocess.DEVNULL)
        b0, b1, b2, a1, a2 = np.loadtxt(path)
    b, a = butter(2, 30.0, btype="low", fs=250.0)
    ours_b, ours_a = np.array([b0, b1, b2]), np.array([1.0, a1, a2])
    err = max(np.max(np.abs(ours_b - b)), np.max(np.abs(ours_a - a)))
    print("scipy b", b, "a", a)
    print("ours  b", ours_b, "a", ours_a)
    print(f"max abs difference {err:.2e}")
    ok = err < 1e-12
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
