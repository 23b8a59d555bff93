#!/usr/bin/python3
"""Run dobibs-sim on every malformed configuration listed in CORPUS_DIR/expected.tsv.

usage: run_malformed.py DOBIBS_SIM_BINARY CORPUS_DIR

expected.tsv: one case per line, tab-separated: file, subcommand, then substrings that must all
appear in stderr. Blank lines and lines starting with '#' are ignored. Subcommands:

  validate         dobibs-sim validate FILE
  run              dobibs-sim run FILE -o SANDBOX/out/x.h5   (must fail before writing anything)
  run-config-path  dobibs-sim run FILE                       (the file's own output.path)

Every case runs with an empty temporary SANDBOX directory, holding only a file named SENTINEL,
as its working directory (FILE is passed as an absolute path), and must:
  - exit with code exactly 2 (bad input), within the timeout;
  - print every listed substring to stderr, starting with "error: ";
  - print no "terminate called", "Aborted", "internal error", signal or stack-trace text;
  - print nothing to stdout;
  - leave SANDBOX exactly as it was (same entries, SENTINEL byte-identical).
Every *.yaml directly in CORPUS_DIR must be listed at least once.
A last column "xfail: REASON" marks a case known to fail on the current code: its failure is
reported as XFAIL and not counted; when it passes it is reported as XPASS and counted as failed
(remove the marker with the fix).
Prints one line per case, "# K xfail", and a final line "N passed, M failed"; exits 1 if any failed.
"""

import hashlib
import os
import re
import shutil
import subprocess
import sys
import tempfile
import time

TIMEOUT_S = 60
MODES = ("validate", "run", "run-config-path")
FORBIDDEN = [
    "terminate called",
    "Aborted",
    "internal error",
    "Segmentation fault",
    "core dumped",
    "what():",
    "stack trace",
    "Stack trace",
    "backtrace",
    "AddressSanitizer",
    "runtime error:",  # UBSan
]
# Frames as printed by glibc backtraces, gdb, libunwind or boost::stacktrace.
STACK_FRAME = re.compile(r"^\s*#\d+\s+0x[0-9a-f]+|\[0x[0-9a-f]{6,}\]|^\s*\d+#\s", re.M)
SENTINEL_BYTES = b"dobibs-sim malformed-config sentinel: must not change\n" + bytes(range(256))


def snapshot(root):
    """Every entry under root (relative path -> kind, size, sha256 of the bytes for files)."""
    entries = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for d in dirnames:
            entries[os.path.relpath(os.path.join(dirpath, d), root)] = ("dir",)
        for f in filenames:
            p = os.path.join(dirpath, f)
            with open(p, "rb") as fh:
                data = fh.read()
            entries[os.path.relpath(p, root)] = ("file", len(data), hashlib.sha256(data).hexdigest())
    return entries


def read_cases(corpus):
    path = os.path.join(corpus, "expected.tsv")
    cases, problems = [], []
    with open(path, encoding="utf-8") as f:
        for n, line in enumerate(f, 1):
            line = line.rstrip("\n")
            if not line.strip() or line.startswith("#"):
                continue
            cols = line.split("\t")
            if len(cols) < 3 or not all(cols):
                problems.append(f"expected.tsv:{n}: need file, subcommand and at least one substring")
                continue
            if cols[1] not in MODES:
                problems.append(f"expected.tsv:{n}: unknown subcommand '{cols[1]}'")
                continue
            if not os.path.isfile(os.path.join(corpus, cols[0])):
                problems.append(f"expected.tsv:{n}: no file {cols[0]} in {corpus}")
                continue
            xfail = None
            if cols[-1].startswith("xfail:"):
                xfail = cols.pop()[len("xfail:"):].strip()
                if len(cols) < 3:
                    problems.append(f"expected.tsv:{n}: an xfail case still needs a substring")
                    continue
            cases.append((cols[0], cols[1], cols[2:], xfail))
    listed = {c[0] for c in cases}
    for name in sorted(os.listdir(corpus)):
        if name.endswith(".yaml") and name not in listed:
            problems.append(f"{name}: not listed in expected.tsv")
    return cases, problems


