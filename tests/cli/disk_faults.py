#!/usr/bin/python3
"""Output-disk faults: a read-only file system and a full one (tmpfs mounts; needs root).

usage: disk_faults.py DOBIBS_SIM_BINARY REPO_ROOT

  (a) read-only tmpfs (mount -o ro): `run -o RO/x.h5`, `sweep -o RO` and `sweep -o RO/sub` exit 2
      before simulating, with a message naming the path and the reason.
  (b) a tmpfs with room for about three traces: a 16-run sweep with `traces: all` fills it
      mid-sweep: exit 4, "error: cannot write <path under the mount>: ... (No space left on
      device)", no crash text, no temporary file left, every final-name file complete. After
      `mount -o remount,size=...` (bigger, contents kept) the same command resumes: it skips the
      records present and its results equal an uninterrupted sweep on an ordinary disk.
  (c) a tmpfs with room for every record but not for summary.h5: exit 4 naming summary.h5,
      every record complete, none of the four summary files under its final name (they are one
      set); remount bigger, resume, identical results. Then the disk fills again while the same
      command rewrites the summaries: exit 4 naming summary.h5, the previous set byte-identical.
  (d) `run` (1 s scenario) onto a disk already full (a filler file): exit 4 after simulating,
      naming the path; no x.h5 and no temporary file left; after deleting the filler the same
      command succeeds and the trace reads back.
  (e) a sweep onto a full disk: sweep.origin cannot be written: exit 4 naming it.

Mounts live in a temporary directory and are always unmounted. Exits 77 (skip) when mounting
is not permitted (not root, or no CAP_SYS_ADMIN). Last line "N passed, M failed".
"""

import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import kill_resume as kr  # noqa: E402  (h5py checks; exits 77 without h5py)

FORBIDDEN = kr.FORBIDDEN
PAGE = 4096
TIMEOUT_S = 120

passed = 0
failed = 0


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


def run(argv, cwd):
    t0 = time.monotonic()
    try:
        p = subprocess.run(argv, cwd=cwd, stdin=subprocess.DEVNULL, capture_output=True,
                           timeout=TIMEOUT_S)
    except subprocess.TimeoutExpired:
        return None, "", f"timed out after {TIMEOUT_S} s", TIMEOUT_S
    return (p.returncode, p.stdout.decode("utf-8", "replace"), p.stderr.decode("utf-8", "replace"),
            time.monotonic() - t0)


class Mount:
    """A tmpfs at path; unmounted on exit."""

    def __init__(self, path, options):
        self.path = path
        self.options = options
        self.mounted = False

    def __enter__(self):
        os.makedirs(self.path, exist_ok=True)
        try:
            p = subprocess.run(["mount", "-t", "tmpfs", "-o", self.options, "tmpfs", self.path],
                               capture_output=True, text=True)
        except OSError as e:  # no mount(8)
            raise PermissionError(str(e)) from e
        if p.returncode != 0:
            raise PermissionError(p.stderr.strip() or f"mount exited {p.returncode}")
        self.mounted = True
        return self

    def remount(self, options):
        p = subprocess.run(["mount", "-o", "remount," + options, self.path], capture_output=True,
                           text=True)
        return p.returncode == 0, p.stderr.strip()

    def __exit__(self, *exc):
        if self.mounted:
            p = subprocess.run(["umount", self.path], capture_output=True, text=True)
            if p.returncode != 0:
                subprocess.run(["umount", "-l", self.path], capture_output=True)
            self.mounted = False
        return False


def pages(n):
    return int(math.ceil(n / PAGE)) * PAGE


def temps_under(d):
    out = []
    for dirpath, _, filenames in os.walk(d):
        out += [os.path.relpath(os.path.join(dirpath, n), d) for n in filenames if kr.is_temp(n)]
    return out


def clean_error(err, rc, want_rc, label, must_contain):
    """Shared checks on a failing command's exit code and stderr."""
    report(rc == want_rc, f"{label}: exit code {want_rc}", f"exit {rc}, stderr {err.strip()[:300]!r}")
    missing = [s for s in must_contain if s not in err]
    report(err.startswith("error: ") and not missing,
           f"{label}: message names the path and the reason",
           f"lacks {missing}: {err.strip()[:300]!r}" if missing or not err.startswith("error: ")
           else err.strip()[:200])
    bad = [s for s in FORBIDDEN if s in err]
    report(not bad, f"{label}: no crash text", f"{bad}")


def write_sweep(path, root, traces):
    scenario = os.path.join(root, "configs", "paper", "scenario.yaml")
    with open(path, "w", encoding="utf-8") as f:
        f.write("name: disk_faults\n"
                "controllers: [bs, dob_bs, ibs, dob_ibs]\n"
                "scenarios:\n"
                f"  - name: paper\n    file: {scenario}\n"
                "    set: {duration: 0.5, metrics.window_start: 0.2}\n"
                "seeds: 4\n"
                f"traces: {traces}\n")


def headers_of(ref):
    import csv
    h = {}
    for name in ("runs.csv", "summary.csv"):
        with open(os.path.join(ref, name), encoding="utf-8") as f:
            h[name] = next(csv.reader(f))
    return h


