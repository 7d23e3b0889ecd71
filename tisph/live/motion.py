"""A sinusoidal tank motion whose amplitude and period may change while the tank moves."""
from __future__ import annotations

import math

from ..motion import Motion


class AdjustableSinusoid(Motion):
    """S(t) = A(t) cos(theta(t)), starting as the thesis' A cos(2 pi t / T).

    A new period changes d theta / dt from then on, so the tank never jumps; a new
    amplitude is reached by a linear ramp over one period, so the position stays
    continuous and the velocity changes by at most (A' - A) / T.  `max_amplitude`
    bounds every amplitude a slider may ask for: the neighbour grid is sized for it.
    """

    def __init__(self, amplitude: float, period: float, max_amplitude: float):
        self.max_amplitude = max_amplitude
        self.phase = 0.0  # theta(t) = omega t + phase
        self.omega = 2.0 * math.pi / period
        self.a_from = self.a_to = amplitude
        self.ramp_t0, self.ramp_span = 0.0, period

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def theta(self, t: float) -> float:
        return self.omega * t + self.phase

    def amplitude(self, t: float) -> float:
        s = min(1.0, max(0.0, (t - self.ramp_t0) / self.ramp_span))
        return self.a_from + (self.a_to - self.a_from) * s

    def position(self, t: float) -> float:
        return self.amplitude(t) * math.cos(self.theta(t))

    def velocity(self, t: float) -> float:
        ramping = self.ramp_t0 <= t < self.ramp_t0 + self.ramp_span
        da = (self.a_to - self.a_from) / self.ramp_span if ramping else 0.0
        th = self.theta(t)
        return da * math.cos(th) - self.amplitude(t) * self.omega * math.sin(th)

    def extent(self, t_end: float) -> tuple[float, float]:
        return -self.max_amplitude, self.max_amplitude

    def set_period(self, t: float, period: float) -> None:
        theta = self.theta(t)
        self.omega = 2.0 * math.pi / period
        self.phase = theta - self.omega * t  # the same theta at t: no jump

    def launch_form(self, t: float):
        """The fused launch's form (`tisph.motion.Motion.launch_form`) while the amplitude holds
        from t on: never during a ramp, nor before one (the launch could run into it)."""
        if self.a_from == self.a_to or t >= self.ramp_t0 + self.ramp_span:
            return 1, self.amplitude(t), self.omega, self.phase
        return None

    def set_amplitude(self, t: float, amplitude: float) -> None:
        if amplitude > self.max_amplitude:
            raise ValueError(f"amplitude {amplitude:g} m is above the {self.max_amplitude:g} m the grid was sized for")
        self.a_from, self.a_to = self.amplitude(t), amplitude
        self.ramp_t0, self.ramp_span = t, self.period
