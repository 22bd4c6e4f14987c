#!/usr/bin/env python3
"""Fits the diffuse intensity model I = K * cos^n(alpha) * r^-p to the real UTM-30LX captures
(docs/simulator.md, "Intensity model"). Standard library only.

    scripts/fit-intensity.py [SHARED_DIR]      (default: ../shared beside the checkout)

Planar walls are found in each scan by split-and-merge line fits; alpha is the angle between a
beam and its wall's normal. Prints the fits and the per-wall residuals.
"""
import math
import os
import sys

ARES, AFRT = 1440, 540  # PP of both captures (UTM-30LX and UTM-30LX-EW)


def decode(chars):
    v = 0
    for c in chars:
        v = (v << 6) | (ord(c) - 0x30)
    return v


def raw_me_scan(path):
    """The ME scan of a plain SCIP byte file: [(range_mm, intensity)] per step, first echo."""
    text = open(path, 'rb').read().decode('latin1')
    for reply in text.split('\n\n'):
        lines = reply.split('\n')
        if lines[0].startswith('ME') and len(lines) > 3 and lines[1].startswith('99'):
            data = ''.join(l[:-1] for l in lines[3:] if l)  # drop each block's check character
            steps, i = [], 0
            while i < len(data):
                if data[i] == '&':  # a further echo of the step: not used
                    i += 7
                    continue
                steps.append((decode(data[i:i + 3]), decode(data[i + 3:i + 6])))
                i += 6
            return steps
    raise SystemExit(f'{path}: no ME scan')


def ubh_mean_scan(path):
    """The UrgBenri recording's scans averaged per step (a static scene: 52 scans)."""
    lines = open(path).read().split('\n')
    scans = [[tuple(map(int, p.split('|'))) for p in lines[i + 1].split(';') if p]
             for i, l in enumerate(lines) if l == '[scan]']
    n = len(scans)
    return [(round(sum(s[k][0] for s in scans) / n), sum(s[k][1] for s in scans) / n)
            for k in range(len(scans[0]))], n


def points(scan, first_step=0):
    out = []
    for i, (r, it) in enumerate(scan):
        a = (first_step + i - AFRT) * 2 * math.pi / ARES
        out.append((r / 1000.0, it, a, r / 1000.0 * math.cos(a), r / 1000.0 * math.sin(a)))
    return out


def line_fit(ps):
    n = len(ps)
    mx, my = sum(p[3] for p in ps) / n, sum(p[4] for p in ps) / n
    sxx = sum((p[3] - mx) ** 2 for p in ps)
    syy = sum((p[4] - my) ** 2 for p in ps)
    sxy = sum((p[3] - mx) * (p[4] - my) for p in ps)
    th = 0.5 * math.atan2(2 * sxy, sxx - syy)
    nx, ny = -math.sin(th), math.cos(th)
    rms = math.sqrt(sum(((p[3] - mx) * nx + (p[4] - my) * ny) ** 2 for p in ps) / n)
    return (nx, ny), rms


def walls(ps, min_points=15, tolerance=0.01):
    """Split-and-merge: runs of continuous ranges, split at the farthest point from the chord."""
    runs, cur = [], []
    for p in ps:
        if p[0] < 0.1 or p[1] <= 0:
            if cur:
                runs.append(cur)
            cur = []
            continue
        if cur and abs(p[0] - cur[-1][0]) > max(0.05, 0.05 * p[0]):
            runs.append(cur)
            cur = []
        cur.append(p)
    if cur:
        runs.append(cur)
    found = []

    def split(seg):
        if len(seg) < min_points:
            return
        a, b = seg[0], seg[-1]
        dx, dy = b[3] - a[3], b[4] - a[4]
        length = math.hypot(dx, dy) or 1e-9
        d = [abs((p[3] - a[3]) * dy - (p[4] - a[4]) * dx) / length for p in seg]
        k = max(range(len(seg)), key=lambda i: d[i])
        if d[k] > tolerance * max(1.0, a[0]):
            split(seg[:k])
            split(seg[k + 1:])
            return
        normal, rms = line_fit(seg)
        if rms < 0.004 + 0.002 * a[0]:
            found.append((seg, normal))

    for r in runs:
        split(r)
    return found


