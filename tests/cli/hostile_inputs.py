"""Hostile cases for the inputs added after the first two rounds: wind CSV files, the `sitl:`
section, eval-controller traces and CSVs, the Python package and scripts, and what happens
between commands (stdout, special files, clobbers). Loaded by hostile.py (same harness: every
case must exit cleanly, fast, in bounded memory, and leave every file it did not own unchanged).

Classes (the `cls` of each case; hostile.py prints the counts per class):
  crash-exit1     valid-looking input that crashed or ended with an internal error
  memory          unbounded reads and resource limits (inputs, traces, sweeps, the work limit)
  special-inputs  FIFOs, devices, directories as the new inputs; outputs that name an input
  silent-results  wrong results and lost outputs with exit 0 (stdout, NaN/inf, contradictions,
                  CSV columns and bytes, dumps that do not load back)
  python          the dobibs package and the scripts
  messages        errors that hide what is wrong
"""

import os
import re
import signal
import stat
import subprocess

H = None  # the hostile module (set by build)
PY = "/usr/bin/python3"
WIND = "t,wn,we,wd\n0,1,2,3\n10,1,2,0\n"


def scen(extra="", **kw):
    return H.scen(extra, **kw)


def wind_cfg(path="w.csv", extra=""):
    return scen("wind: {model: csv, csv: {path: " + path + "}}\n" + extra)


def py_wrap(*args):
    """Run /usr/bin/python3 ARGS instead of dobibs-sim ({d}, {repo} substituted)."""
    def wrap(argv, d):
        return [PY] + [H.fmt(a, d) for a in args]
    return wrap


def no_text(*texts):
    def check(d, r):
        return [f"stderr shows {t!r}" for t in texts if t.lower() in r.err.lower()]
    return check


def make_trace(rel, *overrides, config=None):
    """Setup: a short real trace at `rel` (the paper scenario, 0.2 s)."""
    def make(d):
        argv = [H.BIN, "run", config or H.SCENARIO, "-o", os.path.join(d, rel), "-q",
                "--set", "duration=0.2", "--set", "metrics.window_start=0.1", *overrides]
        r = H.execute(argv, d, timeout=30)
        if r.rc != 0:
            raise RuntimeError(f"trace setup: exit {r.rc}: {r.err[:300]}")
    return make


def edit_trace(rel, fn):
    """Setup: a real trace at `rel`, then fn(h5py.File) edits it."""
    def make(d):
        make_trace(rel)(d)
        import h5py  # noqa: PLC0415
        with h5py.File(os.path.join(d, rel), "r+") as f:
            fn(f)
    return make


def replace_ds(name, fn):
    def edit(f):
        v = f[name][()]
        del f[name]
        f[name] = fn(v)
    return edit


# ----------------------------------------------------------------------------------------------


def crash_cases():
    case = H.case
    # base: chains: thousands of files deep overflowed the stack; a base listed twice per level
    # was read 2^n times. Both are refused with the limit named, quickly.
    def chain(n, fanout=1, last=None):
        def make(d):
            for i in range(n):
                nxt = f"c{i + 1}.yaml" if i + 1 < n else (last or H.SCENARIO)
                bases = ", ".join([nxt] * fanout)
                with open(os.path.join(d, f"c{i}.yaml"), "w") as f:
                    f.write(f"base: [{bases}]\n" if fanout > 1 else f"base: {nxt}\n")
        return make
    for n in (65, 3000, 20000):
        case(f"base_chain_{n}_deep[validate]", "crash-exit1", ["validate", "{d}/c0.yaml"],
             setup=chain(n), err=["c64.yaml", "nested too deep", "64"], timeout=20)
    # 62 files, then the paper scenario and its vehicle file: 64, the limit.
    case("base_chain_64_deep_ok[validate]", "crash-exit1", ["validate", "{d}/c0.yaml"], rc=0,
         setup=chain(62), timeout=20)
    case("base_chain_3000_under_1MiB_stack[validate]", "crash-exit1", ["validate", "{d}/c0.yaml"],
         setup=chain(3000), wrap=lambda argv, d: ["sh", "-c", 'ulimit -s 1024; exec "$@"', "sh"] + argv,
         err=["nested too deep"], timeout=20)
    case("base_diamond_2^30[validate]", "crash-exit1", ["validate", "{d}/c0.yaml"],
         setup=chain(30, fanout=2, last="leaf.yaml"), files={"leaf.yaml": "duration: 1\n"},
         err=["too many included files", "256"], timeout=10)
    case("section_chain_deep[validate]", "crash-exit1", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": scen("vehicle: v0.yaml\n")},
         setup=lambda d: [open(os.path.join(d, f"v{i}.yaml"), "w").write(f"base: v{i + 1}.yaml\n")
                          for i in range(200)],
         err=["nested too deep"], timeout=20)
    case("base_chain_in_sweep[validate]", "crash-exit1", ["validate", "{d}/sweep.yaml"],
         files={"sweep.yaml": H.sweep_yaml(scen_file="c0.yaml")}, setup=chain(5000),
         err=["nested too deep"], timeout=20)
    # verify with a law that has no error system: refused, never the four backstepping laws.
    for law in ("se3", "px4"):
        case(f"verify_set_{law}[verify]", "crash-exit1",
             ["verify", "--set", f"controller.type={law}", "--duration", "0.2"],
             err=["controller.type", law, "error system", "bs, dob_bs, ibs, dob_ibs"],
             stdout_empty=True, timeout=20)
    case("verify_file_px4[verify]", "crash-exit1",
         ["verify", "{repo}/configs/baselines/px4_v1_5_gains.yaml", "--duration", "0.2"],
         err=["controller.type px4", "error system"], stdout_empty=True, timeout=20)
    case("verify_file_se3_set_back_to_bs[verify]", "crash-exit1",
         ["verify", "{repo}/configs/baselines/se3_rotorpy.yaml", "--duration", "0.2", "--set",
          "controller.type=bs"], rc=0, allow_new=[], timeout=60,
         check=lambda d, r: [] if "PASS" in r.out else ["verify of bs did not pass"])
    # sitl: with a law the authors' code cannot wrap: refused at load (it validated, then every
    # run ended with an internal error); with sitl.code off the law flies in the pipeline.
    plain = "{d}/p.yaml"

    def sitl_law(year, law):
        return lambda d: H.fmt("base: {repo}/configs/sitl/%s.yaml\nduration: 1\n"
                               "metrics: {window_start: 0.5}\n" % year, d) + f"controller: {{type: {law}}}\n"
    for year in ("2019", "2020"):
        for law in ("se3", "px4"):
            for sub, argv in (("validate", ["validate", plain]),
                              ("run", ["run", plain, "-o", "{d}/out/x.h5"]),
                              ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"]),
                              ("dump-config", ["dump-config", plain])):
                case(f"sitl_{year}_{law}_code_on[{sub}]", "crash-exit1", argv,
                     files={"p.yaml": sitl_law(year, law),
                            "sweep.yaml": f"name: s\ncontrollers: [{law}]\nscenarios:\n"
                                          "  - {name: x, file: p.yaml}\nseeds: 1\n"},
                     err=["controller.type", "sitl.code.enabled: false"], timeout=20)
        case(f"sitl_{year}_se3_code_off_runs[run]", "crash-exit1",
             ["run", plain, "-o", "{d}/out/x.h5", "-q", "--set", "sitl.code.enabled=false"], rc=(0, 3),
             files={"p.yaml": sitl_law(year, "se3")}, allow_new=["out"], timeout=60)
    # A subcommand that does not exist is named, with the closest one.
    for got, near in (("rnu", "run"), ("Run", "run"), ("vaildate", "validate"), ("swep", "sweep"),
                      ("xyzzy", None), ("eval", None)):
        case(f"unknown_subcommand_{got}[cli]", "crash-exit1", [got, "x.yaml"],
             err=[f"unknown subcommand '{got}'"] + ([f"did you mean '{near}'"] if near else []) +
             ["expected one of: run, validate"], timeout=5)


