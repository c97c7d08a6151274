#!/usr/bin/python3
"""Pictures for docs/viewer.md (Debian's python3 with matplotlib, numpy and PIL).

  viewer.py model OUT.png                      the preview model: rays from an eye through the
                                               lens centres to the camera plane, and which
                                               view each lens shows for eyes at several
                                               distances (the paper display's numbers)
  viewer.py sweep OUT.png OUT.gif LABEL=PNG... preview PNGs side by side with their labels,
                                               and the same as an animated GIF (there and back)
  viewer.py quilt QUILT.png C R OUT.png        a quilt with each tile's view number
Run through tools/docs/viewer-pictures.sh, which renders the previews and the quilt first.
"""
import math
import sys
import numpy as np
import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
from PIL import Image, ImageDraw

# The paper display (docs/geometry.md): W = 0.3456 m, 48 lenses, 80 views, 40 degrees, D = 2 m.
W, LX, NX, D = 0.3456, 48, 80, 2.0
T = math.tan(math.radians(20))


def view_a(l, ex, ez, lx=LX, nx=NX, w=W, d=D):
    """src/viewer/preview.h: the continuous view column lens l shows to an eye at (ex, ez)."""
    cx = ((l + 0.5) / lx - 0.5) * w
    s = cx / d + (ex - cx) / ez
    return (s / T + 1) * nx / 2 - 0.5


def model(out):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.4), gridspec_kw={"width_ratios": [1.2, 1]})
    # (a) Top view, not to scale: 8 lenses, 9 views, D = 2 W; eyes at D and at D / 2.
    w, lx, nx, d = 1.0, 8, 9, 2.0
    half = d * T
    cams = [half * (2 * (a + 0.5) / nx - 1) for a in range(nx)]
    ax.plot([-w / 2, w / 2], [0, 0], color="k", lw=3)
    for l in range(lx + 1):
        ax.plot([-w / 2 + l * w / lx] * 2, [-0.04, 0.04], color="k", lw=1)
    ax.plot(cams, [d] * nx, "o", color="tab:blue", ms=5)
    ax.plot([-half, half], [d, d], color="tab:blue", lw=0.8)
    ax.text(half + 0.05, d, "viewpoints a = 0..%d\non Z = D" % (nx - 1), va="center", fontsize=9, color="tab:blue")
    ax.text(w / 2 + 0.05, -0.02, "lens array, Z = 0", va="center", fontsize=9)
    for (ex, ez, col, name) in ((cams[6], d, "tab:green", "eye at viewpoint 6 (Z = D):\nevery lens shows view 6"),
                                (0.05, d / 2, "tab:red", "eye at Z = D/2: each lens\nshows another view")):
        for l in range(lx):
            cx = -w / 2 + (l + 0.5) * w / lx
            s = cx / d + (ex - cx) / ez
            ax.plot([cx, s * d], [0, d], color=col, lw=0.8, alpha=0.8)
        ax.plot([ex], [ez], "*", color=col, ms=14)
        ax.text(ex + 0.07, ez - 0.05 if ez < d else ez + 0.12, name, color=col, fontsize=9, va="top" if ez < d else "bottom")
    ax.set_aspect("equal")
    ax.set_xlim(-1.25, 1.75)
    ax.set_ylim(-0.25, 2.6)
    ax.set_xlabel("X")
    ax.set_ylabel("Z (viewer side)")
    ax.set_title("(a) the ray from the eye through each lens centre picks the view", fontsize=10)
    # (b) The view column each lens shows, the paper display, eyes on the axis.
    ls = np.arange(LX)
    for ez, col in ((0.25, "tab:blue"), (0.5, "tab:red"), (1.0, "tab:orange"), (2.0, "tab:green"), (4.0, "tab:purple"), (8.0, "tab:brown")):
        a = np.array([view_a(l, 0.0, ez) for l in ls])
        inside = (a >= -0.5) & (a <= NX - 0.5)
        bx.plot(ls[inside], np.clip(a[inside], 0, NX - 1), "-", color=col, label="eye at Z = %g m" % ez)
    bx.axhspan(-0.5, NX - 0.5, color="0.93", zorder=0)
    bx.set_xlabel("lens column l (paper display: 48 lenses)")
    bx.set_ylabel("view column a that lens shows (80 views)")
    bx.set_title("(b) eye on the axis: nearer than D = 2 m the lenses on the right show\n"
                 "left views; farther, the order turns; beyond the grey band: black", fontsize=10)
    bx.legend(fontsize=8, loc="upper right")
    bx.set_ylim(-5, NX + 20)
    fig.tight_layout()
    fig.savefig(out, dpi=90)


def sweep(out_png, out_gif, items):
    frames, labels = [], []
    for item in items:
        label, path = item.rsplit("=", 1)
        frames.append(Image.open(path).convert("RGB"))
        labels.append(label)
    fw, fh = frames[0].size
    cols = min(len(frames), 5)
    rows = (len(frames) + cols - 1) // cols
    pad = 18
    strip = Image.new("RGB", (cols * (fw + 4), rows * (fh + pad + 4)), "white")
    draw = ImageDraw.Draw(strip)
    gif = []
    for i, (f, label) in enumerate(zip(frames, labels)):
        x, y = (i % cols) * (fw + 4), (i // cols) * (fh + pad + 4)
        draw.text((x + 2, y + 3), label, fill="black")
        strip.paste(f, (x, y + pad))
        g = Image.new("RGB", (fw, fh + pad), "white")
        ImageDraw.Draw(g).text((3, 3), label, fill="black")
        g.paste(f, (0, pad))
        gif.append(g)
    strip.save(out_png, optimize=True)
    loop = gif + gif[-2:0:-1]
    loop[0].save(out_gif, save_all=True, append_images=loop[1:], duration=180, loop=0, optimize=True)


def quilt(path, c, r, out):
    img = Image.open(path).convert("RGB")
    scale = min(1.0, 640 / img.size[0])
    img = img.resize((int(img.size[0] * scale), int(img.size[1] * scale)), Image.LANCZOS)
    draw = ImageDraw.Draw(img)
    tw, th = img.size[0] / c, img.size[1] / r
    for i in range(c * r):
        x, y = (i % c) * tw, (r - 1 - i // c) * th
        draw.rectangle([x, y, x + tw - 1, y + th - 1], outline="yellow")
        draw.rectangle([x + 2, y + 2, x + 24, y + 14], fill="black")
        draw.text((x + 4, y + 3), str(i), fill="yellow")
    img.save(out, optimize=True)


if __name__ == "__main__":
    what = sys.argv[1]
    if what == "model":
        model(sys.argv[2])
    elif what == "sweep":
        sweep(sys.argv[2], sys.argv[3], sys.argv[4:])
    elif what == "quilt":
        quilt(sys.argv[2], int(sys.argv[3]), int(sys.argv[4]), sys.argv[5])
    else:
        sys.exit(__doc__)
