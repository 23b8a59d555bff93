#!/usr/bin/python3
"""Between two commands: races on one sweep directory, and results that must not go silently wrong.

usage: sweep_races.py DOBIBS_SIM_BINARY REPO_ROOT

Races (processes on this host, local file system; docs/sweep-directory.md, "Locks"):
  - two `sweep` processes of the same shard into one directory: the second is refused (exit 2)
    naming the first (pid, host), the first finishes, results equal an undisturbed sweep; the
    same with both started at once, many times: exactly one runs the shard;
  - two processes of different shards into one directory at the same time, while traces are
    being written: neither removes the other's in-flight temporary files (the first used to
    abort), both exit 0, and `merge` gives the undisturbed results; an old temporary file of a
    killed process is kept while a process works in the directory and removed by the merge;
  - two different sweeps started into one new directory at the same time, many times: exactly
    one claims it, the other is refused naming the first, the origin is whole;
  - `merge` while a shard is still running: says so, and a later merge is complete.
Silent wrong results:
  - editing the wind CSV (wind.csv.path) between invocations re-runs every run that read it
    (its records no longer match), and the new results are those of the new file; an edit that
    leaves the numbers the same, or the same file moved, re-runs nothing;
  - a sweep started by a relative path (from its directory) with a wind CSV, merged from
    elsewhere: every record is accepted and the summaries equal the sweep's own;
  - records that became invalid (another code version) or went missing never empty good
    summaries: merge keeps them (exit 2 when every record it finds is invalid, 3 when fewer runs
    than the existing summaries hold are valid).
A file system without locks (fcntl locks failing with ENOLCK, as on NFS mounted `nolock`-less
without lockd, or Lustre without -o flock; simulated with an LD_PRELOAD shim when a C compiler
is there): the sweep warns and completes, stale temporary files are kept (no liveness check is
possible), and two different sweeps started into one new directory are still told apart by the
atomic creation of sweep.origin.
Bounded work on big input:
  - a sweep listing one large scenario file 1500 times loads it once (under a 1 GiB address-space
    limit), and an error in the first scenario's `set` is reported before the others are read.

Prints one line per check and a last line "N passed, M failed"; exits 1 if any check failed.
"""

import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time

FORBIDDEN = ["Traceback", "terminate called", "Aborted", "internal error", "Segmentation fault",
             "core dumped", "what():"]

passed = failed = 0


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


class Env:
    def __init__(self, binary, root, work):
        self.bin, self.root, self.work = binary, root, work
        self.scenario = os.path.join(root, "configs", "paper", "scenario.yaml")

    def sweep_file(self, name, body, sub=""):
        d = os.path.join(self.work, sub) if sub else self.work
        os.makedirs(d, exist_ok=True)
        p = os.path.join(d, name)
        with open(p, "w", encoding="utf-8") as f:
            f.write(body)
        return p

    def small(self, name, duration=1.0, seeds=4, traces="none", extra=""):
        return self.sweep_file(name, (
            f"name: {name.split('.')[0]}\ncontrollers: [bs, dob_bs, ibs, dob_ibs]\nscenarios:\n"
            f"  - {{name: paper, file: {self.scenario}, set: {{duration: {duration}, "
            f"metrics.window_start: {duration / 2}}}}}\n"
            f"seeds: {seeds}\ntraces: {traces}\n{extra}"))

    def start(self, *args, cwd=None, limit_as=None):
        def pre():
            if limit_as:
                resource.setrlimit(resource.RLIMIT_AS, (limit_as, limit_as))
        return subprocess.Popen([self.bin, *args], cwd=cwd or self.work, stdin=subprocess.DEVNULL,
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                preexec_fn=pre if limit_as else None)

    def run(self, *args, cwd=None, timeout=300, limit_as=None):
        p = self.start(*args, cwd=cwd, limit_as=limit_as)
        try:
            out, err = p.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            out, err = p.communicate()
            return None, out.decode(errors="replace"), "TIMEOUT " + err.decode(errors="replace")
        return p.returncode, out.decode(errors="replace"), err.decode(errors="replace")


def finish(p, timeout=300):
    try:
        out, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        p.kill()
        out, err = p.communicate()
        return None, err.decode(errors="replace")
    return p.returncode, err.decode(errors="replace")


def clean(err):
    return [s for s in FORBIDDEN if s in err]


def read(path):
    with open(path, "rb") as f:
        return f.read()


def same_summaries(a, b, names=("runs.csv", "summary.csv", "summary.md")):
    return [n for n in names if not (os.path.exists(os.path.join(a, n)) and
                                     os.path.exists(os.path.join(b, n)) and
                                     read(os.path.join(a, n)) == read(os.path.join(b, n)))]


