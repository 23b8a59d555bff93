"""Watch a flight: the vehicle's body frame and rotors in 3-D over the reference and the flown
path, with the time, and optional panels (position error; the observer's d_hat against the true
disturbance d_f). Written as GIF (Pillow) or MP4 (ffmpeg) by matplotlib.

    tr = dobibs.run("configs/paper/dob_ibs.yaml", set={"duration": 20})
    dobibs.animate(tr, out="flight.gif")

The plot's axes are east, north and up (the simulator's N frame is north-east-down); the
vehicle is drawn enlarged (the factor is in the title) so that it can be seen over a path of
metres. Frames are sampled from the trace at a fixed rate: `fps` frames per video second,
`speed` simulated seconds per video second.
"""

import math

import numpy as np

from ._common import InputError

# Rotor positions in B (FRD) in units of the arm length L, in the trace's rotor order
# (docs/hdf5-layout.md: 0 front-right, 1 rear-left, 2 front-left, 3 rear-right; "x" frame).
_S = 1.0 / math.sqrt(2.0)
ROTORS_B = np.array([[_S, _S, 0.0], [-_S, -_S, 0.0], [_S, -_S, 0.0], [-_S, _S, 0.0]])
ROTOR_COLOR = "#e6007e"   # the rotor discs (a colour nothing else uses: the tests look for it)
ARM_COLOR = "#202020"
AXIS_COLORS = ("#d62728", "#2ca02c", "#1f77b4")  # b1, b2, b3
PANELS = ("error", "disturbance")


def _enu(p_ned):
    """Points in N (north, east, down) as plot coordinates (east, north, up)."""
    p = np.asarray(p_ned, dtype=float)
    return np.stack([p[..., 1], p[..., 0], -p[..., 2]], axis=-1)


