"""The live window: a GGUI view of a running `Controller`, with widgets for every change.

Left: the tank, particles coloured by speed, vorticity or pressure, walls light grey,
baffle dark grey; below it the wave probe against time (blue) with the linear
reference (grey) while it applies.  Right: the model switches (a button cycles
each through its choices), sliders for the numbers, the geometry (rebuilds the
particles), run controls and the figures (particles, particle-steps/s, simulated
over wall time).  Each frame runs as many steps as fit its budget (1/fps less the
drawing time), so the window stays interactive on CPU as on CUDA.
"""
from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import taichi as ti

from ..config import PARAM_BY_KEY, ConfigError
from ..render.quantities import QUANTITIES, auto_limit
from .controller import COLOURS, SWITCHES, Controller, _key
from .draw import ParticleColours

SIZE = (1280, 760)
TANK_AREA = (0.0, 0.30, 0.70, 1.0)  # x0, y0, x1, y1 of the canvas (y up) for the tank
PLOT_AREA = (0.05, 0.04, 0.68, 0.26)
PANEL_X = 0.71  # GUI panels start here (fractions of the window)
SLIDERS = {  # name: (low, high) of the slider; the Param table still validates
    "alpha": (0.0, 0.5), "nu": (0.0, 1e-2), "delta": (0.0, 0.5), "cs": (0.0, 0.5),
    "cfl": (0.05, 0.6), "coefsound": (5.0, 40.0), "amplitude": (0.0, 1.0), "period": (0.3, 3.0),
}
PRESSURE = "pressure"


