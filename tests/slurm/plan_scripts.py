#!/usr/bin/python3
"""The scripts `sweep --plan` writes, read and run without SLURM: every value that reaches them
is refused with exit 2 (naming the flag or key, writing nothing) or lands quoted, so that no value
becomes a command or a directive.

usage: plan_scripts.py DOBIBS_SIM_BINARY [-k SUBSTRING] [-v]

Refused values: newlines, $(), backticks, quotes, ';', '%', leading '-', unicode and very long
values in --partition/--account/--mem/--time/--task-time/--merge-time/--sbatch and their
`slurm:` keys, broken preambles, unusable paths. Accepted hostile values (output directory, sweep
name, --sbatch values, preambles, container image) must:
  - leave every #SBATCH line one option whose value, split as sbatch splits it (shell-like:
    quotes group, '#' starts a comment), is exactly the value given (% doubled in patterns);
  - pass `bash -n`, and when run (the array task with SLURM_ARRAY_TASK_ID, the merge and report
    modes, submit.sh with an `sbatch` stub recording its arguments, `apptainer` stubbed for
    --container) run the sweep as planned and never create the canary file the values try to.
Last line: "N passed, M failed".
"""
import os
import re
import shlex
import shutil
import stat
import subprocess
import sys
import tempfile

BIN = None
VERBOSE = False
CANARY = "canary"  # a value that runs `touch canary` in the sandbox would create it


def sweep_text(name="plan-test", slurm=""):
    return (f"name: {name}\ncontrollers: [bs]\nscenarios:\n  - {{name: s, file: cfg.yaml}}\n"
            f"seeds: 2\ntraces: none\n{slurm}")


SCENARIO = None


def setup(work, name="plan-test", slurm="", sweep_name="sweep.yaml"):
    with open(os.path.join(work, "cfg.yaml"), "w") as f:
        f.write(f"base: {SCENARIO}\nduration: 0.5\nmetrics: {{window_start: 0.25}}\n")
    path = os.path.join(work, sweep_name)
    with open(path, "w") as f:
        f.write(sweep_text(name, slurm))
    return path


def run(argv, cwd, env=None, timeout=120):
    e = dict(os.environ)
    for k in list(e):
        if k.startswith(("SLURM_", "SBATCH_")):
            del e[k]
    e.update(env or {})
    return subprocess.run(argv, cwd=cwd, env=e, capture_output=True, text=True, timeout=timeout)


def sbatch_lines(text):
    """The #SBATCH directives sbatch reads: from the top, until the first non-comment line."""
    out = []
    for line in text.splitlines()[1:]:
        if not line.startswith("#"):
            break
        if line.startswith("#SBATCH"):
            out.append(line)
    return out


def sbatch_split(line):
    """A #SBATCH line's words as sbatch takes them (shell-like; an unquoted # ends the line)."""
    lex = shlex.shlex(line[len("#SBATCH"):], posix=True)
    lex.whitespace_split = True
    lex.commenters = "#"
    return list(lex)


class Result:
    def __init__(self):
        self.passed = self.failed = 0

    def check(self, name, problems):
        if problems:
            self.failed += 1
            print(f"FAIL {name}")
            for p in problems[:6]:
                print(f"     {p}")
        else:
            self.passed += 1
            if VERBOSE:
                print(f"ok   {name}")


def refused_case(res, name, args, key, slurm="", pre=None, out="o"):
    """--plan with `args` exits 2 naming `key` and creates nothing."""
    work = tempfile.mkdtemp(prefix="dobibs-plan-")
    try:
        sweep = setup(work, slurm=slurm)
        if pre:
            pre(work)
        before = sorted(os.listdir(work))
        r = run([BIN, "sweep", sweep, "-o", os.path.join(work, out), "--plan"] + args, work)
        problems = []
        if r.returncode != 2:
            problems.append(f"exit {r.returncode}, expected 2; stderr: {r.stderr[-300:]!r}")
        if key.lower() not in r.stderr.lower():
            problems.append(f"stderr does not name {key!r}: {r.stderr[-300:]!r}")
        if "internal error" in r.stderr or "terminate" in r.stderr:
            problems.append(f"crash text: {r.stderr[-300:]!r}")
        if sorted(os.listdir(work)) != before:
            problems.append(f"created {sorted(set(os.listdir(work)) - set(before))}")
        res.check(f"refused[{name}]", problems)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def stub(path, body):
    with open(path, "w") as f:
        f.write("#!/bin/bash\n" + body)
    os.chmod(path, 0o755)


