#!/usr/bin/python3
"""Kill dobibs-sim at many points and check that what it leaves is complete and resumable.

usage: kill_resume.py DOBIBS_SIM_BINARY REPO_ROOT

A 16-run sweep (bs, dob_bs, ibs, dob_ibs x 4 seeds of REPO_ROOT/configs/paper/scenario.yaml cut to
3 s, traces of seed 0) runs once uninterrupted into ref/. Then, into fresh directories:

  - SIGKILL after delays spread over the measured length of the full sweep, and SIGKILL the
    moment given events are seen (a trace's temporary file exists, the N-th record appears, the
    summary write has begun). After every kill, each file under a final name must be complete:
    the shard's journal (journal/0-of-1.journal, docs/sweep-directory.md) starts with its format
    line and every line but the last is a whole entry whose checksum holds (the last may be torn:
    the entry being appended when the process died); every record names a run of the sweep;
    every *.h5 opens with h5py and every dataset in it reads; CSVs have a header and a trailing
    newline; summary.md, sweep.origin and the shard status are whole; a record of a traced run
    implies its trace. Temporary files (".NAME.tmp.PID.N") may be left, but never under a final
    name.
    Then the same command is re-run to completion (resume): it must skip exactly the records
    present and give runs.csv, summary.csv and summary.md byte-identical to ref/, and equal
    datasets and attributes in summary.h5, every trace and every record (the same record line
    for every run).
  - A chain: kill, re-run, kill later, ..., on one directory, then resume to completion.
  - SIGINT and SIGTERM mid-sweep: exit code 130 within 5 s, stderr says interrupted / resume,
    no crash text, records complete, shard status "complete 0"; resume gives identical results.
  - `run` (60 s default scenario, -o into a temp dir) killed with SIGKILL at several delays:
    the final-name file is absent or complete; SIGINT/SIGTERM: 130, file absent or complete with
    status "interrupted".

Prints one line per check, the kills survived, and a last line "N passed, M failed"; exits 1 if
any check failed.
"""

import csv
import io
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time

try:
    import h5py
    import numpy as np
except ImportError as e:  # the Debian packages python3-h5py / python3-numpy
    print(f"SKIP: {e}")
    sys.exit(77)

FORBIDDEN = ["Traceback", "terminate called", "Aborted", "internal error", "Segmentation fault",
             "core dumped", "AddressSanitizer", "runtime error:", "what():"]
SIGNAL_TIMEOUT_S = 5.0
STATUS_RE = re.compile(r"shard 0 of 1\nruns 16\nran \d+\nskipped \d+\nrerun \d+\nstale_temps_removed \d+\nfailed \d+\ncomplete [01]\n\Z")

passed = 0
failed = 0
kills = {"sweep SIGKILL": 0, "run SIGKILL": 0, "SIGINT": 0, "SIGTERM": 0}
survived = {k: 0 for k in kills}  # kills after which every check on the files passed
phases = {}


def report(ok, what, detail=""):
    global passed, failed
    if ok:
        passed += 1
        print(f"ok   {what}" + (f" ({detail})" if detail else ""))
    else:
        failed += 1
        print(f"FAIL {what}" + (f": {detail}" if detail else ""))
    sys.stdout.flush()
    return ok


def is_temp(name):
    return name.startswith(".") and ".tmp." in name


# ------------------------------------------------------------------------------------------
# What a directory may hold after a kill


def h5_problems(path):
    """Open with h5py and read every dataset and attribute; a list of problems."""
    try:
        with h5py.File(path, "r") as f:
            for k in f.attrs:
                f.attrs[k]
            names = []
            f.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
            for n in names:
                f[n][()]
                for k in f[n].attrs:
                    f[n].attrs[k]
            if not names:
                return ["no datasets"]
            if "format" not in f.attrs:
                return ["no 'format' attribute"]
    except Exception as e:  # noqa: BLE001 -- any failure to read is the finding
        return [f"h5py cannot read it: {type(e).__name__}: {e}"]
    return []


def fnv1a(data):
    h = 0xcbf29ce484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


MAGIC = b"dobibs-sweep-journal 1"
RUN_IDS = {}  # run index -> id, from the reference sweep's runs.csv


