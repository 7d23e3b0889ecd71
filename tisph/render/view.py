"""The fixed window onto the tank: world box, pixel size, and the projection to it.

The box holds the tank with its wall layers at both ends of its motion range
(min S .. max S over the run), plus a small margin, so every frame of a run (and
both panels of a comparison) uses the same scale and the tank visibly moves.
World coordinates are metres (x along the tank, z up); the picture's y grows
downwards.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import ConfigError, Settings
from ..scene import cells

PLOT_WIDTH = 960  # px: the particle area of one panel
MARGIN = 0.02  # m around the tank
RADIUS_OVER_DP = 0.75  # disc radius in dp: past dp/sqrt(2), so a square lattice shows no gaps


def lattice_spacing(settings: Settings) -> tuple[float, float]:
    """(dx, dz) of the scene's particle lattice, as `tisph.scene.build_particles` lays it."""
    v = settings.values
    return (v["tank.length"] / cells(v["tank.length"], settings.dp),
            v["fluid.depth"] / cells(v["fluid.depth"], settings.dp))


def motion_range(settings: Settings, fallback: tuple[float, float] = (0.0, 0.0)) -> tuple[float, float]:
    """(min S, max S) of the scene's tank motion over its run; `fallback` where the motion file is gone."""
    from ..motion import motion_from_settings

    try:
        return motion_from_settings(settings).extent(settings["time.t_end"])
    except ConfigError:
        return fallback


@dataclass(frozen=True)
class View:
    x0: float
    z0: float
    x1: float
    z1: float
    width: int = PLOT_WIDTH

    @classmethod
    def for_tank(cls, settings: Settings, s_range: tuple[float, float] | None = None,
                 width: int = PLOT_WIDTH) -> "View":
        """The tank of `settings` over the motion range `s_range` = (min S, max S), by default the scene's."""
        v = settings.values
        s_min, s_max = s_range or motion_range(settings)
        dx, dz = lattice_spacing(settings)
        height = cells(v["tank.height"], dz) * dz
        wall_x, wall_z = v["boundary.layers"] * dx, v["boundary.layers"] * dz
        top = height + (wall_z if v["tank.lid"] else 0.0)
        return cls(s_min - wall_x - MARGIN, -wall_z - MARGIN, v["tank.length"] + s_max + wall_x + MARGIN,
                   top + MARGIN, width)

    def union(self, other: "View") -> "View":
        """The smallest view holding both (so two panels share one scale and box)."""
        return View(min(self.x0, other.x0), min(self.z0, other.z0), max(self.x1, other.x1), max(self.z1, other.z1),
                    max(self.width, other.width))

    @property
    def scale(self) -> float:
        """Pixels per metre."""
        return self.width / (self.x1 - self.x0)

    @property
    def height(self) -> int:
        return int(round((self.z1 - self.z0) * self.scale))

    @property
    def size(self) -> tuple[int, int]:
        return self.width, self.height

    def radius_px(self, dp: float) -> float:
        """Disc radius for particles of spacing dp."""
        return max(1.0, RADIUS_OVER_DP * dp * self.scale)

    def unit(self, x: np.ndarray) -> np.ndarray:
        """World (N, 2) to [0, 1]^2 with y up (the renderers' canvas coordinates)."""
        x = np.asarray(x, dtype=np.float64)
        return np.column_stack([(x[:, 0] - self.x0) / (self.x1 - self.x0), (x[:, 1] - self.z0) / (self.z1 - self.z0)])

    def pixels(self, x: np.ndarray) -> np.ndarray:
        """World (N, 2) to picture pixel coordinates (column, row), row 0 at the top."""
        u = self.unit(x)
        return np.column_stack([u[:, 0] * self.width, (1.0 - u[:, 1]) * self.height])
