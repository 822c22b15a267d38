"""scanshade against Mesa's software OpenGL, side by side in one run.

    python benchmarks/bench_opengl.py [--frames 50] [--rounds 3] [--goal] [--busy N] [--samples 4] [--json results.json]

For each case (a scene at a size) it times, as the median of --frames
frames after a warm-up:
- scanshade gouraud and phong, in a process of its own (kernels compiled
  and cached before timing; the frame includes geometry, raster and
  shading, and ends in a float32 RGB image; like OpenGL's framebuffer, one
  output array is drawn into frame after frame, render(..., out=));
- Mesa's llvmpipe with 1 and 2 threads (LP_NUM_THREADS) and softpipe
  (GALLIUM_DRIVER=softpipe), each in a process of its own, drawing the
  same mesh arrays from vertex buffer objects with fixed-function lighting
  (GL_SMOOTH, the equivalent of gouraud): glClear, one glDrawElements per
  object, glFinish.
Each configuration is a worker process that stays up for the whole run.
A round times every case in every configuration, one case after another,
the configurations of a case back to back, so the times that make a
ratio are taken seconds apart: a shared host's speed drifts by tens of
percent over minutes. Each time reported is the median over the rounds,
each ratio the median of the rounds' own ratios. --goal runs only the
three cases the speed goals name (teapot at 640x480 and 1920x1080, the
200k-triangle sphere). It prints a Markdown table with the ratios
scanshade / llvmpipe (2 threads). --busy N keeps N other processes
spinning on the CPU the whole time, a shared machine made repeatable:
with 2 cores and --busy 1, every frame shares a core with another job.
--samples 4 times both renderers multisampled: scanshade with [render]
samples = 4, Mesa drawing into a 4-sample framebuffer object (RGBA8 and a
24-bit depth, as its window buffer) resolved into the window buffer by
glBlitFramebuffer within each frame.
Needs libosmesa6 and libglu1-mesa (Debian) and PyOpenGL (the `reference` extra).
"""

from __future__ import annotations

import argparse
import ctypes
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests" / "reference"))

SPHERE_200K = {
    "render": {"width": 1920, "height": 1080},
    "camera": {"eye": [0.0, 0.0, 3.2]},
    "light": [{"position": [1.0, 1.0, 2.0, 0.0]},
              {"position": [-2.0, 1.0, 2.0, 1.0], "diffuse": [0.3, 0.3, 0.6], "specular": [0.5, 0.5, 0.5]}],
    "object": [{"mesh": {"primitive": "sphere", "slices": 448, "stacks": 224}, "material": "chrome"}],
}
SCENES = ("teapot", "diffuse_spheres", "specular_grid", "two_lights", "desk_lamp")
CASES = [(name, size) for name in SCENES for size in ((640, 480), (1920, 1080))]
CASES.append(("sphere 200k, 2 lights", (1920, 1080)))
GOAL_CASES = [("teapot", (640, 480)), ("teapot", (1920, 1080)), ("sphere 200k, 2 lights", (1920, 1080))]


def load_case(name):
    import scanshade
    from scanshade.scene.load import scene_from_dict

    if name in SCENES:
        return without_effects(scanshade.load_scene(ROOT / "scenes" / f"{name}.toml"))
    return scene_from_dict(SPHERE_200K, "sphere_200k.toml", ROOT)


def without_effects(scene):
    """Fixed-function lighting only, as the OpenGL side draws it: no shadows, textures or blending."""
    import dataclasses

    objects = tuple(dataclasses.replace(o, texture="", material=dataclasses.replace(o.material, alpha=1.0))
                    for o in scene.objects)
    return dataclasses.replace(scene, objects=objects, render=dataclasses.replace(scene.render, shadows=False))


def median_ms(draw, frames):
    draw()
    draw()
    times = []
    for _ in range(frames):
        t = time.perf_counter()
        draw()
        times.append(time.perf_counter() - t)
    return float(np.median(times) * 1e3)


SAMPLES = int(os.environ.get("BENCH_SAMPLES", "1"))   # the workers' sample count (main() sets it)