def accepted_case(res, name, args, out_name="o", sweep_name="sweep.yaml", slurm="", expect=None,
                  container=False, name_in_sweep="plan-test"):
    """--plan succeeds; the scripts parse, their directives are exact, and running them runs the
    sweep and creates no canary. `expect`: {option: value} the #SBATCH lines must carry."""
    work = tempfile.mkdtemp(prefix="dobibs-plan-")
    problems = []
    try:
        sweep = setup(work, name=name_in_sweep, slurm=slurm, sweep_name=sweep_name)
        out = os.path.join(work, out_name)
        extra = []
        stubs = os.path.join(work, "stubs")
        os.mkdir(stubs)
        if container:
            image = os.path.join(work, "img $(touch canary).sif")
            open(image, "w").close()
            extra = ["--container", image]
            # apptainer exec --bind LIST IMAGE dobibs-sim ARGS...: record, then run the real one.
            stub(os.path.join(stubs, "apptainer"),
                 f'printf "%s\\n" "$@" >>{shlex.quote(os.path.join(work, "apptainer.args"))}\n'
                 f'[[ $1 == exec && $2 == --bind && $5 == dobibs-sim ]] || exit 99\n'
                 f'shift 5\nexec {shlex.quote(BIN)} "$@"\n')
        r = run([BIN, "sweep", sweep, "-o", out, "--plan", "--tasks", "2"] + args + extra, work)
        if r.returncode != 0:
            res.check(f"accepted[{name}]", [f"--plan exit {r.returncode}: {r.stderr[-400:]!r}"])
            return
        scripts = {n: os.path.join(out, n) for n in ("sweep.sbatch", "merge.sbatch", "submit.sh")}
        texts = {}
        for n, p in scripts.items():
            if not os.path.isfile(p):
                problems.append(f"{n} missing")
                continue
            texts[n] = open(p, encoding="utf-8", errors="surrogateescape").read()
            b = subprocess.run(["bash", "-n", p], capture_output=True, text=True)
            if b.returncode != 0:
                problems.append(f"bash -n {n}: {b.stderr.strip()}")
        if not (os.stat(scripts["submit.sh"]).st_mode & stat.S_IXUSR):
            problems.append("submit.sh is not executable")
        abs_out = os.path.abspath(out)
        pattern = abs_out.replace("%", "%%")
        for n in ("sweep.sbatch", "merge.sbatch"):
            seen = {}
            for line in sbatch_lines(texts.get(n, "")):
                words = sbatch_split(line)
                if len(words) != 1 or not words[0].startswith("--"):
                    problems.append(f"{n}: #SBATCH line is not one option: {line!r} -> {words}")
                    continue
                k, _, v = words[0][2:].partition("=")
                if k in seen:
                    problems.append(f"{n}: --{k} twice")
                seen[k] = v
            want = {"job-name", "cpus-per-task", "time", "output"} | ({"array", "error"} if n == "sweep.sbatch" else set())
            missing = want - set(seen)
            if missing:
                problems.append(f"{n}: no #SBATCH {sorted(missing)}")
            if n == "sweep.sbatch":
                for k, suffix in (("output", "/slurm/%A_%a.out"), ("error", "/slurm/%A_%a.err")):
                    if seen.get(k) != pattern + suffix:
                        problems.append(f"{n}: --{k} is {seen.get(k)!r}, expected {pattern + suffix!r}")
            if not re.fullmatch(r"[A-Za-z0-9_.-]{1,64}(-merge)?", seen.get("job-name", "")):
                problems.append(f"{n}: job name {seen.get('job-name')!r} is not sanitised")
            for k, v in (expect or {}).items():
                if n == "merge.sbatch" and k == "time":
                    continue  # the merge job's own limit
                if seen.get(k) != v:
                    problems.append(f"{n}: --{k} is {seen.get(k)!r}, expected {v!r}")
            unexpected = set(seen) - want - set(expect or {}) - {"array", "error"}
            if unexpected:
                problems.append(f"{n}: unexpected directives {sorted(unexpected)}")
        # Run them: the two array tasks, the merge, the report, submit.sh with sbatch stubbed.
        sb_log = os.path.join(work, "sbatch.args")
        stub(os.path.join(stubs, "sbatch"),
             f'printf "%s\\n" "$@" "--" >>{shlex.quote(sb_log)}\necho 4242\n')
        env = {"PATH": stubs + ":" + os.environ.get("PATH", "/usr/bin:/bin")}
        for task in ("0", "1"):
            t = run(["bash", scripts["sweep.sbatch"]], work, dict(env, SLURM_ARRAY_TASK_ID=task, SLURM_CPUS_PER_TASK="1"))
            if t.returncode != 0:
                problems.append(f"array task {task}: exit {t.returncode}: {t.stderr[-300:]!r}")
        m = run(["bash", scripts["merge.sbatch"]], work, dict(env, SLURM_JOB_ID="77"))
        if m.returncode != 0:
            problems.append(f"merge.sbatch: exit {m.returncode}: {m.stderr[-300:]!r}")
        elif not os.path.isfile(os.path.join(out, "summary.csv")):
            problems.append("merge.sbatch did not write summary.csv")
        rep = run(["bash", scripts["merge.sbatch"], "report", "77"], work, env)
        if rep.returncode != 0 or "all 2 shards complete" not in rep.stdout:
            problems.append(f"report mode: exit {rep.returncode}: {rep.stdout[-200:]!r} {rep.stderr[-200:]!r}")
        elif name_in_sweep not in rep.stdout:
            problems.append(f"report does not print the sweep's name literally: {rep.stdout!r}")
        s = run(["bash", scripts["submit.sh"]], work, env)
        if s.returncode != 0:
            problems.append(f"submit.sh: exit {s.returncode}: {s.stderr[-300:]!r}")
        calls = open(sb_log).read().split("\n--\n") if os.path.exists(sb_log) else []
        calls = [c.split("\n") for c in calls if c.strip()]
        want_calls = [["--parsable", "--array=0-1", os.path.join(abs_out, "sweep.sbatch"), "0"],
                      ["--parsable", "--dependency=afterok:4242", "--kill-on-invalid-dep=yes",
                       os.path.join(abs_out, "merge.sbatch")],
                      ["--parsable", "--dependency=afterany:4242:4242", os.path.join(abs_out, "merge.sbatch"),
                       "report", "4242"]]
        if calls != want_calls:
            problems.append(f"submit.sh called sbatch as {calls}, expected {want_calls}")
        if container:
            a = open(os.path.join(work, "apptainer.args")).read().split("\n") if os.path.exists(
                os.path.join(work, "apptainer.args")) else []
            binds = a[2].split(",") if len(a) > 2 else []
            if abs_out not in binds or f"{work}:{work}:ro" not in binds:
                problems.append(f"apptainer --bind {binds}: lacks {abs_out} or {work}:{work}:ro")
            if len(a) < 4 or a[3] != image:
                problems.append(f"apptainer image argument {a[3:4]}, expected {image!r}")
        for root, _, files in os.walk(work):
            if CANARY in files:
                problems.append(f"a value ran as a command: {os.path.join(root, CANARY)} exists")
        if not os.path.isfile(os.path.join(out, "shards", "1-of-2.status")):
            problems.append("array task 1 did not run shard 1 of 2")
        res.check(f"accepted[{name}]", problems)
    finally:
        shutil.rmtree(work, ignore_errors=True)