def case_read_only(binary, root, work):
    ro = os.path.join(work, "ro")
    with Mount(ro, "ro,size=1m"):
        sweep = os.path.join(work, "all.yaml")
        out = os.path.join(ro, "x.h5")
        rc, so, err, took = run([binary, "run", "-o", out, "-q"], work)
        clean_error(err, rc, 2, "read-only: run -o RO/x.h5", [out, "Read-only file system"])
        report(took < 10, "read-only: run fails before simulating", f"{took:.2f} s")
        rc, so, err, _ = run([binary, "sweep", sweep, "-o", ro, "-q"], work)
        clean_error(err, rc, 2, "read-only: sweep -o RO", [ro, "Read-only file system"])
        sub = os.path.join(ro, "sub")
        rc, so, err, _ = run([binary, "sweep", sweep, "-o", sub, "-q"], work)
        clean_error(err, rc, 2, "read-only: sweep -o RO/sub", [sub, "Read-only file system"])
        report(os.listdir(ro) == [], "read-only: nothing appeared in the mount", f"{os.listdir(ro)}")


def case_full_mid_sweep(binary, work, sweep, ref):
    """(b) traces: all on a tmpfs with room for about three and a half runs."""
    headers = headers_of(ref)
    trace = pages(os.path.getsize(os.path.join(ref, "traces/paper/g000/bs/s000.h5")))
    record = pages(os.path.getsize(os.path.join(ref, "journal/0-of-1.journal")) // 16)
    origin = pages(os.path.getsize(os.path.join(ref, "sweep.origin")))
    size = origin + 3 * (trace + record) + trace // 2
    mnt = os.path.join(work, "full-b")
    out = os.path.join(mnt, "out")
    argv = [binary, "sweep", sweep, "-o", out, "-j", "2", "-q"]
    with Mount(mnt, f"size={size // 1024}k") as m:
        rc, so, err, took = run(argv, work)
        label = f"full disk mid-sweep ({size // 1024} KiB tmpfs, traces: all)"
        clean_error(err, rc, 4, label, ["cannot write " + out + "/", "No space left on device"])
        report(so == "", f"{label}: nothing on stdout with -q", repr(so[:200]))
        problems, state = kr.scan(out, headers, traced=lambda run_id: True)
        report(not problems, f"{label}: every final-name file complete",
               "; ".join(problems[:5]) or f"{state['records']} records, {state['traces']} traces")
        report(1 <= state["records"] < 16, f"{label}: the disk filled mid-sweep",
               f"{state['records']}/16 runs recorded")
        t = temps_under(out)
        report(not t, f"{label}: no temporary file left", f"{t}")
        ok, msg = m.remount("size=32m")
        if not report(ok, "remount the tmpfs bigger (contents kept)", msg):
            return
        rc, so, err, _ = run(argv, work)
        report(rc == 0, f"{label}: resume after freeing space exits 0", f"exit {rc}: {err.strip()[:300]}")
        st = kr.read_status(out)
        report(st.get("skipped") == str(state["records"]) and st.get("complete") == "1",
               f"{label}: resume skipped the {state['records']} records present", f"{st}")
        diffs = kr.compare_with_ref(out, ref)
        report(not diffs, f"{label}: resumed results identical to an uninterrupted sweep",
               "; ".join(diffs[:5]))


def case_full_summary(binary, work, sweep, ref):
    """(c) traces: none; room for the records and the CSVs but not summary.h5: no summary file
    appears (the four are one set, renamed only when all are complete)."""
    headers = headers_of(ref)
    summaries = ("runs.csv", "summary.csv", "summary.md", "summary.h5")
    size = pages(os.path.getsize(os.path.join(ref, "sweep.origin")))
    size += pages(os.path.getsize(os.path.join(ref, "journal/0-of-1.journal")))
    for n in ("shards/0-of-1.status", "runs.csv", "summary.csv", "summary.md"):
        size += pages(os.path.getsize(os.path.join(ref, n)))
    size += 2 * PAGE  # the status file's temporary, the directory probe
    size += pages(os.path.getsize(os.path.join(ref, "summary.h5")) // 2)
    mnt = os.path.join(work, "full-c")
    out = os.path.join(mnt, "out")
    argv = [binary, "sweep", sweep, "-o", out, "-j", "2", "-q"]
    with Mount(mnt, f"size={size // 1024}k") as m:
        rc, so, err, _ = run(argv, work)
        label = f"full disk at the summary ({size // 1024} KiB tmpfs, traces: none)"
        clean_error(err, rc, 4, label, [os.path.join(out, "summary.h5"), "No space left on device"])
        problems, state = kr.scan(out, headers, traced=lambda run_id: False)
        report(not problems and state["records"] == 16, f"{label}: 16 complete records, "
               "every final-name file complete",
               "; ".join(problems[:5]) or f"{state['records']} records, summaries {sorted(state['summary'])}")
        present = [n for n in summaries if os.path.exists(os.path.join(out, n))]
        report(not present, f"{label}: no summary file under its final name (one set, all or none)",
               f"{present}")
        t = temps_under(out)
        report(not t, f"{label}: no temporary file left", f"{t}")
        ok, msg = m.remount("size=32m")
        if not report(ok, "remount the tmpfs bigger (contents kept)", msg):
            return
        rc, so, err, _ = run(argv, work)
        report(rc == 0, f"{label}: re-run after freeing space exits 0", f"exit {rc}: {err.strip()[:300]}")
        st = kr.read_status(out)
        report(st.get("skipped") == "16", f"{label}: re-run skipped all 16 runs", f"{st}")
        diffs = kr.compare_with_ref(out, ref)
        report(not diffs, f"{label}: results identical to an uninterrupted sweep", "; ".join(diffs[:5]))

        # The disk fills again (a filler leaves room for the CSV and Markdown temporaries but not
        # for summary.h5), and the same command rewrites the summaries: it fails naming
        # summary.h5, and the previous set is intact, byte for byte.
        before = {n: open(os.path.join(out, n), "rb").read() for n in summaries}
        free = os.statvfs(mnt).f_bavail * os.statvfs(mnt).f_frsize
        keep = sum(pages(len(before[n])) for n in summaries[:3]) + 4 * PAGE + pages(len(before["summary.h5"]) // 2)
        with open(os.path.join(mnt, "filler"), "wb") as f:
            f.write(b"\0" * max(free - keep, 0))
        rc, so, err, _ = run(argv, work)
        label2 = "full disk while the summaries are rewritten"
        clean_error(err, rc, 4, label2, [os.path.join(out, "summary.h5"), "No space left on device"])
        after = {n: open(os.path.join(out, n), "rb").read() if os.path.exists(os.path.join(out, n)) else None
                 for n in summaries}
        changed = [n for n in summaries if after[n] != before[n]]
        report(not changed, f"{label2}: the previous set of summary files is intact", f"changed: {changed}")
        t = temps_under(out)
        report(not t, f"{label2}: no temporary file left", f"{t}")
        os.remove(os.path.join(mnt, "filler"))


def fill(path):
    """Fill the file system holding path with a filler file; returns the filler's path."""
    filler = os.path.join(path, "filler")
    fd = os.open(filler, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o644)
    try:
        while os.write(fd, b"\0" * PAGE) == PAGE:
            pass
    except OSError:
        pass
    finally:
        os.close(fd)
    return filler


def case_full_run(binary, work):
    """(d) a single run onto a full disk."""
    mnt = os.path.join(work, "full-d")
    with Mount(mnt, "size=256k"):
        filler = fill(mnt)
        out = os.path.join(mnt, "x.h5")
        argv = [binary, "run", "-o", out, "-q", "--set", "duration=1", "--set",
                "metrics.window_start=0.5"]
        rc, so, err, _ = run(argv, work)
        label = "run onto a full disk"
        clean_error(err, rc, 4, label, [out, "No space left on device"])
        left = sorted(set(os.listdir(mnt)) - {"filler"})
        report(not left, f"{label}: no x.h5 and no temporary file left", f"{left}")
        os.remove(filler)
        rc, so, err, _ = run(argv, work)
        report(rc == 0 and not kr.h5_problems(out), f"{label}: after freeing space the run succeeds",
               f"exit {rc}: {err.strip()[:300]}")
    # (e) a sweep whose very first write (sweep.origin) cannot happen.
    mnt = os.path.join(work, "full-e")
    with Mount(mnt, "size=64k"):
        fill(mnt)
        out = os.path.join(mnt, "out")
        rc, so, err, _ = run([binary, "sweep", os.path.join(work, "none.yaml"), "-o", out, "-q"], work)
        label = "sweep onto a full disk"
        clean_error(err, rc, 4, label, [os.path.join(out, "sweep.origin"), "No space left on device"])
        t = temps_under(mnt)
        report(not t, f"{label}: no temporary file left", f"{t}")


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
    work = tempfile.mkdtemp(prefix="dobibs-disk-")
    try:
        # Can we mount at all?
        try:
            with Mount(os.path.join(work, "probe"), "size=64k"):
                pass
        except PermissionError as e:
            print(f"SKIP: cannot mount a tmpfs ({e}); disk-fault tests need root")
            return 77
        for traces in ("all", "none"):
            write_sweep(os.path.join(work, f"{traces}.yaml"), root, traces)
        refs = {}
        for traces in ("all", "none"):
            ref = os.path.join(work, f"ref-{traces}")
            rc, so, err, _ = run([binary, "sweep", os.path.join(work, f"{traces}.yaml"), "-o", ref,
                                  "-j", "2", "-q"], work)
            if not report(rc == 0, f"reference sweep (traces: {traces}) on an ordinary disk",
                          f"exit {rc}: {err.strip()[:300]}"):
                return 1
            refs[traces] = ref
        case_read_only(binary, root, work)
        case_full_mid_sweep(binary, work, os.path.join(work, "all.yaml"), refs["all"])
        case_full_summary(binary, work, os.path.join(work, "none.yaml"), refs["none"])
        case_full_run(binary, work)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"# {time.monotonic() - t0:.1f} s")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