def scanshade_timer():
    """time(case, frames) -> {key: ms}: scanshade's gouraud and phong frames of a case."""
    import dataclasses

    import scanshade

    def time_case(case, frames):
        name, size = case
        scene = load_case(name)
        image = np.empty((size[1], size[0], 3), np.float32)
        out = {}
        for mode in ("gouraud", "phong"):
            s = dataclasses.replace(scene, render=dataclasses.replace(scene.render, shading=mode, samples=SAMPLES,
                                                                        width=size[0], height=size[1]))
            out[f"{name} {size[0]}x{size[1]} {mode}"] = median_ms(lambda: scanshade.render(s, out=image), frames)
        return out

    return time_case


def mesa_timer():
    """time(case, frames) -> {key: ms}, in a worker whose environment chose the Mesa driver and threads;
    each case keeps its OpenGL context, made current again before it is timed."""
    import gl_reference as ref

    problem = ref.unavailable()
    if problem:
        raise SystemExit(f"OpenGL reference unavailable: {problem}")
    GL, GLU, osmesa = ref._gl
    frames_of = {}

    def time_case(case, frames):
        name, size = case
        if case not in frames_of:
            frames_of[case] = _mesa_frame(GL, GLU, osmesa, load_case(name), size)
        frame = frames_of[case]
        frame.make_current()
        return {f"{name} {size[0]}x{size[1]} gouraud": median_ms(frame, frames)}

    return time_case


def _mesa_frame(GL, GLU, osmesa, scene, size):
    import gl_reference as ref
    from scanshade.assets import object_mesh

    width, height = size
    buffer = np.zeros((height, width, 4), np.uint8)
    ctx = osmesa.OSMesaCreateContextExt(osmesa.OSMESA_RGBA, 24, 0, 0, None)
    osmesa.OSMesaMakeCurrent(ctx, buffer, GL.GL_UNSIGNED_BYTE, width, height)
    GL.glViewport(0, 0, width, height)
    multisample = _multisample_framebuffer(GL, width, height) if SAMPLES > 1 else None
    GL.glEnable(GL.GL_DEPTH_TEST)
    GL.glClearColor(*[float(c) for c in scene.render.background], 0.0)
    GL.glMatrixMode(GL.GL_PROJECTION)
    cam = scene.camera
    if cam.projection == "ortho":
        GL.glOrtho(*[float(x) for x in cam.ortho], float(cam.near), float(cam.far))
    else:
        GLU.gluPerspective(float(cam.fov_y), width / height, float(cam.near), float(cam.far))
    GL.glMatrixMode(GL.GL_MODELVIEW)
    for i, light in enumerate(scene.lights):
        if light.space == "eye":
            ref._set_light(GL, i, light)
    GLU.gluLookAt(*[float(x) for x in (*cam.eye, *cam.target, *cam.up)])
    for i, light in enumerate(scene.lights):
        if light.space == "world":
            ref._set_light(GL, i, light)
    GL.glLightModelfv(GL.GL_LIGHT_MODEL_AMBIENT, ref._rgba(scene.light_model.ambient))
    GL.glLightModeli(GL.GL_LIGHT_MODEL_LOCAL_VIEWER, int(scene.light_model.local_viewer))
    GL.glLightModeli(GL.GL_LIGHT_MODEL_TWO_SIDE, int(scene.light_model.two_side))
    GL.glEnable(GL.GL_LIGHTING)
    GL.glEnable(GL.GL_NORMALIZE)
    GL.glShadeModel(GL.GL_SMOOTH)
    draws = []
    for index, obj in enumerate(scene.objects):
        mesh = object_mesh(obj, index, scene)
        vbo, ibo = GL.glGenBuffers(2)
        interleaved = np.ascontiguousarray(np.hstack((mesh.positions, mesh.normals)), dtype=np.float32)
        GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
        GL.glBufferData(GL.GL_ARRAY_BUFFER, interleaved.nbytes, interleaved, GL.GL_STATIC_DRAW)
        faces = np.ascontiguousarray(mesh.faces, dtype=np.uint32)
        GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, ibo)
        GL.glBufferData(GL.GL_ELEMENT_ARRAY_BUFFER, faces.nbytes, faces, GL.GL_STATIC_DRAW)
        draws.append((obj, vbo, ibo, faces.size))

    def frame():
        if multisample is not None:
            GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, multisample)
        GL.glClear(GL.GL_COLOR_BUFFER_BIT | GL.GL_DEPTH_BUFFER_BIT)
        for obj, vbo, ibo, count in draws:
            GL.glPushMatrix()
            ref._model_transform(GL, obj)
            ref._set_material(GL, GL.GL_FRONT_AND_BACK, obj.material)
            GL.glBindBuffer(GL.GL_ARRAY_BUFFER, vbo)
            GL.glBindBuffer(GL.GL_ELEMENT_ARRAY_BUFFER, ibo)
            GL.glEnableClientState(GL.GL_VERTEX_ARRAY)
            GL.glEnableClientState(GL.GL_NORMAL_ARRAY)
            GL.glVertexPointer(3, GL.GL_FLOAT, 24, None)
            GL.glNormalPointer(GL.GL_FLOAT, 24, ctypes.c_void_p(12))
            GL.glDrawElements(GL.GL_TRIANGLES, count, GL.GL_UNSIGNED_INT, None)
            GL.glPopMatrix()
        if multisample is not None:   # the resolve, into the window buffer
            GL.glBindFramebuffer(GL.GL_READ_FRAMEBUFFER, multisample)
            GL.glBindFramebuffer(GL.GL_DRAW_FRAMEBUFFER, 0)
            GL.glBlitFramebuffer(0, 0, width, height, 0, 0, width, height, GL.GL_COLOR_BUFFER_BIT, GL.GL_NEAREST)
        GL.glFinish()

    frame.keep_alive = (buffer, ctx)   # OSMesa draws into `buffer` through a raw pointer
    frame.make_current = lambda: osmesa.OSMesaMakeCurrent(ctx, buffer, GL.GL_UNSIGNED_BYTE, width, height)
    return frame


