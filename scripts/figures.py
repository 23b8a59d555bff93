#!/usr/bin/python3
"""Figures 3-8 of the paper from the traces a sweep kept.

usage: figures.py SWEEP_DIR [-o OUT_DIR] [--seed K] [--scenario NAME] [--grid INDEX]
                  [--window-start T]

Uses SWEEP_DIR/summary.h5 (table /runs) to find the trace of seed index K of every controller
at one scenario and grid point (SWEEP_DIR/traces/<scenario>/g<grid>/<controller>/s<K>.h5,
layout `dobibs-trace`, docs/hdf5-layout.md) and writes, each as PNG and PDF, into OUT_DIR:

  fig3_trajectories                  desired and actual paths in the horizontal plane, per controller
  fig4_error_norm                    ||p - p_d|| against time, all controllers
  fig5_dobibs_position_error         DOB-IBS: components of p - p_d
  fig6_dobibs_disturbance_estimate   DOB-IBS: d_hat components, with the true d_f dashed
  fig7_dobibs_euler                  DOB-IBS: roll, pitch, yaw
  fig8_dobibs_inputs                 DOB-IBS: thrust u, torques tau, per-rotor thrusts
  fig_estimate_lag                   DOB-IBS, SITL replica traces only (/loop): the position the
                                     law was fed against the truth, and the lag that best aligns
                                     them (argmin over tau of the RMS of p^(t) - p(t - tau))

Frames: N is north-east-down. Fig. 3 is a map view: east (y) to the right, north (x) up.
Time: t = 0 is the start of the run, or the switch-on command when the run flies the take-off and
hover first (sitl.procedure: the trace starts at t < 0); that part is shaded "before switch-on".
Fig. 6 names the true d_f by the run's own disturbance model (disturbance.model and
disturbance.aero of the trace's stored config).

Exit status: 0 on success, 2 on bad input (missing directory or traces, unknown scenario,
grid point or seed, no DOB-IBS trace for figures 5-8).
"""

import argparse
import os
import sys

try:
    import numpy as np
except ImportError as _e:  # pragma: no cover - depends on the installation
    print(f"figures.py: error: {_e}; run with /usr/bin/python3 (Debian python3-numpy)",
          file=sys.stderr)
    sys.exit(2)

sys.dont_write_bytecode = True  # no __pycache__ next to the scripts
# The dobibs package of this checkout (python/dobibs).
sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "python"))
import dobibs  # noqa: E402
from dobibs import scripting as dh  # noqa: E402

FOCUS = "DOB-IBS"  # the controller of figures 5-8
AXES = ("x (north)", "y (east)", "z (down)")
AXIS_COLORS = ("#1f77b4", "#d62728", "#2ca02c")
DPI = 120
SMOOTH_S = 0.25  # moving-average width for the noisy input signals [s]


def error(tr):
    return tr["state/position"] - tr["reference/position"]


def status_note(tr):
    st = tr.attrs.get("status", "ok")
    return "" if st == "ok" else f" [{st} at t = {tr.attrs.get('t_end', float('nan')):.2f} s]"


def time_axis(ax, t_first, t_end, label=True):
    """x from the first sample to t_end; a take-off before switch-on (t < 0) is shaded."""
    if t_first < 0:
        ax.axvspan(t_first, 0, color="#f3dcb4", alpha=0.55, lw=0, zorder=0,
                   label="before switch-on" if label else None)
        ax.axvline(0, color="0.35", lw=0.7, ls="-.", zorder=1)
    ax.set_xlim(min(t_first, 0.0), t_end)


def disturbance_label(tr):
    """The run's true d_f as its stored config defines it (disturbance.model and the non-zero
    disturbance.aero terms), for a title: e.g. "$d_f$ = $c\\,(w - v)$, c = 0.03 N s/m"; just
    "$d_f$" when the config cannot be read (no PyYAML)."""
    model = tr.config_value("disturbance.model")
    if not isinstance(model, str):
        return "$d_f$"

    def coefficient(symbol, key, unit):
        v = tr.config_value(f"disturbance.{key}")
        return f", {symbol} = {v:g} {unit}" if dobibs.is_number(v) else ""

    forms = {
        "linear_drag": r"$c\,(w - v)$" + coefficient("c", "linear_coefficient", "N s/m"),
        "quadratic_drag": r"$k\,\Vert w - v\Vert\,(w - v)$"
                          + coefficient("k", "quadratic_coefficient", "N s²/m²"),
        "constant": "a constant force",
        "none": None,
    }
    parts = [forms.get(model, model)]
    aero = tr.config_value("disturbance.aero")
    aero = aero if isinstance(aero, dict) else {}
    for name, keys in (("parasitic drag", ("parasitic_linear", "parasitic_quadratic")),
                       ("rotor drag", ("rotor_drag",)), ("translational lift", ("translational_lift",)),
                       ("axial inflow", ("axial_inflow",))):
        values = [aero.get(k, 0) for k in keys]
        if any(any(x != 0 for x in v) if isinstance(v, list) else v != 0 for v in values):
            parts.append(name)
    parts = [x for x in parts if x]
    return "$d_f$ = " + (" + ".join(parts) if parts else "0")