def journal_entries(path):
    """(problems, {run index: record line}) of one journal file: the format line, whole lines
    with a valid checksum (the last line may be torn), records naming a run of the sweep."""
    with open(path, "rb") as fh:
        data = fh.read()
    if not data:
        return [], {}  # created, nothing written yet
    lines = data.split(b"\n")
    torn = lines.pop()  # b"" when the file ends with a newline
    if lines and lines[0] != MAGIC:
        return [f"first line {lines[0][:40]!r}, expected {MAGIC!r}"], {}
    if not lines and not MAGIC.startswith(torn):
        return [f"not a journal: {torn[:40]!r}"], {}
    problems, records = [], {}
    for no, line in enumerate(lines[1:], start=2):
        body, _, sum_hex = line.rpartition(b"\t")
        if sum_hex != b"%016x" % fnv1a(body):
            problems.append(f"line {no}: checksum does not hold: {line[:60]!r}")
            continue
        f = line.split(b"\t")
        if f[0] == b"R":
            index, run_id = int(f[1]), f[2].decode()
            if RUN_IDS and RUN_IDS.get(index) != run_id:
                problems.append(f"line {no}: run {index} named {run_id!r}, expected {RUN_IDS.get(index)!r}")
            records.setdefault(index, line)
    return problems, records


def journal_records(d):
    """{run index: record line} over every journal of a sweep directory (the first of a run)."""
    out = {}
    jd = os.path.join(d, "journal")
    for name in sorted(os.listdir(jd)) if os.path.isdir(jd) else []:
        for k, v in journal_entries(os.path.join(jd, name))[1].items():
            out.setdefault(k, v)
    return out


def csv_problems(path, header):
    with open(path, "rb") as fh:
        data = fh.read()
    if not data:
        return ["empty"]
    if not data.endswith(b"\n"):
        return ["no trailing newline"]
    rows = list(csv.reader(io.StringIO(data.decode("utf-8"))))
    if rows[0] != header:
        return [f"header {rows[0][:4]}..., expected {header[:4]}..."]
    bad = [i for i, r in enumerate(rows) if len(r) != len(header)]
    if bad:
        return [f"row {bad[0]} has {len(rows[bad[0]])} fields, header {len(header)}"]
    return []


def scan(d, headers, traced=lambda run_id: run_id.endswith("/s000")):
    """Check every file under d. Returns (problems, state) where state counts what is there.
    traced(run_id): whether that run writes a trace (seed 0 only, as in this sweep)."""
    problems = []
    state = {"records": 0, "traces": 0, "temps": 0, "summary": set(), "temp_names": []}
    if not os.path.isdir(d):
        return problems, state
    records = set()
    traces = set()
    for dirpath, dirnames, filenames in os.walk(d):
        for name in filenames:
            p = os.path.join(dirpath, name)
            rel = os.path.relpath(p, d)
            if is_temp(name):
                state["temps"] += 1
                state["temp_names"].append(rel)
                continue
            if name.endswith(".tmp") or ".tmp." in name:
                problems.append(f"{rel}: a temporary-looking name that is not a hidden temp file")
                continue
            errs = []
            if rel.startswith("journal/") and name.endswith(".journal"):
                errs, recs = journal_entries(p)
                records.update(r.split(b"\t")[2].decode() for r in recs.values())
            elif rel == "sweep.lock":
                pass  # the directory's lock file (empty)
            elif rel.startswith("traces/") and name.endswith(".h5"):
                errs = h5_problems(p)
                traces.add(rel[len("traces/"):-len(".h5")])
            elif rel in ("runs.csv", "summary.csv"):
                errs = csv_problems(p, headers[rel])
                state["summary"].add(rel)
            elif rel == "summary.h5":
                errs = h5_problems(p)
                state["summary"].add(rel)
            elif rel == "summary.md":
                with open(p, "rb") as fh:
                    t = fh.read()
                if not (t.startswith(b"# Sweep") and t.endswith(b"\n")):
                    errs = ["incomplete"]
                state["summary"].add(rel)
            elif rel == "sweep.origin":
                with open(p, "rb") as fh:
                    t = fh.read()
                if not (t.startswith(b"sweep_file /") and t.endswith(b"\n")):
                    errs = [f"incomplete: {t!r}"]
            elif rel == "shards/0-of-1.status":
                with open(p, "r", encoding="utf-8") as fh:
                    t = fh.read()
                if not STATUS_RE.match(t):
                    errs = [f"incomplete: {t!r}"]
            else:
                errs = ["unexpected file"]
            problems.extend(f"{rel}: {e}" for e in errs)
    # The record is written last: a traced run's record implies its complete trace.
    for r in records:
        if traced(r) and r not in traces:
            problems.append(f"the journal has a record of {r} but traces/{r}.h5 does not exist")
    state["records"] = len(records)
    state["traces"] = len(traces)
    # The four summary files are one set: none or all under their final names (a kill can only
    # fall between two of their renames, a window of microseconds).
    if 0 < len(state["summary"]) < 4:
        problems.append(f"a partial set of summary files: {sorted(state['summary'])}")
    return problems, state


