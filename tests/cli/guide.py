#!/usr/bin/python3
"""Runs every command block of docs/guide.md that is marked as tested, in order.

usage: guide.py DOBIBS_SIM_BINARY REPO_ROOT

A block is marked by an HTML comment line `<!-- tested -->` directly above its opening fence
(```sh or ```python). The blocks run in one scratch directory that looks like a checkout:
configs/ and scripts/ link to the repository's, python/ is a copy (pip builds in it), and
build/dobibs-sim links to the given binary. Shell blocks run with `bash -euo pipefail`, Python
blocks with /usr/bin/python3, each as its own process in the scratch directory; a block fails
on a non-zero exit status. The test also fails when the guide has no tested blocks, when a
fenced sh/python block is not marked (every command in the guide must be run), or when a
block's output mentions a traceback.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

FENCE = re.compile(r"^```(\w*)\s*$")


def blocks(text):
    """[(line number, language, code, tested)] of the fenced blocks of a Markdown text."""
    out, lines, i = [], text.splitlines(), 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m and m.group(1):
            tested = i > 0 and lines[i - 1].strip() == "<!-- tested -->"
            start, body = i + 1, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            out.append((start, m.group(1), "\n".join(body) + "\n", tested))
        i += 1
    return out


def scratch_checkout(repo, binary, work):
    for d in ("configs", "scripts"):
        os.symlink(os.path.join(repo, d), os.path.join(work, d))
    shutil.copytree(os.path.join(repo, "python"), os.path.join(work, "python"),
                    ignore=shutil.ignore_patterns("__pycache__", "build", "*.egg-info"))
    os.makedirs(os.path.join(work, "build"))
    os.symlink(binary, os.path.join(work, "build", "dobibs-sim"))


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    binary, repo = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    guide = os.path.join(repo, "docs", "guide.md")
    with open(guide, encoding="utf-8") as fh:
        found = blocks(fh.read())
    failures = 0
    unmarked = [(ln, lang) for ln, lang, _, tested in found if lang in ("sh", "python") and not tested]
    for ln, lang in unmarked:
        print(f"FAIL docs/guide.md:{ln}: a ```{lang} block is not marked <!-- tested -->")
        failures += 1
    tested = [b for b in found if b[3]]
    if not tested:
        print("FAIL docs/guide.md has no tested blocks")
        return 1
    work = tempfile.mkdtemp(prefix="dobibs-guide-")
    try:
        scratch_checkout(repo, binary, work)
        env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "BUILD_DIR")}
        env["PYTHONDONTWRITEBYTECODE"] = "1"
        for ln, lang, code, _ in tested:
            cmd = ["bash", "-euo", "pipefail", "-c", code] if lang == "sh" else ["/usr/bin/python3", "-c", code]
            t0 = time.monotonic()
            p = subprocess.run(cmd, cwd=work, env=env, capture_output=True, text=True, timeout=600)
            ok = p.returncode == 0 and "Traceback" not in p.stdout + p.stderr
            first = code.strip().splitlines()[0]
            print(f"{'ok  ' if ok else 'FAIL'} docs/guide.md:{ln} ({lang}, {time.monotonic() - t0:.1f} s): {first}")
            if not ok:
                failures += 1
                print(f"     exit {p.returncode}\n     stdout: {p.stdout[-1500:]}\n     stderr: {p.stderr[-1500:]}")
        # What the blocks claim to write.
        for path in ("out/error.png", "out/kdf/grid_controller.gains.k_df.png", "out/law.csv",
                     "out/law-bs.json", "out/elsewhere/table1/table1.md", "out/cluster/summary.h5"):
            if not os.path.isfile(os.path.join(work, path)):
                print(f"FAIL the guide's commands did not write {path}")
                failures += 1
        # The sbatch options the cluster section passes reach the script.
        sbatch = os.path.join(work, "out/cluster/sweep.sbatch")
        text = open(sbatch, encoding="utf-8").read() if os.path.isfile(sbatch) else ""
        for line in ("#SBATCH --partition=short", "#SBATCH --account=my-project", "#SBATCH --mem=2G",
                     "#SBATCH --time=00:30:00", "#SBATCH --qos=normal", "export OMP_NUM_THREADS=1"):
            if line not in text.splitlines():
                print(f"FAIL out/cluster/sweep.sbatch lacks the line {line!r}")
                failures += 1
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(tested)} blocks run, {failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
