#!/usr/bin/env python3
"""A wavefront peer of strata: every pixel as a tensor element, one bounce per step.

    wavefront.py SCENE.txt OUT.pfm OUT.json RENDERS WARMUP

SCENE.txt is `strata export`'s text (host/src/bench/peer_scene.rs). The stages are
strata's (SPEC Algorithm 3): primary rays, closest hit over all spheres (Ray Tracing Gems
ch. 7 roots, lower index wins a tie), shadow rays from SPEC's offset origin, Blinn-Phong
lighting, mirror rays that die at a miss or a matte sphere; each bounce's layer is kept
and the stack is unwound into the image. Arithmetic in float32.

Runs on PyTorch (CUDA when available, timed with CUDA events; STRATA_PEER_DEVICE=cpu
forces the CPU) and, where PyTorch is not installed, on NumPy (wall time only), so it can
be checked on a machine without a GPU. Writes the image as PFM and
{"device", "device_ms", "wall_ms"} as JSON.
"""

import json
import os
import struct
import sys
import time

try:
    import torch

    XP = "torch"
except ImportError:  # checked on CPU with NumPy where PyTorch is absent
    import numpy as np

    XP = "numpy"


def read_scene(path):
    with open(path) as f:
        lines = [l.split() for l in f.read().splitlines() if l.strip()]
    if lines[0] != ["strata-scene", "1"]:
        raise SystemExit(f"{path}: not a strata-scene 1 file")
    kv = {}
    i = 1
    while i < len(lines):
        key = lines[i][0]
        if key in ("lights", "spheres"):
            n = int(lines[i][1])
            kv[key] = [[float(x) for x in row] for row in lines[i + 1 : i + 1 + n]]
            i += 1 + n
        else:
            kv[key] = lines[i][1:]
            i += 1
    return kv


class Xp:
    """The few array operations the renderer needs, on torch or numpy."""

    def __init__(self, device):
        self.device = device

    def tensor(self, data):
        if XP == "torch":
            return torch.tensor(data, dtype=torch.float32, device=self.device)
        return np.asarray(data, dtype=np.float32)

    def zeros(self, shape):
        if XP == "torch":
            return torch.zeros(shape, dtype=torch.float32, device=self.device)
        return np.zeros(shape, dtype=np.float32)

    def arange(self, n):
        if XP == "torch":
            return torch.arange(n, device=self.device, dtype=torch.int64)
        return np.arange(n, dtype=np.int64)

    def full_int(self, n, v):
        if XP == "torch":
            return torch.full((n,), v, dtype=torch.int64, device=self.device)
        return np.full((n,), v, dtype=np.int64)

    def min_arg(self, t):
        """Minimum and its first index along the last axis."""
        if XP == "torch":
            v, i = t.min(-1)
            return v, i
        i = t.argmin(-1)
        return np.take_along_axis(t, i[:, None], -1)[:, 0], i

    def sqrt(self, x):
        return torch.sqrt(x) if XP == "torch" else np.sqrt(x)

    def where(self, c, a, b):
        return torch.where(c, a, b) if XP == "torch" else np.where(c, a, b)

    def pow(self, x, y):
        return torch.pow(x, y) if XP == "torch" else np.power(x, y)

    def stack(self, xs):
        return torch.stack(xs, -1) if XP == "torch" else np.stack(xs, -1)

    def to_host(self, x):
        return x.cpu().numpy() if XP == "torch" else x


def dot(a, b):
    return (a * b).sum(-1)


def normalize(v, xp):
    return v * (1.0 / xp.sqrt(dot(v, v)))[..., None]