def _multisample_framebuffer(GL, width, height):
    fbo = GL.glGenFramebuffers(1)
    GL.glBindFramebuffer(GL.GL_FRAMEBUFFER, fbo)
    for storage, attachment in ((GL.GL_RGBA8, GL.GL_COLOR_ATTACHMENT0), (GL.GL_DEPTH_COMPONENT24, GL.GL_DEPTH_ATTACHMENT)):
        rb = GL.glGenRenderbuffers(1)
        GL.glBindRenderbuffer(GL.GL_RENDERBUFFER, rb)
        GL.glRenderbufferStorageMultisample(GL.GL_RENDERBUFFER, SAMPLES, storage, width, height)
        GL.glFramebufferRenderbuffer(GL.GL_FRAMEBUFFER, attachment, GL.GL_RENDERBUFFER, rb)
    if GL.glCheckFramebufferStatus(GL.GL_FRAMEBUFFER) != GL.GL_FRAMEBUFFER_COMPLETE:
        raise SystemExit(f"no complete {SAMPLES}-sample framebuffer")
    return fbo


CONFIGS = {
    "scanshade": {},
    "llvmpipe 1 thread": {"PYOPENGL_PLATFORM": "osmesa", "LP_NUM_THREADS": "1"},
    "llvmpipe 2 threads": {"PYOPENGL_PLATFORM": "osmesa", "LP_NUM_THREADS": "2"},
    "softpipe": {"PYOPENGL_PLATFORM": "osmesa", "GALLIUM_DRIVER": "softpipe"},
}
MESA_CONFIGS = [c for c in CONFIGS if c != "scanshade"]
class Worker:
    """A configuration's process (its environment chooses the Mesa driver), timing one case per request."""

    def __init__(self, config, goal):
        env = dict(os.environ, **CONFIGS[config])
        command = [sys.executable, __file__, "--worker", config] + (["--goal"] if goal else [])
        self.log = tempfile.TemporaryFile("w+")     # a pipe left unread could fill and stall the worker
        self.process = subprocess.Popen(command, env=env, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                        stderr=self.log, text=True)
        self.error = None

    def time(self, case_index, frames):
        if self.error is None:
            try:
                self.process.stdin.write(json.dumps([case_index, frames]) + "\n")
                self.process.stdin.flush()
                line = self.process.stdout.readline()
                if not line:
                    raise OSError("the worker stopped")
                return json.loads(line)
            except (OSError, ValueError):
                self.process.kill()
                self.process.wait()
                self.log.seek(0)
                lines = self.log.read().strip().splitlines()
                self.error = lines[-1] if lines else "failed"
        return {"error": self.error}

    def close(self):
        if self.process.poll() is None:
            self.process.stdin.close()
            self.process.wait()
        self.log.close()


def serve(config, cases):
    """The worker's side: a case index and a frame count per line in, that case's times out."""
    time_case = scanshade_timer() if config == "scanshade" else mesa_timer()
    for line in sys.stdin:
        case_index, frames = json.loads(line)
        print(json.dumps(time_case(cases[case_index], frames)), flush=True)