def wait_for(pred, timeout=60.0):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.001)
    return False


def temps(d):
    out = []
    for dp, _, names in os.walk(d):
        out += [os.path.relpath(os.path.join(dp, n), d) for n in names if n.startswith(".") and ".tmp." in n]
    return out


def status(d, shard="0-of-1"):
    try:
        with open(os.path.join(d, "shards", shard + ".status"), encoding="utf-8") as f:
            return dict(ln.rsplit(" ", 1) for ln in f.read().splitlines() if " " in ln)
    except OSError:
        return {}


# ------------------------------------------------------------------------------------------


def same_shard(env):
    sweep = env.small("same.yaml", duration=2.0, seeds=4)
    ref = os.path.join(env.work, "same-ref")
    rc, _, err = env.run("sweep", sweep, "-o", ref, "-j", "2", "-q")
    report(rc == 0, "same shard: reference sweep", err[:200])
    d = os.path.join(env.work, "same")
    a = env.start("sweep", sweep, "-o", d, "-j", "1", "-q")
    report(wait_for(lambda: os.path.exists(os.path.join(d, "journal", "0-of-1.journal"))),
           "same shard: the first process opened its journal")
    rc_b, _, err_b = env.run("sweep", sweep, "-o", d, "-j", "1", "-q")
    rc_a, err_a = finish(a)
    report(rc_b == 2 and "being run by another process" in err_b and f"pid {a.pid}" in err_b,
           "same shard: the second process is refused, naming the first (pid, host)",
           f"exit {rc_b}: {err_b.strip()[:300]}")
    report(rc_a == 0 and not clean(err_a), "same shard: the first finishes undisturbed",
           f"exit {rc_a}: {err_a.strip()[:300]}")
    diffs = same_summaries(d, ref)
    report(not diffs, "same shard: results equal an undisturbed sweep", f"{diffs}")
    # Both at once, again and again: exactly one of each pair runs the shard.
    outcomes = []
    for i in range(6):
        di = os.path.join(env.work, f"same-{i}")
        ps = [env.start("sweep", sweep, "-o", di, "-j", "1", "-q") for _ in range(2)]
        res = [finish(p) for p in ps]
        codes = sorted(r[0] for r in res)
        outcomes.append(codes)
        if codes == [0, 2]:
            lost = [r[1] for r in res if r[0] == 2][0]
            if "another process" not in lost and "another sweep" not in lost:
                outcomes[-1] = ["unexpected refusal", lost[:200]]
        elif codes == [0, 0]:
            # The second started after the first had finished (fast machine): it skipped all.
            st = status(di)
            if st.get("ran") not in ("0", "64"):
                outcomes[-1] = ["both ran", st]
        if not same_summaries(di, ref) == []:
            outcomes[-1] = ["results differ", same_summaries(di, ref)]
        shutil.rmtree(di, ignore_errors=True)
    report(all(o in ([0, 2], [0, 0]) for o in outcomes),
           "same shard, started together 6 times: one runs it, the other is refused or finds it done",
           f"{outcomes}")


