#!/usr/bin/python3
"""Hostile input and faults: every case must exit cleanly, fast, in bounded memory,
and leave every file it did not own byte-identical.

usage: hostile.py DOBIBS_SIM_BINARY REPO_ROOT [-k SUBSTRING] [-v] [-j N]

Each case is a command line, the files it is given (created in a fresh sandbox directory, which
is also its working directory) and what must hold afterwards:
  - the exit code (2 bad input, 130 interrupted, 0/3 where a result is expected);
  - stderr substrings (case-insensitive; a tuple means "any of"): the file, the key, the limit hit;
  - bounded time: the process is killed after `timeout` seconds and the case FAILS as a hang;
    after a SIGINT/SIGTERM it must exit within SIGNAL_EXIT_S;
  - bounded memory: RLIMIT_AS (2 GiB unless the case says otherwise); death by any signal, or
    crash text (Segmentation, Aborted, terminate, what():, sanitizer reports) FAILS;
  - never clobber: every entry that existed before (regular files by content, symlinks by
    target, FIFOs and device nodes by kind) is unchanged, and a case expecting exit 2 creates
    nothing at all; a SENTINEL/ directory in every sandbox is checked too;
  - case-specific checks (JSON parsed strictly, determinism across two runs, resume results).

A case that fails on today's code carries `xfail_reason` (see XFAIL below): it is reported as
XFAIL and does not fail the test; when it passes it is reported as XPASS, which FAILS the test,
so that the marker is removed when the fix lands. Last line: "N passed, M xfail, K failed".
"""

import hashlib
import json
import os
import re
import resource
import shlex
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import threading
import time
from concurrent.futures import ThreadPoolExecutor

GIB = 1 << 30
DEFAULT_AS = 2 * GIB
DEFAULT_TIMEOUT_S = 10.0
SIGNAL_EXIT_S = 1.5  # the issue asks for "within about 1 s"; margin for a loaded machine
FORBIDDEN = ["segmentation fault", "aborted", "terminate called", "what():", "core dumped",
             "addresssanitizer", "leaksanitizer", "runtime error:", "stack trace", "internal error",
             "traceback"]
SENTINEL_BYTES = b"dobibs-sim hostile-input sentinel: must not change\n" + bytes(range(256))

BIN = REPO = None
SCENARIO = None  # REPO/configs/paper/scenario.yaml

# ----------------------------------------------------------------------------------------------
# Cases failing on today's code (main at the time of writing), with the reason. The next phase
# removes an entry when its fix lands; an entry whose case passes is reported as XPASS (a failure).
XFAIL = {}


def xf(reason, *names):
    for n in names:
        XFAIL[n] = reason


# ----------------------------------------------------------------------------------------------


class Case:
    def __init__(self, name, cls, argv, files=None, setup=None, rc=2, err=(), timeout=None,
                 mem=DEFAULT_AS, sig=None, trigger=None, check=None, env=None, may_change=(),
                 allow_new=None, nproc=None, as_user=None, stdout_empty=False, skip=None,
                 wrap=None, err_prefix="error: "):
        self.name, self.cls, self.argv = name, cls, argv
        self.files = files or {}
        self.setup = setup
        self.rc = rc if isinstance(rc, (tuple, set, frozenset)) else (rc,)
        self.err = list(err)
        self.timeout = timeout or DEFAULT_TIMEOUT_S
        self.mem = mem
        self.sig = sig            # signal number sent when trigger holds
        self.trigger = trigger    # seconds after start, or fn(sandbox) -> bool
        self.check = check        # fn(sandbox, result) -> list of problems
        self.env = env or {}
        self.may_change = may_change  # relative paths (prefixes) allowed to change
        # New entries: None = nothing new when every allowed rc is 2; else a list of prefixes.
        self.allow_new = allow_new
        self.nproc = nproc
        self.as_user = as_user
        self.stdout_empty = stdout_empty
        self.skip = skip          # fn() -> reason or None
        self.wrap = wrap          # fn(argv, sandbox) -> argv (e.g. run inside a namespace)
        self.err_prefix = err_prefix  # how stderr starts on exit 2 (a script: "NAME: error:")
        self.xfail_reason = None


CASES = []


def case(*a, **k):
    c = Case(*a, **k)
    if any(x.name == c.name for x in CASES):
        raise SystemExit(f"duplicate case name {c.name}")
    CASES.append(c)
    return c


# ----------------------------------------------------------------------------------------------
# Sandboxes


def snapshot(root):
    """Every entry under root: relative path -> a description that changes when it changes."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            rel = os.path.relpath(p, root)
            st = os.lstat(p)
            m = st.st_mode
            if stat.S_ISLNK(m):
                out[rel] = ("link", os.readlink(p))
            elif stat.S_ISDIR(m):
                out[rel] = ("dir",)
            elif stat.S_ISREG(m):
                with open(p, "rb") as f:
                    out[rel] = ("file", hashlib.sha256(f.read()).hexdigest(), st.st_ino)
            elif stat.S_ISFIFO(m):
                out[rel] = ("fifo", st.st_ino)
            elif stat.S_ISCHR(m) or stat.S_ISBLK(m):
                out[rel] = ("dev", st.st_rdev, st.st_ino)
            else:
                out[rel] = ("other", m)
        # do not descend into symlinked directories (os.walk does not by default)
    return out


def fmt(s, d):
    return s.replace("{d}", d).replace("{repo}", REPO).replace("{scenario}", SCENARIO)


def make_files(d, files):
    for rel, content in files.items():
        p = os.path.join(d, rel)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        if callable(content):
            content = content(d)
        if isinstance(content, str):
            content = fmt(content, d).encode("utf-8")
        with open(p, "wb") as f:
            f.write(content)


class Result:
    pass


def limits(mem, nproc, as_user):
    def pre():
        os.setsid()
        resource.setrlimit(resource.RLIMIT_CORE, (0, 0))
        if mem:
            resource.setrlimit(resource.RLIMIT_AS, (mem, mem))
        if as_user is not None:
            os.setgid(as_user)
            os.setuid(as_user)
        if nproc is not None:
            resource.setrlimit(resource.RLIMIT_NPROC, (nproc, nproc))

    return pre


def execute(argv, cwd, env=None, timeout=DEFAULT_TIMEOUT_S, mem=DEFAULT_AS, sig=None,
            trigger=None, nproc=None, as_user=None):
    """Run argv; returns a Result (rc None on a hang, negative on death by signal)."""
    r = Result()
    full_env = dict(os.environ)
    for k in ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT", "SLURM_ARRAY_TASK_MIN",
              "SLURM_CPUS_PER_TASK", "SLURM_JOB_ID"):
        full_env.pop(k, None)
    full_env.update(env or {})
    t0 = time.monotonic()
    p = subprocess.Popen(argv, cwd=cwd, env=full_env, stdin=subprocess.DEVNULL,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         preexec_fn=limits(mem, nproc, as_user))
    out, err = [], []
    readers = [threading.Thread(target=lambda s=s, b=b: b.append(s.read()), daemon=True)
               for s, b in ((p.stdout, out), (p.stderr, err))]
    for t in readers:
        t.start()
    r.hang = r.sig_late = False
    r.sig_sent = None
    deadline = t0 + timeout
    while p.poll() is None:
        now = time.monotonic()
        if sig is not None and r.sig_sent is None:
            fire = trigger(cwd) if callable(trigger) else now - t0 >= (trigger or 0)
            if fire:
                p.send_signal(sig)
                r.sig_sent = now
                deadline = now + SIGNAL_EXIT_S
        if now >= deadline:
            if r.sig_sent is not None:
                r.sig_late = True
            else:
                r.hang = True
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
            p.wait()
            break
        time.sleep(0.002)
    r.wall = time.monotonic() - t0
    r.after_sig = None if r.sig_sent is None else time.monotonic() - r.sig_sent
    for t in readers:
        t.join(5)
    r.rc = None if (r.hang or r.sig_late) else p.returncode
    r.raw_rc = p.returncode
    r.out = (out[0] if out else b"").decode("utf-8", "replace")
    r.err = (err[0] if err else b"").decode("utf-8", "replace")
    return r


# A signal case whose trigger is an event (a file appearing) may find the command finished before
# the poller saw the event on a loaded machine: that attempt tested nothing, so it is run again
# in a fresh sandbox, up to this many times, before "the signal was never sent" is a failure.
SIGNAL_EVENT_ATTEMPTS = 4


def run_case(c):
    """A list of problems (empty: the case passed)."""
    if c.skip:
        why = c.skip()
        if why:
            return None, why
    for attempt in range(1, SIGNAL_EVENT_ATTEMPTS + 1):
        problems, skip, missed = run_case_once(c)
        if not (missed and callable(c.trigger)):
            return problems, skip
    problems.append(f"(the signal's event was missed in all {SIGNAL_EVENT_ATTEMPTS} attempts)")
    return problems, skip


def run_case_once(c):
    """(problems, None, whether a signal was due but never sent) of one attempt."""
    d = tempfile.mkdtemp(prefix="dobibs-hostile-")
    try:
        os.chmod(d, 0o777)
        os.makedirs(os.path.join(d, "SENTINEL"))
        with open(os.path.join(d, "SENTINEL", "bytes"), "wb") as f:
            f.write(SENTINEL_BYTES)
        make_files(d, c.files)
        if c.setup:
            c.setup(d)
        before = snapshot(d)
        argv = [BIN] + [fmt(a, d) for a in c.argv]
        if c.wrap:
            argv = c.wrap(argv, d)
        env = {k: fmt(v, d) for k, v in c.env.items()}
        r = execute(argv, d, env, c.timeout, c.mem, c.sig, c.trigger, c.nproc, c.as_user)
        problems = []
        if r.hang:
            problems.append(f"HANG: still running after {c.timeout:.0f} s (killed)")
        elif r.sig_late:
            problems.append(f"did not exit within {SIGNAL_EXIT_S} s of signal {c.sig}")
        elif r.rc < 0:
            problems.append(f"CRASH: killed by signal {-r.rc} ({signal.Signals(-r.rc).name})")
        elif r.rc not in c.rc:
            problems.append(f"exit code {r.rc}, expected {' or '.join(map(str, c.rc))}")
        if c.sig is not None and r.sig_sent is None and not r.hang:
            problems.append("the signal was never sent (the command ended first)")
        low = r.err.lower() + r.out.lower()[:20000]
        for s in FORBIDDEN:
            if s in low:
                problems.append(f"crash text {s!r}")
        if r.rc is not None and r.rc == 2 and not r.err.startswith(c.err_prefix):
            problems.append(f"stderr does not start with {c.err_prefix!r}")
        el = r.err.lower()
        for s in c.err:
            alts = s if isinstance(s, tuple) else (s,)
            alts = tuple(fmt(a, d) for a in alts)
            if not any(a.lower() in el for a in alts):
                problems.append(f"stderr lacks {' | '.join(map(repr, alts))}")
        if c.stdout_empty and r.out:
            problems.append(f"stdout not empty: {r.out[:120]!r}")
        after = snapshot(d)
        changed = [k for k in before
                   if after.get(k) != before[k] and not any(k.startswith(m) for m in c.may_change)]
        if changed:
            problems.append(f"CLOBBER: changed or removed {sorted(changed)[:6]}")
        added = sorted(set(after) - set(before))
        allow = c.allow_new
        if allow is None:
            allow = [] if set(c.rc) == {2} else [""]
        bad_new = [k for k in added if not any(k.startswith(a) for a in allow)]
        if bad_new:
            problems.append(f"created {bad_new[:6]} (bad input must leave nothing behind)")
        if c.check and not r.hang:
            try:
                problems += c.check(d, r)
            except Exception as e:  # noqa: BLE001 -- a check that crashes is a failure
                problems.append(f"check raised {type(e).__name__}: {e}")
        if problems:
            took = f"{r.wall:.2f} s"
            if r.after_sig is not None:
                took += f", {r.after_sig:.2f} s after the signal"
            problems.append(f"[{took}] stderr: {r.err.strip()[:300]!r}")
        return problems, None, c.sig is not None and r.sig_sent is None and not r.hang
    finally:
        subprocess.run(["chmod", "-R", "u+rwX", d], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)


# ----------------------------------------------------------------------------------------------
# Building blocks

SHORT = "duration: 0.2\nmetrics: {window_start: 0.1}\n"


def scen(extra="", base=None):
    """A short scenario on top of the paper's; top-level keys in `extra` replace the defaults."""
    defaults = {"duration": "0.2", "metrics": "{window_start: 0.1}", "output": "{path: out/x.h5}"}
    for k in re.findall(r"^([A-Za-z_]+):", extra, re.M):
        defaults.pop(k, None)
    head = "".join(f"{k}: {v}\n" for k, v in defaults.items())
    return f"base: {base or '{scenario}'}\n{head}{extra}"


def sweep_yaml(extra="", scen_file="cfg.yaml", name="paper", seeds=2, controllers="[bs, ibs]",
               traces="none"):
    return (f"name: hostile\ncontrollers: {controllers}\nscenarios:\n"
            f"  - {{name: {name}, file: {scen_file}}}\nseeds: {seeds}\ntraces: {traces}\n{extra}")


