"""Plots `ccmt forward --format csv` curves (P(Top Event) against time) on a log scale as SVG.

Standard library only. Usage:
  python3 forward_plot.py OUT.svg LABEL=FILE.csv [LABEL=FILE.csv ...]
"""

import csv
import math
import sys

W, H = 720, 420
LEFT, RIGHT, TOP, BOTTOM = 70, 200, 20, 50
LO, HI = -9, 0  # decades
COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b"]
DASHES = ["", "6,3", "", "6,3", "2,2", "2,2"]


def series(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    event = [c for c in rows[0] if c not in ("k", "time")][0]
    return [(float(r["time"]), float(r[event])) for r in rows]


def main():
    out, specs = sys.argv[1], sys.argv[2:]
    curves = [(s.split("=", 1)[0], series(s.split("=", 1)[1])) for s in specs]
    t_max = max(t for _, pts in curves for t, _ in pts)
    px = lambda t: LEFT + (W - LEFT - RIGHT) * t / t_max
    py = lambda p: TOP + (H - TOP - BOTTOM) * (HI - max(math.log10(p), LO)) / (HI - LO)
    svg = [f'<svg xmlns="http://www.w3.org/2000/svg" width="{W}" height="{H}" font-family="sans-serif" font-size="12">',
           f'<rect width="{W}" height="{H}" fill="white"/>']
    for d in range(LO, HI + 1):
        y = py(10.0 ** d)
        svg.append(f'<line x1="{LEFT}" y1="{y:.1f}" x2="{W - RIGHT}" y2="{y:.1f}" stroke="#ddd"/>')
        svg.append(f'<text x="{LEFT - 6}" y="{y + 4:.1f}" text-anchor="end">1e{d}</text>')
    for t in range(0, int(t_max) + 1, 10):
        x = px(t)
        svg.append(f'<line x1="{x:.1f}" y1="{TOP}" x2="{x:.1f}" y2="{H - BOTTOM}" stroke="#eee"/>')
        svg.append(f'<text x="{x:.1f}" y="{H - BOTTOM + 16}" text-anchor="middle">{t}</text>')
    svg.append(f'<text x="{(LEFT + W - RIGHT) / 2}" y="{H - 12}" text-anchor="middle">time [s] (2/3 s per step)</text>')
    svg.append(f'<text x="16" y="{(TOP + H - BOTTOM) / 2}" transform="rotate(-90 16 {(TOP + H - BOTTOM) / 2})" text-anchor="middle">P(Collision by t)</text>')
    svg.append(f'<rect x="{LEFT}" y="{TOP}" width="{W - LEFT - RIGHT}" height="{H - TOP - BOTTOM}" fill="none" stroke="black"/>')
    for i, (label, pts) in enumerate(curves):
        shown = [(t, p) for t, p in pts if p > 0]
        path = " ".join(f"{px(t):.1f},{py(p):.1f}" for t, p in shown)
        svg.append(f'<polyline points="{path}" fill="none" stroke="{COLOURS[i % 6]}" stroke-width="2" stroke-dasharray="{DASHES[i % 6]}"/>')
        y = TOP + 16 + 18 * i
        svg.append(f'<line x1="{W - RIGHT + 10}" y1="{y - 4}" x2="{W - RIGHT + 34}" y2="{y - 4}" stroke="{COLOURS[i % 6]}" stroke-width="2" stroke-dasharray="{DASHES[i % 6]}"/>')
        svg.append(f'<text x="{W - RIGHT + 40}" y="{y}">{label}</text>')
    svg.append("</svg>")
    with open(out, "w") as f:
        f.write("\n".join(svg) + "\n")


if __name__ == "__main__":
    main()
