#!/usr/bin/python3
"""Runs every command block of docs/plugins.md marked <!-- tested -->, in order, as a new user
would: install this build to a scratch prefix, build the example plug-in out of tree against
the installed package, check it, fly it, and fly it in a sweep beside DOB-IBS with paired seeds.

usage: plugins_doc.py BUILD_DIR REPO_ROOT

The blocks run in one scratch directory in which build/ links to BUILD_DIR (the blocks install
from it); each sh block runs with `bash -euo pipefail` as its own process. The test fails when
a block fails, when a sh block is not marked, or when the outputs the blocks claim are missing.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from guide import blocks  # noqa: E402


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    build, repo = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    doc = os.path.join(repo, "docs", "plugins.md")
    with open(doc, encoding="utf-8") as fh:
        found = blocks(fh.read())
    failures = 0
    for ln, lang, _, tested in found:
        if lang == "sh" and not tested:
            print(f"FAIL docs/plugins.md:{ln}: a ```sh block is not marked <!-- tested -->")
            failures += 1
    tested = [b for b in found if b[3]]
    if not tested:
        print("FAIL docs/plugins.md has no tested blocks")
        return 1
    work = tempfile.mkdtemp(prefix="dobibs-plugins-doc-")
    outputs = {}
    try:
        os.symlink(build, os.path.join(work, "build"))
        env = {k: v for k, v in os.environ.items() if k not in ("CMAKE_PREFIX_PATH",)}
        for ln, lang, code, _ in tested:
            t0 = time.monotonic()
            p = subprocess.run(["bash", "-euo", "pipefail", "-c", code], cwd=work, env=env,
                               capture_output=True, text=True, timeout=900)
            outputs[ln] = p.stdout + p.stderr
            first = code.strip().splitlines()[0]
            ok = p.returncode == 0
            print(f"{'ok  ' if ok else 'FAIL'} docs/plugins.md:{ln} ({time.monotonic() - t0:.1f} s): {first}")
            print("     " + "\n     ".join((p.stdout + p.stderr).strip().splitlines()[-12:]))
            if not ok:
                failures += 1
                print(f"     exit {p.returncode}")
        everything = "\n".join(outputs.values())
        # What the blocks claim: check-controller passed, the run flew, the sweep compared.
        for needle in ("result: PASS (10 checks)", "status       ok", "paired", "| paper | - | PD | 4 | 0 |",
                       "| paper | - | PD k_p=5 | 4 | 0 |", "PD k_p=5 − DOB-IBS | 4 |"):
            if needle not in everything:
                print(f"FAIL the blocks' output lacks {needle!r}")
                failures += 1
        for path in ("out/my-pd.h5", "out/my-pd-law.csv", "results/pd-vs-dobibs",
                     "my-pd-cpp/build/libpd_cpp.so"):
            if not os.path.exists(os.path.join(work, path)):
                print(f"FAIL the blocks did not write {path}")
                failures += 1
        if not re.search(r"DOB-IBS", everything):
            print("FAIL the sweep's summary does not show DOB-IBS")
            failures += 1
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(tested)} blocks run, {failures} failure(s)")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
