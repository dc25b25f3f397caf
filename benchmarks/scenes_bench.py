"""Benchmark of the scenes stage: render states/s, encode images/s, time for the six scenes.

    PYTHONPATH=. .venv/bin/python benchmarks/scenes_bench.py [--threads 2] [--encode-n 96] [--full]

Renders every default MiniWorld scene (all states) and times it; times each encoder on
``--encode-n`` of the rendered views (``--full``: on all of them, efficientnet_lite0 only) and
prints the measured render time plus the measured or extrapolated encode time for the stage.
The resnet50 row uses a randomly initialised ResNet-50 (throughput only, not features).
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time

os.environ.setdefault("PYGLET_HEADLESS", "true")
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

import numpy as np  # noqa: E402
import torch  # noqa: E402

from pipeline.scenes.sources import miniworld as ms  # noqa: E402
from pipeline.scenes.encoders import ResNet50, get_encoder  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--encode-n", type=int, default=96)
    ap.add_argument("--size", type=int, default=224)
    ap.add_argument("--full", action="store_true")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    size = (args.size, args.size)

    print(f"render: image {size}, fov {ms.DEFAULT_FOV_DEG}, camera {ms.DEFAULT_CAM_HEIGHT} m")
    total_states, total_render, views = 0, 0.0, []
    for name, spec in ms.SCENE_SPECS.items():
        t0 = time.perf_counter()
        r = ms.enumerate_scene(spec, seed=0, image_size=size, name=name)
        wall = time.perf_counter() - t0
        total_states += r.num_states
        total_render += wall
        views.append(r.observation)
        print(f"  {name:15s} {r.num_states:4d} states  render {r.render_seconds:6.2f} s "
              f"({r.num_states / r.render_seconds:6.1f} states/s incl. env setup)  total {wall:6.2f} s")
    print(f"  all six: {total_states} states in {total_render:.1f} s = {total_states / total_render:.1f} states/s")
    allv = np.concatenate(views)

    with tempfile.TemporaryDirectory() as tmp:
        path = os.path.join(tmp, "r50.pth")
        torch.save(ResNet50().state_dict(), path)
        encoders = {
            "efficientnet_lite0": get_encoder("efficientnet_lite0"),
            "resnet50 (random weights)": get_encoder("resnet50", weights=path, weights_origin="random"),
            "random_cnn": get_encoder("random_cnn", dim=64),
        }
        rates = {}
        for label, enc in encoders.items():
            n = len(allv) if (args.full and label == "efficientnet_lite0") else min(args.encode_n, len(allv))
            enc.encode(allv[:8], batch_size=8)  # warm-up
            t0 = time.perf_counter()
            enc.encode(allv[:n], batch_size=32)
            dt = time.perf_counter() - t0
            rates[label] = n / dt
            print(f"encode {label:26s} {n:5d} images in {dt:6.1f} s = {n / dt:6.1f} images/s "
                  f"({args.threads} threads)")
    enc_eff = total_states / rates["efficientnet_lite0"]
    print(f"stage estimate (render measured + efficientnet_lite0 encode "
          f"{'measured' if args.full else 'extrapolated'}): {total_render:.0f} s + {enc_eff:.0f} s "
          f"= {(total_render + enc_eff) / 60:.1f} min (excluding the N x N distances and HDF5 writes)")


if __name__ == "__main__":
    main()
