"""Scene settings: every parameter declared once, validated, and overridable.

Each `Param` carries its section, name, type, default, unit, allowed range or
choices and a description (the pattern of SPlisHSPlasH's parameter objects), so
one declaration drives TOML validation, `--set` overrides and the metadata
written to outputs.  Model names are words, never integer codes.
"""
from __future__ import annotations

import difflib
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .memory import memory_problem
from .models import DensityDiffusion, Eos, Kernel, Scheme, Turbulence, Viscosity, words


class ConfigError(ValueError):
    """A scene or command-line setting is wrong; the message is one line for the user."""


@dataclass(frozen=True)
class Param:
    section: str
    name: str
    kind: type  # float, int, bool or str
    default: Any  # None: the key is required
    unit: str = ""
    low: float | None = None  # inclusive unless low_open
    high: float | None = None  # inclusive unless high_open
    low_open: bool = False
    high_open: bool = False
    choices: tuple[str, ...] = ()
    doc: str = ""

    @property
    def key(self) -> str:
        return f"{self.section}.{self.name}"

    def allowed(self) -> str:
        if self.choices:
            return "one of " + ", ".join(repr(c) for c in self.choices)
        lo = "(" if self.low_open or self.low is None else "["
        hi = ")" if self.high_open or self.high is None else "]"
        a = "-inf" if self.low is None else f"{self.low:g}"
        b = "inf" if self.high is None else f"{self.high:g}"
        if self.kind in (float, int):
            return f"a{'n integer' if self.kind is int else ' number'} in {lo}{a}, {b}{hi}"
        return "true or false" if self.kind is bool else "text"

    def check(self, value: Any, where: str) -> Any:
        """Return `value` converted to this parameter's type, or raise ConfigError."""
        bad = f"{where}{self.key} = {value!r}: must be {self.allowed()}"
        if self.kind is bool:
            if not isinstance(value, bool):
                raise ConfigError(f"{where}{self.key} = {value!r}: must be true or false")
            return value
        if self.kind is str:
            if not isinstance(value, str):
                raise ConfigError(bad)
            if self.choices and value not in self.choices:
                raise _not_one_of(f"{where}{self.key}", value, self.choices)
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ConfigError(bad)
        if self.kind is int:
            if isinstance(value, float) and not value.is_integer():
                raise ConfigError(bad)
            value = int(value)
        else:
            value = float(value)
        if not math.isfinite(value):
            raise ConfigError(bad)
        if self.low is not None and (value < self.low or (self.low_open and value == self.low)):
            raise ConfigError(bad)
        if self.high is not None and (value > self.high or (self.high_open and value == self.high)):
            raise ConfigError(bad)
        return value


