#!/usr/bin/python3
"""Hostile input to the sweep readers: python/dobibs/sweep.py and the scripts built on it.

usage: sweep_reader.py DOBIBS_SIM_BINARY REPO_ROOT

A small grid sweep (2 controllers x 2 grid points x 3 seeds, one grid point failing) is run once;
then copies of its directory are damaged and read with this checkout's dobibs package:
  - runs.csv / summary.csv (the CSV fallback, summary.h5 removed): a float column with one bad
    cell, a negative seed, a seed beyond 2^64 - 1, a fractional count, a huge index, a short row,
    a duplicate column, a non-UTF-8 byte: each an InputError naming the file, the line and the
    column, never a column silently turned into strings or a wrapped seed;
  - summary.h5: a 2-D column, columns of different lengths, an unknown format_version;
  - the Table API: a missing column is a ColumnError (an InputError and a KeyError), a row out
    of range a RowError (an InputError and an IndexError), both naming the source;
  - the journals (dobibs.read_journals): the records equal runs.csv's, a torn last line is
    skipped, a damaged line is skipped and reported with file and line, a journal of another
    format is refused;
  - the scripts: `table1.py -o DIR/summary` is refused (exit 2) and summary.md is untouched; a
    grid point whose seeds all failed has empty cells and "all N" in table1's table, and one
    line naming the controllers it could not compare; `grid_plot.py --heatmap` over the two keys
    writes its figure and marks the failed point, and refuses a key that is not in the grid.

Prints one line per check and a last line "N passed, M failed"; exits 1 if any check failed.
"""

import csv
import os
import shutil
import subprocess
import sys
import tempfile

sys.dont_write_bytecode = True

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


def expect_error(what, fn, *needles, kinds=()):
    import dobibs  # noqa: PLC0415
    try:
        fn()
    except dobibs.InputError as e:
        msg = str(e)
        missing = [n for n in needles if n not in msg]
        wrong = [k.__name__ for k in kinds if not isinstance(e, k)]
        return report(not missing and not wrong, what,
                      (f"message lacks {missing}: " if missing else "") +
                      (f"not a {wrong}: " if wrong else "") + msg[:240])
    except Exception as e:  # noqa: BLE001 -- any other exception is the finding
        return report(False, what, f"raw {type(e).__name__}: {e}")
    return report(False, what, "no error")