SUMMARY_NAMES = ("runs.csv", "summary.csv", "summary.md", "summary.h5")


def phase_of(state):
    if state["records"] == 0 and not state["summary"]:
        return "before the first record"
    if state["records"] < 16:
        return "mid-sweep"
    # The four summaries are written to temporary files, then renamed together: a kill between
    # the first temporary file and the last rename is during the summary write.
    summary_temps = [n for n in state["temp_names"] if "/" not in n and any(
        os.path.basename(n).startswith("." + f + ".") for f in ("runs.csv", "summary.csv", "summary.md", "summary.h5"))]
    if len(state["summary"]) < 4 and summary_temps:
        return "during the summary write"
    if len(state["summary"]) == 0:
        summary_temps = [t for t in state["temp_names"] if any(f".{n}.tmp." in t for n in SUMMARY_NAMES)]
        if summary_temps:
            return "during the summary write"
        return "after the last record, before the summaries"
    if len(state["summary"]) < 4:
        return "partial set of summaries"
    return "after the summaries"


# ------------------------------------------------------------------------------------------
# Comparing a finished directory with ref/


def h5_content(path):
    """{name: (value, attrs)} for the root and every dataset, values as numpy arrays."""
    out = {}

    def attrs(o):
        return {k: np.asarray(o.attrs[k]) for k in o.attrs}

    with h5py.File(path, "r") as f:
        out["/"] = (None, attrs(f))

        def visit(n, o):
            if isinstance(o, h5py.Dataset):
                out[n] = (np.asarray(o[()]), attrs(o))
            else:
                out[n] = (None, attrs(o))

        f.visititems(visit)
    return out


def arrays_equal(a, b):
    if a is None or b is None:
        return a is None and b is None
    if a.shape != b.shape or a.dtype.kind != b.dtype.kind:
        return False
    if a.dtype.kind == "f":
        return np.array_equal(a, b, equal_nan=True)
    return np.array_equal(a, b)


def h5_diff(pa, pb):
    a, b = h5_content(pa), h5_content(pb)
    if set(a) != set(b):
        return f"objects differ: {sorted(set(a) ^ set(b))[:5]}"
    for n in a:
        va, aa = a[n]
        vb, ab = b[n]
        if not arrays_equal(va, vb):
            return f"dataset {n} differs"
        if set(aa) != set(ab):
            return f"attributes of {n} differ: {sorted(set(aa) ^ set(ab))}"
        for k in aa:
            if not arrays_equal(aa[k], ab[k]):
                return f"attribute {n}@{k} differs"
    return None


