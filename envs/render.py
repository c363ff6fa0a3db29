"""Offscreen MP4s of G1 trajectories, with markers: target spheres and force arrows.

A trajectory file (:func:`save_trajectory`, npz) holds the robot's ``qpos`` per frame and any
number of marker sets: ``sphere/<name>`` (T, K, 3) positions and ``arrow/<name>`` (T, K, 6)
origins and vectors, each with its colour. :func:`render_mp4` draws it with a camera that
follows the pelvis.

Offscreen rendering needs an OpenGL backend chosen before MuJoCo is imported (``MUJOCO_GL``:
``osmesa``, Debian's libosmesa6, on a CPU machine; ``egl`` on a GPU one), so code that has
already imported MuJoCo renders through :func:`render_mp4_subprocess`, which runs this module
as a fresh process with the backend set (``python -m ceer_envs.render TRAJ.npz OUT.mp4``).
Writing MP4 needs the ``render`` extra (imageio, imageio-ffmpeg).
"""

from __future__ import annotations

import argparse
import ctypes.util
import os
import subprocess
import sys
from collections.abc import Iterable
from pathlib import Path

import numpy as np

from ceer_envs.atomic import replacing

SPHERE_RADIUS_M = 0.03
ARROW_WIDTH_M = 0.012
ARROW_M_PER_N = 0.02
"""Force arrows: 2 cm per newton."""
COLOURS = {
    "command": (0.2, 0.45, 1.0, 0.8),     # what the command asked of the hands
    "impedance": (0.1, 0.9, 0.3, 0.8),    # x_imp = x_ref + F / Kp: where a compliant hand should be
    "force": (1.0, 0.15, 0.1, 0.9),       # the spring forces at the push points
}


def gl_backend() -> str:
    """The backend to render with: ``MUJOCO_GL`` if set, else osmesa where libOSMesa is installed,
    else egl."""
    return os.environ.get("MUJOCO_GL") or ("osmesa" if ctypes.util.find_library("OSMesa") else "egl")


def save_trajectory(path: Path, dt: float, qpos: np.ndarray, spheres: dict[str, np.ndarray] | None = None,
                    arrows: dict[str, np.ndarray] | None = None) -> Path:
    """Write a trajectory file atomically: ``qpos`` (T, nq) at ``dt`` (s), sphere positions
    (T, K, 3) and arrows (T, K, 6: origin, vector in m) by colour name (``COLOURS``)."""
    path = Path(path)
    qpos = np.asarray(qpos, dtype=float)
    data = {"dt": np.array(dt), "qpos": qpos}
    for kind, sets, width in (("sphere", spheres or {}, 3), ("arrow", arrows or {}, 6)):
        for name, v in sets.items():
            v = np.asarray(v, dtype=float)
            if name not in COLOURS or v.ndim != 3 or v.shape[0] != len(qpos) or v.shape[2] != width:
                raise ValueError(f"save_trajectory: {kind} {name!r} of shape {v.shape}; expected a colour of "
                                 f"{sorted(COLOURS)} and ({len(qpos)}, K, {width})")
            data[f"{kind}/{name}"] = v
    with replacing(path) as tmp, tmp.open("wb") as f:
        np.savez_compressed(f, **data)
    return path


def frame_indices(num_frames: int, dt: float, fps: float) -> np.ndarray:
    """The frames shown at ``fps`` of a trajectory at ``dt`` (nearest frame)."""
    n = int(np.floor((num_frames - 1) * dt * fps + 1e-9)) + 1
    return np.minimum(np.round(np.arange(n) / fps / dt).astype(int), num_frames - 1)


def _add_geom(scene, geom_type, rgba, size=(0.0, 0.0, 0.0), pos=(0.0, 0.0, 0.0)):
    import mujoco

    if scene.ngeom >= scene.maxgeom:
        return None
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, geom_type, np.asarray(size, float), np.asarray(pos, float), np.eye(3).ravel(),
                        np.asarray(rgba, np.float32))
    scene.ngeom += 1
    return g


def draw_markers(scene, spheres: Iterable[tuple[str, np.ndarray]], arrows: Iterable[tuple[str, np.ndarray]]) -> None:
    """Add one frame's spheres ((K, 3) per colour) and arrows ((K, 6) per colour, vectors in N are
    scaled by ``ARROW_M_PER_N`` by the caller) to a MuJoCo scene."""
    import mujoco

    for name, pos in spheres:
        for p in pos:
            _add_geom(scene, mujoco.mjtGeom.mjGEOM_SPHERE, COLOURS[name], (SPHERE_RADIUS_M,) * 3, p)
    for name, rows in arrows:
        for row in rows:
            if np.linalg.norm(row[3:]) < 1e-4:
                continue
            g = _add_geom(scene, mujoco.mjtGeom.mjGEOM_ARROW, COLOURS[name])
            if g is not None:
                mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH_M, row[:3], row[:3] + row[3:])


