"""How fast the synthetic rig films: frame sets per second, render + sensor + JPEG.

Renders N frame sets of the gloved hand (``handle_app.core.synth.motions`` and the
glove of ``handle_app.core.synth.glove`` where present, otherwise a representative
scene of 23 small spheres, 20 capsules and a box near 650 mm) through the three
cameras of the thesis rig, with sensor noise, the YUYV round trip and JPEG encoding.

    .venv/bin/python benchmarks/bench_render.py --frames 60 --workers 2
"""

from __future__ import annotations

import argparse
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

from handle_app.core.synth.render import SUPERSAMPLE, render_camera
from handle_app.core.synth.rig import CameraModel, thesis_rig
from handle_app.core.synth.scene import Box, Capsule, MarkerId, Scene, Sphere
from handle_app.core.synth.sensor import SensorModel, capture_bgr, encode_jpeg


def representative_scene(rng: np.random.Generator) -> Scene:
    """23 markers (6 mm, three 15 mm), 20 finger-like capsules and a palm box near 650 mm."""
    spheres = []
    for i in range(23):
        radius = 7.5 if i >= 20 else 3.0
        centre = np.array([rng.uniform(-90, 90), rng.uniform(-70, 70), rng.uniform(600, 700)])
        spheres.append(Sphere(centre, radius, np.array([0.8, 0.1, 0.1]), MarkerId("index", f"m{i}"), "red"))
    capsules = []
    for _ in range(20):
        p0 = np.array([rng.uniform(-90, 90), rng.uniform(-70, 70), rng.uniform(600, 700)])
        direction = rng.normal(size=3)
        capsules.append(Capsule(p0, p0 + 35.0 * direction / np.linalg.norm(direction), 7.0, np.full(3, 0.03)))
    palm = np.eye(4)
    palm[:3, 3] = (0.0, 0.0, 670.0)
    return Scene(spheres, capsules, [Box(palm, np.array([40.0, 45.0, 12.0]), np.full(3, 0.03))])


def glove_scenes(n: int) -> list[Scene] | None:
    """``n`` frame sets of the tip-to-tip motion, or None without the glove modules."""
    try:
        from handle_app.core.synth.motions import motion_frames  # noqa: PLC0415
    except ImportError:
        return None
    return [frame.scene() for frame in motion_frames("tip-to-tip", n)]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=60, help="frame sets to render")
    parser.add_argument("--supersample", type=int, default=SUPERSAMPLE)
    parser.add_argument("--workers", type=int, default=2, help="threads, one camera per task")
    parser.add_argument("--representative", action="store_true", help="do not use the glove modules")
    args = parser.parse_args()

    rig = thesis_rig()
    t0 = time.perf_counter()
    for camera in rig.cameras:  # the ray caches are built once per process
        camera.subsample_rays(args.supersample)
        camera.subsample_rays(1)
    print(f"ray caches: {time.perf_counter() - t0:.2f} s (once)")

    t0 = time.perf_counter()
    scenes = None if args.representative else glove_scenes(args.frames)
    source = "glove (tip-to-tip)"
    if scenes is None:
        rng = np.random.default_rng(0)
        scenes = [representative_scene(rng) for _ in range(args.frames)]
        source = "representative"
    scene_time = time.perf_counter() - t0
    counts = scenes[0]
    print(
        f"scene: {source}, {len(counts.spheres)} spheres, {len(counts.capsules)} capsules, "
        f"{len(counts.boxes)} boxes; built in {1e3 * scene_time / len(scenes):.1f} ms per frame set"
    )

    sensor = SensorModel()
    stages = {"render": 0.0, "sensor": 0.0, "jpeg": 0.0}

    def film(scene: Scene, camera: CameraModel, seed: int) -> tuple[int, dict[str, float]]:
        times: dict[str, float] = {}
        rng = np.random.default_rng(seed)
        clock = time.perf_counter()

        def lap(name: str) -> None:
            nonlocal clock
            now = time.perf_counter()
            times[name] = now - clock
            clock = now

        rendering = render_camera(scene, camera, supersample=args.supersample)
        lap("render")
        image = capture_bgr(rendering.image, sensor=sensor, rng=rng)
        lap("sensor")
        data = encode_jpeg(image, sensor.jpeg_quality)
        lap("jpeg")
        return len(data), times

    pool = ThreadPoolExecutor(args.workers) if args.workers > 1 else None
    film(scenes[0], rig.cameras[0], 0)  # warm-up
    t0 = time.perf_counter()
    n_bytes = 0
    for k, scene in enumerate(scenes):
        seeds = [3 * k + i for i in range(3)]
        if pool is not None:
            results = list(pool.map(film, [scene] * 3, rig.cameras, seeds))
        else:
            results = [film(scene, camera, seed) for camera, seed in zip(rig.cameras, seeds, strict=True)]
        for size, times in results:
            n_bytes += size
            for name, value in times.items():
                stages[name] += value
    elapsed = time.perf_counter() - t0
    if pool is not None:
        pool.shutdown()

    n = len(scenes)
    print(
        f"{n} frame sets ({3 * n} images, supersample {args.supersample}, {args.workers} worker(s)): "
        f"{elapsed:.2f} s, {n / elapsed:.2f} frame sets/s, mean JPEG {n_bytes / (3 * n) / 1024:.1f} KiB"
    )
    for name, value in stages.items():
        print(f"  {name:7s} {1e3 * value / (3 * n):6.1f} ms per image (summed over threads)")


if __name__ == "__main__":
    main()
