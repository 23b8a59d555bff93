#!/usr/bin/python3
"""Runs the console examples of the docs and compares what they print with what the page shows.

usage: doc_console.py DOBIBS_SIM_BINARY REPO_ROOT

A block is a fenced ```console block with an HTML comment line `<!-- tested -->` directly above
it, in README.md or docs/*.md. In it, a line starting with "$ " is a command and the lines up to
the next command are what it prints (stdout and stderr together, in order). `$ cat NAME` shows
a file: the test writes the shown lines into NAME before the command runs, so an example's input
is the text on the page. The commands of one block run in order in one scratch directory that
looks like the top of a checkout (configs/ links to the repository's, build/dobibs-sim to the
given binary), each with bash; the page shows that directory as /home/me/dobibs-sim.

Also: every controller the registry lists (`dobibs-sim --help`) is named in the controller.type
and sweep `controllers` rows of docs/configuration.md, so the page's lists stay the registry's.
Prints one line per block and check, and "N passed, M failed"; exits 1 on any failure.
"""

import glob
import os
import re
import shutil
import subprocess
import sys
import tempfile

SHOWN_DIR = "/home/me/dobibs-sim"
FENCE = re.compile(r"^```(\w*)\s*$")


def console_blocks(path):
    """[(line number, [(command, expected output lines)])] of the tested console blocks."""
    lines = open(path, encoding="utf-8").read().splitlines()
    out, i = [], 0
    while i < len(lines):
        m = FENCE.match(lines[i])
        if m and m.group(1) == "console" and i > 0 and lines[i - 1].strip() == "<!-- tested -->":
            start, steps = i + 1, []
            i += 1
            while i < len(lines) and not lines[i].startswith("```"):
                if lines[i].startswith("$ "):
                    steps.append((lines[i][2:], []))
                elif steps:
                    steps[-1][1].append(lines[i])
                i += 1
            out.append((start, steps))
        i += 1
    return out


def registry_names(binary):
    text = subprocess.run([binary, "--help"], capture_output=True, text=True, timeout=60).stdout
    tail = text.split("Controllers (controller.type):", 1)[1]
    return [m.group(1) for m in re.finditer(r"^  (\w+)\s{2,}", tail, re.M)]


def table_row(text, key):
    """The Markdown table row whose first cell is `key` (in backticks) and which speaks of the
    registered controllers (the key tables have other `type` rows)."""
    rows = re.findall(rf"^\| `{re.escape(key)}` \|.*$", text, re.M)
    return next((r for r in rows if "registered" in r), "")


def main():
    if len(sys.argv) != 3:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    binary, repo = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    pages = [os.path.join(repo, "README.md")] + sorted(glob.glob(os.path.join(repo, "docs", "*.md")))
    passed = failed = 0

    def report(ok, what, detail=""):
        nonlocal passed, failed
        passed += ok
        failed += not ok
        print(f"{'ok  ' if ok else 'FAIL'} {what}" + ("" if ok else f"\n{detail}"))

    found = [(p, b) for p in pages for b in console_blocks(p)]
    report(bool(found), f"{len(found)} tested console blocks found", "     none: is the marker gone?")
    for page, (line, steps) in found:
        rel = os.path.relpath(page, repo)
        work = tempfile.mkdtemp(prefix="dobibs-doc-")
        try:
            os.symlink(os.path.join(repo, "configs"), os.path.join(work, "configs"))
            os.makedirs(os.path.join(work, "build"))
            os.symlink(binary, os.path.join(work, "build", "dobibs-sim"))
            problems = []
            for cmd, expected in steps:
                m = re.fullmatch(r"cat (\S+)", cmd)
                if m:
                    with open(os.path.join(work, m.group(1)), "w", encoding="utf-8") as fh:
                        fh.write("\n".join(expected) + "\n")
                p = subprocess.run(["bash", "-c", "exec 2>&1\n" + cmd], cwd=work,
                                   capture_output=True, text=True, timeout=120)
                got = p.stdout.replace(os.path.realpath(work), SHOWN_DIR).replace(work, SHOWN_DIR)
                if got.rstrip("\n").splitlines() != expected:
                    problems.append(f"     $ {cmd}\n     page:\n       " + "\n       ".join(expected)
                                    + "\n     printed:\n       " + "\n       ".join(got.splitlines()))
            report(not problems, f"{rel}:{line}: {len(steps)} commands print what the page shows",
                   "\n".join(problems))
        finally:
            shutil.rmtree(work, ignore_errors=True)

    names = registry_names(binary)
    conf = open(os.path.join(repo, "docs", "configuration.md"), encoding="utf-8").read()
    for key in ("type", "controllers"):
        row = table_row(conf, key)
        listed = re.findall(r"`(\w+)`", row)
        missing = [n for n in names if n not in listed]
        report(bool(names) and not missing,
               f"docs/configuration.md `{key}` row names every registered controller ({', '.join(names)})",
               f"     missing {missing} in: {row[:300]}")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
