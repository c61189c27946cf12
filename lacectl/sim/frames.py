"""Render a rollout to PNG frames and an animated GIF."""
from __future__ import annotations

import numbers
from pathlib import Path

import numpy as np
from PIL import Image

from lacectl.errors import ConfigError


class FrameRecorder:
    """A rollout callback that renders every `every` sim seconds into `folder`."""

    def __init__(self, folder, every: float = 0.1, width: int = 640, height: int = 480, camera=None):
        if isinstance(every, bool) or not isinstance(every, numbers.Real) or not (np.isfinite(every) and every > 0):
            raise ConfigError(f"every = {every!r}: expected a positive number of sim seconds between frames")
        for name, v in (("width", width), ("height", height)):
            if isinstance(v, bool) or int(v) != v or v < 1:
                raise ConfigError(f"{name} = {v!r}: expected a positive number of pixels")
        self.folder = Path(folder)
        self.folder.mkdir(parents=True, exist_ok=True)
        self.every, self.width, self.height, self.camera = every, width, height, camera
        self.paths: list[Path] = []
        self._next = 0.0

    def __call__(self, system) -> None:
        if system.sim_time() + 1e-9 >= self._next:
            self.capture(system)
            self._next = system.sim_time() + self.every

    def capture(self, system) -> Path:
        rgb = system.render(self.width, self.height, camera=self.camera)
        path = self.folder / f"frame_{len(self.paths):04d}.png"
        Image.fromarray(np.asarray(rgb, dtype=np.uint8)).save(path)
        self.paths.append(path)
        return path

    def write_gif(self, name: str = "demo.gif", fps: float = 10.0, scale: float = 0.5) -> Path:
        if not self.paths:
            raise ConfigError("no frames recorded")
        size = (int(self.width * scale), int(self.height * scale))
        frames = [Image.open(p).convert("RGB").resize(size) for p in self.paths]
        out = self.folder / name
        frames[0].save(out, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
        return out
