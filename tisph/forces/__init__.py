"""The fused neighbour pass of weakly compressible SPH: continuity, momentum, viscosity, density
diffusion and the turbulence stress in one loop over each particle's neighbours.

    pair.py         the terms of one pair, as calls into `tisph.models`, and the reductions
    gather.py       traversal for GPUs: each particle sums over its neighbours in the cells
    symmetric.py    traversal for CPUs: each pair once, written to both; lists the pairs
    listed.py       between sorts (CPU): each particle gathers over its listed partners
    params.py       the runtime numbers (sliders) and the pair constants read from them
    interaction.py  `Interaction`: the fields, and `evaluate`, which picks the traversal
"""
from .interaction import CPU_MIN_BLOCK, MAX_NEIGHBOURS, MAX_OFFSET, Interaction
from .listed import CHUNK
from .params import RuntimeParams
from .symmetric import LANES

__all__ = ["CHUNK", "CPU_MIN_BLOCK", "LANES", "MAX_NEIGHBOURS", "MAX_OFFSET", "Interaction", "RuntimeParams"]