def two_shards(env):
    sweep = env.small("shards.yaml", duration=2.0, seeds=4, traces="all")
    ref = os.path.join(env.work, "shards-ref")
    rc, _, err = env.run("sweep", sweep, "-o", ref, "-j", "2", "-q")
    report(rc == 0, "two shards: reference sweep", err[:200])
    d = os.path.join(env.work, "shards")
    a = env.start("sweep", sweep, "-o", d, "-j", "1", "-q", "--shard", "0/2")
    seen_temp = wait_for(lambda: any("traces" in t for t in temps(d)), 60)
    report(seen_temp, "two shards: shard 0 is writing a trace (its temporary file exists)")
    # An old temporary file of a killed process, dated two minutes back.
    stale = os.path.join(d, "traces", "paper", "g000", "bs", ".s099.h5.tmp.999999.7")
    os.makedirs(os.path.dirname(stale), exist_ok=True)
    with open(stale, "w") as f:
        f.write("x")
    t = time.time() - 120
    os.utime(stale, (t, t))
    in_flight = set(temps(d)) - {os.path.relpath(stale, d)}
    rc_b, _, err_b = env.run("sweep", sweep, "-o", d, "-j", "1", "-q", "--shard", "1/2")
    rc_a, err_a = finish(a)
    report(rc_a == 0 and not clean(err_a),
           "two shards: shard 0 finishes although shard 1 started while it wrote traces",
           f"exit {rc_a}: {err_a.strip()[:300]}")
    report(rc_b == 0 and not clean(err_b), "two shards: shard 1 exit 0", f"exit {rc_b}: {err_b.strip()[:300]}")
    removed = status(d, "1-of-2").get("stale_temps_removed")
    report(removed == "0" and os.path.exists(stale),
           "two shards: shard 1 removed no temporary file while shard 0 was alive",
           f"stale_temps_removed {removed}; in flight then {sorted(in_flight)[:3]}")
    rc, out, err = env.run("merge", d)
    report(rc == 0, "two shards: merge exits 0", f"exit {rc}: {err.strip()[:300]}")
    report(not os.path.exists(stale), "two shards: merge (nobody alive) removed the stale temporary file")
    diffs = same_summaries(d, ref)
    report(not diffs, "two shards: merged results equal an undisturbed sweep", f"{diffs}")
    # merge while a shard still runs: it says so; the shard's later merge is complete.
    d2 = os.path.join(env.work, "shards-live")
    rc, _, _ = env.run("sweep", sweep, "-o", d2, "-j", "2", "-q", "--shard", "0/2")
    b = env.start("sweep", sweep, "-o", d2, "-j", "1", "-q", "--shard", "1/2")
    wait_for(lambda: os.path.exists(os.path.join(d2, "journal", "1-of-2.journal")))
    rc, _, err = env.run("merge", d2)
    report(rc == 3 and "still working" in err, "merge during a running shard: exit 3, says a process is still working",
           f"exit {rc}: {err.strip()[-300:]}")
    rc_b, err_b = finish(b)
    rc, _, err = env.run("merge", d2)
    report(rc_b == 0 and rc == 0 and not same_summaries(d2, ref), "merge after the shard ended: complete, equal results",
           f"shard exit {rc_b}, merge exit {rc}: {err.strip()[:200]}")


def two_sweeps_one_dir(env):
    a_file = env.small("claim_a.yaml", duration=0.5, seeds=1)
    b_file = env.small("claim_b.yaml", duration=0.5, seeds=1)
    results = []
    for i in range(10):
        d = os.path.join(env.work, f"claim-{i}")
        ps = [env.start("sweep", f, "-o", d, "-j", "1", "-q") for f in (a_file, b_file)]
        res = [finish(p) for p in ps]
        codes = [r[0] for r in res]
        origin = read(os.path.join(d, "sweep.origin")).decode() if os.path.exists(os.path.join(d, "sweep.origin")) else ""
        winner = "a" if "claim_a.yaml" in origin else "b" if "claim_b.yaml" in origin else "?"
        ok = sorted(codes) == [0, 2] and codes[0 if winner == "a" else 1] == 0 and \
            "another sweep" in res[1 if winner == "a" else 0][1] and origin.count("sweep_file") == 1
        results.append("ok" if ok else f"exit {codes}, origin {origin!r}, {[r[1][:150] for r in res]}")
        shutil.rmtree(d, ignore_errors=True)
    report(all(r == "ok" for r in results),
           "two different sweeps into one new directory, 10 times at once: one claims it, the other is refused",
           "; ".join(r for r in results if r != "ok")[:600])