def grid(axes, values=2):
    """A grid of `axes` keys with `values` values each, all valid (distinct keys)."""
    pool = ["controller.gains.k1", "controller.gains.k2", "controller.gains.k3",
            "controller.gains.k4", "controller.gains.k5", "controller.gains.k_df",
            "vehicle.mass", "vehicle.arm_length", "vehicle.gravity", "actuator.time_constant",
            "actuator.thrust_scale", "actuator.thrust_bias", "actuator.max_rotor_thrust",
            "actuator.max_reaction_torque", "disturbance.linear_coefficient",
            "disturbance.quadratic_coefficient", "wind.time_constant", "wind.step",
            "controller.clamps.delta1", "controller.clamps.thrust", "controller.clamps.z",
            "controller.yaw.k_psi", "controller.yaw.k_r", "controller.yaw.psi_d",
            "controller.model.mass", "controller.model.gravity", "controller.min_thrust",
            "trajectory.A", "trajectory.B", "trajectory.period_start", "trajectory.period_end",
            "trajectory.ramp_duration", "integrator.rtol", "integrator.atol",
            "integrator.atol_rotor", "integrator.max_step", "limits.max_tilt",
            "limits.max_position_error", "limits.ground_z", "output.rate",
            "metrics.window_end", "initial.position"]
    vals = {"controller.yaw.psi_d": ["0", "0.1", "0.2"], "initial.position": ["[0.5, 0.5, -1]", "[0.4, 0.5, -1]", "[0.3, 0.5, -1]"],
            "limits.ground_z": ["0", "0.1", "0.2"], "actuator.thrust_bias": ["0", "0.01", "0.02"],
            "metrics.window_end": ["0.2", "0.19", "0.18"], "integrator.max_step": ["0", "0.01", "0.02"],
            "wind.step": ["0.004", "0.005", "0.006"], "vehicle.gravity": ["9.81", "9.8", "9.7"],
            "integrator.rtol": ["1e-4", "2e-4", "3e-4"], "integrator.atol": ["1e-6", "2e-6", "3e-6"],
            "integrator.atol_rotor": ["1e-4", "2e-4", "3e-4"], "output.rate": ["100", "50", "20"],
            "trajectory.ramp_duration": ["8", "7", "6"]}
    if axes > len(pool):
        raise ValueError("too many axes")
    lines = []
    for i in range(axes):
        k = pool[i]
        v = vals.get(k, [f"{1 + 0.01 * j}" for j in range(values)])[:values]
        if k in ("vehicle.mass",):
            v = ["1.2", "1.25", "1.3"][:values]
        lines.append(f"  {k}: [{', '.join(v)}]")
    return "grid:\n" + "\n".join(lines) + "\n"


def mkfifo(rel):
    def s(d):
        os.mkfifo(os.path.join(d, rel))
    return s


def symlink(target, rel):
    def s(d):
        os.symlink(fmt(target, d), os.path.join(d, rel))
    return s


def hardlink(src, rel):
    def s(d):
        os.link(os.path.join(d, src), os.path.join(d, rel))
    return s


def mknod(rel, major=1, minor=3):
    def s(d):
        os.mknod(os.path.join(d, rel), 0o666 | stat.S_IFCHR, os.makedev(major, minor))
    return s


def mkdir(rel):
    def s(d):
        os.makedirs(os.path.join(d, rel), exist_ok=True)
    return s


def chain(*fns):
    def s(d):
        for f in fns:
            f(d)
    return s


def file_appears(pattern):
    rx = re.compile(pattern)

    def t(d):
        for dirpath, _, names in os.walk(d):
            for n in names:
                if rx.search(os.path.relpath(os.path.join(dirpath, n), d)):
                    return True
        return False
    return t


def strict_json(text):
    def bad_constant(x):
        raise ValueError(f"non-JSON token {x}")
    return json.loads(text, parse_constant=bad_constant)


# ----------------------------------------------------------------------------------------------
# 1. YAML resource bombs: aliases, billion laughs, nesting, size, key counts

ALIAS_ERR = ("alias", "recurs", "cycle")
LIMIT_ERR = ("limit", "at most", "maximum", "too many", "too large", "too deep", "exceeds")


def yaml_cases():
    self_ref = "a: &a [*a]\n"
    variants = {
        "alias_self_seq": self_ref,
        "alias_self_map": "a: &a {b: *a}\n",
        "alias_nested": "a: &a {b: [1, {c: [*a]}]}\n",
        "alias_in_section": scen("controller: &c {gains: *c}\n"),
        "alias_in_vector": scen("vehicle: {inertia: &i [*i, 1, 1]}\n"),
        "alias_self_block": "a: &a\n  - b: *a\n",
        "alias_mutual": "a: &a [&b [*a, *b]]\n",
    }
    for name, text in variants.items():
        subs = ("validate", "dump-config", "run") if name in ("alias_self_seq", "alias_in_section") else ("validate",)
        for sub in subs:
            argv = [sub, "{d}/bomb.yaml"] + (["-o", "{d}/out/x.h5"] if sub == "run" else [])
            case(f"{name}[{sub}]", "yaml-alias", argv, files={"bomb.yaml": text},
                 err=["bomb.yaml", ALIAS_ERR], timeout=5)
    case("alias_via_base[validate]", "yaml-alias", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="bomb.yaml"), "bomb.yaml": self_ref},
         err=["bomb.yaml", ALIAS_ERR], timeout=5)
    case("alias_via_section_file[validate]", "yaml-alias", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("vehicle: veh.yaml\n"), "veh.yaml": "mass: &m [*m]\n"},
         err=["veh.yaml", ALIAS_ERR], timeout=5)
    for sub in ("validate", "dump-config", "run"):
        argv = [sub, "{d}/cfg.yaml", "--set", "controller.gains=&a [*a]"]
        if sub == "run":
            argv += ["-o", "{d}/out/x.h5"]
        case(f"alias_via_set[{sub}]", "yaml-alias", argv, files={"cfg.yaml": scen()},
             err=["--set", ALIAS_ERR], timeout=5)
    case("alias_via_set_bundled[run]", "yaml-alias",
         ["run", "--set", "wind={a: &a [*a]}", "-o", "{d}/out/x.h5"], err=["--set", ALIAS_ERR],
         timeout=5)
    case("alias_in_sweep[validate]", "yaml-alias", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("paper_rmse: &p {BS: *p}\n")},
         err=["sweep.yaml", ALIAS_ERR], timeout=5)
    case("alias_in_sweep_grid[sweep]", "yaml-alias", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("grid: {wind.mean: &g [*g]}\n")},
         err=["sweep.yaml", ALIAS_ERR], timeout=5)
    case("alias_via_sweep_set[sweep]", "yaml-alias",
         ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--set", "wind.mean=&a [*a]"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, err=["--set", ALIAS_ERR],
         timeout=5)
    # A legitimate alias must keep working (the limit must not reject ordinary YAML).
    case("alias_legit_reuse[validate]", "yaml-alias", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": scen("sensors:\n  position: &s {noise_std: [0.01, 0.01, 0.01], rate: 50, delay: 0.04}\n"
                                 "  velocity: *s\n")})

    # Billion laughs: 9 levels of 9 aliases = 9^9 ~ 3.9e8 nodes from a 400-byte file.
    lol = ["l0: &l0 [x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 9):
        lol.append(f"l{i}: &l{i} [" + ", ".join([f"*l{i - 1}"] * 9) + "]")
    laughs = "\n".join(lol) + "\n"
    for sub in ("validate", "dump-config", "run"):
        argv = [sub, "{d}/lol.yaml"] + (["-o", "{d}/out/x.h5"] if sub == "run" else [])
        case(f"billion_laughs[{sub}]", "yaml-bomb", argv, files={"lol.yaml": laughs},
             err=["lol.yaml", ("alias", "nodes", "expansion")], timeout=3)
    case("billion_laughs_as_base[validate]", "yaml-bomb", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="lol.yaml"), "lol.yaml": laughs},
         err=["lol.yaml", ("alias", "nodes", "expansion")], timeout=3)
    set_bomb = ("wind={l0: &l0 [x,x,x,x,x,x,x,x], " +
                ", ".join(f"l{i}: &l{i} [" + ",".join([f"*l{i - 1}"] * 8) + "]" for i in range(1, 9)) + "}")
    case("billion_laughs_via_set[validate]", "yaml-bomb",
         ["validate", "{d}/cfg.yaml", "--set", set_bomb], files={"cfg.yaml": scen()},
         err=["--set", ("alias", "nodes", "expansion")], timeout=3)
    case("billion_laughs_in_sweep[validate]", "yaml-bomb", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("paper_rmse:\n  " +
                                                                   laughs.replace("\n", "\n  "))},
         err=["sweep.yaml", ("alias", "nodes", "expansion")], timeout=3)

    # Deep nesting.
    for depth in (10000, 100000):
        case(f"deep_flow_seq_{depth}[validate]", "yaml-nesting", ["validate", "{d}/n.yaml"],
             files={"n.yaml": "a: " + "[" * depth + "]" * depth + "\n"},
             err=["n.yaml", ("nest", "depth", "deep")], timeout=5)
    case("deep_flow_map[validate]", "yaml-nesting", ["validate", "{d}/n.yaml"],
         files={"n.yaml": "a: " + "{a: " * 20000 + "1" + "}" * 20000 + "\n"},
         err=["n.yaml", ("nest", "depth", "deep")], timeout=5)
    case("deep_block_seq[validate]", "yaml-nesting", ["validate", "{d}/n.yaml"],
         files={"n.yaml": "a:\n" + "".join(" " * i + "-\n" for i in range(1, 3000)) + " " * 3000 + "- 1\n"},
         # 4.5 MB of indentation: the 1 MiB file-size limit may be the one hit first.
         err=["n.yaml", ("nest", "depth", "deep", "too large")], timeout=5)
    case("deep_via_set[validate]", "yaml-nesting",
         ["validate", "{d}/cfg.yaml", "--set", "wind=" + "[" * 20000 + "]" * 20000],
         files={"cfg.yaml": scen()}, err=["--set", ("nest", "depth", "deep")], timeout=5)
    case("deep_via_set_path[validate]", "yaml-nesting",
         ["validate", "{d}/cfg.yaml", "--set", "." .join(["wind"] * 20000) + "=1"],
         files={"cfg.yaml": scen()}, err=["--set", ("nest", "depth", "deep", "unknown key", "not a section")], timeout=5)
    # Moderate nesting that the limit must still accept (a typical config is < 6 deep).
    case("nesting_32_is_fine[validate]", "yaml-nesting", ["validate", "{d}/n.yaml"],
         files={"n.yaml": scen("extra: " + "[" * 32 + "]" * 32 + "\n")},
         err=["unknown key 'extra'"], timeout=5)

    # Huge documents and many keys.
    def big(d):
        return b"# " + b"x" * (8 << 20) + b"\nduration: 1\n"
    case("huge_comment_8MiB[validate]", "yaml-size", ["validate", "{d}/big.yaml"],
         files={"big.yaml": big}, err=["big.yaml", ("size", "large", "MiB", "bytes")], timeout=5)
    case("huge_scalar_8MiB[validate]", "yaml-size", ["validate", "{d}/big.yaml"],
         files={"big.yaml": lambda d: b"name: " + b"n" * (8 << 20) + b"\n"},
         err=["big.yaml", ("size", "large", "MiB", "bytes")], timeout=5)
    case("huge_base_file[validate]", "yaml-size", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="big.yaml"), "big.yaml": big},
         err=["big.yaml", ("size", "large", "MiB", "bytes")], timeout=5)
    def keys40k(d):
        return "".join(f"k{i}: {i}\n" for i in range(40000))
    case("keys_40000_top[validate]", "yaml-keys", ["validate", "{d}/keys.yaml"],
         files={"keys.yaml": keys40k}, err=["keys.yaml", ("unknown key", "too many keys")],
         timeout=2)
    case("keys_40000_nested[validate]", "yaml-keys", ["validate", "{d}/keys.yaml"],
         files={"keys.yaml": scen("wind:\n" + "".join(f"  k{i}: {i}\n" for i in range(40000)))},
         err=["keys.yaml", ("unknown key", "too many keys")], timeout=2)
    case("keys_40000_last_duplicate[validate]", "yaml-keys", ["validate", "{d}/keys.yaml"],
         files={"keys.yaml": lambda d: keys40k(d) + "k0: again\n"}, err=["keys.yaml", ("duplicate", "too many keys")],
         timeout=2)
    case("keys_20000_in_sweep_grid[validate]", "yaml-keys", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("grid:\n" + "".join(
             f"  x{i}: [1]\n" for i in range(20000)))},
         err=["sweep.yaml", ("unknown key", "too many", "grid", "axes")], timeout=5)
    case("list_2e5_items[validate]", "yaml-keys", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": lambda d: fmt(scen("vehicle: {inertia: [" + ", ".join(["1"] * 200000) + "]}\n"), d)},
         err=["cfg.yaml", ("vehicle.inertia", "too many", "size")], timeout=5)
    case("set_10000_times[validate]", "yaml-keys",
         ["validate", "{d}/cfg.yaml"] + [a for i in range(10000) for a in ("--set", f"seed={i}")],
         files={"cfg.yaml": scen()}, rc=(0, 2), allow_new=[], timeout=5)
    # Variants added with the fix: a three-node alias cycle, a wide (not deep) expansion, and the
    # limits at their edges (64 levels and 10 000 keys accepted, one more refused).
    case("alias_cycle_three[validate]", "yaml-alias", ["validate", "{d}/bomb.yaml"],
         files={"bomb.yaml": "a: &a [&b [&c [*a]]]\n"}, err=["bomb.yaml", ALIAS_ERR], timeout=5)
    case("alias_cycle_in_key_value[validate]", "yaml-alias", ["validate", "{d}/bomb.yaml"],
         files={"bomb.yaml": scen("wind: &w {mean: [0, 0, 0], gust: {w: *w}}\n")},
         err=["bomb.yaml", ALIAS_ERR], timeout=5)
    wide = "big: &b [" + ", ".join(["1"] * 5000) + "]\nuse: [" + ", ".join(["*b"] * 30) + "]\n"
    case("alias_wide_expansion[validate]", "yaml-bomb", ["validate", "{d}/wide.yaml"],
         files={"wide.yaml": wide}, err=["wide.yaml", ("alias", "nodes", "expansion")], timeout=3)
    for depth, ok in ((63, True), (65, False)):
        case(f"nesting_{depth}[validate]", "yaml-nesting", ["validate", "{d}/n.yaml"],
             files={"n.yaml": scen("extra: " + "[" * depth + "]" * depth + "\n")},
             err=["unknown key 'extra'"] if ok else ["n.yaml", ("nest", "depth", "deep")],
             timeout=5)
    for nkeys, ok in ((10000, True), (10001, False)):
        case(f"keys_{nkeys}_in_section[validate]", "yaml-keys", ["validate", "{d}/keys.yaml"],
             files={"keys.yaml": scen("wind:\n" + "".join(f"  k{i}: {i}\n" for i in range(nkeys)))},
             err=["keys.yaml", "unknown key 'wind.k0'" if ok else "too many keys"], timeout=5)
    case("set_path_65_parts[validate]", "yaml-nesting",
         ["validate", "{d}/cfg.yaml", "--set", ".".join(["wind"] * 65) + "=1"],
         files={"cfg.yaml": scen()}, err=["--set", ("nest", "deep")], timeout=5)