def memory_cases():
    case = H.case
    # eval-controller --trace: every dataset's shape is checked against /time.
    import numpy as np  # noqa: PLC0415
    shapes = {
        "time_2d": ("time", lambda t: np.stack([t, t], 1), ["/time", "shape (N,)"]),
        "time_scalar_rows": ("time", lambda t: t[:1], ["/state/position", "one row per sample"]),
        "position_short": ("state/position", lambda p: p[:5], ["/state/position", "(5, 3)"]),
        "position_2_columns": ("state/position", lambda p: p[:, :2], ["/state/position", "shape (21, 3), got (21, 2)"]),
        "quaternion_1d": ("state/quaternion", lambda q: q[:, 0], ["/state/quaternion", "got (21,)"]),
        "body_rate_long": ("state/body_rate", lambda w: np.concatenate([w, w]), ["/state/body_rate"]),
        "controller_u_short": ("controller/u", lambda u: u[:3], ["/controller/u", "(3,)"]),
        "time_int": ("time", lambda t: (t * 1000).astype("int64"), ["/time", "floating-point"]),
        "time_text": ("time", lambda t: np.array([b"x"] * len(t)), ["/time", "floating-point"]),
    }
    for tag, (ds, fn, err) in shapes.items():
        case(f"eval_trace_{tag}[eval-controller]", "memory",
             ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
             setup=edit_trace("t.h5", replace_ds(ds, fn)), err=["t.h5"] + err, stdout_empty=True,
             timeout=20)
    case("eval_trace_config_2MiB[eval-controller]", "memory",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
         setup=edit_trace("t.h5", lambda f: f.attrs.__setitem__("config_yaml", "#" * (2 << 20))),
         err=["config_yaml", "1 MiB"], timeout=20)
    def no_config(f):
        import h5py  # noqa: PLC0415
        del f.attrs["config_yaml"]
        f.attrs.create("config_yaml", np.array([], dtype=h5py.string_dtype()))
    case("eval_trace_config_empty_array[eval-controller]", "memory",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"], setup=edit_trace("t.h5", no_config),
         err=["config_yaml", "one string"], timeout=20)
    def names(*n):
        def edit(f):
            import h5py  # noqa: PLC0415
            f["controller"].attrs["controller_state_names"] = np.array(list(n), dtype=h5py.string_dtype())
        return edit
    case("eval_trace_state_name_path[eval-controller]", "memory",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
         setup=edit_trace("t.h5", names("../state/position")), err=["controller_state_names"], timeout=20)
    case("eval_trace_300_state_names[eval-controller]", "memory",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
         setup=edit_trace("t.h5", names(*[f"s{i}" for i in range(300)])), err=["256 names"], timeout=20)
    # The states CSV is read row by row: 200 000 rows (8.6 MB) in 150 MB of address space (the
    # rows were kept as strings: 367 MB resident for 100 000 rows, 1.2 GB for 100 MB).
    case("eval_csv_200k_rows_in_150MB[eval-controller]", "memory",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/e.csv"], files={"s.csv": H.big_csv(200000)},
         rc=0, mem=150 << 20, allow_new=["e.csv"], timeout=180)
    case("eval_csv_257MiB[eval-controller]", "memory", ["eval-controller", "{d}/s.csv"],
         setup=lambda d: open(os.path.join(d, "s.csv"), "wb").truncate((257 << 20)),
         err=["s.csv", "too large", "256 MiB"], timeout=10)
    case("eval_csv_line_1MiB[eval-controller]", "memory", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": "t," + "x" * (1 << 20) + "\n"}, err=["s.csv:1", "line too long"], timeout=10)
    # The wind CSV: size and line limits, read through the safe reader.
    case("wind_csv_65MiB[validate]", "memory", ["validate", "{d}/cfg.yaml"], files={"cfg.yaml": wind_cfg()},
         setup=lambda d: open(os.path.join(d, "w.csv"), "wb").truncate(65 << 20),
         err=["w.csv", "too large", "64 MiB"], timeout=10)
    case("wind_csv_no_newline_8MiB[validate]", "memory", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": wind_cfg(), "w.csv": lambda d: b"t,wn,we,wd\n0" + b"0" * (8 << 20)},
         err=["w.csv:2", "line too long"], timeout=10)
    case("wind_csv_1e6_rows_ok[validate]", "memory", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": wind_cfg(), "w.csv": lambda d: ("t,wn,we,wd\n" + "".join(
             f"{i * 0.001},1,2,3\n" for i in range(1000000))).encode()}, mem=1 << 30, timeout=30)
    # A sweep listing one large scenario many times: each file parsed and held once (its runs
    # share it), so 2000 listings of a 1 MB file stay far below 1 GiB.
    def big_sweep(d):
        with open(os.path.join(d, "big.yaml"), "w") as f:
            f.write(f"base: {H.SCENARIO}\nduration: 0.2\nmetrics: {{window_start: 0.1}}\n"
                    "name: '" + "n" * 1000000 + "'\n")
        with open(os.path.join(d, "sweep.yaml"), "w") as f:
            f.write("name: big\ncontrollers: [bs]\nseeds: 1\nscenarios:\n" +
                    "".join(f"  - {{name: s{i}, file: big.yaml}}\n" for i in range(2000)))
    case("sweep_one_big_scenario_2000_times[validate]", "memory", ["validate", "{d}/sweep.yaml"], rc=0,
         setup=big_sweep, mem=1 << 30, timeout=60)
    # Distinct files whose trees exceed 256 MiB in all are refused before all are held: 700
    # hard links (distinct paths) to a full dump, in a directory 3000 characters deep (every node
    # of a tree keeps its file's path: about 0.5 MiB per tree: the limit is hit near the 500th).
    deep = "/".join(["x" * 250] * 12)
    def many_scenarios(d):
        r = H.execute([H.BIN, "dump-config", "--set", "duration=0.2", "--set", "metrics.window_start=0.1"], d,
                      timeout=10)
        top = os.path.join(d, deep)
        os.makedirs(top)
        with open(os.path.join(top, "s0.yaml"), "w") as f:
            f.write(r.out)
        for i in range(1, 700):
            os.link(os.path.join(top, "s0.yaml"), os.path.join(top, f"s{i}.yaml"))
        with open(os.path.join(top, "sweep.yaml"), "w") as f:
            f.write("name: big\ncontrollers: [bs]\nseeds: 1\nscenarios:\n" +
                    "".join(f"  - {{name: s{i}, file: s{i}.yaml}}\n" for i in range(700)))
    case("sweep_distinct_scenarios_over_256MiB[validate]", "memory", ["validate", "{d}/" + deep + "/sweep.yaml"],
         setup=many_scenarios, err=["sweep.yaml", "256 MiB"], mem=1 << 30, timeout=60)
    # limits.max_work: the take-off hover and the restarts count.
    sitl = "{repo}/configs/sitl/2019.yaml"
    case("work_takeoff_hover_600s[validate]", "memory",
         ["validate", sitl, "--set", "duration=1", "--set", "metrics.window_start=0.5",
          "--set", "sitl.procedure.enabled=true", "--set", "sitl.procedure.hover_duration=600",
          "--set", "limits.max_work=1e7"], err=["limits.max_work", "take-off hover"], timeout=10)
    case("work_wind_steps_restart[validate]", "memory",
         ["validate", "{d}/cfg.yaml", "--set", "limits.max_work=3e7"],
         files={"cfg.yaml": scen("duration: 10\nmetrics: {window_start: 1}\nwind: {step: 2e-5}\n")},
         err=["wind.step", "solver restart"], timeout=10)
    case("work_sensor_restart_in_sweep_grid[validate]", "memory", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": scen("duration: 100\nmetrics: {window_start: 1}\nlimits: {max_work: 1e8}\n"),
                "sweep.yaml": H.sweep_yaml("grid:\n  sensors.position.rate: [50, 90000]\n")},
         err=["sensors.position.rate", "limits.max_work"], timeout=10)


