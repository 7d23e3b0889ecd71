"""Frames of a running simulation and the movie made of them (`tisph run --render`).

Files, beside the probes in the run directory:
- `frames/frame_NNNNN.png`: frame k shows the first step at or after t = k / fps
  (simulated time); each is written to `.part` and renamed, so a frame file is
  always whole;
- `frames/render.json`: the quantity, fps, renderer and, per frame, its time and
  colour limit, rewritten (atomically) after every frame;
- `movie.mp4`: H.264 at `fps` frames per second, so one second of video is one
  simulated second; written (to `.part`, then renamed) when the run stops,
  including when it is interrupted.

Colour range: `--color-max` fixes it; otherwise it starts at the automatic limit of
the first frame and only ever grows (to the next nice number when a frame's 99th
percentile exceeds it), so colours keep their meaning through a movie except at
the few frames where the bar's label visibly changes.

Resume: a resumed run keeps the frames up to its checkpoint time, deletes the ones
the interrupted run drew after it (the resumed run draws those again, the same
on CPU, where resuming is bit for bit), and carries on with the stored quantity,
fps and colour limit; `movie.mp4` is rebuilt from all frames when it stops.
"""
from __future__ import annotations

import json
import math
import os
import time
from pathlib import Path

import numpy as np

from ..config import ConfigError
from .frame import render, save_png
from .quantities import QUANTITIES, auto_limit, fluid_values
from .state import FlowState
from .view import View

FRAMES = "frames"
MOVIE = "movie.mp4"
META = "render.json"
EPS = 1e-9
FRAME_COMPRESSION = 1  # zlib level: frames are many and feed the movie; fast beats small


def frame_name(k: int) -> str:
    return f"frame_{k:05d}.png"


class FrameRecorder:
    """Draws frame k at the first step with t >= k / fps; writes the movie at the end."""

    def __init__(self, out_dir: Path, quantity: str, fps: float, renderer, color_max: float | None = None):
        if quantity not in QUANTITIES:
            raise ConfigError(f"--render {quantity!r}: must be one of {', '.join(QUANTITIES)}")
        self.dir = Path(out_dir) / FRAMES
        self.movie = Path(out_dir) / MOVIE
        self.quantity, self.fps, self.renderer = quantity, float(fps), renderer
        self.fixed = color_max is not None
        self.limit = color_max
        self.next_k = 0
        self.frames: list[dict] = []  # per frame: k, t, limit
        self.render_s = 0.0
        self.view: View | None = None

    # -- resume ---------------------------------------------------------------
    @staticmethod
    def stored(out_dir: Path) -> dict | None:
        """The render.json of an earlier run in `out_dir`, or None."""
        path = Path(out_dir) / FRAMES / META
        if not path.exists():
            return None
        try:
            return json.loads(path.read_text())
        except (OSError, json.JSONDecodeError) as e:
            raise ConfigError(f"{path}: cannot read ({e.__class__.__name__})") from None

    def continue_from(self, t: float) -> None:
        """Keep the stored frames drawn at or before `t` (the checkpoint), drop the rest."""
        meta = self.stored(self.dir.parent) or {"frames": []}
        self.frames = [f for f in meta["frames"] if f["t"] <= t + EPS]
        kept = {frame_name(f["k"]) for f in self.frames}
        for p in self.dir.glob("frame_*.png*"):
            if p.name not in kept:
                p.unlink()
        if self.frames:
            last = self.frames[-1]
            self.next_k = last["k"] + 1
            self.limit = self.limit if self.fixed else last["limit"]
        else:  # frames start with this resume (the run had none): number them by time all the same
            self.next_k = math.floor(t * self.fps + EPS)
        self.render_s = meta.get("render_s", 0.0)

    def start_fresh(self) -> None:
        """A new run: no frame or movie of an earlier run in this directory may pass for this one's."""
        for p in self.dir.glob("frame_*.png*") if self.dir.exists() else []:
            p.unlink()
        for p in (self.dir / META, self.movie, self.movie.with_name(MOVIE + ".part")):
            p.unlink(missing_ok=True)

    # -- during the run -------------------------------------------------------
    def due(self, t: float) -> bool:
        return t >= self.due_at()

    def due_at(self) -> float:
        """The time from which the next frame is due."""
        return self.next_k / self.fps - EPS

    def capture(self, solver) -> None:
        t0 = time.perf_counter()
        if self.view is None:
            self.view = View.for_tank(solver.settings)
        state = FlowState.from_solver(solver, self.view)
        if not self.fixed:
            values = fluid_values(self.quantity, state)
            limit = auto_limit(values)
            if self.limit is None or limit > self.limit:
                self.limit = limit  # only ever grows; auto_limit is a round number already
        lo, hi = QUANTITIES[self.quantity].range(self.limit)
        self.dir.mkdir(parents=True, exist_ok=True)
        save_png(render(self.renderer, [state], self.quantity, lo, hi), self.dir / frame_name(self.next_k),
                 compress_level=FRAME_COMPRESSION)
        self.frames.append({"k": self.next_k, "t": solver.t, "limit": self.limit})
        self.next_k = math.floor(solver.t * self.fps + EPS) + 1
        self.render_s += time.perf_counter() - t0
        self._write_meta()

    def _write_meta(self) -> None:
        meta = {"quantity": self.quantity, "fps": self.fps, "renderer": self.renderer.name,
                "color_max": self.limit if self.fixed else None, "render_s": self.render_s, "frames": self.frames}
        path = self.dir / META
        tmp = path.with_name(META + ".tmp")
        tmp.write_text(json.dumps(meta, indent=1) + "\n")
        os.replace(tmp, path)

    # -- at the end -------------------------------------------------------------
    def finish(self) -> dict:
        """Write movie.mp4 from every frame on disk; a summary of the rendering for summary.json."""
        t0 = time.perf_counter()
        files = [self.dir / frame_name(f["k"]) for f in self.frames]
        if files:
            write_movie(files, self.movie, self.fps)
        movie_s = time.perf_counter() - t0
        return {"quantity": self.quantity, "fps": self.fps, "renderer": self.renderer.name,
                "frames": len(files), "render_s": self.render_s, "movie_s": movie_s,
                "color_max": self.limit, "color_max_fixed": self.fixed,
                "movie": MOVIE if files else None}


def write_movie(frames: list[Path], path: Path, fps: float) -> Path:
    """An H.264 MP4 (yuv420p, playable everywhere) of same-sized PNG frames, written whole or not at all."""
    import imageio_ffmpeg
    from PIL import Image

    tmp = path.with_name(path.name + ".part")
    first = Image.open(frames[0])
    writer = imageio_ffmpeg.write_frames(str(tmp), first.size, fps=fps, codec="libx264", quality=7,
                                         pix_fmt_out="yuv420p", macro_block_size=16, ffmpeg_log_level="error",
                                         output_params=["-f", "mp4"])
    writer.send(None)  # start ffmpeg
    try:
        for f in frames:
            with Image.open(f) as im:
                writer.send(np.ascontiguousarray(np.asarray(im.convert("RGB"))))
    finally:
        writer.close()
    os.replace(tmp, path)
    return path


def read_movie(path: Path) -> list[np.ndarray]:
    """Every frame of a movie, as (height, width, 3) uint8 arrays (tests, checks)."""
    import imageio.v2 as imageio

    reader = imageio.get_reader(path, format="FFMPEG")
    try:
        return [np.asarray(f) for f in reader]
    finally:
        reader.close()