def compare_with_ref(d, ref):
    """A list of differences between a completed sweep directory and ref/."""
    diffs = []
    for name in ("runs.csv", "summary.csv", "summary.md"):
        try:
            with open(os.path.join(d, name), "rb") as fa, open(os.path.join(ref, name), "rb") as fb:
                if fa.read() != fb.read():
                    diffs.append(f"{name} is not byte-identical")
        except OSError as e:
            diffs.append(f"{name}: {e}")
    want, got = journal_records(ref), journal_records(d)
    for k in sorted(want):
        if got.get(k) != want[k]:
            diffs.append(f"record of run {k} differs or is missing")
    finals = []
    for dirpath, _, filenames in os.walk(ref):
        for name in filenames:
            rel = os.path.relpath(os.path.join(dirpath, name), ref)
            if rel.endswith(".h5"):
                finals.append(rel)
    for rel in sorted(finals):
        pa, pb = os.path.join(d, rel), os.path.join(ref, rel)
        if not os.path.exists(pa):
            diffs.append(f"{rel} missing")
            continue
        try:
            x = h5_diff(pa, pb)
        except Exception as e:  # noqa: BLE001
            x = f"unreadable: {e}"
        if x:
            diffs.append(f"{rel}: {x}")
    return diffs


def read_status(d):
    try:
        with open(os.path.join(d, "shards", "0-of-1.status"), encoding="utf-8") as f:
            return dict(ln.rsplit(" ", 1) for ln in f.read().splitlines() if " " in ln)
    except OSError:
        return {}


# ------------------------------------------------------------------------------------------
# Processes


class Ctx:
    def __init__(self, binary, root, work):
        self.binary = binary
        self.root = root
        self.work = work
        self.sweep = os.path.join(work, "kill_resume.yaml")
        self.ref = os.path.join(work, "ref")
        self.headers = {}
        self.full_s = 1.0

    def sweep_argv(self, out):
        return [self.binary, "sweep", self.sweep, "-o", out, "-j", "2", "-q"]


def start(argv, cwd):
    return subprocess.Popen(argv, cwd=cwd, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)


def kill_after(p, delay, sig=signal.SIGKILL, t0=None):
    """Send sig at t0 + delay (unless the process ended). True when the signal was sent."""
    t0 = time.monotonic() if t0 is None else t0
    while True:
        left = t0 + delay - time.monotonic()
        if p.poll() is not None:
            return False
        if left <= 0:
            break
        time.sleep(min(left, 0.002))
    p.send_signal(sig)
    return True