class LiveWindow:
    def __init__(self, controller: Controller, fps: float = 20.0, show_window: bool = True):
        self.c = controller
        self.frame_s = 1.0 / fps
        self.window = ti.ui.Window("tisph live", SIZE, vsync=False, show_window=show_window)
        self.canvas = self.window.get_canvas()
        self.gui = self.window.get_gui()
        self.draw_s = 0.0
        self.limit = {}  # colour-range limit per quantity, eased between frames
        self._fields = {}
        self._particles = None
        self._skip = False  # a flip that compiles: draw the notice first, compile next frame
        self.plot_span = 0.0
        self.geometry = {"baffle": controller.settings["baffle.enabled"], "dp": controller.settings.dp,
                         "depth": controller.settings["fluid.depth"]}

    # -- one frame -----------------------------------------------------------
    def frame(self) -> None:
        if not self._skip:
            self.c.advance(max(0.002, self.frame_s - self.draw_s))
        self._skip = False
        t0 = time.perf_counter()
        self._widgets()
        self._draw()
        self.draw_s = time.perf_counter() - t0

    def run(self, frames: int | None = None, screenshot: Path | None = None) -> None:
        n = 0
        while self.window.running and (frames is None or n < frames):
            self.frame()
            n += 1
            if screenshot is not None and frames is not None and n == frames:
                self.save(screenshot)
            self.window.show()

    def save(self, path: Path) -> None:
        """The current frame as PNG (call before `window.show()`)."""
        path.parent.mkdir(parents=True, exist_ok=True)
        self.window.save_image(str(path))

    # -- widgets ---------------------------------------------------------------
    def _widgets(self) -> None:
        c, gui = self.c, self.gui
        with gui.sub_window("Models", PANEL_X, 0.0, 0.29, 0.23) as w:
            models = c.models()
            for switch in SWITCHES:
                if w.button(f"{switch}: {models[switch]}"):
                    choices = PARAM_BY_KEY[_key(switch)].choices
                    nxt = choices[(choices.index(models[switch]) + 1) % len(choices)]
                    self._skip = c.set_model(switch, nxt)
        with gui.sub_window("Numbers (no recompile)", PANEL_X, 0.23, 0.29, 0.27) as w:
            numbers = c.numbers()
            for name, (lo, hi) in SLIDERS.items():
                if c.motion is None and name in ("amplitude", "period"):
                    continue
                if name == "amplitude":
                    hi = c.motion.max_amplitude
                new = w.slider_float(name, numbers[name], lo, hi)
                if abs(new - numbers[name]) > 1e-12 * max(1.0, abs(hi)):
                    self._apply(lambda: c.set_number(name, new))
        with gui.sub_window("Geometry (rebuilds the particles)", PANEL_X, 0.50, 0.29, 0.15) as w:
            g = self.geometry
            g["baffle"] = w.checkbox("baffle", g["baffle"])
            g["dp"] = w.slider_float("dp (m)", g["dp"], 0.004, 0.05)
            g["depth"] = w.slider_float("depth (m)", g["depth"], 0.05, c.settings["tank.height"] * 0.9)
            if w.button("rebuild"):
                self._apply(lambda: c.rebuild(baffle=g["baffle"], dp=g["dp"], depth=g["depth"]))
        with gui.sub_window("Run", PANEL_X, 0.65, 0.29, 0.35) as w:
            if w.button("resume" if c.paused else "pause"):
                c.toggle_pause()
            if w.button("single step"):
                c.single_step()
            if w.button("reset"):
                c.reset()
            if w.button(f"colour: {c.colour}"):
                c.colour = COLOURS[(COLOURS.index(c.colour) + 1) % len(COLOURS)]
            if w.button("screenshot"):
                self._screenshot = True
            st = c.stats()
            w.text(f"t = {st.t:.3f} s, {st.steps} steps, {st.particles} particles")
            w.text(f"{st.particle_steps_per_s / 1e6:.2f} M particle-steps/s, sim/wall {st.sim_per_wall:.3f}")
            q = c.colour
            unit = "Pa" if q == PRESSURE else QUANTITIES[q].unit
            signed = q == "vorticity"
            w.text(f"colour {q}: {'-' if signed else '0 to '}{self.limit.get(q, 0):.3g}"
                   f"{' to +' + format(self.limit.get(q, 0), '.3g') if signed else ''} {unit}")
            if self.plot_span:
                w.text(f"plot: {c.settings.probes[0].name}, +/-{self.plot_span:.3g} m, last 5 s "
                       "(blue SPH, grey linear)")
            if c.message:
                w.text(c.message[:70])

    def _apply(self, change) -> None:
        try:
            change()
        except ConfigError as e:
            self.c.message = str(e)

    # -- drawing -------------------------------------------------------------
    def _box(self) -> tuple[float, float, float, float]:
        """World box (x0, z0, x1, z1) of the tank and its walls over the whole motion range."""
        s, m, ini = self.c.settings, self.c.motion, self.c.solver.initial
        reach = m.max_amplitude if m is not None else 0.0
        wall = s["boundary.layers"] * s.dp + 0.02
        top = ini.height + (wall if s["tank.lid"] else 0.02)
        return -reach - wall, -wall, ini.length + reach + wall, top

    def _buffer(self, name: str, n: int, dim: int = 2):
        f = self._fields.get(name)
        if f is None or f.shape[0] < n:
            f = ti.Vector.field(dim, ti.f32, 1 << max(10, (n - 1).bit_length()))
            self._fields[name] = f
        return f

    def _upload(self, name: str, data: np.ndarray, fill: float):
        f = self._buffer(name, len(data), data.shape[1])
        full = np.full((f.shape[0], data.shape[1]), fill, np.float32)
        full[: len(data)] = data
        f.from_numpy(full)
        return f

    def _colours(self) -> ParticleColours:
        if self._particles is None or self._particles.solver is not self.c.solver:  # after a rebuild
            self._particles = ParticleColours(self.c.solver)
        return self._particles

    def _draw(self) -> None:
        ti.set_logging_level(ti.ERROR)  # GGUI's staging kernels warn about f64 -> f32 under f64 defaults
        try:
            self._draw_all()
        finally:
            ti.set_logging_level(ti.WARN)

    def _draw_all(self) -> None:
        c, canvas = self.c, self.canvas
        canvas.set_background_color((1.0, 1.0, 1.0))
        q = c.colour
        particles = self._colours()
        values = particles.fluid_values(q)
        limit = auto_limit(values) if len(values) else 1.0
        self.limit[q] = limit if q not in self.limit else max(limit, 0.9 * self.limit[q] + 0.1 * limit)
        lo, hi = (-self.limit[q], self.limit[q]) if q == "vorticity" else (0.0, self.limit[q])
        scale = particles.fill(q, lo, hi, self._box(), TANK_AREA, SIZE)
        canvas.circles(particles.pos, radius=0.6 * c.settings.dp * scale / SIZE[1], per_vertex_color=particles.col)
        self._plot(canvas)
        if getattr(self, "_screenshot", False):
            self._screenshot = False
            path = Path(f"tisph_live_{c.solver.steps:07d}.png")
            self.save(path)
            c.message = f"saved {path}"

    def _plot(self, canvas) -> None:
        """The wave probe (blue) and the linear reference (grey) over the last few seconds."""
        c = self.c
        if len(c.series_t) < 2:
            return
        t = np.asarray(c.series_t)
        eta = np.asarray(c.series_eta)
        series = [(eta, (0.12, 0.35, 0.75))]
        ref = c.reference(t)
        if ref is not None:
            series.insert(0, (np.asarray(ref), (0.6, 0.6, 0.6)))
        x0, y0, x1, y1 = PLOT_AREA
        t_lo = max(t[0], t[-1] - 5.0)
        keep = t >= t_lo
        span = self.plot_span = max(1e-3, np.nanmax([np.nanmax(np.abs(s[keep])) for s, _ in series]))
        axis = np.array([[x0, (y0 + y1) / 2], [x1, (y0 + y1) / 2]], np.float32)
        canvas.lines(self._upload("axis", axis, 0.0), 0.002, color=(0.4, 0.4, 0.4))
        for k, (values, colour) in enumerate(series):
            px = x0 + (t[keep] - t_lo) / max(1e-9, t[-1] - t_lo) * (x1 - x0)
            py = (y0 + y1) / 2 + np.nan_to_num(values[keep]) / span * (y1 - y0) / 2
            pts = np.column_stack([px, py]).astype(np.float32)
            segments = np.repeat(pts, 2, axis=0)[1:-1]  # (p0 p1)(p1 p2)...
            canvas.lines(self._upload(f"plot{k}", segments, -10.0), 0.003, color=colour)
