#!/usr/bin/python3
"""The replica's Table 1, as `dobibs-sim sweep configs/sitl/table1.yaml` prints it.

usage: sitl_table1.py DOBIBS_SIM_BINARY REPO_ROOT

Flies the bundled sweep (the 2019 replica under the paper's W = (0, -15, 0) m/s, take-off and
8 s hover before switch-on, 4 laws x 20 paired seeds, RMSE of the truth and of the estimate)
and checks what docs/reproduction.md reports of it:
  - no run is lost;
  - in both metrics the paper's ordering BS > DOB-BS > IBS > DOB-IBS holds with non-overlapping
    95 % confidence intervals between neighbours;
  - against the estimate every row is within 2x of the paper's Table 1 (1.49-1.85 measured);
    against the truth BS and DOB-BS are within 2x and IBS, DOB-IBS within 3.2x (2.59 and 2.99
    measured: the GPS-delay mismatch, docs/reproduction.md);
  - summary.md prints the paper's column beside ours.
"""

import csv
import os
import subprocess
import sys
import tempfile

PAPER = {"BS": 0.26645, "DOB-BS": 0.14387, "IBS": 0.088845, "DOB-IBS": 0.052095}
ORDER = ["BS", "DOB-BS", "IBS", "DOB-IBS"]
# Largest accepted RMSE / paper per scenario and law: the 2x the docs claim, and for the truth
# metric's IBS and DOB-IBS the measured ratio plus ~0.16-0.2 (several times the 95 % CI of a
# 20-seed mean, ~2 % here, but not a different set-up).
BOUND = {"sitl-2019-estimate": {c: 2.0 for c in ORDER},
         "sitl-2019-truth": {"BS": 2.0, "DOB-BS": 2.0, "IBS": 2.75, "DOB-IBS": 3.2}}


def main():
    binary, repo = sys.argv[1], sys.argv[2]
    failures = []
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "t1")
        r = subprocess.run([binary, "sweep", os.path.join(repo, "configs/sitl/table1.yaml"), "-j", "2",
                            "-q", "-o", out], capture_output=True, text=True, timeout=900)
        if r.returncode != 0:
            print(f"FAIL sweep exit {r.returncode}: {r.stderr[-500:]}")
            return 1
        with open(os.path.join(out, "summary.csv"), newline="") as fh:
            rows = list(csv.DictReader(fh))
        with open(os.path.join(out, "summary.md"), encoding="utf-8") as fh:
            md = fh.read()
    by = {(row["scenario"], row["controller"]): row for row in rows}

    def check(ok, what):
        print(f"{'ok  ' if ok else 'FAIL'} {what}")
        if not ok:
            failures.append(what)

    for scenario, bounds in BOUND.items():
        cells = [by.get((scenario, c)) for c in ORDER]
        check(all(cells), f"{scenario}: a row for each of {ORDER}")
        if not all(cells):
            continue
        for c, row in zip(ORDER, cells):
            n, failed = int(row["n"]), int(row["failed"])
            mean, ci = float(row["rmse_mean"]), float(row["rmse_ci95"])
            ratio = mean / PAPER[c]
            check(n == 20 and failed == 0, f"{scenario} {c}: 20 seeds flown, none lost (n {n}, failed {failed})")
            check(ratio <= bounds[c], f"{scenario} {c}: {mean:.4f} ± {ci:.4f} m = {ratio:.2f}x the paper "
                                      f"(bound {bounds[c]}x)")
        for hi, lo in zip(cells, cells[1:]):
            a = float(hi["rmse_mean"]) - float(hi["rmse_ci95"])
            b = float(lo["rmse_mean"]) + float(lo["rmse_ci95"])
            check(a > b, f"{scenario}: {hi['controller']} > {lo['controller']} with non-overlapping 95 % CIs "
                         f"({a:.4f} > {b:.4f})")
    check("paper Table 1" in md and "0.052095" in md, "summary.md has the paper's column")
    print(f"{len(failures)} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