def _did_you_mean(word: str, options) -> str:
    close = difflib.get_close_matches(word, list(options), n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _not_one_of(what: str, value, options) -> ConfigError:
    listed = ", ".join(map(repr, options))
    return ConfigError(f"{what} = {value!r}: must be one of {listed}{_did_you_mean(str(value), options)}")


P = Param
PARAMS: tuple[Param, ...] = (
    P("scene", "name", str, "unnamed", doc="name written to outputs"),
    P("scene", "description", str, "", doc="free text"),
    P("tank", "length", float, None, "m", 0.0, None, low_open=True, doc="inner length L"),
    P("tank", "height", float, None, "m", 0.0, None, low_open=True, doc="inner height H"),
    P("tank", "lid", bool, True, doc="close the tank with a top wall"),
    P("fluid", "depth", float, None, "m", 0.0, None, low_open=True, doc="still-water depth of the fluid block"),
    P("fluid", "x_min", float, 0.0, "m", 0.0, None, doc="left edge of the fluid block (tank frame)"),
    P("fluid", "x_max", float, -1.0, "m", doc="right edge of the fluid block; -1 means the tank length"),
    P("baffle", "enabled", bool, False, doc="vertical plate standing on the tank bottom"),
    P("baffle", "x", float, -1.0, "m", doc="baffle centre (tank frame); -1 means the tank centre"),
    P("baffle", "height", float, 0.3, "m", 0.0, None, low_open=True, doc="height above the tank bottom"),
    P("baffle", "thickness", float, 0.025, "m", 0.0, None, low_open=True, doc="thickness along x"),
    P("motion", "type", str, "none", choices=("none", "sinusoid", "file"),
      doc="tank motion: none, S(t) = A cos(2 pi t / T), or (t, x) rows from a file"),
    P("motion", "amplitude", float, 0.0, "m", 0.0, None, doc="A of S(t) = A cos(2 pi t / T)"),
    P("motion", "period", float, 1.0, "s", 0.0, None, low_open=True, doc="T of S(t)"),
    P("motion", "file", str, "", doc="CSV of t, x rows (s, m), relative to the scene file"),
    P("resolution", "dp", float, 0.008, "m", 0.0, None, low_open=True, doc="particle spacing"),
    P("resolution", "coefh", float, 0.91924, "", 0.5, 2.0, doc="h = coefh sqrt(2) dp (DualSPHysics)"),
    P("physics", "rho0", float, 1000.0, "kg/m^3", 0.0, None, low_open=True, doc="reference density"),
    P("physics", "gravity", float, 9.81, "m/s^2", 0.0, None, doc="magnitude of g, pointing -z"),
    P("physics", "gamma", float, 7.0, "", 1.0, None, doc="Tait exponent"),
    P("physics", "coefsound", float, 20.0, "", 0.0, None, low_open=True,
      doc="c0 = coefsound sqrt(g h_swl)"),
    P("physics", "kernel", str, "wendland", choices=words(Kernel), doc="smoothing kernel"),
    P("physics", "eos", str, "tait", choices=words(Eos), doc="equation of state"),
    P("physics", "viscosity", str, "artificial", choices=words(Viscosity),
      doc="artificial (Monaghan 1992, alpha) or laminar (Lo & Shao 2002, nu)"),
    P("physics", "alpha", float, 0.01, "", 0.0, None, doc="Monaghan artificial viscosity"),
    P("physics", "visco_bound_factor", float, 1.0, "", 0.0, None,
      doc="multiplies alpha or nu for fluid-boundary pairs (DualSPHysics ViscoBoundFactor)"),
    P("physics", "nu", float, 1e-6, "m^2/s", 0.0, None, doc="kinematic viscosity of the laminar model"),
    P("physics", "turbulence", str, "none", choices=words(Turbulence),
      doc="eddy viscosity on top of the viscosity model: none, SPS (Dalrymple & Rogers 2006) "
          "or the mixing-length model (the thesis' RANS)"),
    P("physics", "cs", float, 0.12, "", 0.0, None, doc="Smagorinsky constant C_s of sps and mixing_length"),
    P("physics", "ci", float, 0.0066, "", 0.0, None, doc="isotropic (Blin) constant C_I of sps"),
    P("physics", "body_force_x", float, 0.0, "m/s^2", doc="uniform acceleration along x (drives channel flow)"),
    P("physics", "density_diffusion", str, "molteni", choices=words(DensityDiffusion),
      doc="density diffusion: none, Molteni & Colagrossi 2009, or Fourtakas et al. 2019"),
    P("physics", "delta", float, 0.1, "", 0.0, None, doc="delta-SPH coefficient"),
    P("time", "t_end", float, 10.0, "s", 0.0, None, low_open=True, doc="simulated time"),
    P("time", "scheme", str, "wcsph", choices=words(Scheme),
      doc="pressure scheme: weakly compressible (wcsph) or divergence-free SPH (dfsph, Bender & Koschier 2015)"),
    P("time", "cfl", float, 0.2, "", 0.0, 1.0, low_open=True, doc="Courant number of the variable dt"),
    P("time", "coefdtmin", float, 0.05, "", 0.0, 1.0, low_open=True,
      doc="dt floor = coefdtmin h / c0"),
    P("time", "integrator", str, "symplectic", choices=("symplectic", "verlet"), doc="time integration"),
    P("time", "verlet_steps", int, 40, "", 1, None, doc="Verlet: a plain Euler step every this many steps"),
    P("dfsph", "cfl", float, 0.4, "", 0.0, 1.0, low_open=True, doc="dfsph: dt <= cfl dp / max |v|"),
    P("dfsph", "wave_cfl", float, 0.5, "", 0.0, None, low_open=True, doc="dfsph: dt <= wave_cfl dp/sqrt(g depth)"),
    P("dfsph", "dt_max", float, 0.005, "s", 0.0, None, low_open=True, doc="dfsph: the largest time step"),
    P("dfsph", "density_tolerance", float, 0.001, "", 0.0, 1.0, low_open=True,
      doc="dfsph: the density solve stops at this mean |rho - rho0| / rho0, and none above 10x"),
    P("dfsph", "divergence_tolerance", float, 0.01, "1/s", 0.0, None, low_open=True,
      doc="dfsph: the divergence solve stops at this mean |D rho / Dt| / rho0, and none above 10x"),
    P("dfsph", "max_iterations", int, 200, "", 2, 10000, doc="dfsph: iteration cap of each solve"),
    P("output", "interval", float, 0.01, "s", 0.0, None, low_open=True, doc="probe row interval"),
    P("output", "snapshot_interval", float, 0.0, "s", 0.0, None,
      doc="HDF5 particle snapshot interval; 0 writes none"),
    P("output", "checkpoint_interval", float, 1.0, "s", 0.0, None,
      doc="simulated time between checkpoints; 0: only when the run stops"),
    P("boundary", "layers", int, 3, "", 1, 8, doc="layers of dynamic boundary particles"),
    P("domain", "rho_min", float, 700.0, "kg/m^3", 0.0, None, low_open=True,
      doc="fluid below this density is excluded (RhopOutMin)"),
    P("domain", "rho_max", float, 1300.0, "kg/m^3", 0.0, None, low_open=True,
      doc="fluid above this density is excluded (RhopOutMax)"),
    P("domain", "excluded_max", float, 0.01, "", 0.0, 1.0,
      doc="fraction of fluid particles that may be excluded before the run stops"),
    P("domain", "periodic_x", bool, False,
      doc="x wraps around with period tank.length: no side walls (channel flows; needs motion.type = 'none')"),
    P("domain", "margin_top", float, 0.5, "", 0.0, None,
      doc="room above the tank for splashes, as a fraction of the tank height (open tanks)"),
)
PARAM_BY_KEY = {p.key: p for p in PARAMS}
SECTIONS = sorted({p.section for p in PARAMS} | {"probes"})

PROBE_KEYS = {"name": str, "type": str, "x": float, "z": float, "method": str}
PROBE_TYPES = ("elevation", "pressure")
ELEVATION_METHODS = ("fraction", "max_particle")


@dataclass(frozen=True)
class Probe:
    name: str
    type: str  # "elevation" or "pressure"
    x: float  # tank frame, m
    z: float = 0.0  # tank frame, m (pressure probes)
    method: str = "fraction"  # elevation probes: "fraction" or "max_particle"


@dataclass
class Settings:
    """Validated settings: `values[key]` for every declared key, plus the probes."""

    values: dict[str, Any]
    probes: list[Probe] = field(default_factory=list)
    source: str = "<defaults>"
    base_dir: Path = field(default_factory=Path.cwd)
    text: str = ""  # the scene file as given, for output metadata

    def __getitem__(self, key: str) -> Any:
        return self.values[key]

    # Derived quantities, named once (SPEC section 1).
    @property
    def dp(self) -> float:
        return self.values["resolution.dp"]

    @property
    def h(self) -> float:
        return self.values["resolution.coefh"] * math.sqrt(2.0) * self.dp

    @property
    def fluid_x_max(self) -> float:
        x = self.values["fluid.x_max"]
        return self.values["tank.length"] if x < 0 else x

    @property
    def baffle_x(self) -> float:
        x = self.values["baffle.x"]
        return 0.5 * self.values["tank.length"] if x < 0 else x

    @property
    def c0(self) -> float:
        """Reference sound speed c0 = coefsound sqrt(g h_swl) (DualSPHysics)."""
        v = self.values
        return v["physics.coefsound"] * math.sqrt(v["physics.gravity"] * v["fluid.depth"])


def parse_override(text: str) -> tuple[str, Any]:
    """Parse one `--set section.key=value`; the value is TOML, or a bare word."""
    if "=" not in text:
        raise ConfigError(f"--set {text!r}: expected section.key=value")
    key, raw = (s.strip() for s in text.split("=", 1))
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    return key, value


def load_settings(path: str | Path, overrides: dict[str, Any] | None = None) -> Settings:
    """Read a scene TOML file, apply overrides, validate everything."""
    path = Path(path)
    where = f"{path}: "
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise ConfigError(f"{path}: cannot read scene file ({e.__class__.__name__})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ConfigError(f"{where}not valid TOML: {e}") from None
    settings = settings_from_dict(data, overrides or {}, where=where)
    settings.source = str(path)
    settings.base_dir = path.resolve().parent
    settings.text = text
    return settings


def settings_from_dict(data: dict, overrides: dict[str, Any] | None = None, where: str = "") -> Settings:
    values: dict[str, Any] = {}
    probes_raw = data.get("probes", [])
    for section, content in data.items():
        if section not in SECTIONS:
            raise ConfigError(f"{where}unknown section [{section}]{_did_you_mean(section, SECTIONS)}")
        if section == "probes":
            continue
        if not isinstance(content, dict):
            raise ConfigError(f"{where}{section} must be a table ([{section}])")
        for name, value in content.items():
            key = f"{section}.{name}"
            if key not in PARAM_BY_KEY:
                raise ConfigError(f"{where}unknown key {key}{_did_you_mean(key, PARAM_BY_KEY)}")
            values[key] = value
    for key, value in (overrides or {}).items():
        if key.startswith("probes"):
            raise ConfigError(f"--set {key}: probes are set in the scene file only")
        if key not in PARAM_BY_KEY:
            raise ConfigError(f"--set {key}: unknown key{_did_you_mean(key, PARAM_BY_KEY)}")
        values[key] = value
    checked = {}
    for p in PARAMS:
        if p.key in values:
            checked[p.key] = p.check(values[p.key], where)
        elif p.default is None:
            raise ConfigError(f"{where}missing required key {p.key} ({p.unit}, {p.allowed()}: {p.doc})")
        else:
            checked[p.key] = p.default
    if checked["motion.type"] == "sinusoid":
        for key in ("motion.amplitude", "motion.period"):
            if key not in values:
                raise ConfigError(f"{where}missing key {key}: required when motion.type = 'sinusoid'")
    settings = Settings(checked, _parse_probes(probes_raw, where))
    check_consistency(settings, where)
    return settings


def _parse_probes(raw, where: str) -> list[Probe]:
    if not isinstance(raw, list):
        raise ConfigError(f"{where}probes must be an array of tables ([[probes]])")
    probes, names = [], set()
    for i, item in enumerate(raw):
        tag = f"{where}probes[{i}]"
        if not isinstance(item, dict):
            raise ConfigError(f"{tag} must be a table")
        for k in item:
            if k not in PROBE_KEYS:
                raise ConfigError(f"{tag}: unknown key {k!r}{_did_you_mean(k, PROBE_KEYS)}")
        for k in ("name", "type", "x"):
            if k not in item:
                raise ConfigError(f"{tag}: missing key {k!r}")
        if not isinstance(item["name"], str) or not item["name"].isidentifier():
            raise ConfigError(f"{tag}.name = {item['name']!r}: must be a word (letters, digits, _)")
        if item["name"] in names or item["name"] in ("t", "tank_x"):
            raise ConfigError(f"{tag}.name = {item['name']!r}: must be unique and not t or tank_x")
        names.add(item["name"])
        if item["type"] not in PROBE_TYPES:
            raise _not_one_of(f"{tag}.type", item["type"], PROBE_TYPES)
        if item["type"] == "pressure" and "z" not in item:
            raise ConfigError(f"{tag}: a pressure probe needs z")
        method = item.get("method", "fraction")
        if item["type"] == "pressure" and "method" in item:
            raise ConfigError(f"{tag}.method: only elevation probes have a method")
        if method not in ELEVATION_METHODS:
            raise _not_one_of(f"{tag}.method", method, ELEVATION_METHODS)
        for k in ("x", "z"):
            if k in item and (isinstance(item[k], bool) or not isinstance(item[k], (int, float))):
                raise ConfigError(f"{tag}.{k} = {item[k]!r}: must be a number (m)")
        probes.append(Probe(item["name"], item["type"], float(item["x"]), float(item.get("z", 0.0)), method))
    return probes


def check_consistency(s: Settings, where: str = "") -> None:
    """Checks that involve more than one key (geometry against the tank, and so on)."""
    v = s.values
    L, H, dp = v["tank.length"], v["tank.height"], s.dp
    if v["fluid.depth"] > H:
        raise ConfigError(f"{where}fluid.depth = {v['fluid.depth']:g}: deeper than tank.height = {H:g}")
    if v["fluid.depth"] < 4 * dp:
        raise ConfigError(f"{where}resolution.dp = {dp:g}: the water would be fewer than 4 particles deep "
                          f"(fluid.depth = {v['fluid.depth']:g})")
    if not (0 <= v["fluid.x_min"] < s.fluid_x_max <= L):
        raise ConfigError(f"{where}fluid.x_min, fluid.x_max = {v['fluid.x_min']:g}, {s.fluid_x_max:g}: "
                          f"need 0 <= x_min < x_max <= tank.length = {L:g}")
    if s.fluid_x_max - v["fluid.x_min"] < 4 * dp:
        raise ConfigError(f"{where}resolution.dp = {dp:g}: the fluid block would be fewer than 4 particles wide")
    if v["domain.rho_min"] >= v["physics.rho0"] or v["domain.rho_max"] <= v["physics.rho0"]:
        raise ConfigError(f"{where}domain.rho_min, domain.rho_max must bracket physics.rho0")
    if v["baffle.enabled"]:
        half = 0.5 * v["baffle.thickness"]
        if not (half <= s.baffle_x <= L - half):
            raise ConfigError(f"{where}baffle.x = {s.baffle_x:g}: the baffle must lie inside the tank (0, {L:g})")
        if v["baffle.height"] >= H:
            raise ConfigError(f"{where}baffle.height = {v['baffle.height']:g}: must be below tank.height = {H:g}")
        if v["baffle.thickness"] < dp * (1 - 1e-9):
            raise ConfigError(f"{where}baffle.thickness = {v['baffle.thickness']:g}: thinner than a particle "
                              f"(resolution.dp = {dp:g})")
    if v["domain.periodic_x"]:
        if v["motion.type"] != "none":
            raise ConfigError(f"{where}domain.periodic_x = true: needs motion.type = 'none' "
                              f"(got {v['motion.type']!r})")
        if L < 8 * s.h:
            raise ConfigError(f"{where}domain.periodic_x = true: tank.length = {L:g} must be at least "
                              f"4 cells of 2h = {2 * s.h:g}")
    layers = math.ceil((2.0 * s.h - 0.5 * dp) / dp - 1e-9)  # a wall as deep as the support of fluid beside it
    if v["time.scheme"] == "dfsph" and v["boundary.layers"] < layers:
        raise ConfigError(f"{where}boundary.layers = {v['boundary.layers']}: time.scheme = 'dfsph' needs walls "
                          f"as deep as the kernel support 2h, at least {layers} layers")
    if v["motion.type"] == "file" and not v["motion.file"]:
        raise ConfigError(f"{where}motion.file: required when motion.type = 'file'")
    problem = memory_problem(s)
    if problem:
        raise ConfigError(f"{where}{problem}")
    for p in s.probes:
        inside_z = 0.0 <= p.z <= H
        if not (0.0 <= p.x <= L) or not inside_z:
            raise ConfigError(f"{where}probe {p.name!r} at (x={p.x:g}, z={p.z:g}): outside the tank "
                              f"[0, {L:g}] x [0, {H:g}]")