def special_cases():
    case = H.case
    reg = ("regular file", "named pipe", "device", "not a regular")
    fifo = H.mkfifo("w.csv")
    # The wind CSV as a FIFO, a device, a directory, through a symlink.
    for sub, argv in (("validate", ["validate", "{d}/cfg.yaml"]),
                      ("run", ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5"]),
                      ("dump-config", ["dump-config", "{d}/cfg.yaml"]),
                      ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"]),
                      ("eval-config", ["eval-controller", "{d}/s.csv", "-c", "{d}/cfg.yaml"])):
        case(f"wind_csv_fifo[{sub}]", "special-inputs", argv, setup=fifo,
             files={"cfg.yaml": wind_cfg(), "sweep.yaml": H.sweep_yaml(), "s.csv": H.big_csv(1)},
             err=["w.csv", reg], timeout=3)
    case("wind_csv_fifo_set[run]", "special-inputs",
         ["run", "--set", "wind.model=csv", "--set", "wind.csv.path={d}/w.csv", "-o", "{d}/out/x.h5"],
         setup=fifo, err=["w.csv", reg], timeout=3)
    for tag, target in (("dev_zero", "/dev/zero"), ("dev_urandom", "/dev/urandom"),
                        ("dev_stdin", "/dev/stdin")):
        case(f"wind_csv_{tag}[validate]", "special-inputs", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": wind_cfg(target)}, err=[target, reg], timeout=3)
    case("wind_csv_symlink_to_fifo[validate]", "special-inputs", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": wind_cfg("link.csv")}, setup=H.chain(fifo, H.symlink("{d}/w.csv", "link.csv")),
         err=["link.csv", reg], timeout=3)
    case("wind_csv_directory[validate]", "special-inputs", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": wind_cfg("wd")}, setup=H.mkdir("wd"),
         err=["wd", "is a directory", "CSV"], timeout=3)
    # eval-controller's CSV of states and its trace.
    for tag, setup in (("fifo", H.mkfifo("in")), ("dir", H.mkdir("in")), ("devnull", H.symlink("/dev/null", "in"))):
        case(f"eval_csv_{tag}[eval-controller]", "special-inputs", ["eval-controller", "{d}/in"],
             setup=setup, err=["in", reg + ("directory",)], timeout=3)
        case(f"eval_trace_{tag}[eval-controller]", "special-inputs",
             ["eval-controller", "--trace", "{d}/in", "--times", "1"], setup=setup,
             err=["in", reg + ("directory",)], timeout=3)
    # Outputs that name an input: the wind CSV the run read, the trace eval-controller read.
    inp = ("read as input", "input")
    for tag, out in (("direct", "{d}/w.csv"), ("dot_dot", "{d}/sub/../w.csv"),
                     ("hardlink", "{d}/hard.csv")):
        case(f"run_output_is_wind_csv_{tag}[run]", "special-inputs",
             ["run", "{d}/cfg.yaml", "-o", out, "-q"],
             files={"cfg.yaml": wind_cfg(), "w.csv": WIND, "sub/keep": "x"},
             setup=H.hardlink("w.csv", "hard.csv") if tag == "hardlink" else None,
             err=["w.csv" if tag != "hardlink" else "hard.csv", inp], timeout=10)
    case("sweep_trace_is_wind_csv[sweep]", "special-inputs", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         files={"cfg.yaml": wind_cfg("w.csv"), "sweep.yaml": H.sweep_yaml(traces="all"), "w.csv": WIND},
         setup=H.chain(H.mkdir("o/traces/paper/g000/bs"), lambda d: open(os.path.join(d, "o", "sweep.origin"), "w").write(
             f"sweep_file {os.path.join(d, 'sweep.yaml')}\n"), H.hardlink("w.csv", "o/traces/paper/g000/bs/s000.h5")),
         err=["s000.h5", inp], may_change=["o/"], allow_new=["o/"], timeout=20)
    case("eval_output_is_trace[eval-controller]", "special-inputs",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1", "-o", "{d}/t.h5"],
         setup=make_trace("t.h5"), err=["t.h5", inp], timeout=20)
    case("eval_output_is_trace_config_wind[eval-controller]", "special-inputs",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1", "-o", "{d}/w.csv"],
         files={"cfg.yaml": wind_cfg(), "w.csv": WIND},
         setup=lambda d: make_trace("t.h5", config=os.path.join(d, "cfg.yaml"))(d), err=["w.csv", inp],
         timeout=20)
    case("eval_output_is_states_hardlink[eval-controller]", "special-inputs",
         ["eval-controller", "{d}/s.csv", "-o", "{d}/h.csv"], files={"s.csv": H.big_csv(2)},
         setup=H.hardlink("s.csv", "h.csv"), err=["h.csv", inp], timeout=10)


def silent_cases():
    case = H.case
    # Write errors on stdout: every command's output is checked at exit (exit 4).
    full = lambda argv, d: ["sh", "-c", 'exec "$@" > /dev/full', "sh"] + argv  # noqa: E731
    for sub, argv in (("dump-config", ["dump-config"]), ("validate", ["validate", "{scenario}"]),
                      ("run", ["run", "--no-trace", "--set", "duration=0.2", "--set", "metrics.window_start=0.1"]),
                      ("verify", ["verify", "--duration", "0.2"]),
                      ("eval-controller", ["eval-controller", "{d}/s.csv"]),
                      ("eval-columns", ["eval-controller", "--columns"]),
                      ("dump-config-sweep", ["dump-config", "{d}/sweep.yaml"]),
                      ("help", ["--help"])):
        case(f"stdout_dev_full[{sub}]", "silent-results", argv, wrap=full, rc=4,
             files={"s.csv": H.big_csv(3), "cfg.yaml": scen(), "sweep.yaml": H.sweep_yaml()},
             err=["cannot write the output to stdout"], allow_new=[], timeout=60)
    case("stdout_closed[validate]", "silent-results", ["validate", "{scenario}"], rc=4,
         wrap=lambda argv, d: ["sh", "-c", 'exec "$@" >&-', "sh"] + argv, err=["stdout"], timeout=10)
    case("stdout_dev_full_quiet_run_ok[run]", "silent-results",
         ["run", "--no-trace", "-q", "--set", "duration=0.2", "--set", "metrics.window_start=0.1"],
         wrap=full, rc=0, allow_new=[], timeout=20)
    # Turbulence at the corners of the keys' ranges: finite wind, runs ok.
    def finite_wind(d, r):
        import h5py  # noqa: PLC0415
        import numpy as np  # noqa: PLC0415
        with h5py.File(os.path.join(d, "out", "x.h5")) as f:
            w = f["environment/wind"][()]
            st = f.attrs["status"]
        st = st.decode() if isinstance(st, bytes) else str(st)
        return [] if np.isfinite(w).all() and st == "ok" else [f"status {st}, wind finite: {np.isfinite(w).all()}"]
    for model in ("dryden", "von_karman"):
        for L, V, step in ((1e5, 0.1, 1e-3), (1e-3, 1000, 1e-6), (1, 1000, 1e-6), (1e4, 0.1, 0.004)):
            case(f"turbulence_{model}_L{L:g}_V{V:g}_step{step:g}[run]", "silent-results",
                 ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5", "-q"],
                 files={"cfg.yaml": scen(f"wind: {{model: {model}, step: {step}, turbulence: "
                                         f"{{scale_length: [{L}, {L}, {L}], airspeed: {V}}}}}\n")},
                 rc=0, allow_new=["out"], check=finite_wind, timeout=60)
    # A recorded value that is not finite is never status ok.
    def never_ok_with_nonfinite(d, r):
        import h5py  # noqa: PLC0415
        import numpy as np  # noqa: PLC0415
        bad = []
        with h5py.File(os.path.join(d, "out", "x.h5")) as f:
            st = f.attrs["status"]
            st = st.decode() if isinstance(st, bytes) else str(st)
            f.visititems(lambda n, o: bad.append(n) if isinstance(o, h5py.Dataset) and o.dtype.kind == "f"
                         and not np.isfinite(o[()]).all() else None)
        return [f"SILENT: status ok with non-finite {bad[:3]}"] if bad and st == "ok" else []
    for tag, extra in (("ou_sigma_1e308", "wind: {model: ou, sigma: [1e308, 1e308, 0], mean: [1.7e308, 0, 0]}\n"),
                       ("ou_sigma_1e308_long", "duration: 2\nwind: {model: ou, sigma: [1e308, 0, 0], mean: [1e308, 0, 0]}\n"),
                       ("jmavsim_sigma_1e308", "wind: {model: jmavsim, sigma: [1e308, 0, 0], mean: [1e308, 0, 0]}\n")):
        case(f"nonfinite_recorded_{tag}[run]", "silent-results", ["run", "{d}/cfg.yaml", "-o", "{d}/out/x.h5", "-q"],
             files={"cfg.yaml": scen(extra + "disturbance: {model: none}\n")}, rc=(0, 3), allow_new=["out"],
             check=never_ok_with_nonfinite, timeout=30)
    # Contradictory SITL values: cross-field checks.
    sitl = "{repo}/configs/sitl/2019.yaml"
    short = ["--set", "duration=1", "--set", "metrics.window_start=0.5"]
    for tag, st, key in (
            ("thrust_min_above_max", "sitl.output.thrust_min=0.9", "sitl.output.thrust_min"),
            ("thrust_min_equal_max", "sitl.output={thrust_min: 0.5, thrust_max: 0.5, hover_normalised: 0.5}", "thrust_min"),
            ("hover_outside_clamps", "sitl.output.hover_normalised=0.05", "sitl.output.hover_normalised"),
            ("clock_zero_period_quantum", "sitl.output_clock={mean: 0.0005, spread: 0, quantum: 0.001, min_period: 0}", "sitl.output_clock"),
            ("clock_zero_period_spread", "sitl.output_clock={mean: 0.004, spread: 1, quantum: 0, min_period: 0}", "sitl.output_clock"),
            ("clock_never_ticks", "sitl.output_clock.mean=10", "sitl.output_clock.mean"),
            ("clock_min_period_huge", "sitl.output_clock.min_period=1e6", "sitl.output_clock.min_period"),
            ("sim_step_run_long", "sitl.sim_step=1", "sitl.sim_step"),
            ("controller_interval_run_long", "sitl.controller_interval=1", "sitl.controller_interval"),
            ("gps_interval_run_long", "sitl.sensors.gps_interval=5", "sitl.sensors.gps_interval"),
            ("procedure_px4_thr_min_above_max", "sitl.procedure.px4.MPC_THR_MIN=0.95", "sitl.procedure.px4.MPC_THR_MIN")):
        case(f"sitl_{tag}[validate]", "silent-results", ["validate", sitl, *short, "--set", st], err=[key], timeout=10)
    case("sitl_thrust_min_above_max[run]", "silent-results", ["run", sitl, *short, "--set", "sitl.output.thrust_min=0.9",
                                                      "-o", "{d}/out/x.h5"], err=["sitl.output.thrust_min"], timeout=10)
    case("sitl_clock_in_file[validate]", "silent-results", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": f"base: {{repo}}/configs/sitl/2019.yaml\nduration: 1\nmetrics: {{window_start: 0.5}}\n"
                            "sitl:\n  output: {thrust_min: 0.8}\n"}, err=["cfg.yaml:5", "sitl.output.thrust_min"], timeout=10)
    case("sitl_clock_in_sweep_grid[validate]", "silent-results", ["validate", "{d}/sweep.yaml"],
         files={"cfg.yaml": "base: {repo}/configs/sitl/2019.yaml\nduration: 1\nmetrics: {window_start: 0.5}\n",
                "sweep.yaml": H.sweep_yaml("grid:\n  sitl.output.thrust_max: [0.7, 0.2]\n")},
         err=["thrust_min"], timeout=20)
    case("px4_thr_min_above_max[validate]", "silent-results",
         ["validate", "{scenario}", "--set", "controller.type=px4", "--set", "controller.px4.MPC_THR_MIN=0.9",
          "--set", "controller.px4.MPC_THR_MAX=0.5"], err=["controller.px4.MPC_THR_MIN"], timeout=10)
    case("bs_thrust_clamp_below_min[validate]", "silent-results",
         ["validate", "{scenario}", "--set", "controller.clamps={enabled: true, thrust: 0.0005}"],
         err=["controller.clamps.thrust"], timeout=10)
    # CSV columns and bytes.
    cols = ",".join(H.EVAL_COLS)
    row = ",".join(H.EVAL_ROW[c] for c in H.EVAL_COLS)
    case("eval_csv_duplicate_column[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": cols + ",p_x\n" + row + ",5\n"}, err=["s.csv:1", "'p_x' appears twice"],
         stdout_empty=True, timeout=10)
    case("eval_csv_duplicate_unused_column[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": cols + ",note,note\n" + row + ",a,b\n"}, err=["'note' appears twice"], timeout=10)
    # The wind CSV's header is fixed: a repeated, reordered or extra column is refused (never
    # last-wins, never read by position under the wrong name).
    for tag, hdr, err in (("repeated_wn", "t,wn,wn,wd", ["w.csv:1:6", "'we'", "got 'wn'"]),
                          ("repeated_t", "t,t,wn,we,wd", ["w.csv:1:3", "got 't'"]),
                          ("extra_wd", "t,wn,we,wd,wd", ["w.csv:1:12", "no more columns"]),
                          ("reordered", "t,wd,we,wn", ["w.csv:1:3", "'wn'", "got 'wd'"]),
                          ("case", "T,WN,WE,WD", ["w.csv:1:1", "got 'T'"])):
        case(f"wind_csv_header_{tag}[validate]", "silent-results", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": wind_cfg(), "w.csv": hdr + "\n0,1,2,3,4\n10,1,2,0,4\n"}, err=err, timeout=10)
    case("eval_csv_unnamed_column[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": cols + ",,x\n" + row + ",1,2\n"}, err=["has no name"], timeout=10)
    for tag, bad in (("nul", "1\x002"), ("nul_end", "1\x00"), ("escape", "1\x1b[31m"), ("cr", "1\r2"),
                     ("vt", "\x0b1")):
        r2 = row.split(",")
        r2[2] = bad
        case(f"eval_csv_control_{tag}[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv", "-o", "{d}/e.csv"],
             files={"s.csv": cols + "\n" + ",".join(r2) + "\n"}, err=["s.csv:2", "control character"], timeout=10)
        case(f"wind_csv_control_{tag}[validate]", "silent-results", ["validate", "{d}/cfg.yaml"],
             files={"cfg.yaml": wind_cfg(), "w.csv": "t,wn,we,wd\n0," + bad + ",2,3\n"},
             err=["w.csv:2", "control character"], timeout=10)
    case("eval_csv_bad_row_no_partial_stdout[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": cols + "\n" + (row + "\n") * 5000 + row.replace("1,", "x,", 1) + "\n"},
         err=["s.csv:5002"], stdout_empty=True, timeout=20)
    case("eval_csv_crlf_and_bom_ok[eval-controller]", "silent-results", ["eval-controller", "{d}/s.csv", "-o", "{d}/e.csv"],
         files={"s.csv": lambda d: b"\xef\xbb\xbf" + (cols + "\r\n" + row + "\r\n").encode()}, rc=0,
         allow_new=["e.csv"], timeout=10)
    # A dump of a scenario with a relative wind CSV validates wherever it is saved.
    def dump_and_validate(d, r):
        os.makedirs(os.path.join(d, "elsewhere"), exist_ok=True)
        p = os.path.join(d, "elsewhere", "dump.yaml")
        with open(p, "w") as f:
            f.write(r.out)
        probs = []
        for cwd in (d, os.path.join(d, "elsewhere"), "/"):
            rr = H.execute([H.BIN, "validate", p], cwd, timeout=10)
            if rr.rc != 0:
                probs.append(f"the dump does not validate from {cwd}: {rr.err[:200]}")
        return probs
    case("dump_relative_wind_csv_validates[dump-config]", "silent-results", ["dump-config", "sub/cfg.yaml"], rc=0,
         files={"sub/cfg.yaml": wind_cfg(), "sub/w.csv": WIND}, allow_new=["elsewhere"],
         check=dump_and_validate, timeout=30)
    case("dump_set_wind_csv_validates[dump-config]", "silent-results",
         ["dump-config", "--set", "wind.model=csv", "--set", "wind.csv.path=w.csv"], rc=0,
         files={"w.csv": WIND}, allow_new=["elsewhere"], check=dump_and_validate, timeout=30)
    case("dump_sweep_wind_csv_validates[dump-config]", "silent-results", ["dump-config", "s/sweep.yaml"], rc=0,
         files={"s/cfg.yaml": wind_cfg(), "s/w.csv": WIND, "s/sweep.yaml": H.sweep_yaml(controllers="[bs]")},
         allow_new=["elsewhere"], check=lambda d, r: dump_and_validate(d, type("R", (), {"out": r.out.split("---", 2)[1]})()),
         timeout=30)
    # Between two commands: a sweep whose wind CSV was edited. The record vouches for the CSV's
    # samples, not only its path: a resumed sweep re-runs, merge refuses to replace the summaries.
    wind_b = "t,wn,we,wd\n0,3,2,3\n10,1,2,0\n"
    def swept(rel_sweep="s/sweep.yaml", edit=True, out="o", cwd=None):
        def make(d):
            r = H.execute([H.BIN, "sweep", rel_sweep, "-o", out, "-q"], cwd or d, timeout=60)
            if r.rc != 0:
                raise RuntimeError(f"sweep setup: exit {r.rc}: {r.err[:300]}")
            if edit:
                with open(os.path.join(d, "s", "w.csv"), "w") as f:
                    f.write(wind_b)
        return make
    wind_sweep = {"s/cfg.yaml": wind_cfg(), "s/w.csv": WIND,
                  "s/sweep.yaml": H.sweep_yaml(controllers="[bs]")}

    def resumed_equals_fresh(d, r):
        fresh = os.path.join(d, "fresh")
        rr = H.execute([H.BIN, "sweep", "s/sweep.yaml", "-o", fresh, "-q"], d, timeout=60)
        a, b = (open(os.path.join(x, "summary.csv")).read() for x in (os.path.join(d, "o"), fresh))
        probs = [] if rr.rc == 0 and a == b else [
            f"SILENT: the resumed sweep's summary differs from a fresh one's with the edited CSV:\n{a}\n{b}"]
        return probs + ([] if "re-run" in r.err and "wind CSV" in r.err else [f"no re-run said: {r.err[:300]!r}"])
    case("wind_csv_edited_sweep_resume_reruns[sweep]", "silent-results", ["sweep", "s/sweep.yaml", "-o", "o", "-q"],
         rc=0, files=wind_sweep, setup=swept(), may_change=["o/"], allow_new=["o/", "fresh"],
         check=resumed_equals_fresh, timeout=120)
    case("wind_csv_edited_merge_keeps_summaries[merge]", "silent-results", ["merge", "o"], files=wind_sweep,
         setup=swept(), err=["none of the 2 records", "wind CSV", "left unchanged"], timeout=60)
    case("wind_csv_edited_merge_two_shards[merge]", "silent-results", ["merge", "o", "o2"], files=wind_sweep,
         setup=H.chain(swept(edit=False), swept(out="o2")), err=["none of the 4 records", "left unchanged"],
         timeout=90)
    case("wind_csv_same_samples_merge_ok[merge]", "silent-results", ["merge", "o"], rc=0, files=wind_sweep,
         setup=H.chain(swept(edit=False), lambda d: open(os.path.join(d, "s", "w.csv"), "a").write("# a comment\n")),
         may_change=["o/"], allow_new=[], timeout=60)
    # A relative sweep path with a relative wind CSV: merge and resume from another directory.
    for tag, wrap in (("from_root", lambda argv, d: ["sh", "-c", 'cd / && exec "$@"', "sh"] + argv),
                      ("from_sub", lambda argv, d: ["sh", "-c", 'cd s && exec "$@"', "sh"] + argv)):
        case(f"relative_sweep_wind_csv_merge_{tag}[merge]", "silent-results", ["merge", "{d}/o"], rc=0,
             files=wind_sweep, setup=swept(edit=False), wrap=wrap, may_change=["o/"], allow_new=[],
             check=lambda d, r: [] if "1 runs found, 0 missing" in r.err or "2 runs found, 0 missing" in r.err
             else [f"records rejected: {r.err[:300]!r}"], timeout=60)
        case(f"relative_sweep_wind_csv_resume_{tag}[sweep]", "silent-results",
             ["sweep", "{d}/s/sweep.yaml", "-o", "{d}/o", "-q"], rc=0, files=wind_sweep,
             setup=swept(edit=False), wrap=wrap, may_change=["o/"], allow_new=[],
             check=lambda d, r: [f"re-ran completed runs: {r.err[:300]!r}"] if "re-run" in r.err else [],
             timeout=60)
    # The four summary files are replaced together: a failed write (here summary.h5 over the file
    # size limit) leaves the previous four, never new CSVs beside an old summary.h5.
    def fsize(limit):
        code = ("import os, resource, signal, sys; signal.signal(signal.SIGXFSZ, signal.SIG_IGN); "
                f"resource.setrlimit(resource.RLIMIT_FSIZE, ({limit}, {limit})); os.execv(sys.argv[1], sys.argv[1:])")
        return lambda argv, d: [PY, "-c", code] + argv
    summaries = ["o/runs.csv", "o/summary.csv", "o/summary.md", "o/summary.h5"]
    def snapshot_summaries(d):
        os.makedirs(os.path.join(d, "before"), exist_ok=True)
        for p in summaries:
            with open(os.path.join(d, p), "rb") as f, open(os.path.join(d, "before", os.path.basename(p)), "wb") as g:
                g.write(f.read())
    def summaries_unchanged(d, r):
        probs = []
        for p in summaries:
            with open(os.path.join(d, p), "rb") as f, open(os.path.join(d, "before", os.path.basename(p)), "rb") as g:
                if f.read() != g.read():
                    probs.append(f"LOST: {p} was replaced although the summary write failed")
        left = [n for n in os.listdir(os.path.join(d, "o")) if ".tmp." in n]
        return probs + ([f"temporary files left: {left}"] if left else [])
    for sub, argv in (("sweep", ["sweep", "s/sweep.yaml", "-o", "o", "-q"]), ("merge", ["merge", "o"])):
        case(f"summary_h5_write_fails_keeps_all[{sub}]", "silent-results", argv, rc=4, files=wind_sweep,
             setup=H.chain(swept(edit=sub == "sweep"), snapshot_summaries), wrap=fsize(48 << 10),
             err=["summary.h5"], err_prefix="", may_change=["o/journal/", "o/shards/"], allow_new=["o/"],
             check=summaries_unchanged, timeout=90)
    # A trace run with a relative wind CSV: eval-controller takes its stored config from anywhere.
    case("eval_trace_of_wind_csv_run[eval-controller]", "silent-results",
         ["eval-controller", "--trace", "{d}/sub/t.h5", "--times", "0.1"], rc=0,
         files={"sub/cfg.yaml": wind_cfg(), "sub/w.csv": WIND},
         setup=lambda d: make_trace("sub/t.h5", config=os.path.join(d, "sub", "cfg.yaml"))(d), timeout=30)


