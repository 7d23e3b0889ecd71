"""The physical models, one module per family, and the switches that choose among them.

Each family's choices are a `StrEnum` declared here, once: `tisph.config` builds the
scene keys' allowed words from them, and the command line reads them without loading
Taichi (the family modules import it).  The formulas live in the family modules:

    kernels            W and grad W (Wendland 1995, Monaghan & Lattanzio 1985)
    eos                P(rho) and c(rho) (Tait: Monaghan 1994; linear)
    viscosity          Monaghan (1992) artificial, Lo & Shao (2002) laminar, and its dt limit
    density_diffusion  Molteni & Colagrossi (2009), Fourtakas et al. (2019)
    turbulence         SPS (Dalrymple & Rogers 2006) and the mixing length
    boundary           dynamic boundary particles (Crespo et al. 2007)

`Models` is one combination of choices: the force pass takes it as a compile-time
argument, so each combination compiles once and a model that is off compiles away.
"""
from __future__ import annotations

from dataclasses import dataclass
from enum import Enum, StrEnum


class Scheme(StrEnum):
    """The pressure scheme: weakly compressible (an equation of state) or divergence-free (a solve)."""
    WCSPH = "wcsph"
    DFSPH = "dfsph"


class Kernel(StrEnum):
    WENDLAND = "wendland"
    CUBIC = "cubic"


class Eos(StrEnum):
    TAIT = "tait"
    LINEAR = "linear"


class Viscosity(StrEnum):
    ARTIFICIAL = "artificial"
    LAMINAR = "laminar"


class DensityDiffusion(StrEnum):
    NONE = "none"
    MOLTENI = "molteni"
    FOURTAKAS = "fourtakas"


class Turbulence(StrEnum):
    NONE = "none"
    SPS = "sps"
    MIXING_LENGTH = "mixing_length"


def words(choices: type[Enum]) -> tuple[str, ...]:
    """The words a scene may give for a family, in declaration order."""
    return tuple(c.value for c in choices)


@dataclass(frozen=True)
class Models:
    """Compile-time model switches (hashable: each combination compiles once)."""

    kernel: Kernel = Kernel.WENDLAND
    eos: Eos = Eos.TAIT
    gamma_is_7: bool = True
    viscosity: Viscosity = Viscosity.ARTIFICIAL
    density_diffusion: DensityDiffusion = DensityDiffusion.MOLTENI
    turbulence: Turbulence = Turbulence.NONE

    KEYS = ("physics.kernel", "physics.eos", "physics.viscosity", "physics.density_diffusion", "physics.turbulence")
    """The settings whose words choose the models (`from_settings`; gamma chooses only the fast path)."""

    @classmethod
    def from_settings(cls, s) -> "Models":
        """The switches of a `tisph.config.Settings`."""
        return cls(kernel=Kernel(s["physics.kernel"]), eos=Eos(s["physics.eos"]),
                   gamma_is_7=s["physics.gamma"] == 7.0, viscosity=Viscosity(s["physics.viscosity"]),
                   density_diffusion=DensityDiffusion(s["physics.density_diffusion"]),
                   turbulence=Turbulence(s["physics.turbulence"]))

    @property
    def turbulent(self) -> bool:
        return self.turbulence != Turbulence.NONE
