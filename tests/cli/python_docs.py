#!/usr/bin/python3
"""Executes every code block of docs/python.md, in order, as a reader would.

usage: python_docs.py REPO_ROOT

Python blocks run in one namespace (so later blocks see earlier names), shell blocks with bash;
all from a scratch directory holding links to the repository's configs/, python/ and scripts/
($SCRATCH names it). Then the files the page says it writes are checked: run.h5 (a trace),
flight.gif (an animation of several frames, not blank) and flight.mp4.
"""

import os
import re
import shutil
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True


def blocks(text):
    return [(m.group(1), m.group(2)) for m in
            re.finditer(r"^```(python|sh)\n(.*?)^```", text, re.S | re.M)]


def main():
    if len(sys.argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    repo = os.path.abspath(sys.argv[1])
    with open(os.path.join(repo, "docs", "python.md"), encoding="utf-8") as fh:
        found = blocks(fh.read())
    assert len([b for b in found if b[0] == "python"]) >= 6, "docs/python.md lost its examples"
    scratch = tempfile.mkdtemp(prefix="dobibs-pydocs-")
    old = os.getcwd()
    try:
        for d in ("configs", "python", "scripts"):
            os.symlink(os.path.join(repo, d), os.path.join(scratch, d))
        os.chdir(scratch)
        sys.path.insert(0, os.path.join(repo, "python"))
        env = dict(os.environ, SCRATCH=scratch)
        ns = {"__name__": "__docs__"}
        for i, (lang, code) in enumerate(found, 1):
            print(f"--- block {i} ({lang})", flush=True)
            if lang == "python":
                exec(compile(code, f"docs/python.md block {i}", "exec"), ns)  # noqa: S102
            else:
                p = subprocess.run(["bash", "-euo", "pipefail", "-c", code], env=env,
                                   capture_output=True, text=True, timeout=900)
                sys.stdout.write(p.stdout)
                assert p.returncode == 0, f"block {i}: exit {p.returncode}\n{p.stderr}"
        import dobibs  # noqa: PLC0415
        from PIL import Image  # noqa: PLC0415
        assert dobibs.load_trace("run.h5").status == "ok"
        with Image.open("flight.gif") as im:
            n = getattr(im, "n_frames", 1)
            assert n >= 10, f"flight.gif: {n} frames"
            im.seek(n // 2)
            lo, hi = im.convert("L").getextrema()
            assert hi - lo > 100, f"flight.gif frame {n // 2} is blank ({lo}..{hi})"
        for f in ("flight.mp4", "short.gif"):
            assert os.path.getsize(f) > 10_000, f"{f}: {os.path.getsize(f)} bytes"
    finally:
        os.chdir(old)
        shutil.rmtree(scratch, ignore_errors=True)
    print(f"docs/python.md: all {len(found)} blocks ran")
    return 0


if __name__ == "__main__":
    sys.exit(main())
