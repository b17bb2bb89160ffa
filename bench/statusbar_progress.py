"""Reads the fill of Blender's status-bar progress bar from the X server, from outside Blender.

Run by bench/blender_bind_ui.py (system python3, no numpy; it needs only libX11):

    python3 bench/statusbar_progress.py OUT.txt [INTERVAL_S]

Every INTERVAL_S (default 0.1) it reads the bottom 20 pixel rows of the root window
(XGetImage: the framebuffer Xvfb shows, so what Blender last drew), finds the progress
bar's blue fill and the dark rest of the bar on the same row, and appends a line
`t fraction changed` to OUT.txt: t on the monotonic clock (time.perf_counter, the clock
Blender's Python reads too), fraction = fill / bar width ("-" when no fill is drawn: no job,
or 0 %), changed = 1 when the strip differs from the previous sample (Blender redrew it with
other contents). It runs until killed. Reading from another process keeps the measurement
out of Blender's main thread, whose responsiveness is what is measured.
"""
import ctypes
import sys
import time

ZPIXMAP = 2
ROWS = 20  # the status bar (the timeline's playhead, also blue, is just above it)


class XImage(ctypes.Structure):
    _fields_ = [("width", ctypes.c_int), ("height", ctypes.c_int), ("xoffset", ctypes.c_int),
                ("format", ctypes.c_int), ("data", ctypes.c_void_p),
                ("byte_order", ctypes.c_int), ("bitmap_unit", ctypes.c_int),
                ("bitmap_bit_order", ctypes.c_int), ("bitmap_pad", ctypes.c_int),
                ("depth", ctypes.c_int), ("bytes_per_line", ctypes.c_int),
                ("bits_per_pixel", ctypes.c_int)]


def is_blue(p):
    return p[2] > 150 and p[2] > p[0] + 60


def is_bar_background(p):
    return abs(p[0] - p[1]) < 4 and abs(p[1] - p[2]) < 4 and 28 <= p[0] <= 45


def row_fill(px):
    """(fill, bar width) in pixels on one row of (r, g, b) pixels, or None without a blue run
    followed by the bar's dark rest."""
    x = 0
    n = len(px)
    while x < n and not is_blue(px[x]):
        x += 1
    if x == n:
        return None
    start = x
    while x < n and (is_blue(px[x]) or px[x][2] > px[x][0] + 20):
        x += 1
    fill = x - start
    edge = 0
    while x < n and edge < 2 and not is_bar_background(px[x]):
        x += 1
        edge += 1
    rest = 0
    while x < n and is_bar_background(px[x]):
        x += 1
        rest += 1
    if rest == 0:
        return (fill, fill) if fill > 20 else None  # full
    return fill, fill + edge + rest


def strip_fraction(rows):
    """The fraction on the row where the bar is widest (the bar's text crosses the others)."""
    best = None
    for px in rows:
        r = row_fill(px)
        if r is not None and (best is None or r[1] > best[1]):
            best = r
    return None if best is None else best[0] / float(best[1])


def main():
    out = sys.argv[1]
    interval = float(sys.argv[2]) if len(sys.argv) > 2 else 0.1
    x11 = ctypes.CDLL("libX11.so.6")
    x11.XOpenDisplay.restype = ctypes.c_void_p
    x11.XDefaultRootWindow.restype = ctypes.c_ulong
    x11.XDefaultRootWindow.argtypes = [ctypes.c_void_p]
    x11.XDisplayWidth.argtypes = [ctypes.c_void_p, ctypes.c_int]
    x11.XDisplayHeight.argtypes = [ctypes.c_void_p, ctypes.c_int]
    x11.XGetImage.restype = ctypes.POINTER(XImage)
    x11.XGetImage.argtypes = [ctypes.c_void_p, ctypes.c_ulong, ctypes.c_int, ctypes.c_int,
                              ctypes.c_uint, ctypes.c_uint, ctypes.c_ulong, ctypes.c_int]
    x11.XFree.argtypes = [ctypes.c_void_p]
    dpy = x11.XOpenDisplay(None)
    if not dpy:
        raise SystemExit("statusbar_progress.py: cannot open the X display")
    root = x11.XDefaultRootWindow(dpy)
    w, h = x11.XDisplayWidth(dpy, 0), x11.XDisplayHeight(dpy, 0)
    prev = None
    with open(out, "w") as f:
        while True:
            t = time.perf_counter()
            img = x11.XGetImage(dpy, root, 0, h - ROWS, w, ROWS, ctypes.c_ulong(~0).value,
                                ZPIXMAP)
            if img:
                im = img.contents
                raw = ctypes.string_at(im.data, im.bytes_per_line * im.height)
                bpp = im.bits_per_pixel // 8
                rows = []
                for y in range(im.height):
                    line = raw[y * im.bytes_per_line:y * im.bytes_per_line + w * bpp]
                    # 32-bit TrueColor, little-endian: B, G, R, X
                    rows.append([(line[i + 2], line[i + 1], line[i]) for i in
                                 range(0, len(line), bpp)])
                x11.XFree(ctypes.c_void_p(im.data))
                x11.XFree(img)
                frac = strip_fraction(rows)
                changed = 1 if prev is not None and raw != prev else 0
                prev = raw
                f.write("%.4f %s %d\n" % (t, "-" if frac is None else "%.4f" % frac, changed))
                f.flush()
            time.sleep(max(0.0, interval - (time.perf_counter() - t)))


if __name__ == "__main__":
    main()