def render_mp4(trajectory: Path, out: Path, fps: float = 25.0, width: int = 480, height: int = 360) -> Path:
    """Render a trajectory file to ``out`` (atomically), in this process (``MUJOCO_GL`` must have
    been set before MuJoCo was imported)."""
    with np.load(trajectory) as z:
        data_in = {k: z[k] for k in z.files}
    dt, qpos = float(data_in["dt"]), data_in["qpos"]
    shown = frame_indices(len(qpos), dt, fps)
    spheres = {k.split("/", 1)[1]: v[shown] for k, v in data_in.items() if k.startswith("sphere/")}
    arrows = {k.split("/", 1)[1]: v[shown] for k, v in data_in.items() if k.startswith("arrow/")}
    return write_mp4(qpos[shown], out, fps, width, height, spheres, arrows, where=str(trajectory))


def write_mp4(qpos: np.ndarray, out: Path, fps: float, width: int, height: int,
              spheres: dict[str, np.ndarray] | None = None, arrows: dict[str, np.ndarray] | None = None,
              where: str = "write_mp4") -> Path:
    """Render the G1 at each row of ``qpos`` (F, nq), one video frame each, with the frames'
    markers ((F, K, 3) spheres, (F, K, 6) arrows by colour name), to ``out`` (atomically)."""
    if not os.environ.get("MUJOCO_GL"):
        raise RuntimeError("offscreen rendering needs MUJOCO_GL set before start: MUJOCO_GL=osmesa "
                           "(apt-get install libosmesa6) or MUJOCO_GL=egl")
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise RuntimeError("writing MP4 needs the render extra: pip install 'ceer[render]'") from None
    import mujoco

    from ceer_robots.g1 import G1Options, compile_g1

    model = compile_g1(G1Options(visual=True))
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"{where}: qpos of shape {qpos.shape}; the G1 has {model.nq} values per frame")
    model.vis.global_.offwidth = max(width, model.vis.global_.offwidth)
    model.vis.global_.offheight = max(height, model.vis.global_.offheight)
    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.distance, cam.elevation, cam.azimuth = 3.0, -15.0, 135.0
    renderer = mujoco.Renderer(model, height, width)
    spheres, arrows = spheres or {}, arrows or {}
    try:
        with replacing(Path(out)) as tmp, imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264",
                                                             macro_block_size=8) as writer:
            for f, q in enumerate(qpos):
                data.qpos[:] = q
                mujoco.mj_forward(model, data)
                cam.lookat[:] = data.qpos[0:3]
                renderer.update_scene(data, camera=cam)
                draw_markers(renderer.scene, [(n, v[f]) for n, v in spheres.items()],
                             [(n, v[f]) for n, v in arrows.items()])
                writer.append_data(renderer.render())
    finally:
        renderer.close()
    return Path(out)


def render_mp4_subprocess(trajectory: Path, out: Path, fps: float = 25.0, width: int = 480, height: int = 360,
                          timeout_s: float = 3600.0) -> Path:
    """:func:`render_mp4` in a fresh process with the backend of :func:`gl_backend` set."""
    backend = gl_backend()
    env = {**os.environ, "MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
    proc = subprocess.run([sys.executable, "-m", "ceer_envs.render", str(trajectory), str(out), "--fps", str(fps),
                           "--width", str(width), "--height", str(height)], capture_output=True, text=True, env=env,
                          timeout=timeout_s)
    if proc.returncode != 0:
        tail = (proc.stderr.strip().splitlines() or ["(no output)"])[-1]
        raise RuntimeError(f"rendering {trajectory} with MUJOCO_GL={backend} failed: {tail}")
    return Path(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ceer_envs.render", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("trajectory", type=Path)
    parser.add_argument("out", type=Path)
    parser.add_argument("--fps", type=float, default=25.0)
    parser.add_argument("--width", type=int, default=480)
    parser.add_argument("--height", type=int, default=360)
    args = parser.parse_args(argv)
    try:
        render_mp4(args.trajectory, args.out, args.fps, args.width, args.height)
    except (RuntimeError, ValueError, FileNotFoundError) as exc:
        print(f"ceer_envs.render: error: {exc}", file=sys.stderr)
        return 1
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