def _rotation(q):
    """R_NB from the quaternion [w, x, y, z]."""
    w, x, y, z = q / np.linalg.norm(q)
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                     [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                     [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def _arm_length(trace):
    try:
        v = trace.config_value("vehicle.arm_length")
        return float(v) if v is not None else 0.165
    except (InputError, TypeError, ValueError):
        return 0.165


class _Scene:
    """The figure and the artists that change from frame to frame."""

    def __init__(self, trace, panels, vehicle_scale, dpi, figsize):
        import matplotlib  # noqa: PLC0415
        if matplotlib.get_backend().lower() not in ("agg", "module://matplotlib_inline.backend_inline"):
            matplotlib.use("Agg")
        import matplotlib.pyplot as plt  # noqa: PLC0415
        self.tr = trace
        self.t = trace.time
        self.p = trace["state/position"]
        self.q = trace["state/quaternion"]
        self.pd = trace["reference/position"]
        have_dhat = "controller/d_hat" in trace and "environment/disturbance" in trace
        self.panels = [x for x in panels if x != "disturbance" or have_dhat]
        flown, ref = _enu(self.p), _enu(self.pd)
        pts = np.concatenate([flown, ref])
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = float(max(np.max(hi - lo), 1.0))
        self.L = _arm_length(trace)
        self.scale = vehicle_scale or max(1.0, round(0.15 * span / self.L))
        n = len(self.panels)
        self.fig = plt.figure(figsize=figsize or ((10 if n else 7), 6), dpi=dpi)
        self.ax = self.fig.add_subplot(1, 2 if n else 1, 1, projection="3d") if n else \
            self.fig.add_subplot(1, 1, 1, projection="3d")
        ax = self.ax
        mid = (lo + hi) / 2
        half = span / 2 + self.scale * self.L * 1.5
        ax.set_xlim(mid[0] - half, mid[0] + half)
        ax.set_ylim(mid[1] - half, mid[1] + half)
        ax.set_zlim(mid[2] - half, mid[2] + half)
        ax.set_xlabel("east [m]")
        ax.set_ylabel("north [m]")
        ax.set_zlabel("up [m]")
        ax.view_init(elev=25, azim=-60)
        ax.plot(*ref.T, "--", color="#888888", lw=1, label="reference p_d")
        (self.path,) = ax.plot([], [], [], color="#1f77b4", lw=1.5, label="flown p")
        self.arms = [ax.plot([], [], [], color=ARM_COLOR, lw=2.5)[0] for _ in range(2)]
        self.discs = [ax.plot([], [], [], color=ROTOR_COLOR, lw=2)[0] for _ in range(4)]
        self.axes = [ax.plot([], [], [], color=c, lw=1.5)[0] for c in AXIS_COLORS]
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title(f"{trace.controller}: vehicle drawn x{self.scale:g} "
                     f"(b1 red, b2 green, b3 blue)", fontsize=9)
        self.clock = self.fig.text(0.02, 0.02, "", fontsize=11, family="monospace")
        self.cursors = []
        for i, name in enumerate(self.panels):
            pax = self.fig.add_subplot(n, 2, 2 * i + 2)
            if name == "error":
                e = np.linalg.norm(self.p - self.pd, axis=1)
                pax.plot(self.t, e, color="#1f77b4", lw=1)
                pax.set_ylabel("|p - p_d| [m]")
            else:
                dh, df = trace["controller/d_hat"], trace["environment/disturbance"]
                for k, c in enumerate(AXIS_COLORS):
                    pax.plot(self.t, df[:, k], color=c, lw=1, alpha=0.5)
                    pax.plot(self.t, dh[:, k], "--", color=c, lw=1)
                pax.set_ylabel("d_f (solid), d_hat (dashed) [N]")
            pax.set_xlim(self.t[0], self.t[-1])
            pax.grid(alpha=0.3)
            if i == n - 1:
                pax.set_xlabel("t [s]")
            self.cursors.append(pax.axvline(self.t[0], color="k", lw=0.8))
        self.fig.tight_layout()
        self._circle = np.stack([np.cos(np.linspace(0, 2 * np.pi, 25)),
                                 np.sin(np.linspace(0, 2 * np.pi, 25)),
                                 np.zeros(25)], axis=1) * 0.45

    def draw(self, t, vehicle=True):
        """Update the artists to time t (the last sample at or before it)."""
        i = self.tr.index_at(t)
        flown = _enu(self.p[: i + 1])
        self.path.set_data_3d(flown[:, 0], flown[:, 1], flown[:, 2])
        R = _rotation(self.q[i])  # noqa: N806 - R_NB
        k = self.scale * self.L
        c = self.p[i]
        rot = [c + k * (R @ r) for r in ROTORS_B]
        for arm, (a, b) in zip(self.arms, ((0, 1), (2, 3))):
            seg = _enu(np.array([rot[a], rot[b]]))
            arm.set_data_3d(*seg.T) if vehicle else arm.set_data_3d([], [], [])
        for disc, r in zip(self.discs, rot):
            ring = _enu(r + k * (self._circle @ R.T))
            disc.set_data_3d(*ring.T) if vehicle else disc.set_data_3d([], [], [])
        for j, line in enumerate(self.axes):
            seg = _enu(np.array([c, c + 1.5 * k * R[:, j]]))
            line.set_data_3d(*seg.T) if vehicle else line.set_data_3d([], [], [])
        self.clock.set_text(f"t = {self.t[i]:7.2f} s   |p - p_d| = "
                            f"{np.linalg.norm(self.p[i] - self.pd[i]):.3f} m")
        for cur in self.cursors:
            cur.set_xdata([self.t[i], self.t[i]])
        return [self.path, *self.arms, *self.discs, *self.axes, self.clock, *self.cursors]


def frame_times(trace, fps=15, speed=None, max_frames=400):
    """The times of the frames: every speed / fps simulated seconds from the first sample (speed
    None: the smallest whole number of simulated seconds per video second that keeps the
    animation within max_frames)."""
    t0, t1 = float(trace.time[0]), float(trace.time[-1])
    if speed is None:
        speed = max(1.0, math.ceil((t1 - t0) * fps / max_frames))
    if not (fps > 0 and speed > 0):
        raise ValueError(f"fps and speed must be positive, got fps={fps}, speed={speed}")
    return np.arange(t0, t1 + 1e-9, speed / fps)


def render_frame(trace, t, *, panels=PANELS, vehicle=True, vehicle_scale=None, dpi=80,
                 figsize=None):
    """One frame at time t as an RGB array (height, width, 3) of uint8."""
    import matplotlib.pyplot as plt  # noqa: PLC0415
    scene = _Scene(trace, panels, vehicle_scale, dpi, figsize)
    try:
        scene.draw(t, vehicle=vehicle)
        scene.fig.canvas.draw()
        return np.asarray(scene.fig.canvas.buffer_rgba())[..., :3].copy()
    finally:
        plt.close(scene.fig)


def animate(trace, out="flight.gif", *, fps=15, speed=None, panels=PANELS, vehicle_scale=None,
            dpi=80, figsize=None, max_frames=400):
    """Write an animation of `trace` (a Trace, or a trace file's path) to `out` (.gif with
    Pillow, .mp4 with ffmpeg); returns out. panels: any of "error", "disturbance" (d_hat against
    d_f, when the law logs d_hat)."""
    import matplotlib.animation as manimation  # noqa: PLC0415
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from .trace import Trace, load_trace  # noqa: PLC0415
    if not isinstance(trace, Trace):
        trace = load_trace(trace)
    out = str(out)
    bad = [p for p in panels if p not in PANELS]
    if bad:
        raise ValueError(f"panels: unknown {bad}, expected any of {list(PANELS)}")
    if out.endswith(".gif"):
        writer = manimation.PillowWriter(fps=fps)
    elif out.endswith(".mp4"):
        if not manimation.FFMpegWriter.isAvailable():
            raise InputError(f"{out}: MP4 needs ffmpeg (Debian: ffmpeg); write a .gif instead")
        writer = manimation.FFMpegWriter(fps=fps, codec="libx264", extra_args=["-pix_fmt", "yuv420p"])
    else:
        raise ValueError(f"out: expected a .gif or .mp4 file name, got {out!r}")
    times = frame_times(trace, fps, speed, max_frames)
    scene = _Scene(trace, panels, vehicle_scale, dpi, figsize)
    try:
        anim = manimation.FuncAnimation(scene.fig, scene.draw, frames=times, blit=False)
        anim.save(out, writer=writer)
    finally:
        plt.close(scene.fig)
    return out