def wind_csv(env):
    d = os.path.join(env.work, "wind")
    os.makedirs(d, exist_ok=True)

    def csv_text(we):
        return "t,wn,we,wd\n" + "".join(f"{t},1,{we + 0.1 * t},0\n" for t in range(0, 11))
    with open(os.path.join(d, "wind.csv"), "w") as f:
        f.write(csv_text(-3.0))
    with open(os.path.join(d, "scen.yaml"), "w") as f:
        f.write(f"base: {env.scenario}\nduration: 1\nmetrics: {{window_start: 0.5}}\n"
                "wind: {model: csv, csv: {path: wind.csv}}\n")
    with open(os.path.join(d, "sweep.yaml"), "w") as f:
        f.write("name: wind\ncontrollers: [ibs, dob_ibs]\nscenarios:\n  - {name: w, file: scen.yaml}\n"
                "seeds: 3\ntraces: {first: 1}\n")
    out = os.path.join(d, "out")
    # Started by a relative path from the sweep's directory.
    rc, _, err = env.run("sweep", "sweep.yaml", "-o", "out", "-j", "2", "-q", cwd=d)
    report(rc == 0, "wind CSV: sweep by a relative path exits 0", err[:200])
    first = read(os.path.join(out, "runs.csv"))
    rc, _, err = env.run("merge", out, cwd=env.work)
    report(rc == 0 and "invalid" not in err, "wind CSV: merge from another directory accepts every record",
           f"exit {rc}: {err.strip()[:300]}")
    report(read(os.path.join(out, "runs.csv")) == first, "wind CSV: the merged summaries equal the sweep's")
    # The same numbers written differently (padding, a comment): nothing to re-run.
    with open(os.path.join(d, "wind.csv"), "w") as f:
        f.write("# the same series\n" + csv_text(-3.0).replace(",", ", "))
    rc, _, err = env.run("sweep", "sweep.yaml", "-o", "out", "-j", "2", "-q", cwd=d)
    report(rc == 0 and status(out).get("ran") == "0",
           "wind CSV: the same series written differently re-runs nothing", f"{status(out)}")
    # Edited content: every run is re-run, with the new wind.
    with open(os.path.join(d, "wind.csv"), "w") as f:
        f.write(csv_text(-6.0))
    rc, _, err = env.run("sweep", "sweep.yaml", "-o", "out", "-j", "2", "-q", cwd=d)
    report(rc == 0 and status(out).get("ran") == "6" and "another configuration" in err,
           "wind CSV: an edited file re-runs all 6 runs (records of the old content rejected)",
           f"{status(out)} {err.strip()[:200]}")
    second = read(os.path.join(out, "runs.csv"))
    report(second != first, "wind CSV: the results are those of the new file")
    fresh = os.path.join(d, "fresh")
    rc, _, _ = env.run("sweep", os.path.join(d, "sweep.yaml"), "-o", fresh, "-j", "2", "-q")
    report(rc == 0 and read(os.path.join(fresh, "runs.csv")) == second,
           "wind CSV: they equal a fresh sweep with the new file")


def merge_keeps_summaries(env):
    sweep = env.small("keep.yaml", duration=0.5, seeds=2)
    d = os.path.join(env.work, "keep")
    rc, _, _ = env.run("sweep", sweep, "-o", d, "-j", "2", "-q")
    before = {n: read(os.path.join(d, n)) for n in ("runs.csv", "summary.csv", "summary.md", "summary.h5")}
    j = os.path.join(d, "journal", "0-of-1.journal")
    good = read(j)
    # Every record invalid (another code version: checksums now fail): nothing is written.
    with open(j, "wb") as f:
        f.write(good.replace(b"code_version=", b"code_version=other-"))
    rc, _, err = env.run("merge", d)
    after = {n: read(os.path.join(d, n)) for n in before}
    report(rc == 2 and "none of the" in err and "left unchanged" in err and after == before,
           "merge with every record invalid: exit 2, the good summaries kept byte for byte",
           f"exit {rc}: {err.strip()[-300:]}")
    # Some records gone (the last run's entry cut out): fewer than the summaries hold, kept.
    lines = good.splitlines(keepends=True)
    last_run = max(i for i, ln in enumerate(lines) if ln.startswith(b"R\t"))
    with open(j, "wb") as f:
        f.write(b"".join(lines[:last_run] + lines[last_run + 1:]))
    rc, _, err = env.run("merge", d)
    after = {n: read(os.path.join(d, n)) for n in before}
    report(rc == 3 and "existing summaries are kept" in err and after == before,
           "merge with a record missing: exit 3, the good summaries kept byte for byte",
           f"exit {rc}: {err.strip()[-300:]}")