def python_cases():
    case = H.case
    pkg = "{repo}/python"
    script = ("import sys; sys.path.insert(0, %r); import dobibs\n"
              "from dobibs import scripting as dh\n"
              "def main():\n%s\n    return 0\n"
              "dh.run_main(main)\n")

    def snippet(body):
        lines = "\n".join("    " + ln for ln in body.splitlines())
        return py_wrap("-c", script % (pkg, lines))
    err2 = ["error:"]
    # Bad traces: the package's own error naming the file and the field, exit 2, no traceback.
    import numpy as np  # noqa: PLC0415
    for tag, ds, fn, what in (
            ("time_scalar", "time", lambda t: np.float64(1.0), "/time"),
            ("time_2d", "time", lambda t: np.stack([t, t], 1), "/time"),
            ("time_reversed", "time", lambda t: t[::-1].copy(), "not strictly increasing"),
            ("time_nan", "time", lambda t: np.where(np.arange(len(t)) == 3, np.nan, t), "not finite"),
            ("position_1d", "state/position", lambda p: p[:, 0], "state/position"),
            ("quaternion_short", "state/quaternion", lambda q: q[:3], "state/quaternion")):
        case(f"py_trace_{tag}[python]", "python", [], wrap=snippet(
            "tr = dobibs.load_trace('{d}/t.h5')\ntr.write_states_csv('{d}/s.csv', [0.1])"),
             setup=edit_trace("t.h5", replace_ds(ds, fn)), err=err2 + ["t.h5", what], err_prefix="-c: error:",
             timeout=30)
    def bad_utf8(f):
        import numpy as _np  # noqa: PLC0415
        f.attrs["controller"] = _np.bytes_(b"\xff\xfe")
    case("py_trace_attr_not_utf8[python]", "python", [], wrap=snippet("dobibs.load_trace('{d}/t.h5')"),
         setup=edit_trace("t.h5", bad_utf8), err=["t.h5", "controller", "UTF-8"], err_prefix="-c: error:",
         timeout=30)
    case("py_trace_config_not_yaml[python]", "python", [],
         wrap=snippet("print(dobibs.load_trace('{d}/t.h5').config())"),
         setup=edit_trace("t.h5", lambda f: f.attrs.__setitem__("config_yaml", "a: [1, 2\n  b: {")),
         err=["t.h5", "config_yaml"], err_prefix="-c: error:", timeout=30,
         skip=lambda: None if subprocess.run([PY, "-c", "import yaml"], capture_output=True).returncode == 0 else "no PyYAML")
    case("py_trace_missing_dataset[python]", "python", [],
         wrap=snippet("tr = dobibs.load_trace('{d}/t.h5')\nprint('x' in tr, tr.get('x'))\ntr['nope']"),
         setup=make_trace("t.h5"), err=["t.h5", "no dataset /nope"], err_prefix="-c: error:", timeout=30)
    case("py_state_rows_outside[python]", "python", [],
         wrap=snippet("dobibs.load_trace('{d}/t.h5').state_rows([0.1, 99])"),
         setup=make_trace("t.h5"), err=["t.h5", "99", "outside the trace's samples"], err_prefix="-c: error:",
         timeout=30)
    for tag, arg in (("nan", "float('nan')"), ("text", "'abc'"), ("inf", "float('inf')"), ("huge_int", "10**400")):
        case(f"py_state_rows_time_{tag}[python]", "python", [],
             wrap=snippet(f"dobibs.load_trace('{{d}}/t.h5').state_rows([{arg}])"),
             setup=make_trace("t.h5"), err=["state_rows", "time"], err_prefix="-c: error:", timeout=30)
    case("py_controller_state_index_out_of_range[python]", "python", [],
         wrap=snippet("dobibs.load_trace('{d}/t.h5').controller_state_at(10**6)"),
         setup=make_trace("t.h5"), err=["controller_state_at", "outside"], err_prefix="-c: error:", timeout=30)
    for tag, setup in (("fifo", H.mkfifo("t.h5")), ("dir", H.mkdir("t.h5")), ("dev", H.symlink("/dev/zero", "t.h5"))):
        case(f"py_load_trace_{tag}[python]", "python", [], wrap=snippet("dobibs.load_trace('{d}/t.h5')"),
             setup=setup, err=["t.h5", ("regular file", "directory")], err_prefix="-c: error:", timeout=5)
    case("py_write_states_onto_trace[python]", "python", [],
         wrap=snippet("tr = dobibs.load_trace('{d}/t.h5')\ntr.write_states_csv('{d}/t.h5', [0.1])"),
         setup=make_trace("t.h5"), err=["t.h5", "read as input"], err_prefix="-c: error:", timeout=30)
    case("py_write_states_onto_symlink[python]", "python", [],
         wrap=snippet("dobibs.load_trace('{d}/t.h5').write_states_csv('{d}/l.csv', [0.1])"),
         files={"victim": "keep\n"}, setup=H.chain(make_trace("t.h5"), H.symlink("{d}/victim", "l.csv")),
         err=["l.csv", "symbolic link"], err_prefix="-c: error:", timeout=30)
    case("py_stdout_full[python]", "python", [], rc=4,
         wrap=lambda argv, d: ["sh", "-c", 'exec "$@" > /dev/full', "sh"] + snippet("print('x' * 100000)")(argv, d),
         err=["stdout"], err_prefix="-c: error:", timeout=30)
    # Scripts.
    abl = "{repo}/scripts/ablation_table.py"
    sw = lambda d: H.copy_ref(d, traces="all")  # noqa: E731
    for tag, args, err in (("grid_absent", ["--grid", "5"], ["no grid point 5", "have: 0"]),
                           ("baseline_absent", ["--baseline", "nope"], ["--baseline", "nope", "have: paper"]),
                           ("output_is_summary", ["-o", "{d}/o/summary.h5"], ["summary.h5", "input"])):
        case(f"ablation_table_{tag}[script]", "python", [], wrap=py_wrap(abl, "{d}/o", *args), setup=sw,
             err=err, err_prefix="ablation_table.py: error:", timeout=60)
    def ok_table(d, r):
        return [] if "| paper |" in r.out and "?" not in r.out else [f"table: {r.out[:300]!r}"]
    case("ablation_table_ok[script]", "python", [], wrap=py_wrap(abl, "{d}/o"), setup=sw, rc=0,
         check=ok_table, timeout=60)
    def drop_aggregate(d):
        sw(d)
        import h5py  # noqa: PLC0415
        with h5py.File(os.path.join(d, "o", "summary.h5"), "r+") as f:
            g = f["aggregates"]
            for k in list(g):
                v = g[k][()]
                del g[k]
                g[k] = v[:1]
    case("ablation_table_missing_row[script]", "python", [], wrap=py_wrap(abl, "{d}/o"), setup=drop_aggregate,
         err=["no row", "IBS"], err_prefix="ablation_table.py: error:", timeout=60)
    # load_sweep: a cell that does not fit its column names the file, line and column (a float
    # column turned into strings; a negative seed wrapped to 2^64 - 5).
    def edit_csv(name, fn, drop_h5=True):
        def make(d):
            sw(d)
            if drop_h5:
                os.unlink(os.path.join(d, "o", "summary.h5"))
            p = os.path.join(d, "o", name)
            with open(p, newline="") as f:
                rows = [ln.split(",") for ln in f.read().splitlines()]
            fn(rows)
            with open(p, "w", newline="") as f:
                f.write("\n".join(",".join(r) for r in rows) + "\n")
        return make
    def set_cell(col, value, row=1):
        def fn(rows):
            rows[row][rows[0].index(col)] = value
        return fn
    load = snippet("sw = dobibs.load_sweep('{d}/o')\nprint(sw.runs['rmse'].dtype, sw.runs['seed'].dtype)")
    for tag, name, fn, err in (
            ("float_cell_text", "runs.csv", set_cell("rmse", "abc", 2), ["runs.csv:3", "'rmse'", "expected a number", "'abc'"]),
            ("float_cell_text_summary", "summary.csv", set_cell("rmse_mean", "0.1x"), ["summary.csv:2", "'rmse_mean'", "'0.1x'"]),
            ("seed_negative", "runs.csv", set_cell("seed", "-5"), ["runs.csv:2", "'seed'", "[0, 2^64 - 1]", "'-5'"]),
            ("seed_negative_beside_large", "runs.csv",
             lambda rows: (set_cell("seed", "-5")(rows), set_cell("seed", str((1 << 64) - 1), 2)(rows)),
             ["runs.csv:2", "'seed'", "'-5'"]),
            ("seed_2^64", "runs.csv", set_cell("seed", str(1 << 64)), ["runs.csv:2", "'seed'", "2^64"]),
            ("count_fraction", "runs.csv", set_cell("steps", "1.5"), ["runs.csv:2", "'steps'", "'1.5'"]),
            ("index_negative", "summary.csv", set_cell("grid", "-1"), ["summary.csv:2", "'grid'"]),
            ("duplicate_column", "runs.csv", lambda rows: rows[0].__setitem__(rows[0].index("rmse_x"), "rmse"),
             ["runs.csv:1", "'rmse'", "more than once"]),
            ("field_count", "runs.csv", lambda rows: rows[2].append("x"), ["runs.csv:3", "fields"])):
        case(f"py_load_sweep_{tag}[python]", "python", [], wrap=load, setup=edit_csv(name, fn), err=err,
             err_prefix="-c: error:", timeout=60)
    case("py_load_sweep_blank_lines_numbered[python]", "python", [], wrap=load,
         setup=edit_csv("runs.csv", lambda rows: (rows.insert(1, [""]), set_cell("rmse", "zz", 3)(rows))),
         err=["runs.csv:4", "'zz'"], err_prefix="-c: error:", timeout=60)
    case("py_load_sweep_nan_inf_empty_ok[python]", "python", [], wrap=load, rc=0,
         setup=edit_csv("runs.csv", lambda rows: (set_cell("rmse", "nan")(rows), set_cell("rmse_x", "inf")(rows),
                                                  set_cell("rmse_y", "")(rows))),
         check=lambda d, r: [] if r.out.split() == ["float64", "uint64"] or r.out.split() == ["float64", "int64"]
         else [f"dtypes: {r.out!r}"], timeout=60)
    def h5_cell(group, col, value):
        def make(d):
            sw(d)
            import h5py  # noqa: PLC0415
            with h5py.File(os.path.join(d, "o", "summary.h5"), "r+") as f:
                v = f[group][col][()].astype(object)
                v[0] = value
                del f[group][col]
                f[group][col] = (np.array([x if isinstance(x, str) else repr(x) for x in v], dtype=h5py.string_dtype())
                                 if isinstance(value, str) else v.astype(float))
        return make
    for tag, group, col, value, err in (("h5_seed_negative", "runs", "seed", "-5", ["summary.h5", "'seed'", "row 0", "'-5'"]),
                                        ("h5_rmse_text", "runs", "rmse", "x", ["summary.h5", "'rmse'", "row 0"]),
                                        ("h5_count_nan", "aggregates", "n", float("nan"), ["summary.h5", "'n'", "row 0"])):
        case(f"py_load_sweep_{tag}[python]", "python", [], wrap=load, setup=h5_cell(group, col, value), err=err,
             err_prefix="-c: error:", timeout=60)
    case("py_load_sweep_runs_csv_fifo[python]", "python", [], wrap=snippet("dobibs.read_csv('{d}/r.csv')"),
         setup=H.mkfifo("r.csv"), err=["r.csv", "regular file"], err_prefix="-c: error:", timeout=5)
    case("py_load_sweep_csv_nul[python]", "python", [], wrap=snippet("dobibs.read_csv('{d}/r.csv')"),
         files={"r.csv": "a,b\n1,\x002\n"}, err=["r.csv"], err_prefix="-c: error:", timeout=10)
    # A script's output never takes the name of a sweep's own file (table1.py -o DIR/summary wrote
    # DIR/summary.md), nor goes under its runs/, traces/, shards/.
    t1 = "{repo}/scripts/table1.py"
    for tag, out in (("summary", "{d}/o/summary"), ("runs_dir", "{d}/o/runs/t"), ("dot_dot", "{d}/o/x/../summary"),
                     ("traces_dir", "{d}/o/traces/paper/t")):
        case(f"table1_output_is_sweep_file_{tag}[script]", "python", [], wrap=py_wrap(t1, "{d}/o", "-o", out),
             setup=sw, err=["sweep output directory"], err_prefix="table1.py: error:", timeout=60)
    case("table1_output_tex_unwritable_md_untouched[script]", "python", [], wrap=py_wrap(t1, "{d}/o", "-o", "{d}/t"),
         setup=H.chain(sw, H.mkdir("t.tex")), err=["t.tex", "directory"], err_prefix="table1.py: error:", timeout=60)
    case("table1_output_beside_sweep_ok[script]", "python", [], wrap=py_wrap(t1, "{d}/o", "-o", "{d}/o/table1"),
         setup=sw, rc=0, allow_new=["o/table1."], timeout=60)
    case("ablation_output_is_sweep_md[script]", "python", [], wrap=py_wrap(abl, "{d}/o", "-o", "{d}/o/summary.md"),
         setup=sw, err=["sweep output directory"], err_prefix="ablation_table.py: error:", timeout=60)
    case("figures_output_in_traces[script]", "python", [],
         wrap=py_wrap("{repo}/scripts/figures.py", "{d}/o", "-o", "{d}/o/traces"), setup=sw,
         err=["sweep output directory"], err_prefix="figures.py: error:", timeout=120)
    dist = "{repo}/scripts/disturbance_plot.py"
    hdr = "scenario,controller,rmse_mean,rmse_ci95\n"
    for tag, text, err in (("missing_column", "scenario,rmse_mean\na,1\n", ["s.csv:1", "controller"]),
                           ("bad_number", hdr + "a,BS,0.1,0.01\na,IBS,x,0\n", ["s.csv:3", "rmse_mean", "'x'"]),
                           ("no_rows", hdr, ["no rows"]),
                           ("not_utf8", b"\xff\xfe" + hdr.encode(), ["s.csv", "UTF-8"])):
        case(f"disturbance_plot_{tag}[script]", "python", [], wrap=py_wrap(dist, "{d}/s.csv", "-o", "{d}/p.png"),
             files={"s.csv": text}, err=err, err_prefix="disturbance_plot.py: error:", timeout=60)
    case("disturbance_plot_unknown_format[script]", "python", [], wrap=py_wrap(dist, "{d}/s.csv", "-o", "{d}/p.xyz"),
         files={"s.csv": hdr + "a,BS,0.1,0.01\n"}, err=["p.xyz", "unknown figure format"],
         err_prefix="disturbance_plot.py: error:", timeout=60)
    case("disturbance_plot_output_is_input[script]", "python", [], wrap=py_wrap(dist, "{d}/s.png", "-o", "{d}/s.png"),
         files={"s.png": hdr + "a,BS,0.1,0.01\n"}, err=["s.png", "input"],
         err_prefix="disturbance_plot.py: error:", timeout=60)
    case("disturbance_plot_fifo[script]", "python", [], wrap=py_wrap(dist, "{d}/s.csv", "-o", "{d}/p.png"),
         setup=H.mkfifo("s.csv"), err=["s.csv", "regular file"], err_prefix="disturbance_plot.py: error:",
         timeout=10)
    chk = "{repo}/scripts/check_trace.py"
    for tag, setup in (("fifo", H.mkfifo("t.h5")), ("dir", H.mkdir("t.h5")), ("dev", H.symlink("/dev/zero", "t.h5"))):
        case(f"check_trace_{tag}[script]", "python", [], wrap=py_wrap(chk, "{d}/t.h5"), setup=setup, rc=1,
             err=["t.h5", ("not a regular file", "directory")], allow_new=[], timeout=5)
    fig = "{repo}/scripts/figures.py"
    case("figures_trace_time_reversed[script]", "python", [], wrap=py_wrap(fig, "{d}/o", "-o", "{d}/figs"),
         setup=lambda d: (sw(d), _edit_all_traces(d, replace_ds("time", lambda t: t[::-1].copy()))),
         err=["not strictly increasing"], err_prefix="figures.py: error:", timeout=120)