# ----------------------------------------------------------------------------------------------
# 2. Sweep counts in 64 bits


def count_cases():
    for axes in (20, 31, 32, 40):
        files = {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(axes))}
        for sub, argv in (("validate", ["validate", "{d}/sweep.yaml"]),
                          ("plan", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"]),
                          ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"]),
                          ("dump-config", ["dump-config", "{d}/sweep.yaml"])):
            case(f"grid_{axes}_axes_x2[{sub}]", "sweep-count", argv, files=files,
                 err=["sweep.yaml", ("grid", "runs"), LIMIT_ERR], timeout=3)
    # 2^16 grid points x 1e6 seeds x 4 controllers: 2.6e11 runs must be refused up front.
    files = {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(16), seeds=1000000,
                                                          controllers="[bs, dob_bs, ibs, dob_ibs]")}
    for sub, argv in (("validate", ["validate", "{d}/sweep.yaml"]),
                      ("plan", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"])):
        case(f"runs_2.6e11[{sub}]", "sweep-count", argv, files=files,
             err=["sweep.yaml", "runs", LIMIT_ERR], timeout=3)
    # A grid that is big but allowed must still be counted right (64-bit arithmetic).
    files = {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(10))}
    case("grid_10_axes_counted[validate]", "sweep-count", ["validate", "{d}/sweep.yaml"], rc=0,
         files=files, timeout=30,
         check=lambda d, r: [] if "4096 runs" in r.out else [f"stdout lacks '4096 runs': {r.out[:200]!r}"])
    for seeds in ("1000001", "4294967297", "99999999999999999999", "-1", "0", "1.5", "1e3"):
        case(f"seeds_{seeds}[validate]", "sweep-count", ["validate", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(seeds=seeds)},
             err=["sweep.yaml", "seeds"], timeout=5)
    for first in ("4294967297", "-1"):
        case(f"traces_first_{first}[validate]", "sweep-count", ["validate", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(traces=f"{{first: {first}}}")},
             err=["sweep.yaml", "traces.first"], timeout=5)
    tiny = {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(seeds=1, controllers="[bs]")}
    for shard in ("0/99999999999", "4294967296/4294967297", "1/4294967296", "-1/2", "2/2",
                  "0/0", "1/0", "0/-1", " 0/2", "0/2 ", "0x0/2", "0/2/3", "/", "0/1e3"):
        tag = shard.replace(" ", "_sp_") if shard.strip() else "empty"
        case(f"shard_{tag}[sweep]",
             "sweep-count", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "--shard", shard],
             files=tiny, err=["--shard"], timeout=5)
    for tid, cnt, mn, tag in (("99999999999", "2", None, "id_huge"), ("5", "2", None, "id_ge_count"),
                              ("1", "4294967297", None, "count_wraps"), ("abc", "2", None, "id_text"),
                              ("1", "2", "5", "min_above_id"), ("", "2", None, "id_empty"),
                              ("1", "0", None, "count_zero"), ("1", "2x", None, "count_suffix")):
        env = {"SLURM_ARRAY_TASK_ID": tid, "SLURM_ARRAY_TASK_COUNT": cnt}
        if mn is not None:
            env["SLURM_ARRAY_TASK_MIN"] = mn
        case(f"slurm_array_{tag}[sweep]", "sweep-count", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
             files=tiny, env=env, err=["SLURM_ARRAY_TASK"], timeout=5)
    for tasks in ("0", "-1", "99999999999", "4294967297"):
        case(f"plan_tasks_{tasks}[plan]", "sweep-count",
             ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan", "--tasks", tasks], files=tiny,
             err=["--tasks"], timeout=5)
    for jobs in ("-1", "99999999999", "4294967297"):
        case(f"jobs_{jobs}[sweep]", "sweep-count", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "-j", jobs],
             files=tiny, err=[("--jobs", "-j")], timeout=5)
    for env_cpus in ("99999999999", "-3", "abc"):
        case(f"slurm_cpus_{env_cpus}[sweep]", "sweep-count", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
             files=tiny, env={"SLURM_CPUS_PER_TASK": env_cpus}, err=["SLURM_CPUS_PER_TASK"], timeout=5)
    for bs in ("18446744073709551616", "-1", "+1", "0x10", "1e3", " 1"):
        case(f"base_seed_{bs.strip()}{'_sp' if bs != bs.strip() else ''}[validate]", "sweep-count",
             ["validate", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(f"base_seed: '{bs}'\n")},
             err=["sweep.yaml", "base_seed"], timeout=5)


# ----------------------------------------------------------------------------------------------
# 3. Thread creation failure


def thread_cases():
    many = {"cfg.yaml": scen("duration: 0.05\nmetrics: {window_start: 0.01}\n"),
            "sweep.yaml": sweep_yaml(seeds=16, controllers="[bs, dob_bs, ibs, dob_ibs]")}

    def nobody_ok():
        try:
            import pwd
            pwd.getpwnam("nobody")
        except KeyError:
            return "no user nobody"
        if os.getuid() != 0:
            return "needs root to run as nobody"
        return None

    # As root RLIMIT_NPROC is not enforced, so the sweep runs as nobody with room for 3 threads.
    for j in ("64", "8"):
        case(f"threads_nproc_limited_j{j}[sweep]", "threads",
             ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "-j", j], files=many,
             nproc=3, as_user=65534, rc=(0, 2), allow_new=["o"], timeout=30, skip=nobody_ok,
             err=[], check=lambda d, r: ([] if r.rc == 0 or "thread" in r.err.lower()
                                         else ["exit 2 without naming the thread failure"]))
    # Address space too small for 64 threads' stacks and malloc arenas: the sweep lowers -j to
    # what the limit leaves room for and says so (more threads made allocations fail inside the
    # integrators, which crashed in SUNDIALS), or a thread failure is named.
    for j, mib in (("64", 600), ("16", 400), ("200", 1024)):
        case(f"threads_address_space_j{j}_{mib}MiB[sweep]", "threads",
             ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "-j", j], files=many, mem=mib << 20,
             rc=(0, 2), allow_new=["o"], timeout=30,
             check=lambda d, r: ([] if (r.rc == 0 and "address-space limit" in r.err)
                                 or (r.rc == 2 and "thread" in r.err.lower())
                                 else [f"exit {r.rc} without saying how the limit was met"]))


# ----------------------------------------------------------------------------------------------
# 4. Special files as inputs


def special_file_cases():
    reg = ("regular file", "not a file", "named pipe", "device", "not a regular")
    fifo = mkfifo("fifo.yaml")
    for sub, argv in (("validate", ["validate", "{d}/fifo.yaml"]),
                      ("dump-config", ["dump-config", "{d}/fifo.yaml"]),
                      ("run", ["run", "{d}/fifo.yaml", "-o", "{d}/out/x.h5"]),
                      ("verify", ["verify", "{d}/fifo.yaml", "--duration", "0.1"]),
                      ("sweep", ["sweep", "{d}/fifo.yaml", "-o", "{d}/o"]),
                      ("eval-config", ["eval-controller", "{d}/s.csv", "-c", "{d}/fifo.yaml"])):
        case(f"fifo_as_config[{sub}]", "special-files", argv, setup=fifo,
             files={"s.csv": "t\n"}, err=["fifo.yaml", reg], timeout=2)
    case("fifo_as_base[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="fifo.yaml")}, setup=fifo, err=["fifo.yaml", reg], timeout=2)
    case("fifo_as_section[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("vehicle: fifo.yaml\n")}, setup=fifo, err=["fifo.yaml", reg],
         timeout=2)
    case("fifo_as_sweep_scenario[validate]", "special-files", ["validate", "{d}/sweep.yaml"],
         files={"sweep.yaml": sweep_yaml(scen_file="fifo.yaml")}, setup=fifo,
         err=["fifo.yaml", reg], timeout=2)
    case("fifo_as_eval_input[eval-controller]", "special-files",
         ["eval-controller", "{d}/fifo.yaml"], setup=fifo, err=["fifo.yaml", reg], timeout=2)
    case("fifo_as_merge_origin[merge]", "special-files", ["merge", "{d}/o"],
         setup=chain(mkdir("o"), mkfifo("o/sweep.origin")), err=["sweep.origin", reg], timeout=2)
    for dev in ("/dev/zero", "/dev/urandom"):
        tag = dev.rsplit("/", 1)[1]
        case(f"{tag}_as_base[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": scen(base=dev)}, err=[dev, reg], timeout=2)
        case(f"{tag}_as_config[validate]", "special-files", ["validate", dev], err=[dev, reg],
             timeout=2)
        case(f"{tag}_as_sweep[sweep]", "special-files", ["sweep", dev, "-o", "{d}/o"],
             err=[dev, reg], timeout=2)
        case(f"{tag}_as_eval_input[eval-controller]", "special-files", ["eval-controller", dev],
             err=[dev, reg], timeout=2)
    case("devnull_as_config[validate]", "special-files", ["validate", "/dev/null"],
         err=["/dev/null", reg + ("empty",)], timeout=2)
    case("symlink_to_devzero_as_base[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="z.yaml")}, setup=symlink("/dev/zero", "z.yaml"),
         err=["z.yaml", reg], timeout=2)
    for sub, argv in (("validate", ["validate", "{d}/dir.yaml"]),
                      ("sweep", ["sweep", "{d}/dir.yaml", "-o", "{d}/o"]),
                      ("eval-controller", ["eval-controller", "{d}/dir.yaml"]),
                      ("verify", ["verify", "{d}/dir.yaml"])):
        case(f"directory_as_config[{sub}]", "special-files", argv, setup=mkdir("dir.yaml"),
             err=["dir.yaml", "directory"], timeout=2)
    case("directory_as_sweep_scenario[validate]", "special-files", ["validate", "{d}/sweep.yaml"],
         files={"sweep.yaml": sweep_yaml(scen_file="dir.yaml")}, setup=mkdir("dir.yaml"),
         err=["dir.yaml", "directory"], timeout=2)
    def big(d):
        return b"#" * (8 << 20) + b"\n"
    for sub, argv in (("validate", ["validate", "{d}/big.yaml"]),
                      ("sweep", ["sweep", "{d}/big.yaml", "-o", "{d}/o"])):
        case(f"file_8MiB[{sub}]", "special-files", argv, files={"big.yaml": big},
             err=["big.yaml", ("size", "large", "MiB", "bytes")], timeout=5)
    # Variants added with the fix: a FIFO reached through a symlink, a device as a section file,
    # the size limit at its edge (1 MiB accepted as far as size goes, one byte more refused).
    case("fifo_via_symlink_as_config[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
         setup=chain(mkfifo("p"), symlink("{d}/p", "cfg.yaml")), err=["cfg.yaml", reg], timeout=2)
    case("devzero_as_section[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("wind: z.yaml\n")}, setup=symlink("/dev/zero", "z.yaml"),
         err=["z.yaml", reg], timeout=2)
    for size, ok in ((1 << 20, True), ((1 << 20) + 1, False)):
        body = lambda d, size=size: (fmt(scen(), d).encode() + b"#" * size)[:size - 1] + b"\n"
        case(f"file_size_{size}[validate]", "special-files", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": body}, rc=0 if ok else 2,
             err=[] if ok else ["cfg.yaml", ("size", "large", "MiB")], timeout=5)


# ----------------------------------------------------------------------------------------------
# 5. Signals: every command stops within about 1 s, exit 130, nothing half-written