def mark_window(ax, t0, t_end, label=True):
    """Shade the steady-state metric window [t0, t_end]."""
    if t0 is not None and t0 < t_end:
        ax.axvspan(t0, t_end, color="0.85", alpha=0.35, lw=0, zorder=0,
                   label="RMSE window" if label else None)


def signed(x, decimals=3):
    """'+0.079', '-0.608', and '0.000' rather than '-0.000'."""
    txt = f"{x:+.{decimals}f}"
    return f"{0:.{decimals}f}" if float(txt) == 0 else txt


def headroom(ax, frac=0.3):
    """Extend the y range upwards so a legend in the upper part does not cover the data."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + frac * (hi - lo))


def smooth(y, t, width):
    """Centred moving average of y over `width` seconds (edges: shorter windows)."""
    if len(t) < 3:
        return y
    dt = float(np.median(np.diff(t)))
    n = min(int(round(width / dt)) if dt > 0 else 1, len(y))
    if n < 2:
        return y
    k = np.ones(n)
    y2 = y.reshape(len(y), -1)
    out = np.empty_like(y2, dtype=float)
    norm = np.convolve(np.ones(len(y)), k, mode="same")
    for j in range(y2.shape[1]):
        out[:, j] = np.convolve(y2[:, j], k, mode="same") / norm
    return out.reshape(y.shape)


def envelope(t, y, width):
    """Per-bin (width seconds) minimum and maximum of y: (bin times, lo, hi), NaN-tolerant."""
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    n = max(1, min(int(round(width / dt)) if dt > 0 else 1, len(t)))
    m = len(t) // n * n
    if m == 0:
        return t, y, y
    shape = (m // n, n) + y.shape[1:]
    yb = y[:m].reshape(shape)
    edges = np.append(t[:m:n], t[m - 1])
    # Step-like band: each bin's range drawn over [bin start, next bin start].
    tt = np.repeat(edges, 2)[1:-1]
    lo = np.repeat(np.nanmin(yb, axis=1), 2, axis=0)
    hi = np.repeat(np.nanmax(yb, axis=1), 2, axis=0)
    return tt, lo, hi


def legend_right(ax, **kw):
    return ax.legend(loc="center left", bbox_to_anchor=(1.01, 0.5), borderaxespad=0, **kw)


class Figures:
    def __init__(self, plt, traces, out_dir, where, window_start):
        self.plt, self.traces, self.out_dir, self.where = plt, traces, out_dir, where
        self.window_start = window_start
        self.written = []

    def save(self, fig, name):
        self.written += dh.save_png_pdf(fig, os.path.join(self.out_dir, name), dpi=DPI)
        self.plt.close(fig)

    def t_end(self, tr):
        return float(tr["time"][-1])

    def t_first(self, tr):
        return float(tr["time"][0]) if len(tr["time"]) else 0.0

    # Fig. 3 --------------------------------------------------------------------------------
    def fig3(self):
        plt = self.plt
        n = len(self.traces)
        fig, axs = plt.subplots(1, n, figsize=(2.4 * n + 0.6, 5.0), sharex=True, sharey=True,
                                squeeze=False)
        for i, (name, tr) in enumerate(self.traces.items()):
            ax = axs[0, i]
            p, pd = tr["state/position"], tr["reference/position"]
            # The desired path over its last period only, so the dashes stay visible.
            period = dh.config_number(tr.attrs.get("config_yaml", ""), "trajectory",
                                      "period_end")
            last = tr["time"] >= tr["time"][-1] - (period or np.inf)
            ax.plot(pd[last, 1], pd[last, 0], "k--", lw=1.0, label="desired $p_d$", zorder=3)
            ax.plot(p[:, 1], p[:, 0], color=dh.controller_color(name, i), lw=0.9,
                    label="actual $p$ (colour: controller)", zorder=2)
            ax.plot(p[0, 1], p[0, 0], "o", ms=4, color="k", mfc="none", label="start", zorder=4)
            on = np.flatnonzero(tr["time"] >= 0)
            if self.t_first(tr) < 0 and on.size:
                ax.plot(p[on[0], 1], p[on[0], 0], "x", ms=5, color="k", label="switch-on (t = 0)",
                        zorder=4)
            rmse = tr.attrs.get("rmse")
            ax.set_title(f"{name}" + (f"\nRMSE {rmse:.3f} m" if dh.is_number(rmse) else "")
                         + status_note(tr), fontsize=9)
            ax.set_aspect("equal", adjustable="box")
            ax.set_xlabel("y (east) [m]")
            if i == 0:
                ax.set_ylabel("x (north) [m]")
        allp = np.vstack([np.vstack([tr["state/position"], tr["reference/position"]])
                          for tr in self.traces.values()])
        allp = allp[np.isfinite(allp).all(axis=1)]
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = 0.06 * max(hi[0] - lo[0], hi[1] - lo[1], 0.1)
        axs[0, 0].set_xlim(lo[1] - pad, hi[1] + pad)
        axs[0, 0].set_ylim(lo[0] - pad, hi[0] + pad)
        handles, labels = axs[0, 0].get_legend_handles_labels()
        fig.suptitle(f"Fig. 3 — desired and actual paths in the horizontal plane, whole flight "
                     f"(map view of NED: north x up, east y right)\n{self.where}", fontsize=10)
        fig.tight_layout(rect=(0, 0.06, 1, 1))
        fig.legend(handles, labels, loc="lower center", ncol=3, bbox_to_anchor=(0.5, 0.0),
                   frameon=False)
        self.save(fig, "fig3_trajectories")

    # Fig. 4 --------------------------------------------------------------------------------
    def fig4(self):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        t_end = max(self.t_end(tr) for tr in self.traces.values())
        t_first = min(self.t_first(tr) for tr in self.traces.values())
        mark_window(ax, self.window_start, t_end)
        for i, (name, tr) in enumerate(self.traces.items()):
            e = np.linalg.norm(error(tr), axis=1)
            rmse = tr.attrs.get("rmse")
            lbl = name + (f" (RMSE {rmse:.3f} m)" if dh.is_number(rmse) else "") + status_note(tr)
            ax.plot(tr["time"], e, color=dh.controller_color(name, i), lw=0.9, label=lbl)
        time_axis(ax, t_first, t_end)
        ax.set_ylim(bottom=0)
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(r"tracking error $\Vert\tilde p\Vert = \Vert p - p_d\Vert$ [m]")
        ax.legend(loc="upper right", ncol=1, title="RMSE: over the window, this run",
                  title_fontsize=7)
        ax.set_title(f"Fig. 4 — norm of the position tracking error\n{self.where}")
        fig.tight_layout()
        self.save(fig, "fig4_error_norm")

    # Fig. 5 --------------------------------------------------------------------------------
    def fig5(self, tr):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        t, e = tr["time"], error(tr)
        mark_window(ax, self.window_start, self.t_end(tr))
        for k in range(3):
            ax.plot(t, e[:, k], color=AXIS_COLORS[k], lw=0.9,
                    label=rf"$\tilde p_{k + 1}$ = {AXES[k].split()[0]} error {AXES[k].split()[1]}")
        ax.axhline(0, color="k", lw=0.6)
        time_axis(ax, self.t_first(tr), self.t_end(tr))
        ax.set_xlabel("time t [s]")
        ax.set_ylabel(r"position error $\tilde p = p - p_d$ [m]")
        headroom(ax, 0.15)
        ax.legend(loc="upper right", ncol=2)
        ax.set_title(f"Fig. 5 — {FOCUS} position error components (NED){status_note(tr)}\n"
                     f"{self.where}")
        fig.tight_layout()
        self.save(fig, "fig5_dobibs_position_error")

    # Fig. 6 --------------------------------------------------------------------------------
    def fig6(self, tr):
        plt = self.plt
        fig, axs = plt.subplots(3, 1, figsize=(7.5, 6.0), sharex=True)
        t, dh_, df = tr["time"], tr["controller/d_hat"], tr["environment/disturbance"]
        for k, ax in enumerate(axs):
            mark_window(ax, self.window_start, self.t_end(tr), label=False)
            time_axis(ax, self.t_first(tr), self.t_end(tr), label=k == 0)
            ax.plot(t, df[:, k], "--", color="0.45", lw=0.7, label=f"true $d_{{f{k + 1}}}$")
            ax.plot(t, dh_[:, k], color=AXIS_COLORS[k], lw=1.2,
                    label=rf"estimate $\hat d_{{f{k + 1}}}$")
            w = t >= (self.window_start or 0)
            if w.any():
                ax.axhline(dh_[w, k].mean(), color=AXIS_COLORS[k], lw=0.7, ls=":",
                           label=f"window means: estimate {signed(dh_[w, k].mean())} N, "
                                 f"true {signed(df[w, k].mean())} N")
            ax.set_ylabel(f"$d_{{f{k + 1}}}$, {AXES[k]} [N]")
            headroom(ax, 0.45)
            ax.legend(loc="upper right", ncol=3, fontsize=7)
        axs[-1].set_xlabel("time t [s]")
        fig.suptitle(f"Fig. 6 — {FOCUS} disturbance force estimate $\\hat d_f$ and true "
                     f"{disturbance_label(tr)} (frame N){status_note(tr)}\n{self.where}",
                     fontsize=10)
        fig.tight_layout()
        self.save(fig, "fig6_dobibs_disturbance_estimate")

    # Fig. 7 --------------------------------------------------------------------------------
    def fig7(self, tr):
        plt = self.plt
        fig, ax = plt.subplots(figsize=(7.5, 3.8))
        t, eul = tr["time"], np.degrees(tr["state/euler"])
        mark_window(ax, self.window_start, self.t_end(tr))
        for k, (nm, sym) in enumerate((("roll", r"\phi"), ("pitch", r"\theta"), ("yaw", r"\psi"))):
            ax.plot(t, eul[:, k], color=AXIS_COLORS[k], lw=0.9, label=f"{nm} ${sym}$")
        ax.axhline(0, color="k", lw=0.6)
        time_axis(ax, self.t_first(tr), self.t_end(tr))
        ax.set_xlabel("time t [s]")
        ax.set_ylabel("Euler angle (ZYX) [deg]")
        headroom(ax, 0.12)
        ax.legend(loc="upper right", ncol=3)
        ax.set_title(f"Fig. 7 — {FOCUS} Euler angles of $R_{{NB}}${status_note(tr)}\n{self.where}")
        fig.tight_layout()
        self.save(fig, "fig7_dobibs_euler")

    # Fig. 8 --------------------------------------------------------------------------------
    def fig8(self, tr):
        plt = self.plt
        fig, axs = plt.subplots(3, 1, figsize=(9.0, 6.8), sharex=True)
        t = tr["time"]
        te = self.t_end(tr)
        cfg = tr.attrs.get("config_yaml", "")
        mass = dh.config_number(cfg, "vehicle", "mass")
        g = dh.config_number(cfg, "vehicle", "gravity")
        tmax = dh.config_number(cfg, "actuator", "max_rotor_thrust")
        sw = SMOOTH_S

        ax = axs[0]
        mark_window(ax, self.window_start, te)
        time_axis(ax, self.t_first(tr), te)
        ax.plot(t, tr["command/thrust"], color="k", lw=0.8, label="commanded thrust $u$")
        if mass and g:
            ax.axhline(mass * g, color="0.45", ls=":", lw=0.9, label=f"hover $mg$ = {mass * g:.2f} N")
        ax.set_ylabel("thrust $u$ [N]")
        if tmax:
            # The paper plots the normalised thrust (0.5 in hover): u / (4 T_max).
            full = 4 * tmax
            sec = ax.secondary_yaxis("right", functions=(lambda u: u / full, lambda v: v * full))
            sec.set_ylabel("normalised $u / (4T_{max})$", fontsize=8)
        ax.legend(loc="upper right", ncol=3)

        ax = axs[1]
        mark_window(ax, self.window_start, te, label=False)
        time_axis(ax, self.t_first(tr), te, label=False)
        tau = tr["command/torque"]
        tau_s = smooth(tau, t, sw)
        tt, lo_b, hi_b = envelope(t, tau, sw)
        for k, nm in enumerate(("roll", "pitch", "yaw")):
            ax.fill_between(tt, lo_b[:, k], hi_b[:, k], color=AXIS_COLORS[k], alpha=0.2, lw=0)
            ax.plot(t, tau_s[:, k], color=AXIS_COLORS[k], lw=1.1, label=rf"$\tau_{k + 1}$ ({nm})")
        ax.set_ylabel("torque $\\tau$ (body) [N m]")
        settle = t >= min(2.0, te / 4)
        if settle.sum() > 10:
            lo, hi = np.nanpercentile(tau[settle], [0.2, 99.8])
            peak = float(np.nanmax(np.abs(tau)))
            if np.isfinite([lo, hi]).all() and hi > lo and peak > 2 * max(abs(lo), abs(hi)):
                # A large start-up transient would flatten the rest: zoom on the flight, say so.
                pad = 0.15 * (hi - lo)
                ax.set_ylim(lo - pad, hi + pad)
                ax.text(0.005, 0.97, f"start-up transient clipped (peak |τ| = {peak:.2f} N m)",
                        transform=ax.transAxes, fontsize=7, va="top",
                        bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
        legend_right(ax, title=f"line: {sw:g} s moving mean\nband: min-max per {sw:g} s",
                     title_fontsize=7)

        ax = axs[2]
        mark_window(ax, self.window_start, te, label=False)
        time_axis(ax, self.t_first(tr), te, label=False)
        rot = tr["actuators/rotor_thrust"]
        rot_s = smooth(rot, t, sw)
        names = ("0 front-right", "1 rear-left", "2 front-left", "3 rear-right")
        colors = ("#9467bd", "#8c564b", "#e377c2", "#17becf")
        tt, lo_b, hi_b = envelope(t, rot, sw)
        for k in range(rot.shape[1]):
            ax.fill_between(tt, lo_b[:, k], hi_b[:, k], color=colors[k % 4], alpha=0.18, lw=0)
            ax.plot(t, rot_s[:, k], lw=1.0, color=colors[k % 4], label=f"rotor {names[k]}")
        if tmax:
            ax.axhline(tmax, color="k", ls="--", lw=0.7, label=f"limits 0 and\n$T_{{max}}$ = {tmax:g} N")
            ax.axhline(0, color="k", ls="--", lw=0.7)
        ax.set_ylabel("actual rotor thrust [N]")
        legend_right(ax, fontsize=7)
        ax.set_xlabel("time t [s]")
        fig.suptitle(f"Fig. 8 — {FOCUS} control inputs: commanded thrust and torques, actual rotor "
                     f"thrusts{status_note(tr)}\n{self.where}", fontsize=10)
        fig.tight_layout()
        self.save(fig, "fig8_dobibs_inputs")

    # What the controller saw (SITL replica traces) ---------------------------------------
    def fig_estimate(self, tr):
        if "loop/seen_position" not in tr:
            return False
        plt = self.plt
        t = tr["time"]
        p, pe, pd = tr["state/position"], tr["loop/seen_position"], tr["reference/position"]
        te = self.t_end(tr)
        win = (t >= self.window_start) & (t <= te)
        lag, rms_lag, rms0 = estimate_lag(t[win], pe[win], p[win])
        fig, axs = plt.subplots(3, 1, figsize=(9.0, 8.0), sharex=True)
        t0 = self.window_start
        show = (t >= t0) & (t <= min(te, t0 + 12.0))
        for k, ax in enumerate(axs[:2]):
            ax.plot(t[show], pd[show, k], "k--", lw=0.9, label="reference $p_d$")
            ax.plot(t[show], p[show, k], color=AXIS_COLORS[k], lw=1.2, label="truth $p$")
            ax.plot(t[show], pe[show, k], color="#ff7f0e", lw=1.0,
                    label="fed to the law $\\hat p$ (LPE)")
            ax.set_ylabel(f"{AXES[k]} [m]")
            legend_right(ax, fontsize=7)
        ax = axs[2]
        for k in range(3):
            ax.plot(t[show], pe[show, k] - p[show, k], color=AXIS_COLORS[k], lw=0.9,
                    label=f"$\\hat p - p$, {AXES[k]}")
        ax.axhline(0, color="k", lw=0.5)
        ax.set_ylabel("estimate − truth [m]")
        ax.set_xlabel("time t [s]")
        ax.text(0.005, 0.97,
                f"over [{t0:g}, {te:g}] s: the estimate lags the truth by {lag:.3f} s "
                f"(RMS of $\\hat p(t) - p(t - \\tau)$: {rms_lag * 100:.1f} cm at "
                f"$\\tau$ = {lag:.3f} s, {rms0 * 100:.1f} cm at 0)",
                transform=ax.transAxes, fontsize=8, va="top",
                bbox={"fc": "white", "ec": "none", "alpha": 0.8, "pad": 1})
        legend_right(ax, fontsize=7)
        fig.suptitle(f"{FOCUS}: the position the law was fed against the truth "
                     f"(first 12 s of the window){status_note(tr)}\n{self.where}", fontsize=10)
        fig.tight_layout()
        self.save(fig, "fig_estimate_lag")
        print(f"estimate lag {lag:.3f} s (rms {rms_lag:.4f} m at the lag, {rms0:.4f} m at 0)",
              file=sys.stderr)
        return True


def estimate_lag(t, est, truth, max_lag=0.5):
    """The shift tau in [-max_lag, max_lag] [s] (output-sample resolution) minimising the RMS of
    est(t) - truth(t - tau) over the samples where both are finite; positive: the estimate lags.
    Returns (tau, rms at tau, rms at 0)."""
    dt = float(np.median(np.diff(t)))
    k_max = int(round(max_lag / dt))
    best = (0.0, np.inf)
    rms0 = np.nan
    for k in range(-k_max, k_max + 1):
        if k >= 0:
            a, b = est[k:], truth[:len(truth) - k]
        else:
            a, b = est[:len(est) + k], truth[-k:]
        d = a - b
        d = d[np.isfinite(d).all(axis=1)]
        if len(d) == 0:
            continue
        rms = float(np.sqrt(np.mean(np.sum(d * d, axis=1))))
        if k == 0:
            rms0 = rms
        if rms < best[1]:
            best = (k * dt, rms)
    return best[0], best[1], rms0


def main():
    ap = argparse.ArgumentParser(
        description="Regenerate the paper's Figures 3-8 (PNG and PDF) from the traces of one seed "
                    "of a sweep (figures 5-8 show DOB-IBS).",
        epilog="Exit status: 0 on success, 2 on bad input.")
    ap.add_argument("sweep_dir", metavar="SWEEP_DIR", help="output directory of `dobibs-sim sweep`")
    ap.add_argument("-o", "--output", metavar="OUT_DIR",
                    help="directory for the figures (default: SWEEP_DIR/figures)")
    ap.add_argument("--seed", type=int, default=0, metavar="K",
                    help="seed index whose traces to plot (default: 0)")
    ap.add_argument("--scenario", metavar="NAME", help="sweep scenario (default: the first)")
    ap.add_argument("--grid", type=int, metavar="INDEX", help="grid point index (default: 0)")
    ap.add_argument("--window-start", type=float, metavar="T",
                    help="start of the steady-state window shaded in the time plots [s] "
                         "(default: metrics.window_start of the traces, else 20)")
    args = ap.parse_args()

    s = dobibs.load_sweep(args.sweep_dir)
    scenario = s.resolve_scenario(args.scenario)
    grid, label = s.resolve_grid(scenario, args.grid)
    paths = s.trace_paths(scenario, grid, args.seed)
    if not paths:
        raise dh.InputError(
            f"{args.sweep_dir}: no traces for scenario {scenario!r}, grid point {grid}, seed "
            f"index {args.seed} (the sweep keeps traces only with `traces: all` or "
            "`traces: {first: K}`, K > seed index)")
    traces = {name: dobibs.load_trace(p) for name, p in paths.items()}
    missing = [c for c in s.controllers() if c not in traces]
    if missing:
        print(f"note: no trace for {', '.join(missing)}; left out of figures 3-4", file=sys.stderr)

    window = args.window_start
    if window is None:
        found = [dh.config_number(tr.attrs.get("config_yaml", ""), "metrics", "window_start")
                 for tr in traces.values()]
        window = next((w for w in found if w is not None), 20.0)

    first = next(iter(traces.values()))
    where = (f"sweep {s.name}, scenario {scenario}" + ("" if label == "-" else f" ({label})")
             + f", seed index {args.seed} (seed {first.attrs.get('seed')})")
    out_dir = args.output or os.path.join(args.sweep_dir, "figures")
    plt = dh.pyplot()
    figs = Figures(plt, traces, out_dir, where, window)
    figs.fig3()
    figs.fig4()
    if FOCUS not in traces:
        for p in figs.written:
            print(f"wrote {p}", file=sys.stderr)
        raise dh.InputError(f"no {FOCUS} trace (have: {', '.join(traces)}); figures 5-8 not written")
    tr = traces[FOCUS]
    figs.fig5(tr)
    figs.fig6(tr)
    figs.fig7(tr)
    figs.fig8(tr)
    figs.fig_estimate(tr)
    for p in figs.written:
        print(p)
    return 0


if __name__ == "__main__":
    dh.run_main(main)