def run_rounds(frames, rounds, cases, goal, busy=0):
    """Each round, every case in every configuration, a case's configurations back to back; per key,
    the median over the rounds, and each ratio the median of the rounds' ratios."""
    spinners = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(busy)]
    workers = {config: Worker(config, goal) for config in CONFIGS}
    runs = {config: [{} for _ in range(rounds)] for config in CONFIGS}
    try:
        for r in range(rounds):
            for index in range(len(cases)):
                for config, worker in workers.items():
                    runs[config][r].update(worker.time(index, frames))
    finally:
        for worker in workers.values():
            worker.close()
        for spinner in spinners:
            spinner.kill()
            spinner.wait()
    results = {}
    for config, found in runs.items():
        good = [r for r in found if "error" not in r]
        results[config] = ({key: float(np.median([r[key] for r in good])) for key in good[0]} if good
                           else {"error": found[0]["error"]})
    results["ratios"] = round_ratios(runs, cases)
    return results


def round_ratios(runs, cases):
    """Per case, scanshade's gouraud and phong over llvmpipe's gouraud (2 threads), the median of the
    rounds' ratios."""
    ratios = {}
    for name, size in cases:
        key = f"{name} {size[0]}x{size[1]}"
        for mode in ("gouraud", "phong"):
            found = [ours[f"{key} {mode}"] / ref[f"{key} gouraud"]
                     for ours, ref in zip(runs["scanshade"], runs["llvmpipe 2 threads"])
                     if f"{key} {mode}" in ours and f"{key} gouraud" in ref]
            if found:
                ratios[f"{key} {mode}"] = float(np.median(found))
    return ratios


def machine():
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    import numba

    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, numba {numba.__version__}, "
            f"numpy {np.__version__}, NUMBA_NUM_THREADS={numba.config.NUMBA_NUM_THREADS}")


def table(results, cases):
    ratios = results.get("ratios", {})
    rows = ["| case | scanshade gouraud | scanshade phong | llvmpipe 1 thr | llvmpipe 2 thr | softpipe "
            "| gouraud / llvmpipe 2 | phong / llvmpipe 2 gouraud |", "|---" * 8 + "|"]
    for name, size in cases:
        key = f"{name} {size[0]}x{size[1]}"
        g, p = results["scanshade"][f"{key} gouraud"], results["scanshade"][f"{key} phong"]
        mesa = [results.get(c, {}).get(f"{key} gouraud") for c in MESA_CONFIGS]
        fmt = lambda v: f"{v:.1f} ms" if isinstance(v, float) else "n/a"
        ratio = lambda mode: f"{ratios[f'{key} {mode}']:.2f}x" if f"{key} {mode}" in ratios else "n/a"
        rows.append(f"| {key} | {fmt(g)} | {fmt(p)} | " + " | ".join(fmt(m) for m in mesa)
                    + f" | {ratio('gouraud')} | {ratio('phong')} |")
    return "\n".join(rows)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=50)
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--goal", action="store_true", help="only the three cases of the speed goals")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="keep N other processes spinning on the CPU meanwhile")
    parser.add_argument("--samples", type=int, default=1, choices=(1, 4),
                        help="samples a pixel for both renderers (llvmpipe offers 4 at most)")
    parser.add_argument("--json", type=Path)
    parser.add_argument("--worker", choices=list(CONFIGS), help=argparse.SUPPRESS)
    args = parser.parse_args()
    os.environ["BENCH_SAMPLES"] = str(args.samples)   # the workers inherit it
    cases = GOAL_CASES if args.goal else CASES
    if args.worker:
        serve(args.worker, cases)
        return
    global SAMPLES
    SAMPLES = args.samples
    results = {"machine": machine(), "frames": args.frames, "rounds": args.rounds, "busy": args.busy,
               "samples": args.samples}
    results.update(run_rounds(args.frames, args.rounds, cases, args.goal, args.busy))
    results["load_average"] = os.getloadavg()[0]
    print(f"machine: {results['machine']}\nmedian of {args.frames} frames, median over {args.rounds} rounds "
          f"(ratios: median of the rounds' ratios); {args.samples} sample(s) a pixel; {args.busy} spinning processes beside; "
          f"load average {results['load_average']:.2f}\n")
    print(table(results, cases))
    if args.json:
        args.json.write_text(json.dumps(results, indent=2))


if __name__ == "__main__":
    main()