def main():
    global BIN, VERBOSE, SCENARIO
    args = sys.argv[1:]
    VERBOSE = "-v" in args
    sel = args[args.index("-k") + 1] if "-k" in args else None
    pos = [a for i, a in enumerate(args) if not a.startswith("-") and (i == 0 or args[i - 1] != "-k")]
    BIN = os.path.realpath(pos[0])
    SCENARIO = os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "configs", "paper",
                            "scenario.yaml")
    SCENARIO = os.path.realpath(SCENARIO)
    res = Result()
    inject = ["a\nb", "short\n#SBATCH --wrap=touch canary", "$(touch canary)", "`touch canary`",
              "a;touch canary", "a b", "-x", "--wrap=x", "é", "x" * 300, "a,,b", "a,", '"', "'",
              "a%j", "a#b", "a\\b", "a\tb"]
    cases = []
    for i, v in enumerate(inject):
        cases.append((f"partition_{i}", ["--partition", v], "--partition", "", None))
        cases.append((f"account_{i}", ["--account", v], "--account", "", None))
        cases.append((f"mem_{i}", ["--mem", v], "--mem", "", None))
        cases.append((f"time_{i}", ["--time", v], "--time", "", None))
    cases.append(("account_list", ["--account", "a,b"], "--account", "", None))
    for v in ("lots", "2h", "1.5G", "-1", "2G ", " 2G", "2B", "2GBx", "1234567890123", "G", "2G;x"):
        cases.append((f"mem_{v!r}", ["--mem", v], "--mem", "", None))
    for v in ("2h", "1:2:3:4", "1:60:00", "-5", "30.5", " 30", "1-24", "1-1:60", "1-", "-1", ":30", "30:",
              "1--2", "99999999999", "INFINITE\n", "2 h"):
        cases.append((f"time_{v!r}", ["--time", v], "--time", "", None))
    for v in ("INFINITE", "0", "2h", "a"):
        cases.append((f"task_time_{v}", ["--task-time", v], "--task-time", "", None))
    cases.append(("merge_time_2h", ["--merge-time", "2h"], "--merge-time", "", None))
    for key, v in (("partition", '"a\\nb"'), ("partition", "'$(touch canary)'"), ("account", "'a b'"),
                   ("mem", "lots"), ("time", "2h"), ("time", '"30\\n#SBATCH --wrap=x"')):
        cases.append((f"file_{key}_{v}", [], f"slurm.{key}", f"slurm:\n  {key}: {v}\n", None))
    for v in ("qos=short", "--array=0-5", "-a1", "--output=/tmp/x", "-e/tmp/x", "--wrap=touch canary",
              "--dependency=afterok:1", "--qos=short\n#SBATCH --wrap=x", "--Qos=x", "--qos short",
              "-x", "--mem-per-cpu=lots", "--time-min=2h", "--job-name=x", "--time=10", "--partition=x",
              "--cpus-per-task=4", "-c4", "--parsable", "--wait", "--kill-on-invalid-dep=no", "", "--",
              "--=x", "--qos=\x1b[31m"):
        cases.append((f"sbatch_{v!r}", ["--sbatch=" + v], "--sbatch", "", None))
    cases.append(("sbatch_mem_twice", ["--mem", "2G", "--sbatch=--mem-per-cpu=1G"], "--mem", "", None))
    cases.append(("file_sbatch_wrap", [], "slurm.sbatch", "slurm:\n  sbatch: [--wrap=id]\n", None))
    for i, v in enumerate(("echo 'unterminated", "if true; then", "echo $((", "fi")):
        cases.append((f"preamble_syntax_{i}", ["--preamble", v], "--preamble", "", None))
    cases.append(("file_preamble_syntax", [], "slurm.preamble", "slurm:\n  preamble: \"if true; then\\n\"\n", None))

    def crlf(w):
        open(os.path.join(w, "pre.sh"), "wb").write(b"module load hdf5\r\n")

    def nul(w):
        open(os.path.join(w, "pre.sh"), "wb").write(b"echo a\x00b\n")

    def fifo(w):
        os.mkfifo(os.path.join(w, "pre.sh"))

    def adir(w):
        os.mkdir(os.path.join(w, "pre.sh"))
    for tag, pre in (("crlf", crlf), ("nul", nul), ("fifo", fifo), ("dir", adir), ("missing", None)):
        cases.append((f"preamble_file_{tag}", ["--preamble-file", "pre.sh"], "pre.sh", "", pre))
    for tag, d in (("newline", "a\nb"), ("tab", "a\tb"), ("backslash", "a\\b"), ("esc", "a\x1bb")):
        cases.append((f"output_{tag}", ["-o", d], "output directory", "", None))
    cases.append(("container_missing", ["--container", "no-such.sif"], "--container", "", None))
    cases.append(("container_dash", ["--container", "-x://y"], "--container", "", None))
    cases.append(("container_newline", ["--container", "a\nb.sif"], "--container", "", None))
    cases.append(("container_bind_comma", ["--container", "docker://x/y", "--bind", "a,b"], "--bind", "", None))
    cases.append(("container_output_colon", ["--container", "docker://x/y", "-o", "o:x"], "output directory", "",
                  None))
    for name, a, key, slurm, pre in cases:
        if sel and sel not in name:
            continue
        out = "o"
        if "-o" in a:  # the case's own output directory
            i = a.index("-o")
            out, a = a[i + 1], a[:i] + a[i + 2:]
        refused_case(res, name, a, key, slurm, pre, out)

    hostile_dir = "o p %j %% $(touch canary) `touch canary` ;touch canary 'q\" #é -x"
    accepted = [
        ("plain", [], "o", "sweep.yaml", "", {}, False, "plan-test"),
        ("output_dir_hostile", [], hostile_dir, "sweep.yaml", "", {}, False, "plan-test"),
        ("output_dir_long", [], "d" * 200, "sweep.yaml", "", {}, False, "plan-test"),
        ("output_dir_placeholders", ["--set", "duration=0.5"], "@SETS@ @EXEC@ @OUTPUT_Q@", "sweep.yaml", "", {},
         False, "plan-test"),
        ("sweep_path_hostile", [], "o", "sw $(touch canary) `x` 'q\" %j é.yaml", "", {}, False, "plan-test"),
        ("sweep_name_odd", [], "o", "sweep.yaml", "", {}, False, "n+1.x-y_z"),
        ("site_values", ["--partition", "short,long", "--account", "proj-1.x+y", "--mem", "2GB", "--time",
                         "1-12:30:15", "--sbatch=--qos=normal", "--sbatch=-Cintel"],
         "o", "sweep.yaml", "",
         {"partition": "short,long", "account": "proj-1.x+y", "mem": "2GB", "time": "1-12:30:15", "qos": "normal",
          "constraint": "intel"}, False, "plan-test"),
        ("file_values", [], "o", "sweep.yaml",
         "slurm:\n  partition: gpu\n  account: a1\n  mem: 500M\n  time: '45'\n  sbatch: [--qos=low]\n",
         {"partition": "gpu", "account": "a1", "mem": "500M", "time": "45", "qos": "low"}, False, "plan-test"),
        ("flags_over_file", ["--partition", "b", "--time", "INFINITE"], "o", "sweep.yaml",
         "slurm:\n  partition: a\n  time: '45'\n", {"partition": "b", "time": "INFINITE"}, False, "plan-test"),
        ("sbatch_value_hostile", ["--sbatch=--comment=a b $(touch canary) `touch canary` ; # \" ' % é"], "o",
         "sweep.yaml", "", {"comment": "a b $(touch canary) `touch canary` ; # \" ' % é"}, False, "plan-test"),
        ("preamble_tricky", ["--preamble", "cat <<'EOF' >/dev/null\nDOBIBS_PREAMBLE_END\n$(touch canary)\nEOF",
                             "--preamble", "echo 'it''s' \"$HOME\" >/dev/null",
                             "--preamble", "echo one \\\n  two >/dev/null"], "o", "sweep.yaml", "", {}, False,
         "plan-test"),
        ("container", [], "o", "sweep.yaml", "", {}, True, "plan-test"),
    ]
    for name, a, out_name, sweep_name, slurm, expect, container, sname in accepted:
        if sel and sel not in name:
            continue
        accepted_case(res, name, a, out_name=out_name, sweep_name=sweep_name, slurm=slurm, expect=expect,
                      container=container, name_in_sweep=sname)
    print(f"{res.passed} passed, {res.failed} failed")
    return 1 if res.failed else 0


if __name__ == "__main__":
    sys.exit(main())