def sphere_t(o, d, c, r, xp):
    """strata's intersect::sphere_t for every ray against one sphere; inf for a miss."""
    f = o - c
    b = dot(f, d)
    r2 = r * r
    perp = f - d * b[..., None]
    disc = r2 - dot(perp, perp)
    ok = disc >= 0.0
    root = xp.sqrt(xp.where(ok, disc, 0.0 * disc))
    q = xp.where(b >= 0.0, -(b + root), -(b - root))
    t0 = (dot(f, f) - r2) / q
    t1 = q
    lo = xp.where(t0 < t1, t0, t1)
    hi = xp.where(t0 < t1, t1, t0)
    inf = 0.0 * b + float("inf")
    t = xp.where(lo > 0.0, lo, xp.where(hi > 0.0, hi, inf))
    # q = 0 (a grazing ray from the surface) divides by zero: no hit, as in strata.
    return xp.where(ok & (q != 0.0), t, inf)


def offset_origin(p, n, xp):
    m = abs(p).max(-1)
    m = m.values if XP == "torch" else m
    eps = 1e-4 * xp.where(m > 1.0, m, 0.0 * m + 1.0)
    return p + n * eps[..., None]


def render(s, xp):
    W, H = int(s["image"][0]), int(s["image"][1])
    B = int(s["bounces"][0])
    cam = [float(x) for x in s["camera"]]
    origin, fwd, right, up = (xp.tensor(cam[i : i + 3]) for i in (0, 3, 6, 9))
    tan, aspect = cam[12], cam[13]
    background = xp.tensor([float(x) for x in s["background"]])
    ambient = xp.tensor([float(x) for x in s["ambient"]])
    spheres = s["spheres"]
    lights = s["lights"]
    P = W * H
    idx = xp.arange(P)
    px = (idx % W).float() if XP == "torch" else (idx % W).astype(np.float32)
    py = (idx // W).float() if XP == "torch" else (idx // W).astype(np.float32)
    sx = (2.0 * (px + 0.5) / W - 1.0) * aspect * tan
    sy = (1.0 - 2.0 * (py + 0.5) / H) * tan
    d = normalize(fwd + right * sx[:, None] + up * sy[:, None], xp)
    o = origin + 0.0 * d
    alive = d[:, 0] == d[:, 0]
    # Spheres in chunks, each tested against every ray at once as a (pixels, chunk)
    # array, the chunk kept small enough that the temporaries stay within memory.
    step = max(1, (1 << 24) // max(P, 1))
    chunks = [
        (j0, xp.tensor([q[0:3] for q in spheres[j0 : j0 + step]])[None, :, :],
         xp.tensor([q[3] for q in spheres[j0 : j0 + step]])[None, :])
        for j0 in range(0, len(spheres), step)
    ]
    lts = [(xp.tensor(l[0:3]), xp.tensor(l[3:6])) for l in lights]
    # per-sphere attributes, gathered per pixel by the index of its hit
    att = xp.tensor(spheres) if spheres else xp.zeros((1, 10))
    traced = 1 if all(q[7] == 0.0 for q in spheres) else B + 1
    layers = []
    for _ in range(traced):
        # intersect: closest hit; strict < keeps the lower index on a tie
        best = 0.0 * d[:, 0] + float("inf")
        which = xp.full_int(P, -1)
        for j0, c, r in chunks:
            t = sphere_t(o[:, None, :], d[:, None, :], c, r, xp)  # (P, chunk)
            tmin, jmin = xp.min_arg(t)  # the first of equal minima: the lower index
            closer = tmin < best
            best = xp.where(closer, tmin, best)
            which = xp.where(closer, jmin + j0, which)
        hit = alive & (which >= 0)
        safe = xp.where(hit, best, 0.0 * best)
        point = o + d * safe[:, None]
        # per-pixel sphere attributes (gathered)
        w = xp.where(hit, which, 0 * which)
        g = att[w]
        cen, rad, col = g[:, 0:3], g[:, 3], g[:, 4:7]
        alpha, spec, shin = g[:, 7], g[:, 8], g[:, 9]
        n = (point - cen) * (1.0 / rad)[:, None]
        n = xp.where((dot(n, d) > 0.0)[:, None], -n, n)
        from_ = offset_origin(point, n, xp)
        # shadows + lighting
        local = col * ambient
        v = -d
        for lp, lc in lts:
            to = lp - from_
            dist = xp.sqrt(dot(to, to))
            sd = to * (1.0 / dist)[:, None]
            blocked = dist != dist
            for _j0, c, r in chunks:
                t = sphere_t(from_[:, None, :], sd[:, None, :], c, r, xp)
                blocked = blocked | (t < dist[:, None]).any(-1)
            vis = (~blocked) & hit
            l = normalize(lp - point, xp)
            ndl = dot(n, l)
            diffuse = col * lc * xp.where(ndl > 0.0, ndl, 0.0 * ndl)[:, None]
            half = l + v
            hl = dot(half, half)
            hn = dot(n, half * (1.0 / xp.sqrt(xp.where(hl > 0.0, hl, 0.0 * hl + 1.0)))[:, None])
            lobe = xp.where(hn > 0.0, xp.pow(xp.where(hn > 0.0, hn, 0.0 * hn + 1.0), shin), 0.0 * hn)
            specular = lc * (spec * lobe)[:, None]
            specular = xp.where(((spec > 0.0) & (hl > 0.0))[:, None], specular, 0.0 * specular)
            local = xp.where(vis[:, None], local + diffuse + specular, local)
        rgb = xp.where(hit[:, None], local, xp.where(alive[:, None], background + 0.0 * local, 0.0 * local))
        a = xp.where(hit, alpha, 0.0 * alpha)
        layers.append((rgb, a))
        # reflect: dies at a miss or a matte sphere
        r = normalize(d - n * (2.0 * dot(d, n))[:, None], xp)
        alive = hit & (alpha > 0.0)
        d = xp.where(alive[:, None], r, d)
        o = xp.where(alive[:, None], from_, o)
    image = xp.zeros((P, 3))
    for rgb, a in reversed(layers):
        image = (1.0 - a)[:, None] * rgb + a[:, None] * image
    return xp.to_host(image), W, H


def write_pfm(path, image, W, H):
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        f.write(b"PF\n%d %d\n-1.0\n" % (W, H))
        rows = image.reshape(H, W, 3)
        for y in range(H - 1, -1, -1):
            f.write(struct.pack("<%df" % (W * 3), *rows[y].reshape(-1).tolist()))
    os.replace(tmp, path)


def main():
    if len(sys.argv) != 6:
        raise SystemExit("usage: wavefront.py SCENE.txt OUT.pfm OUT.json RENDERS WARMUP")
    scene_path, pfm, out_json, renders, warmup = sys.argv[1:]
    renders, warmup = int(renders), int(warmup)
    s = read_scene(scene_path)
    if XP == "torch":
        want = os.environ.get("STRATA_PEER_DEVICE")
        device = want or ("cuda" if torch.cuda.is_available() else "cpu")
        name = torch.cuda.get_device_name() if device.startswith("cuda") else "cpu"
        label = f"PyTorch {torch.__version__} on {name}"
    else:
        device, label = "cpu", f"NumPy {np.__version__} on cpu"
    xp = Xp(device)
    cuda = XP == "torch" and device.startswith("cuda")
    device_ms, wall_ms = [], []
    image = None
    for i in range(warmup + max(renders, 1)):
        if cuda:
            torch.cuda.synchronize()
            start, end = torch.cuda.Event(enable_timing=True), torch.cuda.Event(enable_timing=True)
            start.record()
        t0 = time.perf_counter()
        image, W, H = render(s, xp)  # to_host synchronises
        wall = (time.perf_counter() - t0) * 1e3
        if cuda:
            end.record()
            torch.cuda.synchronize()
        if i >= warmup and renders > 0:
            wall_ms.append(wall)
            if cuda:
                device_ms.append(start.elapsed_time(end))
    write_pfm(pfm, image, W, H)
    tmp = out_json + ".tmp"
    with open(tmp, "w") as f:
        json.dump({"device": label, "device_ms": device_ms, "wall_ms": wall_ms}, f)
    os.replace(tmp, out_json)


if __name__ == "__main__":
    main()