def edit_csv(path, fn):
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.reader(f))
    fn(rows)
    with open(path, "w", newline="", encoding="utf-8") as f:
        csv.writer(f, lineterminator="\n").writerows(rows)


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2], file=sys.stderr)
        return 2
    binary, root = os.path.abspath(sys.argv[1]), os.path.abspath(sys.argv[2])
    sys.path.insert(0, os.path.join(root, "python"))
    import dobibs  # noqa: PLC0415
    try:
        import h5py  # noqa: PLC0415
        import numpy as np  # noqa: PLC0415
    except ImportError as e:
        print(f"SKIP: {e}")
        return 77
    work = tempfile.mkdtemp(prefix="dobibs-reader-")
    try:
        sweep = os.path.join(work, "sweep.yaml")
        scen = os.path.join(root, "configs", "paper", "scenario.yaml")
        with open(sweep, "w", encoding="utf-8") as f:
            f.write("name: reader\ncontrollers: [ibs, dob_ibs]\nscenarios:\n"
                    f"  - {{name: paper, file: {scen}, set: {{duration: 1, metrics.window_start: 0.5}}}}\n"
                    "seeds: 3\ngrid:\n  limits.max_position_error: [0.001, 10]\n"
                    "  controller.gains.k1: [4]\n")
        ref = os.path.join(work, "ref")
        p = subprocess.run([binary, "sweep", sweep, "-o", ref, "-j", "2", "-q"], capture_output=True, text=True)
        if not report(p.returncode == 0, "the reference sweep runs", p.stderr[:300]):
            return 1
        sw = dobibs.load_sweep(ref)
        report(sw.runs["rmse"].dtype == float and sw.runs["seed"].dtype == np.uint64
               and sw.aggregates.grid_keys() == ["limits.max_position_error", "controller.gains.k1"],
               "load_sweep: numeric columns, uint64 seeds, the grid keys in order",
               f"{sw.runs['rmse'].dtype}, {sw.runs['seed'].dtype}, {sw.aggregates.grid_keys()}")
        report(list(sw.aggregates["limits.max_position_error"]) == [0.001, 0.001, 10.0, 10.0],
               "the grid values are numbers, one column per key",
               f"{list(sw.aggregates['limits.max_position_error'])}")

        def copy(name):
            d = os.path.join(work, name)
            shutil.copytree(ref, d)
            os.remove(os.path.join(d, "summary.h5"))  # the CSV fallback
            return d

        # CSV: one bad cell, seeds, counts, rows, columns, bytes.
        cases = [
            ("a float column with one bad cell", "runs.csv", lambda r: r[3].__setitem__(r[0].index("rmse"), "0.1x"),
             ["runs.csv:4", "'rmse'", "0.1x"]),
            ("a negative seed", "runs.csv", lambda r: r[2].__setitem__(r[0].index("seed"), "-5"),
             ["runs.csv:3", "'seed'", "non-negative"]),
            ("a seed beyond 2^64 - 1", "runs.csv", lambda r: r[2].__setitem__(r[0].index("seed"), str(2 ** 64)),
             ["runs.csv:3", "'seed'", "64 bits"]),
            ("a fractional count", "summary.csv", lambda r: r[1].__setitem__(r[0].index("n"), "2.5"),
             ["summary.csv:2", "'n'", "integer"]),
            ("a huge index", "runs.csv", lambda r: r[5].__setitem__(0, "9" * 30),
             ["runs.csv:6", "'index'"]),
            ("a float column written 1e999 is infinity, not an error", "runs.csv",
             lambda r: r[1].__setitem__(r[0].index("rmse"), "1e999"), None),
            ("a short row", "runs.csv", lambda r: r[4].pop(), ["runs.csv:5", "fields"]),
            ("a duplicate column", "summary.csv", lambda r: [row.append(row[1]) for row in r] and r[0].__setitem__(-1, r[0][1]),
             ["summary.csv:1", "duplicate"]),
        ]
        for i, (what, name, fn, needles) in enumerate(cases):
            d = copy(f"csv{i}")
            edit_csv(os.path.join(d, name), fn)
            if needles is None:
                try:
                    s2 = dobibs.load_sweep(d)
                    report(s2.runs["rmse"].dtype == float and np.isinf(s2.runs["rmse"][0]), f"CSV: {what}")
                except Exception as e:  # noqa: BLE001
                    report(False, f"CSV: {what}", f"{type(e).__name__}: {e}")
                continue
            expect_error(f"CSV: {what} -> InputError naming file, line and column",
                         lambda d=d: dobibs.load_sweep(d), *needles)
        d = copy("csv-bytes")
        with open(os.path.join(d, "runs.csv"), "ab") as f:
            f.write(b"\xff\xfe\n")
        expect_error("CSV: a byte that is not UTF-8 -> InputError", lambda: dobibs.load_sweep(d),
                     "runs.csv", "UTF-8")

        # summary.h5.
        def h5copy(name, fn):
            d = os.path.join(work, name)
            shutil.copytree(ref, d)
            with h5py.File(os.path.join(d, "summary.h5"), "r+") as f:
                fn(f)
            return d
        d = h5copy("h5-2d", lambda f: (f["runs"].__delitem__("rmse"), f["runs"].create_dataset("rmse", data=np.zeros((12, 2)))))
        expect_error("summary.h5: a 2-D column -> InputError naming it", lambda: dobibs.load_sweep(d),
                     "/runs/rmse", "1-D")
        d = h5copy("h5-len", lambda f: (f["runs"].__delitem__("t_end"), f["runs"].create_dataset("t_end", data=np.zeros(5))))
        expect_error("summary.h5: columns of different lengths -> InputError", lambda: dobibs.load_sweep(d),
                     "/runs", "different lengths")
        d = h5copy("h5-ver", lambda f: f.attrs.__setitem__("format_version", np.int32(9)))
        expect_error("summary.h5: an unknown format_version -> InputError", lambda: dobibs.load_sweep(d),
                     "format_version", "9")

        # The Table API.
        expect_error("Table: a missing column -> ColumnError (InputError, KeyError)",
                     lambda: sw.runs["nope"], "summary.h5", "nope", kinds=(KeyError,))
        expect_error("Table: a row out of range -> RowError (InputError, IndexError)",
                     lambda: sw.runs[999], "summary.h5", "999", kinds=(IndexError,))

        # Journals.
        j = dobibs.read_journals(ref)
        runs = sw.read_runs_csv()
        report(list(j["index"]) == list(runs["index"]) and np.array_equal(j["rmse"], runs["rmse"], equal_nan=True)
               and list(j["seed"]) == list(runs["seed"]) and list(j["status"]) == list(runs["status"]),
               "read_journals: the records equal runs.csv's (index, seed, status, rmse)")
        d = os.path.join(work, "journal-torn")
        shutil.copytree(ref, d)
        jf = os.path.join(d, "journal", "0-of-1.journal")
        with open(jf, "rb") as f:
            data = f.read()
        lines = data.split(b"\n")
        r_lines = [i for i, ln in enumerate(lines) if ln.startswith(b"R\t")]
        bad = lines[r_lines[2]]
        lines[r_lines[2]] = bad[:12] + (b"Y" if bad[12:13] != b"Y" else b"Z") + bad[13:]  # checksum fails
        torn = b"\n".join(lines[:r_lines[-1]]) + b"\n" + lines[r_lines[-1]][:40]
        with open(jf, "wb") as f:
            f.write(torn)
        problems = []
        j2 = dobibs.read_journals(d, problems)
        report(len(j2) == len(j) - 2 and len(problems) == 1 and "0-of-1.journal:" in problems[0]
               and "checksum" in problems[0],
               "read_journals: a torn last line skipped, a damaged line skipped and reported",
               f"{len(j2)} of {len(j)} rows; {problems}")
        with open(jf, "wb") as f:
            f.write(b"dobibs-sweep-journal 7\n")
        expect_error("read_journals: a journal of another format -> InputError naming it",
                     lambda: dobibs.read_journals(d), "0-of-1.journal:1")
        expect_error("read_journals: a directory without journals -> InputError",
                     lambda: dobibs.read_journals(work), "journal")

        # Scripts.
        table1 = os.path.join(root, "scripts", "table1.py")
        before = open(os.path.join(ref, "summary.md"), "rb").read()
        p = subprocess.run([sys.executable, table1, ref, "-o", os.path.join(ref, "summary"), "--grid", "0"],
                           capture_output=True, text=True)
        report(p.returncode == 2 and "summary.md" in p.stderr and
               open(os.path.join(ref, "summary.md"), "rb").read() == before,
               "table1.py -o DIR/summary: refused (exit 2), summary.md untouched",
               f"exit {p.returncode}: {p.stderr.strip()[-200:]}")
        out = os.path.join(work, "t1")
        p = subprocess.run([sys.executable, table1, ref, "-o", out, "--grid", "0"], capture_output=True, text=True)
        md = p.stdout
        rows = [ln for ln in md.splitlines() if ln.startswith("| IBS") or ln.startswith("| DOB-IBS")]
        report(p.returncode == 0 and len(rows) == 2 and all("| all 3 |  |  |" in r for r in rows)
               and "nan" not in md and "not compared with DOB-IBS" in md and "IBS" in md.split("not compared")[1],
               "table1.py: a grid point whose seeds all failed: empty cells, 'all 3', one 'not compared' line",
               f"exit {p.returncode}: {rows} {p.stderr[-200:]}")
        summary_md = open(os.path.join(ref, "summary.md"), encoding="utf-8").read()
        report("nan" not in summary_md and "| 0 | all 3 |  |" in summary_md and "Not compared" in summary_md
               and "reference controller **DOB-IBS**" in summary_md,
               "summary.md: no nan cells, 'all 3', the unpaired comparisons grouped, the reference in the heading")
        grid_plot = os.path.join(root, "scripts", "grid_plot.py")
        prefix = os.path.join(work, "heat")
        p = subprocess.run([sys.executable, grid_plot, ref, "--heatmap", "limits.max_position_error",
                            "controller.gains.k1", "-o", prefix], capture_output=True, text=True)
        report(p.returncode == 0 and os.path.getsize(prefix + ".png") > 1000 and os.path.exists(prefix + ".pdf"),
               "grid_plot.py --heatmap over two keys writes PNG and PDF", f"exit {p.returncode}: {p.stderr[-300:]}")
        p = subprocess.run([sys.executable, grid_plot, ref, "--heatmap", "limits.max_position_error", "nope",
                            "-o", prefix + "2"], capture_output=True, text=True)
        report(p.returncode == 2 and "nope" in p.stderr and not os.path.exists(prefix + "2.png"),
               "grid_plot.py --heatmap with a key not in the grid: exit 2 naming it", p.stderr.strip()[-200:])
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{passed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