def signal_cases():
    for sig in (signal.SIGINT, signal.SIGTERM):
        sn = sig.name
        case(f"verify_{sn}[verify]", "signals", ["verify", "--duration", "400", "--json", "{d}/v.json"], sig=sig,
             trigger=1.0, rc=130, timeout=60, err=["interrupted"], allow_new=[])
        # A long stiff solver call: continuous control, tight tolerances, huge max_steps.
        stiff = scen("duration: 100000\ncontroller: {mode: continuous}\nwind: {model: constant}\n"
                     "sensors:\n" + "".join(f"  {c}: {{noise_std: [0, 0, 0], rate: 0, delay: 0}}\n"
                                         for c in ("position", "velocity", "attitude", "body_rate")) +
                     "integrator: {method: adams, rtol: 1e-14, atol: 1e-16, atol_rotor: 1e-16, max_steps: 1e9}\n"
                     "output: {rate: 0.001}\nactuator: {time_constant: 1e-5}\n")
        case(f"stiff_solver_{sn}[run]", "signals", ["run", "{d}/stiff.yaml", "-o", "{d}/out/x.h5", "-q"],
             files={"stiff.yaml": stiff}, sig=sig, trigger=1.0, rc=130, timeout=60,
             allow_new=["out"], check=no_final("out/x.h5", allow_interrupted=True))
        # Config loading: a sweep with 4096 grid points resolves every point up front.
        case(f"sweep_loading_{sn}[validate]", "signals", ["validate", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(12, 3))}, sig=sig, trigger=1.0,
             rc=130, timeout=60, err=["interrupted"], allow_new=[])
        # eval-controller on 300 000 rows.
        case(f"eval_big_csv_{sn}[eval-controller]", "signals",
             ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"], files={"s.csv": big_csv(300000)},
             sig=sig, trigger=1.0, rc=130, timeout=60, allow_new=[])
        # SIGTERM/SIGINT while run writes its HDF5 trace (the temporary file exists).
        case(f"h5_write_{sn}[run]", "signals",
             ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5", "-q"],
             files={"cfg.yaml": "base: {scenario}\nduration: 20\nmetrics: {window_start: 5}\n"
                                "output: {rate: 10000, reference_derivatives: true}\n"},
             setup=mkdir("out"), sig=sig, trigger=file_appears(r"^out/\.x\.h5\.tmp\."), rc=130,
             timeout=60, allow_new=["out"], check=no_final("out/x.h5", allow_interrupted=False))
        # An interrupted run must keep the previous complete trace of the same name.
        # (3000 s: the run must still be going when the signal comes, 1 s in.)
        case(f"interrupted_run_keeps_trace_{sn}[run]", "signals",
             ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5", "-q"],
             files={"cfg.yaml": "base: {scenario}\nduration: 3000\n", "out/x.h5": b"previous complete trace\n"},
             sig=sig, trigger=1.0, rc=130, timeout=60, allow_new=["out"],
             check=lambda d, r: [])
        case(f"sweep_resume_scan_{sn}[sweep]", "signals", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(12, 3))}, sig=sig,
             trigger=1.0, rc=130, timeout=60, allow_new=["o"])
        # Variants (added with the fix): other long phases and other timings.
        # The resume scan itself: one grid point, 10^6 seeds (loading is quick; listing the
        # runs and scanning their records is not), the signal 0.5 s after sweep.origin appears.
        case(f"sweep_scan_after_origin_{sn}[sweep]", "signals", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(seeds=1000000)}, sig=sig,
             trigger=after(file_appears(r"^o/sweep\.origin$"), 0.5), rc=130, timeout=60, allow_new=["o"],
             check=no_final("o/summary.csv", allow_interrupted=False))
        # merge scanning a journal of 4 x 10^6 damaged lines for 2 x 10^6 expected records.
        case(f"merge_scan_{sn}[merge]", "signals", ["merge", "{d}/a"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(seeds=1000000),
                    "a/sweep.origin": "sweep_file {d}/sweep.yaml\n",
                    "a/journal/0-of-1.journal": damaged_journal(4000000)}, sig=sig, trigger=1.0,
             rc=130, timeout=60, allow_new=[])
        # dump-config and sweep --plan load the same big sweep.
        case(f"dump_config_sweep_{sn}[dump-config]", "signals", ["dump-config", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(12, 3))}, sig=sig, trigger=1.0,
             rc=130, timeout=60, err=["interrupted"], allow_new=[])
        case(f"sweep_plan_loading_{sn}[sweep]", "signals", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(grid(12, 3))}, sig=sig, trigger=1.0,
             rc=130, timeout=60, err=["interrupted"], allow_new=[])
        # The same long solver call in ARKODE (explicit Runge-Kutta), the signal later.
        rk = stiff.replace("method: adams", "method: dp54")
        case(f"rk_solver_{sn}[run]", "signals", ["run", "{d}/rk.yaml", "--no-trace", "-q"],
             files={"rk.yaml": rk}, sig=sig, trigger=1.5, rc=130, timeout=60, allow_new=[])
        # verify early (first variant) and eval-controller writing CSV to stdout, late.
        case(f"verify_early_{sn}[verify]", "signals", ["verify", "--duration", "400"], sig=sig,
             trigger=0.8, rc=130, timeout=60, err=["interrupted"], allow_new=[])
        case(f"eval_big_csv_stdout_{sn}[eval-controller]", "signals", ["eval-controller", "{d}/s.csv"],
             files={"s.csv": big_csv(600000)}, sig=sig, trigger=2.0, rc=130, timeout=60, allow_new=[])
        # An interrupted run keeps an earlier *real* trace (made by a short run) byte for byte.
        case(f"interrupted_run_keeps_real_trace_{sn}[run]", "signals",
             ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5", "-q"],
             files={"cfg.yaml": "base: {scenario}\nduration: 3000\n"},
             setup=earlier_trace("out/x.h5"), sig=sig, trigger=1.0, rc=130, timeout=60,
             allow_new=["out"], check=no_final("out/x.h5", allow_interrupted=True))


def damaged_journal(lines):
    """A sweep journal (docs/sweep-directory.md) of `lines` record lines whose checksums fail."""
    return "dobibs-sweep-journal 1\n" + "R\t1\tx\t0000000000000000\n" * lines


def after(trigger, seconds):
    """A trigger that holds `seconds` after `trigger` first held."""
    first = []

    def t(d):
        if not first and trigger(d):
            first.append(time.monotonic())
        return bool(first) and time.monotonic() - first[0] >= seconds
    return t


def earlier_trace(rel):
    """Setup: a complete trace at `rel`, written by a short run of the paper scenario."""
    def make(d):
        r = execute([BIN, "run", SCENARIO, "-o", os.path.join(d, rel), "-q", "--set", "duration=0.2",
                     "--set", "metrics.window_start=0.1"], d, timeout=30)
        if r.rc != 0:
            raise RuntimeError(f"earlier trace: exit {r.rc}: {r.err[:300]}")
    return make


def no_final(rel, allow_interrupted):
    """After an interrupt: the final name is absent (or, if allowed, a complete file), and no
    temporary file is left."""
    def check(d, r):
        probs = []
        p = os.path.join(d, rel)
        if os.path.exists(p) and not allow_interrupted:
            probs.append(f"{rel} exists after the interrupt (half-written or completed after the signal)")
        for dirpath, _, names in os.walk(d):
            for n in names:
                if ".tmp." in n:
                    probs.append(f"temporary file left: {os.path.relpath(os.path.join(dirpath, n), d)}")
        return probs
    return check


def big_csv(n):
    def make(d):
        cols = ["t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z", "q_w", "q_x", "q_y", "q_z",
                "omega_x", "omega_y", "omega_z", "delta1_x", "delta1_y", "delta1_z", "z_x",
                "z_y", "z_z", "u"]
        row = "1,1,0,-1,0,0,0,1,0,0,0,0,0,0,0,0,0,0,0,0,10\n"
        return (",".join(cols) + "\n" + row * n).encode()
    return make


# ----------------------------------------------------------------------------------------------
# 6. Work limit


def work_cases():
    err = [("estimate", "work"), "limits.max_work"]
    for tag, extra in (("wind_step", "duration: 100000\nwind: {step: 1e-6}\n"),
                       ("output_rate", "duration: 300\noutput: {rate: 1e6}\n"),
                       ("controller_rate", "duration: 100000\ncontroller: {rate: 100000}\n"),
                       ("sensor_rate", "duration: 100000\nsensors: {position: {rate: 100000}}\n")):
        text = f"base: {{scenario}}\n{extra}"
        for sub, argv in (("validate", ["validate", "{d}/w.yaml"]),
                          ("run", ["run", "{d}/w.yaml", "-o", "{d}/out/x.h5"]))[:1 if tag in ("wind_step", "sensor_rate") else 2]:
            case(f"work_{tag}[{sub}]", "work-limit", argv, files={"w.yaml": text}, err=err, timeout=5)
    case("work_override_accepted[validate]", "work-limit",
         ["validate", "{d}/w.yaml", "--set", "limits.max_work=1e13"], rc=0,
         files={"w.yaml": "base: {scenario}\nduration: 100000\nwind: {step: 1e-6}\n"}, timeout=5)
    case("work_via_set[run]", "work-limit",
         ["run", "--set", "wind.step=1e-6", "--set", "duration=100000", "-o", "{d}/out/x.h5"],
         err=err, timeout=5)
    case("work_in_sweep_grid[validate]", "work-limit", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("grid:\n  duration: [0.2, 100000]\n  wind.step: [1e-6]\n")},
         err=err, timeout=5)
    # Variants (added with the fix): other work dimensions, the limit lowered, sweeps.
    for tag, extra, key in (
            ("solver_max_step", "duration: 1000\nintegrator: {max_step: 1e-7}\n", "integrator.max_step"),
            ("sensor_delay_continuous", "duration: 100000\ncontroller: {mode: continuous}\n"
             "sensors: {velocity: {rate: 5000, delay: 0.01}}\n", "sensors.velocity.rate"),
            ("sitl_sim_step", "duration: 100000\noutput: {rate: 1}\nsitl: {sim_step: 1e-4}\n", "sitl.sim_step")):
        base = "{repo}/configs/sitl/2020.yaml" if tag.startswith("sitl") else "{scenario}"
        case(f"work_{tag}[validate]", "work-limit", ["validate", "{d}/w.yaml"],
             files={"w.yaml": f"base: {base}\n{extra}"}, err=err + [key], timeout=5)
    # The bundled scenario is well inside the default but not inside a limit lowered to 1e5.
    case("work_limit_lowered[run]", "work-limit",
         ["run", "--set", "limits.max_work=1e5", "-o", "{d}/out/x.h5"], err=err + ["wind.step"], timeout=5)
    case("work_limit_zero[validate]", "work-limit",
         ["validate", "{d}/w.yaml", "--set", "limits.max_work=0"], files={"w.yaml": scen()},
         err=["limits.max_work"], timeout=5)
    case("work_dump_config[dump-config]", "work-limit", ["dump-config", "{d}/w.yaml"],
         files={"w.yaml": "base: {scenario}\nduration: 300\noutput: {rate: 1e6}\n"}, err=err, timeout=5)
    # sweep checks every grid point before running any (nothing is created).
    case("work_in_sweep_grid[sweep]", "work-limit", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml("grid:\n  duration: [0.2, 1000]\n  output.rate: [100, 1000000]\n")},
         err=err + ["output.rate"], timeout=5)
    case("work_sweep_set[sweep]", "work-limit",
         ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "--set", "wind.step=1e-6", "--set", "duration=100000"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, err=err + ["wind.step"], timeout=5)


# ----------------------------------------------------------------------------------------------
# 7. Never clobber


INPUT_ERR = ("input", "read by", "same file", "is the config", "would overwrite")
NOT_REGULAR = ("regular file", "not a file", "named pipe", "device", "symlink", "symbolic link",
               "directory", "not a regular")