def _edit_all_traces(d, fn):
    import h5py  # noqa: PLC0415
    for dirpath, _, names in os.walk(os.path.join(d, "o", "traces")):
        for n in names:
            with h5py.File(os.path.join(dirpath, n), "r+") as f:
                fn(f)


def message_cases():
    case = H.case
    # A byte-order mark: skipped at the start of a CSV, shown where it is anywhere else.
    case("wind_csv_bom_start_ok[validate]", "messages", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": wind_cfg(), "w.csv": lambda d: b"\xef\xbb\xbf" + WIND.encode()}, timeout=10)
    case("wind_csv_bom_after_space[validate]", "messages", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": wind_cfg(), "w.csv": lambda d: b" \xef\xbb\xbf" + WIND.encode()},
         err=["w.csv:1:2", "\\u{FEFF}t"], timeout=10)
    case("wind_csv_nbsp_in_number[validate]", "messages", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": wind_cfg(), "w.csv": "t,wn,we,wd\n0,1\u00a0,2,3\n".encode()},
         err=["w.csv:2", "\\u{00A0}"], timeout=10)
    case("eval_csv_bom_twice[eval-controller]", "messages", ["eval-controller", "{d}/s.csv"],
         files={"s.csv": lambda d: b"\xef\xbb\xbf\xef\xbb\xbf" + H.big_csv(1)(d)},
         err=["s.csv:1:1", "\\u{FEFF}t", "invisible"], timeout=10)
    case("yaml_bom_mid_file_key[validate]", "messages", ["validate", "{d}/cfg.yaml"],
         files={"cfg.yaml": lambda d: H.fmt(scen(), d).encode() + b"\xef\xbb\xbfseed: 3\n"},
         err=["cfg.yaml:", "\\u{FEFF}seed", "invisible"], timeout=10)
    case("yaml_bom_start_ok[validate]", "messages", ["validate", "{d}/cfg.yaml"], rc=0,
         files={"cfg.yaml": lambda d: b"\xef\xbb\xbf" + H.fmt(scen(), d).encode()}, timeout=10)
    case("set_path_zero_width_space[validate]", "messages",
         ["validate", "{scenario}", "--set", "wind.mean\u200b=[0, 0, 0]"], err=["\\u{200B}", "invisible"], timeout=10)
    # A non-increasing time axis says so, not "outside [1, 0]".
    case("eval_trace_time_reversed[eval-controller]", "messages",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
         setup=edit_trace("t.h5", replace_ds("time", lambda t: t[::-1].copy())),
         err=["/time", "not strictly increasing", "sample 1"], check=no_text("outside"), timeout=20)
    case("eval_trace_time_repeated[eval-controller]", "messages",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1"],
         setup=edit_trace("t.h5", replace_ds("time", lambda t: t.clip(max=0.05))),
         err=["not strictly increasing"], timeout=20)
    case("eval_trace_time_outside[eval-controller]", "messages",
         ["eval-controller", "--trace", "{d}/t.h5", "--times", "0.1,-1"], setup=make_trace("t.h5"),
         err=["-1 s is outside the trace's samples [0, 0.2] s", "before the first sample"], timeout=20)
    # SUNDIALS prints nothing of its own, on an interrupt or a failure.
    stiff = scen("duration: 100000\ncontroller: {mode: continuous}\nwind: {model: constant}\n"
                 "sensors:\n" + "".join(f"  {c}: {{noise_std: [0, 0, 0], rate: 0, delay: 0}}\n"
                                       for c in ("position", "velocity", "attitude", "body_rate")) +
                 "integrator: {method: %s, rtol: 1e-14, atol: 1e-16, atol_rotor: 1e-16, max_steps: 1000000000}\n"
                 "output: {rate: 0.001}\nactuator: {time_constant: 1e-5}\n")
    for method in ("dp54", "adams", "bdf"):
        for sig in (signal.SIGINT, signal.SIGTERM):
            case(f"interrupt_no_solver_text_{method}_{sig.name}[run]", "messages",
                 ["run", "{d}/s.yaml", "--no-trace", "-q"], files={"s.yaml": stiff % method}, sig=sig,
                 trigger=1.0, rc=130, err=["interrupted"], allow_new=[],
                 check=no_text("[ARKODE", "[CVODE", "unrecoverable", "ERROR]"), timeout=60)
        case(f"solver_failure_no_solver_text_{method}[run]", "messages",
             ["run", "{d}/s.yaml", "--no-trace"], files={"s.yaml": scen(f"integrator: {{method: {method}, max_steps: 2}}\n")},
             rc=3, allow_new=[], check=lambda d, r: no_text("[ARKODE", "[CVODE", "WARNING]", "ERROR]")(d, r) + (
                 [] if "solver_failure" in r.out else [f"no solver_failure status: {r.out[:200]!r}"]), timeout=30)


def law_cases():
    """Named laws of a sweep (`laws:`): every malformed entry is an exit 2 naming the sweep file
    and the key, before any run and without touching the output directory; a Python law is
    refused by the command line, which still validates the file."""
    case = H.case
    pd = os.path.join(os.path.dirname(H.BIN), "tests", "plugins", "libplugin_pd.so")
    lib = f"plugin: {{library: {pd}}}"

    def sw(laws, controllers="[bs, pd]", extra=""):
        return {"cfg.yaml": scen(), "sweep.yaml": H.sweep_yaml(
            f"laws: {laws}\n{extra}", controllers=controllers)}
    bad = {
        "no_type": ("{pd: {label: x, %s}}" % lib, ["laws.pd.type"]),
        "type_unknown": ("{pd: {type: pid}}", ["laws.pd.type", "python", "'pid'"]),
        "type_list": ("{pd: {type: [plugin]}}", ["laws.pd.type"]),
        "type_null": ("{pd: {type: ~}}", ["laws.pd.type"]),
        "builtin_name": ("{bs: {type: plugin, %s}}" % lib, ["laws.bs", "built-in law's name"]),
        "name_slash": ("{'a/b': {type: plugin, %s}}" % lib, ["laws.a/b", "expected a name"]),
        "name_dotdot": ("{'..': {type: plugin, %s}}" % lib, ["laws...", "expected a name"]),
        "name_empty": ("{'': {type: plugin, %s}}" % lib, ["laws.", "expected a name"]),
        "unlisted": ("{pd: {type: plugin, %s}, pe: {type: plugin, %s}}" % (lib, lib),
                     ["laws.pe", "not listed in controllers"]),
        "label_pipe": ("{pd: {type: plugin, label: 'a|b', %s}}" % lib, ["laws.pd.label"]),
        "label_newline": ('{pd: {type: plugin, label: "a\\nb", %s}}' % lib, ["laws.pd.label"]),
        "label_long": ("{pd: {type: plugin, label: %s, %s}}" % ("x" * 81, lib), ["laws.pd.label", "81 bytes"]),
        "label_empty": ("{pd: {type: plugin, label: '', %s}}" % lib, ["laws.pd.label"]),
        "label_clash": ("{pd: {type: plugin, label: BS, %s}}" % lib, ["same label 'BS'"]),
        "label_map": ("{pd: {type: plugin, label: {a: 1}, %s}}" % lib, ["laws.pd.label"]),
        "laws_list": ("[pd]", ["laws", "expected a mapping NAME"]),
        "entry_scalar": ("{pd: plugin}", ["laws.pd", "expected a mapping"]),
        "library_missing": ("{pd: {type: plugin, plugin: {library: nowhere.so}}}", ["nowhere.so"]),
        "library_dir": ("{pd: {type: plugin, plugin: {library: %s}}}" % os.path.dirname(pd),
                        ["not a regular file"]),
        "library_none": ("{pd: {type: plugin}}", ["controller.plugin.library"]),
        "param_unknown": ("{pd: {type: plugin, plugin: {library: %s, params: {k_pp: 1}}}}" % pd,
                          ["k_pp", "did you mean 'k_p'"]),
        "param_range": ("{pd: {type: plugin, plugin: {library: %s, params: {k_p: -1}}}}" % pd,
                        ["k_p"]),
        "param_nan": ("{pd: {type: plugin, plugin: {library: %s, params: {k_p: .nan}}}}" % pd,
                      ["k_p"]),
        "builtin_key_unknown": ("{pd: {type: bs, gains: {k9: 1}}}", ["controller.gains.k9"]),
        "builtin_rate_bad": ("{pd: {type: bs, rate: -5}}", ["controller.rate"]),
        "python_continuous": ("{pd: {type: python, mode: continuous}}",
                              ["laws.pd", "a Python law runs sampled"]),
        "per_controller_other": ("{pd: {type: plugin, %s}}" % lib, ["per_controller.px4"]),
        "paired_unknown": ("{pd: {type: plugin, %s}}" % lib, ["paired.reference", "bs, pd"]),
    }
    extra = {"per_controller_other": "per_controller: {px4: {controller.rate: 100}}\n",
             "paired_unknown": "paired: {reference: pe}\n"}
    for name, (laws, err) in bad.items():
        files = sw(laws, extra=extra.get(name, ""))
        for sub, argv in (("validate", ["validate", "{d}/sweep.yaml"]),
                          ("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"])):
            case(f"law_{name}[{sub}]", "laws", argv, files=files, err=["sweep.yaml"] + err, timeout=10)
    # A Python law: valid for validate and merge, refused by sweep and --plan, nothing written.
    files = sw("{pd: {type: python, label: Mine}}")
    case("law_python[validate]", "laws", ["validate", "{d}/sweep.yaml"], rc=0, files=files, timeout=10)
    for sub, argv in (("sweep", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"]),
                      ("plan", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "--plan"])):
        case(f"law_python[{sub}]", "laws", argv, files=files,
             err=["sweep.yaml", "laws.pd: a Python law (type: python) is flown from Python"], timeout=10)
    # Two laws of one library, flown: the ids carry the names, runs.csv the labels.
    files = sw("{pd: {type: plugin, label: PD one, %s}, pe: {type: plugin, label: PD two, "
               "plugin: {library: %s, params: {k_p: 3}}}}" % (lib, pd), controllers="[bs, pd, pe]")

    def labels(d, r):
        text = open(os.path.join(d, "o", "runs.csv"), encoding="utf-8").read()
        want = ["paper/g000/pe/s001", ",PD one,", ",PD two,"]
        return [f"runs.csv lacks {w!r}" for w in want if w not in text]
    case("law_two_plugins_fly[sweep]", "laws", ["sweep", "{d}/sweep.yaml", "-o", "{d}/o", "-q"],
         rc=0, files=files, allow_new=["o"], check=labels, timeout=60)


def build(hostile_module):
    global H
    H = hostile_module
    crash_cases()
    memory_cases()
    special_cases()
    silent_cases()
    python_cases()
    message_cases()
    law_cases()