def kill_when(p, predicate, sig=signal.SIGKILL, timeout=60.0):
    """Poll predicate() and send sig as soon as it holds. True when the signal was sent."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if p.poll() is not None:
            return False
        if predicate():
            p.send_signal(sig)
            return True
        time.sleep(0.0003)
    p.send_signal(sig)
    return True


def finish(p, timeout=120):
    try:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        _, err = p.communicate()
        return None, err.decode("utf-8", "replace")
    return p.returncode, err.decode("utf-8", "replace")


def any_file(d, test):
    for _, _, filenames in os.walk(d):
        for n in filenames:
            if test(n):
                return True
    return False


def count_records(d):
    try:
        return len(journal_records(d))
    except OSError:
        return 0


# ------------------------------------------------------------------------------------------
# Checks


def after_kill(ctx, d, label):
    problems, state = scan(d, ctx.headers)
    ph = phase_of(state)
    phases[ph] = phases.get(ph, 0) + 1
    detail = (f"{ph}; {state['records']}/16 records, {state['traces']} traces, "
              f"{len(state['summary'])} summary files, {state['temps']} temp files")
    ok = report(not problems, f"{label}: every final-name file complete",
                detail if not problems else "; ".join(problems[:6]) + f" [{detail}]")
    state["ok"] = ok
    return state


def resume_and_compare(ctx, d, label, records_before):
    rc, err = finish(start(ctx.sweep_argv(d), ctx.work))
    ok = report(rc == 0, f"{label}: resume exits 0", f"exit {rc}, stderr {err.strip()[:300]!r}")
    if not ok:
        return
    st = read_status(d)
    report(st.get("skipped") == str(records_before) and st.get("complete") == "1",
           f"{label}: resume skipped the {records_before} records present",
           f"status {st}")
    diffs = compare_with_ref(d, ctx.ref)
    report(not diffs, f"{label}: results identical to the uninterrupted sweep", "; ".join(diffs[:5]))
    problems, state = scan(d, ctx.headers)
    report(not problems and state["records"] == 16, f"{label}: directory complete after resume",
           "; ".join(problems[:5]) or f"{state['temps']} stale temp files of killed processes left")


def sigkill_case(ctx, label, trigger):
    """trigger(p, d) sends SIGKILL; returns True if the signal was sent."""
    d = os.path.join(ctx.work, "kill-" + re.sub(r"[^a-z0-9]+", "-", label.lower()).strip("-"))
    p = start(ctx.sweep_argv(d), ctx.work)
    sent = trigger(p, d)
    rc, err = finish(p)
    if not sent or rc != -signal.SIGKILL:
        report(rc == 0, f"{label}: (the sweep ended before the kill, exit {rc})",
               err.strip()[:300])
        shutil.rmtree(d, ignore_errors=True)
        return
    kills["sweep SIGKILL"] += 1
    state = after_kill(ctx, d, label)
    survived["sweep SIGKILL"] += state["ok"]
    resume_and_compare(ctx, d, label, state["records"])
    shutil.rmtree(d, ignore_errors=True)


def reference(ctx):
    os.makedirs(ctx.work, exist_ok=True)
    scenario = os.path.join(ctx.root, "configs", "paper", "scenario.yaml")
    with open(ctx.sweep, "w", encoding="utf-8") as f:
        f.write("name: kill_resume\n"
                "controllers: [bs, dob_bs, ibs, dob_ibs]\n"
                "scenarios:\n"
                f"  - name: paper\n    file: {scenario}\n"
                "    set: {duration: 3, metrics.window_start: 1}\n"
                "seeds: 4\n"
                "traces: {first: 1}\n")
    times = []
    for i in range(2):
        d = ctx.ref if i == 0 else os.path.join(ctx.work, "ref2")
        t0 = time.monotonic()
        rc, err = finish(start(ctx.sweep_argv(d), ctx.work))
        times.append(time.monotonic() - t0)
        if not report(rc == 0, f"reference sweep {i + 1} exits 0", f"exit {rc}: {err.strip()[:400]}"):
            return False
    ctx.full_s = min(times)
    for name in ("runs.csv", "summary.csv"):
        with open(os.path.join(ctx.ref, name), encoding="utf-8") as f:
            ctx.headers[name] = next(csv.reader(f))
    with open(os.path.join(ctx.ref, "runs.csv"), encoding="utf-8") as f:
        RUN_IDS.update({int(r["index"]): r["id"] for r in csv.DictReader(f)})
    problems, state = scan(ctx.ref, ctx.headers)
    report(not problems and state["records"] == 16 and state["traces"] == 4,
           "reference directory is complete (16 records, 4 traces, 4 summaries)",
           "; ".join(problems[:5]) or f"{state['records']} records, {state['traces']} traces")
    diffs = compare_with_ref(os.path.join(ctx.work, "ref2"), ctx.ref)
    report(not diffs, "two uninterrupted sweeps are identical (the comparison is meaningful)",
           "; ".join(diffs[:5]))
    shutil.rmtree(os.path.join(ctx.work, "ref2"), ignore_errors=True)
    # A re-run of a complete sweep changes nothing.
    rc, err = finish(start(ctx.sweep_argv(ctx.ref), ctx.work))
    st = read_status(ctx.ref)
    report(rc == 0 and st.get("skipped") == "16" and st.get("ran") == "0",
           "re-running a complete sweep skips all 16 runs", f"exit {rc}, status {st}")
    print(f"# full sweep: {ctx.full_s:.2f} s wall (best of 2, -j 2)")
    return True


def timed_kills(ctx):
    # Spread over the sweep: start-up, early, middle and late runs, the very end.
    for frac in (0.03, 0.12, 0.25, 0.4, 0.55, 0.7, 0.85, 0.95):
        delay = frac * ctx.full_s
        sigkill_case(ctx, f"SIGKILL at {delay:.3f} s ({frac:.0%} of the sweep)",
                     lambda p, d, delay=delay: kill_after(p, delay))


def event_kills(ctx):
    def trace_temp(d):
        return any_file(os.path.join(d, "traces"), lambda n: is_temp(n))

    sigkill_case(ctx, "SIGKILL while a trace temp file exists",
                 lambda p, d: kill_when(p, lambda: trace_temp(d)))
    sigkill_case(ctx, "SIGKILL when the 1st record appears",
                 lambda p, d: kill_when(p, lambda: count_records(d) >= 1))
    sigkill_case(ctx, "SIGKILL when the 9th record appears",
                 lambda p, d: kill_when(p, lambda: count_records(d) >= 9))
    sigkill_case(ctx, "SIGKILL when the 16th record appears",
                 lambda p, d: kill_when(p, lambda: count_records(d) >= 16))
    # The summary write: the first summary temp file or runs.csv; retried until a kill lands
    # while the summaries' temporary files exist (the window is a few milliseconds); the set
    # of final files must then be empty, since none is renamed before all are complete.
    def summary_started(d):
        try:
            names = os.listdir(d)
        except OSError:
            return False
        return "runs.csv" in names or any(is_temp(n) and "runs.csv" in n for n in names)

    landed = False
    for attempt in range(6):
        before = phases.get("during the summary write", 0)
        sigkill_case(ctx, f"SIGKILL when the summary write starts (attempt {attempt + 1})",
                     lambda p, d: kill_when(p, lambda: summary_started(d)))
        if phases.get("during the summary write", 0) > before:
            landed = True
            break
    report(landed, "a kill landed during the summary write",
           f"phases seen: {phases}")


def chain_kills(ctx):
    """Kill, restart, kill, ... on one directory; each restart resumes the previous one."""
    d = os.path.join(ctx.work, "kill-chain")
    delays = [0.15, 0.35, 0.25, 0.5, 0.3]
    n = 0
    for i, frac in enumerate(delays):
        before = count_records(d)
        p = start(ctx.sweep_argv(d), ctx.work)
        sent = kill_after(p, frac * ctx.full_s)
        rc, err = finish(p)
        if not sent or rc != -signal.SIGKILL:
            if rc != 0:
                report(False, f"chain step {i + 1}: exit {rc}", err.strip()[:300])
            break
        n += 1
        kills["sweep SIGKILL"] += 1
        state = after_kill(ctx, d, f"chain kill {i + 1} at {frac * ctx.full_s:.3f} s")
        survived["sweep SIGKILL"] += state["ok"]
        report(state["records"] >= before, f"chain kill {i + 1}: no record lost",
               f"{before} -> {state['records']}")
    records = count_records(d)
    resume_and_compare(ctx, d, f"chain of {n} kills", records)
    shutil.rmtree(d, ignore_errors=True)


def graceful(ctx, sig):
    name = signal.Signals(sig).name
    d = os.path.join(ctx.work, "sig-" + name)
    p = start(ctx.sweep_argv(d), ctx.work)
    sent = kill_when(p, lambda: count_records(d) >= 3, sig=sig)
    t_sig = time.monotonic()
    rc, err = finish(p, timeout=30)
    took = time.monotonic() - t_sig
    if not sent:
        report(False, f"{name}: the sweep ended (exit {rc}) before 3 records appeared")
        return
    kills[name] += 1
    report(rc == 130, f"{name} mid-sweep: exit code 130", f"exit {rc}")
    report(took < SIGNAL_TIMEOUT_S, f"{name}: exits within {SIGNAL_TIMEOUT_S:.0f} s", f"{took:.3f} s")
    low = err.lower()
    report("interrupt" in low and "resume" in low, f"{name}: stderr says interrupted / resume",
           repr(err.strip()[:300]))
    bad = [s for s in FORBIDDEN if s in err]
    report(not bad, f"{name}: no crash text on stderr", f"{bad}: {err.strip()[:300]!r}")
    state = after_kill(ctx, d, f"{name} mid-sweep")
    survived[name] += state["ok"]
    st = read_status(d)
    report(st.get("complete") == "0" and st.get("ran") == str(state["records"]),
           f"{name}: shard status says incomplete and counts the records kept", f"{st}")
    report(not os.path.exists(os.path.join(d, "runs.csv")),
           f"{name}: no summary written for an interrupted sweep")
    resume_and_compare(ctx, d, name, state["records"])
    shutil.rmtree(d, ignore_errors=True)


def run_single(ctx):
    """`run` with the 60 s default scenario, killed at several delays."""
    d = os.path.join(ctx.work, "single")
    os.makedirs(d, exist_ok=True)
    out = os.path.join(d, "x.h5")
    argv = [ctx.binary, "run", "-o", out, "-q"]
    t0 = time.monotonic()
    rc, err = finish(start(argv, d))
    full = time.monotonic() - t0
    if not report(rc == 0 and not h5_problems(out), "run (60 s scenario) completes",
                  f"exit {rc}: {err.strip()[:300]}"):
        return
    print(f"# single run: {full:.2f} s wall")

    def trace_state():
        names = os.listdir(d)
        temps = [n for n in names if is_temp(n)]
        finals = [n for n in names if not is_temp(n)]
        return temps, finals

    cases = [(f"{f:.0%}", lambda p, f=f: kill_after(p, f * full)) for f in (0.05, 0.2, 0.4, 0.6, 0.75, 0.9)]
    cases.append(("a temp file exists", lambda p: kill_when(p, lambda: trace_state()[0] != [])))
    for label, trigger in cases:
        for n in os.listdir(d):
            os.remove(os.path.join(d, n))
        p = start(argv, d)
        sent = trigger(p)
        rc, err = finish(p)
        temps, finals = trace_state()
        if not sent or rc != -signal.SIGKILL:
            report(rc == 0 and not h5_problems(out),
                   f"run SIGKILL at {label}: (ended before the kill, exit {rc}; file complete)")
            continue
        kills["run SIGKILL"] += 1
        problems = [] if not finals else h5_problems(out)
        if set(finals) - {"x.h5"}:
            problems.append(f"unexpected files {finals}")
        survived["run SIGKILL"] += not problems
        report(not problems, f"run SIGKILL at {label}: no final-name file or a complete one",
               "; ".join(problems) or f"final: {finals or 'none'}, temps: {len(temps)}")
    # Graceful signals on `run`: 130, and the trace (if written) is complete with status interrupted.
    for sig in (signal.SIGINT, signal.SIGTERM):
        name = signal.Signals(sig).name
        for n in os.listdir(d):
            os.remove(os.path.join(d, n))
        p = start(argv, d)
        sent = kill_after(p, 0.4 * full, sig=sig)
        ts = time.monotonic()
        rc, err = finish(p, timeout=30)
        took = time.monotonic() - ts
        if not sent:
            report(rc == 0, f"run {name}: ended before the signal")
            continue
        kills[name] += 1
        problems = []
        if rc != 130:
            problems.append(f"exit {rc}, expected 130")
        if took >= SIGNAL_TIMEOUT_S:
            problems.append(f"took {took:.2f} s to exit")
        problems += [f"stderr has {s!r}" for s in FORBIDDEN if s in err]
        if os.path.exists(out):
            problems += h5_problems(out)
            if not problems:
                with h5py.File(out, "r") as f:
                    status = f.attrs["status"]
                if status != "interrupted":
                    problems.append(f"status attribute {status!r}, expected 'interrupted'")
        survived[name] += not problems
        report(not problems, f"run {name} mid-run: exit 130, trace absent or complete and marked "
               "interrupted", "; ".join(problems) or f"{took:.3f} s; trace "
               f"{'present' if os.path.exists(out) else 'absent'}")
    shutil.rmtree(d, ignore_errors=True)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    binary = os.path.abspath(sys.argv[1])
    root = os.path.abspath(sys.argv[2])
    if not (os.path.isfile(binary) and os.access(binary, os.X_OK)):
        print(f"{binary}: not an executable", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    work = tempfile.mkdtemp(prefix="dobibs-kill-")
    try:
        ctx = Ctx(binary, root, work)
        if reference(ctx):
            timed_kills(ctx)
            event_kills(ctx)
            chain_kills(ctx)
            graceful(ctx, signal.SIGINT)
            graceful(ctx, signal.SIGTERM)
            run_single(ctx)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"# kills survived: {sum(survived.values())} of {sum(kills.values())} ("
          + ", ".join(f"{k} {survived[k]}/{kills[k]}" for k in kills) + ")")
    print(f"# sweep kill phases: {phases}")
    print(f"# {time.monotonic() - t0:.1f} s")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