def clobber_cases():
    cfg = {"cfg.yaml": scen(), "sub/keep": "x"}
    for tag, out in (("direct", "{d}/cfg.yaml"), ("dot_slash", "./cfg.yaml"),
                     ("dot_dot", "sub/../cfg.yaml"), ("double_slash", "{d}//cfg.yaml")):
        case(f"output_is_config_{tag}[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", out, "-q"],
             files=cfg, err=["cfg.yaml", INPUT_ERR], timeout=10)
    case("output_is_config_symlink[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "{d}/link.h5", "-q"],
         files=cfg, setup=symlink("{d}/cfg.yaml", "link.h5"), err=[("cfg.yaml", "link.h5"), INPUT_ERR + NOT_REGULAR], timeout=10)
    case("output_is_config_hardlink[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "{d}/hard.h5", "-q"],
         files=cfg, setup=hardlink("cfg.yaml", "hard.h5"), err=["hard.h5", INPUT_ERR], timeout=10)
    case("output_is_base[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "{d}/base.yaml", "-q"],
         files={"cfg.yaml": scen(base="base.yaml"), "base.yaml": "base: {scenario}\n"},
         err=["base.yaml", INPUT_ERR], timeout=10)
    case("output_is_section_file[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "{d}/veh.yaml", "-q"],
         files={"cfg.yaml": scen("vehicle: veh.yaml\n"),
                "veh.yaml": "mass: 1.2\ninertia: [0.0131, 0.0131, 0.0234]\ngravity: 9.81\narm_length: 0.215\n"},
         err=["veh.yaml", INPUT_ERR], timeout=10)
    # The paper's own chain (scenario.yaml -> ../vehicles/anclq2.yaml), copied into the sandbox:
    # never point an output at the repository itself.
    def copy_configs(d):
        shutil.copytree(os.path.join(REPO, "configs"), os.path.join(d, "configs"))
    case("output_is_bundled_section_copy[run]", "clobber",
         ["run", "{d}/configs/paper/bs.yaml", "-o", "{d}/configs/vehicles/anclq2.yaml", "-q",
          "--set", "duration=0.2", "--set", "metrics.window_start=0.1"],
         setup=copy_configs, err=["anclq2.yaml", INPUT_ERR], timeout=10)
    case("output_path_in_config_is_config[run]", "clobber", ["run", "{d}/cfg.yaml", "-q"],
         files={"cfg.yaml": scen("output: {path: cfg.yaml}\n")}, err=["cfg.yaml", INPUT_ERR], timeout=10)
    case("output_path_via_set_is_config[run]", "clobber",
         ["run", "{d}/cfg.yaml", "-q", "--set", "output.path={d}/cfg.yaml"], files=cfg,
         err=["cfg.yaml", INPUT_ERR], timeout=10)
    case("output_is_config_no_trace_ok[run]", "clobber",
         ["run", "{d}/cfg.yaml", "-o", "{d}/cfg.yaml", "-q", "--no-trace"], files=cfg, rc=(0, 2),
         allow_new=[], timeout=10)
    case("eval_output_is_input[eval-controller]", "clobber",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/s.csv"], files={"s.csv": big_csv(2)},
         err=["s.csv", INPUT_ERR], timeout=10)
    case("eval_output_is_config[eval-controller]", "clobber",
         ["eval-controller", "{d}/s.csv", "-c", "{d}/cfg.yaml", "-o", "{d}/cfg.yaml"],
         files={"s.csv": big_csv(2), "cfg.yaml": scen()}, err=["cfg.yaml", INPUT_ERR], timeout=10)
    case("eval_output_is_base[eval-controller]", "clobber",
         ["eval-controller", "{d}/s.csv", "-c", "{d}/cfg.yaml", "-o", "{d}/base.yaml", "--format", "json"],
         files={"s.csv": big_csv(2), "cfg.yaml": scen(base="base.yaml"), "base.yaml": "base: {scenario}\n"},
         err=["base.yaml", INPUT_ERR], timeout=10)
    case("verify_json_is_config[verify]", "clobber",
         ["verify", "{d}/cfg.yaml", "--duration", "0.5", "--json", "{d}/cfg.yaml"],
         files={"cfg.yaml": "base: {repo}/configs/verify/verify.yaml\n"}, err=["cfg.yaml", INPUT_ERR],
         timeout=20)
    case("sweep_output_is_file[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/cfg.yaml", "-q"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, err=["cfg.yaml"], timeout=10)
    case("sweep_output_holds_inputs[sweep]", "clobber", ["sweep", "{d}/in/sweep.yaml", "-o", "{d}/in", "-q"],
         files={"in/cfg.yaml": scen(), "in/sweep.yaml": sweep_yaml(), "in/runs.csv": "mine\n",
                "in/summary.md": "mine\n"}, rc=2, err=[("runs.csv", "summary.md", "not empty", "not a sweep")],
         timeout=10)
    # Variants added with the fix: the config reached through a symlinked directory, a base file
    # as the eval-controller JSON through '..', verify --json onto a symlink.
    case("output_is_config_via_dir_symlink[run]", "clobber",
         ["run", "{d}/cfg.yaml", "-o", "{d}/alias/cfg.yaml", "-q"], files=cfg,
         setup=symlink("{d}", "alias"), err=["cfg.yaml", INPUT_ERR], timeout=10)
    case("eval_output_is_base_dot_dot[eval-controller]", "clobber",
         ["eval-controller", "{d}/s.csv", "-c", "{d}/cfg.yaml", "-o", "{d}/sub/../b.yaml", "--format", "json"],
         files={"s.csv": big_csv(2), "cfg.yaml": scen(base="b.yaml"), "b.yaml": "base: {scenario}\n", "sub/k": "x"},
         err=["b.yaml", INPUT_ERR], timeout=10)
    case("verify_json_is_symlink[verify]", "clobber", ["verify", "--duration", "0.5", "--json", "{d}/v.json"],
         files={"victim": "keep\n"}, setup=symlink("{d}/victim", "v.json"), err=["v.json", NOT_REGULAR],
         timeout=20)
    # Outputs that are not regular files.
    for tag, setup, name in (("fifo", mkfifo("out.h5"), "out.h5"), ("device", mknod("out.h5"), "out.h5"),
                             ("directory", mkdir("out.h5"), "out.h5"),
                             ("symlink_to_system_file", chain(mkdir("sys"), lambda d: open(os.path.join(d, "sys", "passwd"), "w").write("root:x:0:0\n"),
                                                              symlink("{d}/sys/passwd", "out.h5")), "out.h5"),
                             ("dangling_symlink", symlink("{d}/nowhere/x.h5", "out.h5"), "out.h5")):
        case(f"output_is_{tag}[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "{d}/" + name, "-q"],
             files=cfg, setup=setup, err=[name, NOT_REGULAR], timeout=10)
        case(f"eval_output_is_{tag}[eval-controller]", "clobber",
             ["eval-controller", "{d}/s.csv", "-o", "{d}/" + name], files={"s.csv": big_csv(2)},
             setup=setup, err=[name, NOT_REGULAR], timeout=10)
    case("verify_json_is_fifo[verify]", "clobber", ["verify", "--duration", "0.5", "--json", "{d}/v.json"],
         setup=mkfifo("v.json"), err=["v.json", NOT_REGULAR], timeout=20)
    case("sweep_summary_is_fifo[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, setup=chain(mkdir("o"), mkfifo("o/summary.csv")),
         err=["summary.csv", NOT_REGULAR], timeout=20)
    case("sweep_trace_is_symlink[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(traces="all"), "victim": "keep me\n"},
         setup=chain(mkdir("o/traces/paper/g000/bs"), symlink("{d}/victim", "o/traces/paper/g000/bs/s000.h5")),
         err=["s000.h5", NOT_REGULAR], timeout=20)

    # /dev/null literally, inside a private mount namespace with its own /dev (never the real one).
    def in_ns(argv, d):
        script = ("mount -t tmpfs -o size=1m tmpfs /dev && mknod -m 666 /dev/null c 1 3 && "
                  "mknod -m 666 /dev/urandom c 1 9 && exec \"$@\"")
        return ["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sh"] + argv

    def ns_skip():
        if os.getuid() != 0:
            return "needs root"
        p = subprocess.run(["unshare", "-m", "--propagation", "private", "sh", "-c",
                            "mount -t tmpfs tmpfs /dev && mknod /dev/null c 1 3"], capture_output=True)
        return None if p.returncode == 0 else "cannot mount a private /dev"

    case("output_is_dev_null[run]", "clobber", ["run", "{d}/cfg.yaml", "-o", "/dev/null", "-q"], files=cfg,
         wrap=in_ns, skip=ns_skip, err=["/dev/null", NOT_REGULAR], timeout=10)
    # merge -o onto another sweep's directory.
    case("merge_onto_other_sweep[merge]", "clobber", ["merge", "{d}/a", "-o", "{d}/b"],
         setup=two_sweeps, err=["{d}/b", ("another sweep", "belongs")], timeout=20)
    case("merge_onto_file[merge]", "clobber", ["merge", "{d}/a", "-o", "{d}/cfg.yaml"],
         setup=two_sweeps, err=["cfg.yaml", ("directory", NOT_REGULAR[0])], timeout=20)
    case("merge_onto_config_dir[merge]", "clobber", ["merge", "{d}/a", "-o", "{d}"],
         setup=two_sweeps, err=[("not empty", "not a sweep", "another sweep", "holds")], timeout=20)
    # Variants (added with the fix): a directory holding one unrelated file, --plan into it,
    # special files at other paths the sweep writes, symlink chains, a symlinked runs/ tree.
    sw = {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}
    own = lambda d: open(os.path.join(d, "o", "sweep.origin"), "w").write(  # noqa: E731
        f"sweep_file {os.path.join(d, 'sweep.yaml')}\n")
    case("sweep_output_holds_one_file[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=dict(sw, **{"o/notes.txt": "mine\n"}), err=["not empty", "no sweep.origin"], timeout=10)
    case("sweep_plan_into_foreign_dir[sweep]", "clobber",
         ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"], files=dict(sw, **{"o/notes.txt": "mine\n"}),
         err=["not empty", "no sweep.origin"], timeout=20)
    case("sweep_journal_is_symlink[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=dict(sw, victim="keep me\n"),
         setup=chain(mkdir("o/journal"), own, symlink("{d}/victim", "o/journal/0-of-1.journal")),
         err=["0-of-1.journal", NOT_REGULAR], timeout=20)
    case("sweep_other_shard_journal_is_symlink[sweep]", "clobber",
         ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"], files=dict(sw, victim="keep me\n"),
         setup=chain(mkdir("o/journal"), own, symlink("{d}/victim", "o/journal/1-of-2.journal")),
         err=["1-of-2.journal", NOT_REGULAR], timeout=20)
    case("sweep_lock_is_symlink[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=dict(sw, victim="keep me\n"), setup=chain(mkdir("o"), own, symlink("{d}/victim", "o/sweep.lock")),
         err=["sweep.lock", NOT_REGULAR], timeout=20)
    case("sweep_lock_is_fifo[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=sw, setup=chain(mkdir("o"), own, mkfifo("o/sweep.lock")),
         err=["sweep.lock", NOT_REGULAR], timeout=20)
    case("sweep_trace_symlink_chain[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(traces="all"), "victim": "keep me\n"},
         setup=chain(mkdir("o/traces/paper/g000/ibs"), own, symlink("{d}/victim", "link2"),
                     symlink("{d}/link2", "link1"), symlink("{d}/link1", "o/traces/paper/g000/ibs/s001.h5")),
         err=["s001.h5", NOT_REGULAR], timeout=20)
    case("sweep_journal_dir_is_symlink[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=dict(sw, **{"elsewhere/keep": "x"}), setup=chain(mkdir("o"), own, symlink("{d}/elsewhere", "o/journal")),
         err=["journal", NOT_REGULAR], timeout=20)
    case("sweep_summary_md_dangling[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=sw, setup=chain(mkdir("o"), own, symlink("{d}/nowhere/x", "o/summary.md")),
         err=["summary.md", NOT_REGULAR], timeout=20)
    case("sweep_status_is_fifo[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=sw, setup=chain(mkdir("o/shards"), own, mkfifo("o/shards/0-of-1.status")),
         err=["0-of-1.status", NOT_REGULAR], timeout=20)
    case("sweep_journal_is_config_hardlink[sweep]", "clobber", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files=sw, setup=chain(mkdir("o/journal"), own, hardlink("cfg.yaml", "o/journal/0-of-1.journal")),
         err=["0-of-1.journal", INPUT_ERR], timeout=20)
    case("merge_onto_foreign_files[merge]", "clobber", ["merge", "{d}/a", "-o", "{d}/c"],
         setup=chain(two_sweeps, mkdir("c"), lambda d: open(os.path.join(d, "c", "runs.csv"), "w").write("mine\n")),
         err=["not empty", "no sweep.origin"], timeout=20)


REPO_DIGESTS = {}

REF_LOCK = threading.Lock()
REF = {}


def reference_sweep(traces="all"):
    """A complete small sweep (2 controllers x 2 seeds, 0.2 s), made once and copied per case."""
    with REF_LOCK:
        if traces in REF:
            return REF[traces]
        d = tempfile.mkdtemp(prefix="dobibs-hostile-ref-")
        make_files(d, {"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(traces=traces)})
        r = execute([BIN, "sweep", os.path.join(d, "sweep.yaml"), "-o", os.path.join(d, "o"), "-q", "-j", "2"], d,
                    timeout=60)
        if r.rc != 0:
            raise RuntimeError(f"reference sweep failed: exit {r.rc}: {r.err[:300]}")
        REF[traces] = d
        return d


def copy_ref(d, traces="all", names=("cfg.yaml", "sweep.yaml", "o")):
    ref = reference_sweep(traces)
    for n in names:
        s = os.path.join(ref, n)
        if os.path.isdir(s):
            shutil.copytree(s, os.path.join(d, n), symlinks=True)
        else:
            shutil.copy2(s, os.path.join(d, n))
    # The copy belongs to the sweep file next to it (sweep.origin names the absolute path).
    origin = os.path.join(d, "o", "sweep.origin")
    if os.path.exists(origin):
        with open(origin) as f:
            text = f.read()
        with open(origin, "w") as f:
            f.write(text.replace(os.path.join(ref, "sweep.yaml"), os.path.join(d, "sweep.yaml")))


def two_sweeps(d):
    """a/: the reference sweep; b/: the results of another sweep (another file)."""
    copy_ref(d)
    ref = reference_sweep()
    shutil.copytree(os.path.join(ref, "o"), os.path.join(d, "a"))
    shutil.rmtree(os.path.join(d, "o"))
    with REF_LOCK:
        if "other" not in REF:
            od = tempfile.mkdtemp(prefix="dobibs-hostile-ref-")
            make_files(od, {"cfg.yaml": scen(), "other.yaml": sweep_yaml(seeds=1)})
            r = execute([BIN, "sweep", os.path.join(od, "other.yaml"), "-o", os.path.join(od, "b"), "-q",
                         "-j", "2"], od, timeout=60)
            if r.rc != 0:
                raise RuntimeError(f"second sweep failed: {r.err[:300]}")
            REF["other"] = od
    shutil.copytree(os.path.join(REF["other"], "b"), os.path.join(d, "b"))


# ----------------------------------------------------------------------------------------------
# 8. Unwritable outputs found before any work


def unwritable_cases():
    cfg = {"cfg.yaml": scen(), "afile": "x", "s.csv": big_csv(2)}
    long_cfg = {"cfg.yaml": "base: {scenario}\nduration: 20\nmetrics: {window_start: 10}\n", "afile": "x", "s.csv": big_csv(30000)}
    quick = ("cannot", "not a directory", "writ")
    for tag, out in (("parent_is_file", "{d}/afile/x"), ("in_proc", "/proc/hostile-nope/x")):
        case(f"unwritable_{tag}[run]", "unwritable", ["run", "{d}/cfg.yaml", "-o", out + ".h5"],
             files=long_cfg, err=[out.split("/")[-2] if tag == "parent_is_file" else "/proc/", quick], timeout=5)
        case(f"unwritable_{tag}[eval-controller]", "unwritable",
             ["eval-controller", "{d}/s.csv", "-o", out + ".json"], files=long_cfg,
             err=[quick], timeout=5)
        case(f"unwritable_{tag}[verify]", "unwritable", ["verify", "--json", out + ".json"],
             files=cfg, err=[quick], timeout=5)
        case(f"unwritable_{tag}[sweep]", "unwritable", ["sweep", "{d}/sweep.yaml", "-o", out],
             files={**cfg, "sweep.yaml": sweep_yaml()}, err=[quick], timeout=5)
        case(f"unwritable_{tag}[merge]", "unwritable", ["merge", "{d}/o", "-o", out], setup=copy_ref,
             files={"afile": "x"},  # the parent must exist as a file (else -o is a new path)
             err=[quick], timeout=10)
    # Too-long names: the final name fits in NAME_MAX (255) but the temporary name does not, or
    # neither does. Missing parent directories must not be created before the check.
    for n in (240, 256):
        name = "n" * (n - 3) + ".h5"
        for sub, argv in (("run", ["run", "{d}/cfg.yaml", "-o", "{d}/new/dirs/" + name, "-q"]),
                          ("eval-controller", ["eval-controller", "{d}/s.csv", "-o", "{d}/new/dirs/" + name[:-3] + ".csv"])):
            case(f"long_name_{n}[{sub}]", "unwritable", argv, files=cfg,
                 rc=(0, 2) if n < 250 else 2, allow_new=["new"] if n < 250 else [],
                 check=(lambda d, r: [] if r.rc == 0 or not os.path.exists(os.path.join(d, "new"))
                        else ["exit 2 but created new/ (directories left behind)"]),
                 err=[] if n < 250 else [("name", "long")], timeout=10)
    case("long_name_sweep_dir[sweep]", "unwritable",
         ["sweep", "{d}/sweep.yaml", "-o", "{d}/new/" + "d" * 256, "-q"],
         files={**cfg, "sweep.yaml": sweep_yaml()}, err=[("name", "long")], timeout=10)
    # -o "" is bad input everywhere.
    for sub, argv in (("run", ["run", "{d}/cfg.yaml", "-o", "", "-q"]),
                      ("eval-controller", ["eval-controller", "{d}/s.csv", "-o", ""]),
                      ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "", "-q"]),
                      ("merge", ["merge", "{d}/o", "-o", ""]),
                      ("verify", ["verify", "--duration", "0.2", "--json", ""]),
                      ("set_output_path", ["run", "{d}/cfg.yaml", "--set", "output.path=", "-q"]),
                      ("config_output_path", ["run", "{d}/empty_out.yaml", "-q"])):
        case(f"empty_output[{sub}]", "unwritable", argv,
             files={**cfg, "sweep.yaml": sweep_yaml(), "empty_out.yaml": scen("output: {path: ''}\n")},
             setup=copy_ref if sub == "merge" else None,
             err=[("empty", '""', "''", "got null")], timeout=10)


# ----------------------------------------------------------------------------------------------
# 9. Silent wrong results: eval-controller and JSON


EVAL_COLS = ["t", "p_x", "p_y", "p_z", "v_x", "v_y", "v_z", "q_w", "q_x", "q_y", "q_z",
             "omega_x", "omega_y", "omega_z", "delta1_x", "delta1_y", "delta1_z", "z_x", "z_y",
             "z_z", "u"]
EVAL_ROW = dict(zip(EVAL_COLS, "1 1 0 -1 0 0 0 1 0 0 0 0 0 0 0 0 0 0 0 0 10".split()))


def eval_csv(**over):
    row = dict(EVAL_ROW)
    row.update({k: str(v) for k, v in over.items()})
    return ",".join(EVAL_COLS) + "\n" + ",".join(row[c] for c in EVAL_COLS) + "\n"


STATE_NAMES = {}


def eval_csv_for(law, **over):
    """eval_csv with the law's own state columns (those of `eval-controller --columns`)."""
    if law not in STATE_NAMES:
        r = execute([BIN, "eval-controller", "--columns", "--set", f"controller.type={law}"], REPO, timeout=10)
        m = re.search(r"the law's state \(([^)]*)\)", r.out)
        STATE_NAMES[law] = [n.strip() for n in m.group(1).split(",") if n.strip()] if m else []
    names = STATE_NAMES[law]
    base = [c for c in EVAL_COLS if c in EVAL_ROW and not c.startswith(("delta1_", "z_")) and c != "u"]
    row = {c: EVAL_ROW[c] for c in base}
    row.update({n: "0" for n in names})
    row.update({k: str(v) for k, v in over.items()})
    cols = list(row)
    return ",".join(cols) + "\n" + ",".join(row[c] for c in cols) + "\n"


def eval_deterministic(fmt_name, extra=()):
    """Run the same eval twice more; outputs byte-identical, JSON strict, finite-or-flagged."""
    def check(d, r):
        probs = []
        if r.rc == 2:
            return probs  # rejected as bad input: fine
        outs = []
        for i in range(1):
            o = os.path.join(d, f"again{i}.{fmt_name}")
            rr = execute([BIN, "eval-controller", os.path.join(d, "s.csv"), "-o", o, *extra], d, timeout=10)
            if rr.rc != r.rc:
                probs.append(f"second run exit {rr.rc} != {r.rc}")
            with open(o, "rb") as f:
                outs.append(f.read())
        with open(os.path.join(d, f"e.{fmt_name}"), "rb") as f:
            first = f.read()
        if first != outs[0]:
            probs.append("NONDETERMINISTIC: two runs of the same input differ")
        text = first.decode()
        if fmt_name == "json":
            try:
                rows = strict_json(text)
            except ValueError as e:
                return probs + [f"INVALID JSON: {e}"]
        else:
            lines = text.splitlines()
            hdr = lines[0].split(",")
            rows = [dict(zip(hdr, ln.split(","))) for ln in lines[1:]]
        for row in rows:
            status = row.get("status")
            bad = []
            for k, v in row.items():
                if k == "status":
                    continue
                if v is None or (isinstance(v, str) and v.lower() in ("nan", "-nan", "inf", "-inf")):
                    bad.append(k)
                elif isinstance(v, float) and v != v:
                    bad.append(k)
            # non-finite values must come with a non-ok status (or, in JSON, as null + status)
            if bad and status == "ok":
                probs.append(f"SILENT: status ok with non-finite {bad[:4]}")
        return probs
    return check


def eval_cases():
    inputs = {"t_1e400": {"t": "1e400"}, "t_1e308": {"t": "1e308"}, "t_neg0": {"t": "-0"},
              "t_denormal": {"t": "4.9e-324"}, "t_neg": {"t": "-1e300"},
              "p_1e300": {"p_x": "1e300"}, "v_1e200": {"v_x": "1e200"},
              "omega_1e300": {"omega_x": "1e300"}, "u_1e308": {"u": "1e308"},
              "u_denormal": {"u": "4.9e-324"}, "u_zero": {"u": "0"}, "z_1e300": {"z_x": "1e300"},
              "delta1_inf": {"delta1_x": "inf"}, "p_nan": {"p_x": "nan"},
              "q_denormal": {"q_w": "4.9e-324", "q_x": "0", "q_y": "0", "q_z": "0"},
              "q_huge": {"q_w": "1e300", "q_x": "1e300", "q_y": "0", "q_z": "0"}}
    for tag, over in inputs.items():
        for f in ("json", "csv") if tag in ("t_1e400", "t_1e308", "p_nan", "omega_1e300") else ("json",):
            case(f"eval_{tag}[{f}]", "silent", ["eval-controller", "{d}/s.csv", "-o", "{d}/e." + f],
                 files={"s.csv": eval_csv(**over)}, rc=(0, 2), allow_new=["e.", "again"],
                 check=eval_deterministic(f), timeout=10)
    for tag, q in (("zero", (0, 0, 0, 0)), ("neg_zero", ("-0", "-0", "-0", "-0")),
                   ("tiny", ("1e-200", "0", "0", "0"))):
        case(f"eval_quaternion_{tag}[eval-controller]", "silent",
             ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
             files={"s.csv": eval_csv(q_w=q[0], q_x=q[1], q_y=q[2], q_z=q[3])},
             err=["s.csv", ("quaternion", "q_w")], timeout=10)
    # Variants added with the fix: the other laws (their own non-finite paths), a NaN quaternion
    # component (a value, reported by the law, not a zero rotation), several bad rows at once, a
    # denormal quaternion (norm < 1e-6: bad input), a huge one (a rotation, scaled first).
    for law in ("se3", "px4"):
        for tag, over in (("t_1e308", {"t": "1e308"}), ("p_nan", {"p_x": "nan"}), ("omega_1e300", {"omega_x": "1e300"})):
            case(f"eval_{law}_{tag}[json]", "silent",
                 ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json", "--set", f"controller.type={law}"],
                 files={"s.csv": eval_csv_for(law, **over)}, rc=(0, 2), allow_new=["e.", "again"],
                 check=eval_deterministic("json", ["--set", f"controller.type={law}"]), timeout=10)
    case("eval_quaternion_nan_component[json]", "silent", ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
         files={"s.csv": eval_csv(q_x="nan")}, rc=0, allow_new=["e.", "again"],
         check=lambda d, r: eval_deterministic("json")(d, r) + (
             [] if strict_json(open(os.path.join(d, "e.json")).read())[0]["status"] != "ok"
             else ["a NaN quaternion component gave status ok"]), timeout=10)
    case("eval_quaternion_zero_second_row[eval-controller]", "silent",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
         files={"s.csv": eval_csv() + eval_csv(q_w=0).splitlines()[1] + "\n"},
         err=["s.csv:3", ("quaternion", "q_w")], timeout=10)
    case("eval_quaternion_denormal_rejected[eval-controller]", "silent",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
         files={"s.csv": eval_csv(q_w="0", q_x="0", q_y="4.9e-324", q_z="0")},
         err=["s.csv:2", ("quaternion", "q_w")], timeout=10)
    case("eval_quaternion_huge_is_rotation[eval-controller]", "silent",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
         files={"s.csv": eval_csv(q_w="1e300", q_x="0", q_y="0", q_z="0")}, rc=0, allow_new=["e.json"],
         check=lambda d, r: [] if strict_json(open(os.path.join(d, "e.json")).read())[0]["status"] == "ok"
         else ["(1e300, 0, 0, 0) is the identity rotation: expected status ok"], timeout=10)
    case("eval_overflow_names_column[eval-controller]", "silent",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.csv"],
         files={"s.csv": eval_csv(v_y="-1e999")}, err=["s.csv:2", "v_y", "range"], timeout=10)
    case("eval_quaternion_unnormalised_ok[eval-controller]", "silent",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.json"],
         files={"s.csv": eval_csv(q_w=2, q_x=0, q_y=0, q_z=0)}, rc=0, allow_new=["e.json"],
         check=lambda d, r: [] if strict_json(open(os.path.join(d, "e.json")).read())[0]["status"] == "ok"
         else ["a non-unit quaternion (2,0,0,0) is a rotation: expected status ok"], timeout=10)
    # verify --json with values that are NaN (a run too short to fit a decay rate).
    case("verify_json_strict[verify]", "silent", ["verify", "--duration", "0.001", "--json", "{d}/v.json"],
         rc=(0, 3), allow_new=["v.json"], timeout=30, check=json_file_strict("v.json"))


def json_file_strict(rel):
    def check(d, r):
        p = os.path.join(d, rel)
        if not os.path.exists(p):
            return [f"{rel} not written"]
        try:
            strict_json(open(p).read())
        except ValueError as e:
            return [f"INVALID JSON in {rel}: {e}"]
        return []
    return check


# ----------------------------------------------------------------------------------------------
# 10. Resume trust


def resume_check(want_ran, traces="all", extra=None):
    """After the re-run: results identical to the reference, `want_ran` runs re-run."""
    def check(d, r):
        probs = []
        ref = os.path.join(reference_sweep(traces), "o")
        st = open(os.path.join(d, "o", "shards", "0-of-1.status")).read()
        m = re.search(r"^ran (\d+)$", st, re.M)
        if not m or int(m.group(1)) != want_ran:
            probs.append(f"expected {want_ran} run(s) re-run, status says {st.split()!r}")
        for n in ("runs.csv", "summary.csv", "summary.md"):
            if open(os.path.join(d, "o", n), "rb").read() != open(os.path.join(ref, n), "rb").read():
                probs.append(f"SILENT: {n} differs from an uninterrupted sweep")
        want, got = journal_records(ref), journal_records(os.path.join(d, "o"))
        differ = [k for k in want if got.get(k) != want[k]]
        if differ:
            probs.append(f"the records of runs {differ[:5]} differ from the reference's")
        for dirpath, _, names in os.walk(os.path.join(ref, "traces")):
            for n in names:
                rel = os.path.relpath(os.path.join(dirpath, n), ref)
                if not os.path.exists(os.path.join(d, "o", rel)):
                    probs.append(f"{rel} missing after the re-run")
        if extra:
            probs += extra(d, r)
        return probs
    return check


JOURNAL = "o/journal/0-of-1.journal"


def fnv1a(data):
    h = 0xcbf29ce484222325
    for byte in data:
        h = ((h ^ byte) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def journal_records(sweep_dir):
    """{index: record line} of the journal entries whose checksum holds (the last one of a run),
    without the configuration-independent framing; for comparing two directories' records."""
    out = {}
    for name in sorted(os.listdir(os.path.join(sweep_dir, "journal"))):
        with open(os.path.join(sweep_dir, "journal", name), "rb") as f:
            for line in f.read().split(b"\n")[1:]:
                body, _, sum_hex = line.rpartition(b"\t")
                if line.startswith(b"R\t") and sum_hex == b"%016x" % fnv1a(body):
                    out[int(line.split(b"\t")[1])] = line
    return out


def resign(line, **fields):
    """A record line with fields replaced (by position) and a valid checksum again: FNV-1a detects
    damage, not a deliberate forgery (docs/sweep-directory.md)."""
    parts = line.rpartition(b"\t")[0].split(b"\t")  # the kind ("R"), then the fields
    for k, v in fields.items():
        parts[int(k[1:]) + 1] = v
    body = b"\t".join(parts)
    return body + b"\t%016x" % fnv1a(body)


def resume_cases():
    trace = "o/traces/paper/g000/bs/s000.h5"
    # Run 0 is paper/g000/bs/s000 (controllers [bs, ibs], 2 seeds).
    def edit_record(fn, index=0):
        """Apply fn to run `index`'s record line in the reference's journal."""
        def s(d):
            copy_ref(d)
            p = os.path.join(d, JOURNAL)
            with open(p, "rb") as f:
                lines = f.read().split(b"\n")
            prefix = b"R\t%d\t" % index
            lines = [fn(ln) if ln.startswith(prefix) else ln for ln in lines]
            with open(p, "wb") as f:
                f.write(b"\n".join(lines))
        return s

    def edit_session(fn):
        def s(d):
            copy_ref(d)
            p = os.path.join(d, JOURNAL)
            with open(p, "rb") as f:
                lines = f.read().split(b"\n")
            lines = [fn(ln) if ln.startswith(b"S\t") else ln for ln in lines]
            with open(p, "wb") as f:
                f.write(b"\n".join(lines))
        return s

    def field(line, k, value):
        parts = line.split(b"\t")  # the kind ("R"), then the fields
        parts[k + 1] = value
        return b"\t".join(parts)

    reported = ("re-run", "rerun", "invalid", "corrupt", "checksum", "damaged", "stale")
    argv = ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "-j", "2"]
    # Fields: 0 index, 1 id, 2 seed, 3 config_hash, 4 status, 5 reason, 6 t_end, 7 rmse, ...
    for tag, fn in (("header_only", lambda ln: b"\t".join(ln.split(b"\t")[:4])),
                    ("edited_rmse", lambda ln: field(ln, 7, b"0.0001")),
                    ("edited_status_t_end", lambda ln: field(field(ln, 4, b"ok"), 6, b"0.1")),
                    ("dropped_field", lambda ln: b"\t".join(ln.split(b"\t")[:10] + ln.split(b"\t")[11:])),
                    ("binary_junk", lambda ln: b"\x00\xff" * 100),
                    ("empty", lambda ln: b""),
                    ("tab_in_field", lambda ln: field(ln, 5, b"a\tb")),
                    ("crlf", lambda ln: ln + b"\r")):
        case(f"resume_record_{tag}[sweep]", "resume", argv, setup=edit_record(fn), rc=0,
             may_change=["o/"], check=resume_check(1), err=[reported], timeout=30)
    # Validly re-signed, but not this run's record: another run's id, configuration hash, seed.
    for tag, ch in (("other_run_id", {"f1": b"paper/g000/bs/s001"}),
                    ("other_config_hash", {"f3": b"0123456789abcdef"}),
                    ("other_seed", {"f2": b"12345"}),
                    ("not_a_number", {"f7": b"0.1.2"}),
                    ("index_out_of_range", {"f0": b"99"})):
        case(f"resume_record_{tag}[sweep]", "resume", argv,
             setup=edit_record(lambda ln, ch=ch: resign(ln, **ch)), rc=0, may_change=["o/"],
             check=resume_check(1), err=[reported], timeout=30)
    # A session of another code version: all four of its records are re-run.
    case("resume_session_other_code_version[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=edit_session(lambda ln: resign(re.sub(rb"code_version=[^\t]*", b"code_version=0.0.0 (elsewhere)", ln))),
         check=resume_check(4), err=[("another code version",)], timeout=30)
    case("resume_record_text_after_checksum[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=edit_record(lambda ln: ln + b"\trmse 0"), check=resume_check(1), err=[reported], timeout=30)
    case("resume_record_cut_before_checksum[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=edit_record(lambda ln: ln.rpartition(b"\t")[0]), check=resume_check(1),
         err=[reported], timeout=30)
    # The journal's first line (format) damaged: the whole file is refused for appending, and
    # named; nothing is run on top of it.
    case("resume_journal_magic_damaged[sweep]", "resume", argv, rc=2, may_change=[],
         setup=lambda d: (copy_ref(d), open(os.path.join(d, JOURNAL), "r+b").write(b"X")),
         err=["0-of-1.journal", "not a sweep journal"], timeout=30)
    case("resume_deleted_trace[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=lambda d: (copy_ref(d), os.remove(os.path.join(d, trace))), check=resume_check(1),
         err=[("trace",)], timeout=30)
    case("resume_truncated_trace[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=lambda d: (copy_ref(d), truncate_half(os.path.join(d, trace))), check=resume_check(1),
         err=[("trace",)], timeout=30)
    case("resume_traces_none_to_all[sweep]", "resume", argv, rc=0, may_change=["o/"],
         setup=lambda d: (copy_ref(d, traces="none")) or make_files(d, {"sweep.yaml": sweep_yaml(traces="all")}),
         check=resume_check(4), timeout=30)
    # Temporaries of killed processes (".NAME.tmp.PID.N") are removed when no process holds the
    # directory and they are a minute old; a younger one may be another host's write in flight
    # (locks are not always seen across hosts) and is kept.
    old_temps = ["o/.runs.csv.tmp.999999.0", "o/traces/paper/g000/bs/.s000.h5.tmp.999999.3",
                 "o/shards/.1-of-2.status.tmp.999999.1"]
    young = "o/traces/paper/g000/ibs/.s001.h5.tmp.999998.0"

    def make_temps(d):
        copy_ref(d)
        for rel in old_temps + [young]:
            with open(os.path.join(d, rel), "w") as f:
                f.write("x")
        for rel in old_temps:
            t = time.time() - 120
            os.utime(os.path.join(d, rel), (t, t))

    def temps_left(d, r):
        probs = [f"stale {rel} still there" for rel in old_temps if os.path.exists(os.path.join(d, rel))]
        return probs + ([] if os.path.exists(os.path.join(d, young)) else [f"{young} (written just now) removed"])
    case("resume_cleans_stale_tmp[sweep]", "resume", argv, rc=0, may_change=["o/"], setup=make_temps,
         check=resume_check(0, extra=temps_left), timeout=30)
    case("resume_stale_tmp_other_shard[sweep]", "resume", argv + ["--shard", "1/2"], rc=0,
         may_change=["o/"], setup=make_temps, allow_new=["o/shards/", "o/journal/"],
         check=lambda d, r: temps_left(d, r), timeout=30)
    case("merge_rejects_deleted_trace[merge]", "resume", ["merge", "{d}/o"], rc=3, may_change=["o/"],
         setup=lambda d: (copy_ref(d), os.remove(os.path.join(d, trace))), err=["s000", "trace"], timeout=30)
    case("merge_rejects_empty_record[merge]", "resume", ["merge", "{d}/o"], rc=3, may_change=["o/"],
         setup=edit_record(lambda ln: b""), err=["0-of-1.journal", ("missing", "invalid")], timeout=30)
    # merge must apply the same trust rules as resume, and never replace the summaries of more
    # runs with those of fewer.
    case("merge_rejects_edited_record[merge]", "resume", ["merge", "{d}/o"], rc=3, may_change=["o/"],
         setup=edit_record(lambda ln: field(ln, 7, b"0.0001")), err=["s000", ("missing", "invalid", "checksum")],
         check=lambda d, r: [] if "0.0001" not in open(os.path.join(d, "o", "runs.csv")).read()
         else ["SILENT: merge used the edited RMSE"], timeout=30)
    case("merge_keeps_summaries_of_more_runs[merge]", "resume", ["merge", "{d}/o"], rc=2,
         may_change=["o/journal/"], setup=edit_session(lambda ln: resign(re.sub(rb"code_version=[^\t]*", b"code_version=x", ln))),
         err=["none of the 4 records", "another code version", "left unchanged"],
         check=lambda d, r: [] if open(os.path.join(d, "o", "runs.csv")).read().count("\n") == 5
         else ["merge replaced the summaries of 4 runs"], timeout=30)


def truncate_half(path):
    with open(path, "rb") as f:
        data = f.read()
    with open(path, "wb") as f:
        f.write(data[:len(data) // 2])


# ----------------------------------------------------------------------------------------------
# 11. Names, --set values, documents


def name_cases():
    for tag, name in (("newline", '"a\\nb"'), ("nul", '"a\\0b"'), ("dotdot", '".."'), ("dot", '"."'),
                      ("slash", '"a/b"'), ("cr", '"a\\rb"'), ("len_241", "x" * 241), ("len_300", "x" * 300),
                      ("dotdot_prefix", '"../x"'), ("tab", '"a\\tb"'), ("empty", '""')):
        for sub, argv in (("validate", ["validate", "{d}/sweep.yaml"]),
                          ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"])):
            case(f"scenario_name_{tag}[{sub}]", "names", argv,
                 files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(name=name)},
                 err=["scenarios[].name"], timeout=10)
    case("scenario_name_240_ok[validate]", "names", ["validate", "{d}/sweep.yaml"], rc=0,
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(name="x" * 240)}, timeout=10)
    for tag, name in (("newline", '"a\\nb"'), ("nul", '"a\\0b"'), ("len_300", "x" * 300)):
        case(f"sweep_name_{tag}[plan]", "names", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml().replace("name: hostile", f"name: {name}", 1)},
             err=["sweep.yaml", "name"], timeout=10)

    def sbatch_quoted(d, r):
        p = os.path.join(d, "o p", "sweep.sbatch")
        if not os.path.exists(p):
            return ["no sweep.sbatch"]
        line = [ln for ln in open(p) if ln.startswith("exec ")][0]
        args = shlex.split(line.replace('"${SLURM_ARRAY_TASK_ID}', '"0'))
        return [] if os.path.join(d, "o p") in args else [f"sweep.sbatch does not quote the output dir: {line.strip()!r}"]
    case("plan_output_with_space[plan]", "names", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o p", "--plan"], rc=0,
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, check=sbatch_quoted, timeout=20)
    for tag, val in (("newline", "name=a\nb"), ("newline_seed", "seed=1\n2"), ("cr", "name=a\rb"),
                     ("doc_marker", "duration=3\n---\nduration: 5"), ("doc_end", "duration=3\n...\nx"),
                     ("nul_free_doc", "wind.mean=[0, 0, 0]\n--- [1, 2, 3]")):
        for sub, argv in (("validate", ["validate", "{d}/cfg.yaml", "--set", val]),
                          ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "--set", val])):
            if sub == "sweep" and val.startswith(("name", "seed")):
                val2 = "wind.mean=[0, 0, 0]\n#x" if "newline" in tag else "wind.mean=[0, 0, 0]\r"
                argv = ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q", "--set", val2]
            why = ("newline", "line break", "document", "control character")
            if tag == "newline_seed" and sub == "validate":
                why += ("expected a non-negative integer",)  # YAML folds it to '1 2': also clear
            case(f"set_value_{tag}[{sub}]", "set-values", argv,
                 files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()},
                 err=["--set", why], timeout=10)
    for tag, text in (("scenario", scen() + "---\nduration: -1\n"),
                      ("scenario_doc_end", scen() + "...\n---\nfoo: 1\n"),
                      ("leading_doc", "---\n" + scen() + "---\n")):
        case(f"extra_document_{tag}[validate]", "set-values", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": text}, err=["cfg.yaml", "document"], timeout=10)
    case("extra_document_in_base[validate]", "set-values", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen(base="b.yaml"), "b.yaml": "base: {scenario}\n---\nduration: -1\n"},
         err=["b.yaml", "document"], timeout=10)
    case("extra_document_in_section[validate]", "set-values", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("vehicle: v.yaml\n"),
                "v.yaml": "mass: 1.2\ninertia: [0.0131, 0.0131, 0.0234]\ngravity: 9.81\narm_length: 0.215\n---\nmass: 9\n"},
         err=["v.yaml", "document"], timeout=10)
    case("extra_document_in_sweep[validate]", "set-values", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml() + "---\nseeds: 5\n"},
         err=["sweep.yaml", "document"], timeout=10)
    case("single_leading_doc_marker_ok[validate]", "set-values", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": "---\n" + scen()}, timeout=10)
    # Variants added with the fix: a CRLF in a --set path, a second document in a --set value on
    # its own, a document after '...' in a sweep's scenario file, and eval-controller's config.
    case("set_path_crlf[validate]", "set-values", ["validate", "{d}/cfg.yaml", "--set", "wind.\r\nmean=[0,0,0]"],
         files={"cfg.yaml": scen()}, err=["--set", ("newline", "line break")], timeout=10)
    case("set_value_two_flow_docs[validate]", "set-values",
         ["validate", "{d}/cfg.yaml", "--set", "duration=--- 1\n--- 2"], files={"cfg.yaml": scen()},
         err=["--set", ("newline", "line break", "document")], timeout=10)
    case("extra_document_in_sweep_scenario[validate]", "set-values", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen() + "...\n--- {duration: 9}\n", "sweep.yaml": sweep_yaml()},
         err=["cfg.yaml", "document"], timeout=10)
    case("extra_document_eval_config[eval-controller]", "set-values",
         ["eval-controller", "{d}/s.csv", "-c", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen() + "---\n", "s.csv": "t\n"}, err=["cfg.yaml", "document"], timeout=10)


