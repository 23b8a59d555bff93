#!/usr/bin/python3
"""Run dobibs-sim on every malformed configuration listed in CORPUS_DIR/expected.tsv.

usage: run_malformed.py DOBIBS_SIM_BINARY CORPUS_DIR

expected.tsv: one case per line, tab-separated: file, subcommand, then substrings that must all
appear in stderr. Blank lines and lines starting with '#' are ignored. Subcommands:

  validate         dobibs-sim validate FILE
  run              dobibs-sim run FILE -o SANDBOX/out/x.h5   (must fail before writing anything)
  run-config-path  dobibs-sim run FILE                       (the file's own output.path)
  eval-csv         dobibs-sim eval-controller FILE           (FILE: a CSV of states)
  eval-trace       dobibs-sim eval-controller --trace TRACE --times T, where FILE (*.trace) is a
                   recipe: a real trace of the paper scenario (0.2 s) edited by its lines
                     times T1,T2,...                 the --times argument (default 0.1)
                     edit DATASET OP [ARG]           OP: stack2 (two columns), head N, reverse,
                                                     nan K, column K (keep one), int (as int64)
                     attr NAME repeat N | empty      a root string attribute: N '#', or no string
                     names NAME[,NAME...]            /controller's controller_state_names
                   (the trace is made outside SANDBOX; the case may not touch SANDBOX either)

Every case runs with an empty temporary SANDBOX directory, holding only a file named SENTINEL,
as its working directory (FILE is passed as an absolute path), and must:
  - exit with code exactly 2 (bad input), within the timeout;
  - print every listed substring to stderr, starting with "error: ";
  - print no "terminate called", "Aborted", "internal error", signal or stack-trace text;
  - print nothing to stdout;
  - leave SANDBOX exactly as it was (same entries, SENTINEL byte-identical).
Every *.yaml and *.trace directly in CORPUS_DIR must be listed at least once.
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
MODES = ("validate", "run", "run-config-path", "eval-csv", "eval-trace")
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
        if (name.endswith(".yaml") or name.endswith(".trace")) and name not in listed:
            problems.append(f"{name}: not listed in expected.tsv")
    return cases, problems


TRACE_DIR = None  # one real trace, made once (make_trace), edited per eval-trace case


def base_trace(binary, corpus):
    global TRACE_DIR
    if TRACE_DIR is None:
        TRACE_DIR = tempfile.mkdtemp(prefix="dobibs-malformed-trace-")
        scenario = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(corpus))),
                                "configs", "paper", "scenario.yaml")
        subprocess.run([binary, "run", scenario, "-q", "-o", os.path.join(TRACE_DIR, "base.h5"),
                        "--set", "duration=0.2", "--set", "metrics.window_start=0.1"],
                       check=True, capture_output=True, timeout=TIMEOUT_S)
    return os.path.join(TRACE_DIR, "base.h5")


def make_trace(binary, corpus, recipe, out):
    """The base trace edited by the recipe's lines; returns the --times argument."""
    import h5py  # noqa: PLC0415 -- Debian python3-h5py, as the other CLI tests
    import numpy as np  # noqa: PLC0415
    shutil.copy(base_trace(binary, corpus), out)
    times = "0.1"
    with open(recipe, encoding="utf-8") as r, h5py.File(out, "r+") as f:
        for line in r:
            w = line.split()
            if not w or w[0].startswith("#"):
                continue
            if w[0] == "times":
                times = w[1]
            elif w[0] == "edit":
                v = f[w[1]][()]
                op = w[2]
                arg = int(w[3]) if len(w) > 3 else 0
                v = {"stack2": lambda: np.stack([v, v], 1), "head": lambda: v[:arg],
                     "reverse": lambda: v[::-1].copy(), "int": lambda: (v * 1000).astype("int64"),
                     "nan": lambda: np.where(np.arange(len(v)) == arg, np.nan, v),
                     "column": lambda: v[:, arg]}[op]()
                del f[w[1]]
                f[w[1]] = v
            elif w[0] == "attr":
                del f.attrs[w[1]]
                if w[2] == "empty":
                    f.attrs.create(w[1], np.array([], dtype=h5py.string_dtype()))
                else:
                    f.attrs[w[1]] = "#" * int(w[3])
            elif w[0] == "names":
                f["controller"].attrs["controller_state_names"] = np.array(
                    w[1].split(","), dtype=h5py.string_dtype())
            else:
                raise ValueError(f"{recipe}: unknown recipe line {line.strip()!r}")
    return times


def run_case(binary, corpus, name, mode, substrings):
    """Returns a list of failure reasons (empty: passed)."""
    sandbox = tempfile.mkdtemp(prefix="dobibs-malformed-")
    trace_dir = tempfile.mkdtemp(prefix="dobibs-malformed-t-") if mode == "eval-trace" else None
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
        elif mode == "eval-csv":
            argv = [binary, "eval-controller", config]
        elif mode == "eval-trace":
            trace = os.path.join(trace_dir, name.replace(".trace", ".h5"))
            argv = [binary, "eval-controller", "--trace", trace, "--times",
                    make_trace(binary, corpus, config, trace)]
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
        if trace_dir:
            shutil.rmtree(trace_dir, ignore_errors=True)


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
    if TRACE_DIR:
        shutil.rmtree(TRACE_DIR, ignore_errors=True)
    print(f"# {len(cases)} cases in {time.monotonic() - t0:.1f} s")
    print(f"# {xfailed} xfail")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
