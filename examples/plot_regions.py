#!/usr/bin/env python3
"""Per-region IBS weights over time: loads a session, computes the feature of every 10th
frame and plots the weight of each body part (level 2: head, torso and the four limbs) with
the session's labelled segments shaded, into a PNG.

    python3 examples/plot_regions.py SESSION.bsn -o regions.png [--every 10] [--level 2]

Needs the bisector module (installed, or PYTHONPATH=build/python) and python3-matplotlib.
Make a session to try it on with `bisector synth --out clips --clips 3`."""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import bisector  # noqa: E402


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("session")
    ap.add_argument("-o", "--output", default="regions.png")
    ap.add_argument("--every", type=int, default=10, help="feature of every Nth frame")
    ap.add_argument("--level", type=int, default=2, help="body level 1..5 (2, 6, 14, 28, 38 regions)")
    a = ap.parse_args()

    s = bisector.open_session(a.session)
    frames = s.frames()[:: a.every]
    feats = [f for f in bisector.features(frames) if f.valid]  # parallel, GIL released
    if not feats:
        raise SystemExit(f"{a.session}: no frame has a valid feature")
    t0 = s.start_time
    t = np.array([f.time - t0 for f in feats])
    w = np.stack([f.V[a.level - 1] for f in feats])  # (frames, regions), weights sum to 1
    names = bisector.region_names(a.level)

    fig, ax = plt.subplots(figsize=(10, 4.5), dpi=100)
    ax.stackplot(t, w.T, labels=names, alpha=0.9)
    # The labelled segments: a bar above the plot each, and their bounds over it.
    for i, seg in enumerate(s.segments):
        a0, a1 = seg["start"] - t0, seg["end"] - t0
        y = 1.02 + 0.05 * (i % 2)
        ax.plot([a0, a1], [y, y], color="k", lw=3, clip_on=False, solid_capstyle="butt")
        ax.text(0.5 * (a0 + a1), y + 0.012, seg["label"], ha="center", fontsize=8)
        for x in (a0, a1):
            ax.axvline(x, color="k", lw=0.8, ls="--", alpha=0.6, zorder=3)
    ax.set_xlim(t[0], t[-1])
    ax.set_ylim(0, 1)
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"IBS weight, level {a.level}")
    ax.set_title(f"{s.metadata['object']}: body regions touching the IBS (every {a.every}th frame)", pad=30)
    ax.legend(loc="center left", bbox_to_anchor=(1.0, 0.5), fontsize=8)
    fig.tight_layout()
    fig.savefig(a.output)
    print(f"wrote {a.output}: {len(feats)} features of {len(frames)} frames, {len(names)} regions")


if __name__ == "__main__":
    main()