# ----------------------------------------------------------------------------------------------
# 12. Seed spellings: one parser, same verdicts


SEEDS = ["1", "+1", " 1", "1 ", "0x1", "1e3", "-1", "010", "1.0", "18446744073709551615",
         "18446744073709551616", "36893488147419103232", "", "0b1", "1_000"]


def seed_verdicts():
    """Each spelling through the config file and the command line; same verdict and value."""
    problems = []
    d = tempfile.mkdtemp(prefix="dobibs-hostile-seed-")
    try:
        summary = []
        for s in SEEDS:
            cfg = os.path.join(d, "c.yaml")
            with open(cfg, "w") as f:
                f.write(f"base: {SCENARIO}\nduration: 0.05\nmetrics: {{window_start: 0.01}}\nseed: '{s}'\n")
            a = execute([BIN, "dump-config", cfg], d, timeout=10)
            a_seed = re.search(r"^seed: (\S+)", a.out, re.M)
            out = os.path.join(d, "x.h5")
            if os.path.exists(out):
                os.remove(out)
            b = execute([BIN, "run", "--seed", s, "-q", "-o", out,
                         "--set", "duration=0.05", "--set", "metrics.window_start=0.01"], d, timeout=20)
            b_seed = None
            if b.rc == 0 and os.path.exists(out):
                try:
                    import h5py
                    with h5py.File(out, "r") as f:
                        v = f.attrs.get("seed")
                        b_seed = str(int(v)) if v is not None and not isinstance(v, (bytes, str)) else (v.decode() if isinstance(v, bytes) else v)
                except Exception as e:  # noqa: BLE001
                    b_seed = f"unreadable: {e}"
            va = ("accept " + a_seed.group(1).strip("'\"")) if a.rc == 0 and a_seed else f"reject {a.rc}"
            vb = ("accept " + str(b_seed)) if b.rc == 0 else f"reject {b.rc}"
            summary.append((s, va, vb))
            if va != vb:
                problems.append(f"seed {s!r}: config {va}, --seed {vb}")
            plain = s.isdigit() and int(s) < 2 ** 64
            if not plain and (a.rc == 0 or b.rc == 0) and s not in ("010",):
                problems.append(f"seed {s!r} accepted (config: {va}, --seed: {vb}); expected plain decimal digits only")
            for x, name in ((a, "config"), (b, "--seed")):
                if x.rc not in (0, 2):
                    problems.append(f"seed {s!r} via {name}: exit {x.rc}")
                if not plain and x.rc == 2 and "seed" not in x.err.lower():
                    problems.append(f"seed {s!r} via {name}: message does not name the seed: {x.err[:120]!r}")
        return problems
    finally:
        shutil.rmtree(d, ignore_errors=True)


