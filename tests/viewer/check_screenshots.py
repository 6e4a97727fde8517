#!/usr/bin/env python3
"""Checks two screenshots of the `swarmcap view` page (view_browser_test.sh).

Each must show a rendered scene, not a blank or failed page: many distinct
colours, a good share of pixels away from the page's background, the
estimate's colour (the skeleton is drawn) and the timeline's lost (red) and
uncertain (amber) marks; and the two frames must differ in the 3-D view.
"""
import sys

from PIL import Image, ImageChops

BACKGROUND = (0x1D, 0x20, 0x26)   # page.html / app.js scene background
ESTIMATE = (0xFF, 0x5A, 0x3C)     # app.js COLOURS.estimate (lit: shades of it)
LOST = (0xFF, 0x40, 0x40)
UNCERTAIN = (0xFF, 0xB0, 0x20)


def near(p, q, tol):
    return all(abs(a - b) <= tol for a, b in zip(p, q))


def check(path):
    img = Image.open(path).convert("RGB")
    w, h = img.size
    px = list(img.getdata())
    colours = len(set(px))
    off_background = sum(1 for p in px if not near(p, BACKGROUND, 12)) / len(px)
    # Lit estimate: red dominant, clearly more than green and blue.
    estimate = sum(1 for (r, g, b) in px if r > 120 and r > 1.6 * g and r > 1.6 * b)
    bottom = img.crop((0, int(h * 0.8), w, h))
    lost = sum(1 for p in bottom.getdata() if near(p, LOST, 10))
    uncertain = sum(1 for p in bottom.getdata() if near(p, UNCERTAIN, 10))
    print(f"{path}: {w}x{h}, {colours} colours, {100 * off_background:.1f}% off background, "
          f"{estimate} estimate pixels, timeline marks: {lost} lost, {uncertain} uncertain")
    ok = True
    for cond, what in [(colours >= 200, "too few colours: blank or failed page"),
                       (off_background >= 0.05, "almost all background: nothing drawn"),
                       (estimate >= 200, "the estimated skeleton is not drawn"),
                       (lost >= 10, "no lost frame marked on the timeline"),
                       (uncertain >= 10, "no uncertain frame marked on the timeline")]:
        if not cond:
            print(f"  FAIL: {what}")
            ok = False
    return img, ok


def main():
    if len(sys.argv) != 3:
        sys.exit("usage: check_screenshots.py A.png B.png")
    a, ok_a = check(sys.argv[1])
    b, ok_b = check(sys.argv[2])
    ok = ok_a and ok_b
    if a.size != b.size:
        print("FAIL: the screenshots differ in size")
        sys.exit(1)
    w, h = a.size
    # The 3-D view only (above the control bar): the frames must differ.
    diff = ImageChops.difference(a.crop((0, 0, w, int(h * 0.8))), b.crop((0, 0, w, int(h * 0.8))))
    changed = sum(1 for p in diff.getdata() if max(p) > 24)
    share = changed / (w * int(h * 0.8))
    print(f"frames differ in {changed} pixels ({100 * share:.2f}% of the 3-D view)")
    if share < 0.002:
        print("FAIL: the two frames look the same")
        ok = False
    sys.exit(0 if ok else 1)


if __name__ == "__main__":
    main()