SHIM = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
static int call(const char* name, int fd, int cmd, void* arg) {
  if (cmd == F_OFD_SETLK || cmd == F_OFD_SETLKW || cmd == F_OFD_GETLK || cmd == F_SETLK ||
      cmd == F_SETLKW || cmd == F_GETLK) {
    errno = ENOLCK;
    return -1;
  }
  int (*real)(int, int, ...) = (int (*)(int, int, ...))dlsym(RTLD_NEXT, name);
  return real(fd, cmd, arg);
}
int fcntl(int fd, int cmd, ...) {
  va_list ap; va_start(ap, cmd); void* arg = va_arg(ap, void*); va_end(ap);
  return call("fcntl", fd, cmd, arg);
}
int fcntl64(int fd, int cmd, ...) {
  va_list ap; va_start(ap, cmd); void* arg = va_arg(ap, void*); va_end(ap);
  return call("fcntl64", fd, cmd, arg);
}
"""


def no_locks(env):
    cc = shutil.which("cc") or shutil.which("gcc")
    if not cc:
        print("skip no-locks cases: no C compiler for the LD_PRELOAD shim")
        return
    src, lib = os.path.join(env.work, "nolock.c"), os.path.join(env.work, "nolock.so")
    with open(src, "w") as f:
        f.write(SHIM)
    p = subprocess.run([cc, "-shared", "-fPIC", "-O1", src, "-o", lib, "-ldl"], capture_output=True, text=True)
    if not report(p.returncode == 0, "no locks: the LD_PRELOAD shim builds", p.stderr[:200]):
        return
    os.environ["LD_PRELOAD"] = lib
    try:
        sweep = env.small("nolock.yaml", duration=0.5, seeds=2)
        ref = os.path.join(env.work, "nolock-ref")
        del os.environ["LD_PRELOAD"]
        env.run("sweep", sweep, "-o", ref, "-j", "2", "-q")
        os.environ["LD_PRELOAD"] = lib
        d = os.path.join(env.work, "nolock")
        rc, _, err = env.run("sweep", sweep, "-o", d, "-j", "2", "-q")
        report(rc == 0 and "does not support locks" in err and not clean(err) and not same_summaries(d, ref),
               "no locks: the sweep warns, completes and gives the same results", f"exit {rc}: {err.strip()[:300]}")
        stale = os.path.join(d, "traces", ".x.h5.tmp.999999.0")
        os.makedirs(os.path.dirname(stale), exist_ok=True)
        with open(stale, "w") as f:
            f.write("x")
        t = time.time() - 120
        os.utime(stale, (t, t))
        rc, _, err = env.run("sweep", sweep, "-o", d, "-j", "2", "-q")
        report(rc == 0 and os.path.exists(stale), "no locks: an old temporary file is kept (no liveness check)",
               f"exit {rc}: {err.strip()[-200:]}")
        a_file = env.small("nolock_a.yaml", duration=0.5, seeds=1)
        b_file = env.small("nolock_b.yaml", duration=0.5, seeds=1)
        results = []
        for i in range(6):
            di = os.path.join(env.work, f"nolock-claim-{i}")
            ps = [env.start("sweep", f, "-o", di, "-j", "1", "-q") for f in (a_file, b_file)]
            codes = sorted(finish(q)[0] for q in ps)
            results.append(codes)
            shutil.rmtree(di, ignore_errors=True)
        report(all(c == [0, 2] for c in results),
               "no locks: two different sweeps into one new directory, 6 times at once: one claims it",
               f"{results}")
    finally:
        os.environ.pop("LD_PRELOAD", None)


def big_scenario(env):
    d = os.path.join(env.work, "big")
    os.makedirs(d, exist_ok=True)
    # About 700 KiB of YAML (a long string value), listed 1500 times: 1 GiB if held per entry.
    with open(os.path.join(d, "big.yaml"), "w") as f:
        f.write(f"base: {env.scenario}\nduration: 0.5\nmetrics: {{window_start: 0.2}}\n"
                f"output: {{path: '{'x' * 700000}.h5'}}\n")
    entries = "".join(f"  - {{name: s{i}, file: big.yaml}}\n" for i in range(1500))
    with open(os.path.join(d, "sweep.yaml"), "w") as f:
        f.write("name: big\ncontrollers: [dob_ibs]\nscenarios:\n" + entries)
    t0 = time.monotonic()
    rc, out, err = env.run("validate", os.path.join(d, "sweep.yaml"), limit_as=1 << 30, timeout=120)
    took = time.monotonic() - t0
    report(rc == 0 and not clean(err), "1500 scenarios naming one 700 KiB file: validated in 1 GiB of address space",
           f"exit {rc} in {took:.1f} s: {err.strip()[:200]}")
    bad = entries.replace("  - {name: s0, file: big.yaml}", "  - {name: s0, file: big.yaml, set: {duration: -1}}")
    with open(os.path.join(d, "bad.yaml"), "w") as f:
        f.write("name: big\ncontrollers: [dob_ibs]\nscenarios:\n" + bad)
    t0 = time.monotonic()
    rc, out, err = env.run("validate", os.path.join(d, "bad.yaml"), limit_as=1 << 30, timeout=120)
    report(rc == 2 and "duration" in err and not clean(err),
           "an error in the first scenario's set is reported (exit 2), the others never checked",
           f"exit {rc} in {time.monotonic() - t0:.1f} s: {err.strip()[:200]}")


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    binary, root = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    t0 = time.monotonic()
    work = tempfile.mkdtemp(prefix="dobibs-races-")
    try:
        env = Env(binary, root, work)
        same_shard(env)
        two_shards(env)
        two_sweeps_one_dir(env)
        wind_csv(env)
        merge_keeps_summaries(env)
        no_locks(env)
        big_scenario(env)
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"# {time.monotonic() - t0:.1f} s")
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
