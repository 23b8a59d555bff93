#!/usr/bin/python3
"""dobibs.animate draws the flight: a frame is not blank and shows the vehicle where it flies.

usage: python_animate.py REPO_ROOT

Renders the frame at t = 6 s of a short DOB-IBS run with and without the vehicle: with it, the
rotor discs' colour (used by nothing else) covers a patch of pixels, and the patch is where the
vehicle's position projects on the 3-D axes; without it, that colour is absent. Then writes a
GIF through Pillow and checks its frames differ (the vehicle moves).
"""

import os
import shutil
import sys
import tempfile

import numpy as np

sys.dont_write_bytecode = True


def main():
    if len(sys.argv) != 2:
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    repo = os.path.abspath(sys.argv[1])
    sys.path.insert(0, os.path.join(repo, "python"))
    import dobibs  # noqa: PLC0415
    from dobibs import animation  # noqa: PLC0415
    tr = dobibs.run(os.path.join(repo, "configs", "paper", "dob_ibs.yaml"), seed=2,
                    set={"duration": 8, "metrics.window_start": 1})
    rgb = np.array([int(animation.ROTOR_COLOR[i:i + 2], 16) for i in (1, 3, 5)])

    def rotor_pixels(img):
        return np.argwhere(np.abs(img.astype(int) - rgb).sum(axis=2) < 60)

    with_v = dobibs.render_frame(tr, 6.0, panels=())
    without = dobibs.render_frame(tr, 6.0, panels=(), vehicle=False)
    assert with_v.shape == without.shape and with_v.ndim == 3
    lo, hi = int(with_v.min()), int(with_v.max())
    assert hi - lo > 150, f"blank frame ({lo}..{hi})"
    px, none = rotor_pixels(with_v), rotor_pixels(without)
    assert len(px) > 50, f"the rotors cover {len(px)} pixels"
    assert len(none) == 0, f"{len(none)} rotor-coloured pixels without the vehicle"
    # The rotors are drawn around the vehicle's position: its projection is inside the patch's
    # bounding box (grown by a few pixels).
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from mpl_toolkits.mplot3d import proj3d  # noqa: PLC0415
    scene = animation._Scene(tr, (), None, 80, None)  # noqa: SLF001 - the same figure set-up
    scene.draw(6.0)
    scene.fig.canvas.draw()
    e, n, u = animation._enu(tr["state/position"][tr.index_at(6.0)])  # noqa: SLF001
    x2, y2, _ = proj3d.proj_transform(e, n, u, scene.ax.get_proj())
    xp, yp = scene.ax.transData.transform((x2, y2))
    h = with_v.shape[0]
    row, col = h - yp, xp
    plt.close(scene.fig)
    (r0, c0), (r1, c1) = px.min(axis=0), px.max(axis=0)
    assert r0 - 5 <= row <= r1 + 5 and c0 - 5 <= col <= c1 + 5, \
        f"vehicle at pixel ({row:.0f}, {col:.0f}), rotors in rows {r0}..{r1}, cols {c0}..{c1}"
    work = tempfile.mkdtemp(prefix="dobibs-anim-")
    try:
        from PIL import Image  # noqa: PLC0415
        out = dobibs.animate(tr, os.path.join(work, "f.gif"), fps=4, speed=2)
        with Image.open(out) as im:
            assert im.n_frames == len(animation.frame_times(tr, 4, 2)) and im.n_frames >= 8
            frames = []
            for k in (1, im.n_frames - 1):
                im.seek(k)
                frames.append(np.asarray(im.convert("RGB")))
            assert np.abs(frames[0].astype(int) - frames[1]).sum() > 0, "frames identical"
        try:
            dobibs.animate(tr, os.path.join(work, "f.png"))
        except ValueError as e:
            assert ".gif or .mp4" in str(e)
        else:
            raise AssertionError("f.png accepted")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"ok: frame {with_v.shape}, rotors {len(px)} px around the vehicle; GIF frames differ")
    return 0


if __name__ == "__main__":
    sys.exit(main())