def run_case(binary, corpus, name, mode, substrings):
    """Returns a list of failure reasons (empty: passed)."""
    sandbox = tempfile.mkdtemp(prefix="dobibs-malformed-")
    try:
        sentinel = os.path.join(sandbox, "SENTINEL")
        with open(sentinel, "wb") as f:
            f.write(SENTINEL_BYTES)
        before = snapshot(sandbox)
        config = os.path.abspath(os.path.join(corpus, name))
        if mode == "validate":
            argv = [binary, "validate", config]
        elif mode == "run":
            argv = [binary, "run", config, "-o", os.path.join(sandbox, "out", "x.h5")]
        else:
            argv = [binary, "run", config]
        try:
            p = subprocess.run(argv, cwd=sandbox, capture_output=True, timeout=TIMEOUT_S)
        except subprocess.TimeoutExpired:
            return [f"timed out after {TIMEOUT_S} s"]
        out = p.stdout.decode("utf-8", "replace")
        err = p.stderr.decode("utf-8", "replace")
        reasons = []
        if p.returncode != 2:
            reasons.append(f"exit code {p.returncode}, expected 2")
        if not err.startswith("error: "):
            reasons.append("stderr does not start with 'error: '")
        for s in substrings:
            if s not in err:
                reasons.append(f"stderr lacks {s!r}")
        for s in FORBIDDEN:
            if s in err or s in out:
                reasons.append(f"output contains {s!r}")
        if STACK_FRAME.search(err):
            reasons.append("stderr looks like a stack trace")
        if out:
            reasons.append(f"stdout not empty: {out[:200]!r}")
        after = snapshot(sandbox)
        if after != before:
            added = sorted(set(after) - set(before))
            changed = sorted(k for k in before if after.get(k) != before[k])
            reasons.append(f"sandbox changed (added {added}, changed or removed {changed})")
        try:
            with open(sentinel, "rb") as f:
                if f.read() != SENTINEL_BYTES:
                    reasons.append("SENTINEL bytes changed")
        except OSError as e:
            reasons.append(f"SENTINEL unreadable: {e}")
        if reasons:
            reasons.append(f"stderr was: {err.strip()[:400]!r}")
        return reasons
    finally:
        shutil.rmtree(sandbox, ignore_errors=True)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    binary = os.path.abspath(sys.argv[1])
    corpus = sys.argv[2]
    if not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        print(f"{binary}: not an executable", file=sys.stderr)
        return 2
    if not os.path.isfile(os.path.join(corpus, "expected.tsv")):
        print(f"{corpus}: no expected.tsv", file=sys.stderr)
        return 2
    cases, problems = read_cases(corpus)
    passed = failed = xfailed = 0
    for p in problems:
        print(f"FAIL corpus: {p}")
        failed += 1
    t0 = time.monotonic()
    for name, mode, substrings, xfail in cases:
        t = time.monotonic()
        reasons = run_case(binary, corpus, name, mode, substrings)
        ms = (time.monotonic() - t) * 1e3
        if xfail and reasons:
            xfailed += 1
            print(f"XFAIL {name} [{mode}] ({ms:.0f} ms): {xfail}")
        elif xfail:
            failed += 1
            print(f"XPASS {name} [{mode}] ({ms:.0f} ms): passes now; remove its xfail column")
        elif reasons:
            failed += 1
            print(f"FAIL {name} [{mode}] ({ms:.0f} ms)")
            for r in reasons:
                print(f"     {r}")
        else:
            passed += 1
            print(f"ok   {name} [{mode}] ({ms:.0f} ms)")
    print(f"# {len(cases)} cases in {time.monotonic() - t0:.1f} s")
    print(f"# {xfailed} xfail")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