def samples(scan, min_range=0.3):
    """(wall, range, cos alpha, intensity) of the walls' inner points."""
    out = []
    for w, (seg, (nx, ny)) in enumerate(walls(points(scan))):
        for p in seg[2:-2]:
            c = abs(math.cos(p[2]) * nx + math.sin(p[2]) * ny)
            if p[0] >= min_range and c > 0.2:
                out.append((w, p[0], c, p[1]))
    return out


def lsq(x, y):
    k = len(x[0])
    m = [[sum(r[i] * r[j] for r in x) for j in range(k)] + [sum(r[i] * v for r, v in zip(x, y))]
         for i in range(k)]
    for c in range(k):
        piv = max(range(c, k), key=lambda r: abs(m[r][c]))
        m[c], m[piv] = m[piv], m[c]
        for r in range(k):
            if r != c:
                f = m[r][c] / m[c][c]
                m[r] = [a - f * b for a, b in zip(m[r], m[c])]
    beta = [m[i][k] / m[i][i] for i in range(k)]
    res = [v - sum(b * xi for b, xi in zip(beta, r)) for r, v in zip(x, y)]
    return beta, math.sqrt(sum(e * e for e in res) / len(res))


def report(name, rows):
    lr = [math.log(r[1]) for r in rows]
    lc = [math.log(r[2]) for r in rows]
    li = [math.log(r[3]) for r in rows]
    print(f'{name}: {len(rows)} points on {len(set(r[0] for r in rows))} walls, '
          f'r {min(r[1] for r in rows):.2f}-{max(r[1] for r in rows):.2f} m')
    (a, p, n), rms = lsq([[1, -x, c] for x, c in zip(lr, lc)], li)
    print(f'  free K, p, n:        K {math.exp(a):5.0f}  p {p:+.2f}  n {n:+.2f}  rms {rms:.3f} (log)')
    (a, p), rms = lsq([[1, -x] for x in lr], [v - 0.5 * c for v, c in zip(li, lc)])
    print(f'  n = 0.5, free p:     K {math.exp(a):5.0f}  p {p:+.2f}          rms {rms:.3f}')
    (a,), rms0 = lsq([[1] for _ in lr], [v - 0.5 * c for v, c in zip(li, lc)])
    print(f'  n = 0.5, p = 0:      K {math.exp(a):5.0f}                   rms {rms0:.3f}')
    (a2,), rms2 = lsq([[1] for _ in lr], [v - 0.5 * c + 2 * x for v, c, x in zip(li, lc, lr)])
    print(f'  n = 0.5, p = 2:      K {math.exp(a2):5.0f}                   rms {rms2:.3f}')
    ws = sorted(set(r[0] for r in rows))
    beta, rmsw = lsq([[1 if r[0] == w else 0 for w in ws] + [c] for r, c in zip(rows, lc)], li)
    print(f'  within walls (one level each): slope on log cos = n + p = {beta[-1]:+.2f}, rms {rmsw:.3f}')
    k = math.exp(a)
    print('  wall   points  r (m)  cos  I mean  model (n 0.5, p 0)  residual')
    for w in ws:
        v = [r for r in rows if r[0] == w]
        rm = sum(x[1] for x in v) / len(v)
        cm = sum(x[2] for x in v) / len(v)
        im = sum(x[3] for x in v) / len(v)
        model = k * cm ** 0.5
        print(f'  {w:4d} {len(v):8d} {rm:6.2f} {cm:5.2f} {im:7.0f} {model:12.0f} {100 * (im / model - 1):+12.0f} %')
    return k


def main():
    shared = sys.argv[1] if len(sys.argv) > 1 else os.path.join(
        os.path.dirname(os.path.abspath(__file__)), '..', '..', 'shared')
    raw = raw_me_scan(os.path.join(shared, 'captures/utm-30lx-session.raw'))
    k1 = report('utm-30lx-session.raw (UTM-30LX, 1 ME scan)', samples(raw))
    ubh, n = ubh_mean_scan(os.path.join(shared, 'captures/utm-30lx-ew-me-52scans.ubh'))
    k2 = report(f'utm-30lx-ew-me-52scans.ubh (UTM-30LX-EW, mean of {n} scans)', samples(ubh))
    print(f'wall level K (n 0.5, p 0): geometric mean of the two captures {math.sqrt(k1 * k2):.0f}')


if __name__ == '__main__':
    main()