def seed_cases():
    """Variants added with the fix: the same parser behind --set seed=, a sweep's base_seed and
    --shard; and '010' is decimal ten on both routes."""
    for tag, bad in (("plus", "+1"), ("hex", "0x1"), ("exp", "1e3"), ("minus", "-1"),
                     ("2to64", "18446744073709551616"), ("underscore", "1_000")):
        case(f"seed_set_{tag}[validate]", "seeds", ["validate", "{d}/cfg.yaml", "--set", f"seed='{bad}'"],
             files={"cfg.yaml": scen()}, err=["seed", "integer"], timeout=10)
        case(f"base_seed_{tag}[validate]", "seeds", ["validate", "{d}/sweep.yaml"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml(f"base_seed: '{bad}'\n")},
             err=["base_seed", "integer"], timeout=10)
        case(f"shard_{tag}[sweep]", "seeds", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--shard", f"0/{bad}"],
             files={"cfg.yaml": scen(), "sweep.yaml": sweep_yaml()}, err=["--shard", ("decimal", "K/N")], timeout=10)

    def seed_is_ten(d, r):
        m = re.search(r"^seed: (\S+)", r.out, re.M)
        return [] if m and m.group(1).strip("'\"") == "10" else [f"'010' read as {m.group(1) if m else None}, expected 10"]
    case("seed_010_is_decimal[dump-config]", "seeds", ["dump-config", "{d}/cfg.yaml", "--set", "seed='010'"], rc=0,
         files={"cfg.yaml": scen()}, check=seed_is_ten, timeout=10)


# ----------------------------------------------------------------------------------------------
# 13. Metrics window, validate = sweep, v.yml, misc


def misc_cases():
    empty_window = "metrics: {window_start: 0.1011, window_end: 0.1019}\nsensors: {position: {rate: 50}}\noutput: {rate: 100}\n"

    def run_status(d, r):
        if r.rc == 2:
            return [] if "window" in r.err.lower() else ["exit 2 without naming the window"]
        return [] if "status       ok" not in r.out else ["SILENT: status ok with an empty metrics window"]
    case("metrics_window_empty[run]", "metrics-window", ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5"],
         files={"cfg.yaml": scen(empty_window)}, rc=(2, 3), allow_new=["out"], check=run_status, timeout=10)

    def sweep_consistent(d, r):
        if r.rc == 2:
            return [] if "window" in r.err.lower() else ["exit 2 without naming the window"]
        import csv
        runs = list(csv.DictReader(open(os.path.join(d, "o", "runs.csv"))))
        summ = list(csv.DictReader(open(os.path.join(d, "o", "summary.csv"))))
        md = open(os.path.join(d, "o", "summary.md")).read()
        n_failed_runs = sum(1 for x in runs if x["status"] != "ok")
        n_failed_summary = sum(int(x["failed"]) for x in summ)
        m = re.search(r"## Failed runs \((\d+)\)", md)
        n_md = int(m.group(1)) if m else 0
        probs = []
        if not (n_failed_runs == n_failed_summary == n_md):
            probs.append(f"INCONSISTENT: runs.csv {n_failed_runs} failed, summary.csv {n_failed_summary}, "
                         f"summary.md lists {n_md}")
        if any(x["status"] == "ok" and x["rmse"].lower() in ("nan", "-nan") for x in runs):
            probs.append("SILENT: status ok with RMSE NaN")
        return probs
    case("metrics_window_empty[sweep]", "metrics-window", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": scen(empty_window), "sweep.yaml": sweep_yaml()}, rc=(0, 2, 3), allow_new=["o"],
         check=sweep_consistent, timeout=20)
    # Variants added with the fix: the window between samples of a slower output rate, given by
    # --set in a sweep's grid, and the exact edge cases that do hold one sample.
    case("metrics_window_between_samples_set[validate]", "metrics-window",
         ["validate", "{d}/cfg.yaml", "--set", "output.rate=10", "--set", "metrics.window_end=0.19"],
         files={"cfg.yaml": scen("metrics: {window_start: 0.11}\n")}, err=["window", "output.rate"], timeout=10)
    case("metrics_window_in_grid[validate]", "metrics-window", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen("metrics: {window_start: 0.101}\n"),
                "sweep.yaml": sweep_yaml("grid:\n  metrics.window_end: [0.2, 0.105]\n")},
         err=["window", "output.rate"], timeout=10)
    for tag, extra in (("one_sample_at_start", "metrics: {window_start: 0.1, window_end: 0.105}\noutput: {rate: 100}\n"),
                       ("one_sample_at_end", "metrics: {window_start: 0.195}\noutput: {rate: 100}\n"),
                       ("one_sample_at_window_end", "metrics: {window_start: 0.101, window_end: 0.11}\noutput: {rate: 100}\n")):
        case(f"metrics_window_{tag}[run]", "metrics-window", ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5"],
             files={"cfg.yaml": scen(extra)}, rc=0, allow_new=["out"],
             check=lambda d, r: [] if "status       ok" in r.out and re.search(r"RMSE \|p~\|\s+[0-9.]+ m over .*\(1 samples\)", r.out)
             else [f"expected an ok run with a finite RMSE over 1 sample: {r.out[:300]!r}"], timeout=10)
    case("metrics_window_after_duration[validate]", "metrics-window", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("metrics: {window_start: 0.5}\n")}, err=["window"], timeout=10)

    # validate accepts exactly what sweep runs: a sweep with only base: and output:.
    only_base = {"cfg.yaml": scen(), "s.yaml": "base: cfg.yaml\noutput: {d}/o\n"}
    case("validate_sweep_base_output[validate]", "validate-vs-sweep", ["validate", "{d}/s.yaml"], rc=0,
         files=only_base, check=lambda d, r: [] if "sweep" in r.out else [f"not validated as a sweep: {r.out[:100]!r}"],
         timeout=10)
    case("validate_sweep_base_output[sweep]", "validate-vs-sweep", ["sweep", "{d}/s.yaml", "-q"], rc=0,
         files=only_base, allow_new=["o"], timeout=20)
    case("dump_config_sweep_base_output[dump-config]", "validate-vs-sweep", ["dump-config", "{d}/s.yaml"], rc=0,
         files=only_base, timeout=10)
    # vehicle: v.yml and vv.yml are the same kind of name.
    veh = "mass: 1.2\ninertia: [0.0131, 0.0131, 0.0234]\ngravity: 9.81\narm_length: 0.215\n"
    for fname in ("v.yml", "vv.yml", "v.yaml", "a.b.yml"):
        case(f"section_file_name_{fname}[validate]", "file-names", ["validate", "{d}/cfg.yaml"], rc=0,
             files={"cfg.yaml": scen(f"vehicle: {fname}\n"), fname: veh}, timeout=10)
    for fname in (".yml", ".yaml"):
        case(f"section_file_name_bare{fname}[validate]", "file-names", ["validate", "{d}/cfg.yaml"], rc=(0, 2),
             files={"cfg.yaml": scen(f"vehicle: '{fname}'\n"), fname: veh}, timeout=10,
             check=same_verdict_as(".yml" if fname == ".yaml" else ".yaml"))
    case("base_yml_name[validate]", "file-names", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": scen(base="b.yml"), "b.yml": "base: {scenario}\n"}, timeout=10)


def same_verdict_as(other):
    def check(d, r):
        veh = "mass: 1.2\ninertia: [0.0131, 0.0131, 0.0234]\ngravity: 9.81\narm_length: 0.215\n"
        make_files(d, {"cfg2.yaml": scen(f"vehicle: '{other}'\n"), other: veh})
        r2 = execute([BIN, "validate", os.path.join(d, "cfg2.yaml")], d, timeout=10)
        return [] if r2.rc == r.rc else [f"vehicle: '{other}' exits {r2.rc}, this one {r.rc}"]
    return check


# ----------------------------------------------------------------------------------------------
# XFAIL: the cases failing on main at 30edd2d (measured with its Release build), each with the
# root cause. Remove a case's name here in the commit that fixes it.



# ----------------------------------------------------------------------------------------------


def build_cases():
    yaml_cases()
    count_cases()
    thread_cases()
    special_file_cases()
    signal_cases()
    work_cases()
    clobber_cases()
    unwritable_cases()
    eval_cases()
    resume_cases()
    name_cases()
    seed_cases()
    misc_cases()
    # The inputs added later (wind CSV, sitl:, eval traces, the Python package, scripts).
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    import hostile_inputs  # noqa: PLC0415
    hostile_inputs.build(sys.modules[__name__])


def main():
    global BIN, REPO, SCENARIO
    args = sys.argv[1:]
    flt, verbose, jobs = None, False, 8
    while len(args) > 2:
        if args[-2] == "-k":
            flt = args[-1]
            args = args[:-2]
        elif args[-2] == "-j":
            jobs = int(args[-1])
            args = args[:-2]
        elif args[-1] == "-v":
            verbose = True
            args = args[:-1]
        else:
            break
    if len(args) != 2:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    BIN = os.path.abspath(args[0])
    REPO = os.path.abspath(args[1])
    SCENARIO = os.path.join(REPO, "configs", "paper", "scenario.yaml")
    REPO_DIGESTS.update(snapshot(os.path.join(REPO, "configs")))
    build_cases()
    for c in CASES:
        c.xfail_reason = XFAIL.get(c.name)
    unknown = sorted(set(XFAIL) - {c.name for c in CASES} - {"seed_spellings[validate,run]"})
    todo = [c for c in CASES if not flt or flt in c.name or flt == c.cls]
    t0 = time.monotonic()
    results = {}

    def one(c):
        t = time.monotonic()
        try:
            probs, skipped = run_case(c)
        except Exception as e:  # noqa: BLE001
            probs, skipped = [f"harness error: {type(e).__name__}: {e}"], None
        results[c.name] = (probs, skipped, time.monotonic() - t)

    # Seed spellings are one combined case.
    with ThreadPoolExecutor(max_workers=jobs) as ex:
        seed_future = ex.submit(seed_verdicts) if not flt or flt in "seed_spellings" else None
        list(ex.map(one, todo))
        seed_probs = seed_future.result() if seed_future else None
    counts = {"pass": 0, "xfail": 0, "fail": 0, "xpass": 0, "skip": 0}
    by_class = {}
    seed_case = Case("seed_spellings[validate,run]", "seeds", [])
    seed_case.xfail_reason = XFAIL.get(seed_case.name)
    ordered = [(c, results[c.name]) for c in todo]
    if seed_probs is not None:
        ordered.append((seed_case, (seed_probs, None, 0.0)))
    for c, (probs, skipped, took) in ordered:
        cls = by_class.setdefault(c.cls, {"pass": 0, "xfail": 0, "fail": 0, "xpass": 0, "skip": 0})
        if skipped:
            kind, line = "skip", f"SKIP  {c.name}: {skipped}"
        elif not probs:
            kind = "xpass" if c.xfail_reason else "pass"
            line = (f"XPASS {c.name} ({took:.2f} s): passes now; remove its XFAIL entry"
                    if c.xfail_reason else f"ok    {c.name} ({took:.2f} s)")
        else:
            kind = "xfail" if c.xfail_reason else "fail"
            line = (f"XFAIL {c.name} ({took:.2f} s) [{c.xfail_reason}]" if c.xfail_reason
                    else f"FAIL  {c.name} ({took:.2f} s)")
        counts[kind] += 1
        cls[kind] += 1
        print(line)
        if probs and (kind == "fail" or verbose):
            for p in probs:
                print(f"      {p}")
    if snapshot(os.path.join(REPO, "configs")) != REPO_DIGESTS:
        print("FAIL  CLOBBER: a file under REPO/configs changed during the test")
        counts["fail"] += 1
    for n in unknown:
        print(f"FAIL  XFAIL entry for an unknown case: {n}")
        counts["fail"] += 1
    print("# by class: " + "; ".join(
        f"{k} {v['pass']}/{v['xfail']}/{v['fail'] + v['xpass']}" for k, v in sorted(by_class.items()))
        + "  (pass/xfail/fail)")
    print(f"# {len(ordered)} cases in {time.monotonic() - t0:.1f} s")
    for d in REF.values():
        shutil.rmtree(d, ignore_errors=True)
    print(f"{counts['pass']} passed, {counts['xfail']} xfail, {counts['fail'] + counts['xpass']} failed"
          + (f" ({counts['xpass']} XPASS)" if counts["xpass"] else "")
          + (f", {counts['skip']} skipped" if counts["skip"] else ""))
    return 1 if counts["fail"] + counts["xpass"] else 0


if __name__ == "__main__":
    sys.exit(main())
