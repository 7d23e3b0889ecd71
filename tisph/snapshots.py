"""HDF5 snapshots of the particles, an XDMF index for ParaView, and checkpoints.

Snapshot file layout (`snapshots.h5`, documented in docs/outputs.md):

    /                       attrs: scene (TOML text), version, dp, h, n_particles, n_boundary, precision
    /snapshots/000000       attrs: t (s), step, tank_x (m)
        x    (N, 2)  positions, world frame, m
        v    (N, 2)  velocities, m/s
        rho  (N,)    density, kg/m^3
        p    (N,)    pressure, Pa
        kind (N,)    int8: 0 fluid, 1 wall, 2 baffle, -1 excluded
        id   (N,)    int32 particle id; rows are in id order in every snapshot

Datasets are chunked and gzip-compressed.  While a run writes, the file is
`snapshots.h5.part`; it gets its final name when the run stops, so a file
called `snapshots.h5` is always complete.

A checkpoint (`checkpoint.h5`) holds the solver's full state in its own
(cell-sorted) order and precision, and the run's bookkeeping, so a resumed run
continues bit for bit.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from xml.sax.saxutils import escape

import h5py
import numpy as np

from . import __version__

SNAPSHOTS = "snapshots.h5"
XDMF = "snapshots.xdmf"
CHECKPOINT = "checkpoint.h5"
FIELDS = ("x", "v", "rho", "p", "kind", "id")


class SnapshotError(ValueError):
    """A snapshot or checkpoint file is missing, truncated or not ours."""


def _compressed(group, name, data):
    group.create_dataset(name, data=data, chunks=True, compression="gzip", compression_opts=4, shuffle=True)


class SnapshotWriter:
    """Appends snapshots to `<dir>/snapshots.h5.part`; `close()` gives it its final name."""

    def __init__(self, out_dir: Path, meta: dict, append: bool = False):
        self.final = out_dir / SNAPSHOTS
        self.part = out_dir / (SNAPSHOTS + ".part")
        if append and self.final.exists():
            os.replace(self.final, self.part)
        mode = "a" if append and self.part.exists() else "w"
        self.file = h5py.File(self.part, mode)
        if mode == "w":
            for k, v in meta.items():
                self.file.attrs[k] = v
            self.file.create_group("snapshots")
        self.count = len(self.file["snapshots"])

    def write(self, t: float, step: int, tank_x: float, data: dict[str, np.ndarray]) -> None:
        g = self.file["snapshots"].create_group(f"{self.count:06d}")
        g.attrs["t"], g.attrs["step"], g.attrs["tank_x"] = t, step, tank_x
        for name in FIELDS:
            _compressed(g, name, data[name])
        self.file.flush()
        self.count += 1

    def keep_first(self, n: int) -> None:
        """Drop snapshots after the first `n` (a resumed run writes them again)."""
        snaps = self.file["snapshots"]
        for name in sorted(snaps)[n:]:
            del snaps[name]
        self.count = len(snaps)

    def close(self) -> None:
        if self.file:
            self.file.close()
            self.file = None
            os.replace(self.part, self.final)
            write_xdmf(self.final)


def read_snapshots(path: Path) -> dict:
    """Everything in a snapshot file: attrs and a list of (attrs, arrays) per snapshot."""
    try:
        with h5py.File(path, "r") as f:
            if "snapshots" not in f or "version" not in f.attrs:
                raise SnapshotError(f"{path}: not a tisph snapshot file (no /snapshots group or version)")
            out = {"attrs": dict(f.attrs), "snapshots": []}
            for name in sorted(f["snapshots"]):
                g = f["snapshots"][name]
                out["snapshots"].append((dict(g.attrs), {k: g[k][()] for k in g}))
            return out
    except (OSError, KeyError) as e:
        raise SnapshotError(f"{path}: cannot read as HDF5 ({e.__class__.__name__}: {e})") from None


def read_snapshot_near(path: Path, t: float) -> tuple[dict, dict, dict[str, np.ndarray]]:
    """(file attrs, snapshot attrs, arrays) of the snapshot whose time is nearest `t`; reads only that one.

    Raises SnapshotError where the file is not ours, holds no snapshot, or `t` lies more than
    half a snapshot interval outside the times it holds.
    """
    try:
        with h5py.File(path, "r") as f:
            if "snapshots" not in f or "version" not in f.attrs:
                raise SnapshotError(f"{path}: not a tisph snapshot file (no /snapshots group or version)")
            names = sorted(f["snapshots"])
            if not names:
                raise SnapshotError(f"{path}: holds no snapshot")
            times = np.array([f["snapshots"][n].attrs["t"] for n in names], dtype=np.float64)
            i = int(np.argmin(np.abs(times - t)))
            half = 0.5 * float(np.median(np.diff(times))) if len(times) > 1 else 0.0
            if not times[0] - half - 1e-9 <= t <= times[-1] + half + 1e-9:
                raise SnapshotError(f"{path}: snapshots cover t = {times[0]:.4g} .. {times[-1]:.4g} s; "
                                    f"t = {t:g} s is outside")
            g = f["snapshots"][names[i]]
            return dict(f.attrs), dict(g.attrs), {k: g[k][()] for k in g}
    except (OSError, KeyError) as e:
        raise SnapshotError(f"{path}: cannot read as HDF5 ({e.__class__.__name__}: {e})") from None


def _hdf_item(n: int, dims: str, ntype: str, prec: int, ref: str) -> str:
    return (f'<DataItem Dimensions="{n}{dims}" NumberType="{ntype}" Precision="{prec}" Format="HDF">'
            f"{ref}</DataItem>")


def _column(n: int, col: int, prec: int, ref: str) -> str:
    """One column of an (n, 2) dataset, as an XDMF hyperslab (ParaView wants 3-vectors, not 2)."""
    return (f'<DataItem ItemType="HyperSlab" Dimensions="{n} 1" Type="HyperSlab">'
            f'<DataItem Dimensions="3 2" Format="XML">0 {col} 1 1 {n} 1</DataItem>'
            f"{_hdf_item(n, ' 2', 'Float', prec, ref)}</DataItem>")


def write_xdmf(h5_path: Path) -> Path:
    """An XDMF 3 temporal collection of point clouds that ParaView opens directly."""
    with h5py.File(h5_path, "r") as f:
        snaps = [(name, f["snapshots"][name].attrs["t"], f["snapshots"][name]["x"].shape[0],
                  f["snapshots"][name]["x"].dtype.itemsize) for name in sorted(f["snapshots"])]
    h5 = escape(h5_path.name)
    grids = []
    for name, t, n, prec in snaps:
        base = f"{h5}:/snapshots/{name}"
        attrs = [("vx", _column(n, 0, prec, f"{base}/v")), ("vy", _column(n, 1, prec, f"{base}/v")),
                 ("rho", _hdf_item(n, "", "Float", prec, f"{base}/rho")),
                 ("p", _hdf_item(n, "", "Float", prec, f"{base}/p")),
                 ("kind", _hdf_item(n, "", "Int", 1, f"{base}/kind")),
                 ("id", _hdf_item(n, "", "Int", 4, f"{base}/id"))]
        body = "".join(f'      <Attribute Name="{a}" AttributeType="Scalar" Center="Node">{item}</Attribute>\n'
                       for a, item in attrs)
        grids.append(
            f'    <Grid Name="{name}" GridType="Uniform">\n'
            f'      <Time Value="{t:.9g}"/>\n'
            f'      <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>\n'
            f'      <Geometry GeometryType="XY">{_hdf_item(n, " 2", "Float", prec, base + "/x")}</Geometry>\n'
            f"{body}    </Grid>\n")
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="particles" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "    </Grid>\n  </Domain>\n</Xdmf>\n")
    path = h5_path.with_name(XDMF)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)
    return path


def save_checkpoint(out_dir: Path, solver_state: dict, run_state: dict, settings_blob: dict) -> Path:
    """Write the full state to checkpoint.h5 (temporary name, then renamed)."""
    path = out_dir / CHECKPOINT
    tmp = out_dir / (CHECKPOINT + ".tmp")
    with h5py.File(tmp, "w") as f:
        f.attrs["version"] = __version__
        f.attrs["kind"] = "tisph checkpoint"
        f.attrs["settings"] = json.dumps(settings_blob)
        f.attrs["run"] = json.dumps(run_state)
        scalars = {k: v for k, v in solver_state.items() if k != "particles"}
        f.attrs["solver"] = json.dumps(scalars)
        g = f.create_group("particles")
        for name, data in solver_state["particles"].items():
            g.create_dataset(name, data=data)
    os.replace(tmp, path)
    return path


def load_checkpoint(path: Path) -> tuple[dict, dict, dict]:
    """(solver_state, run_state, settings_blob) from a checkpoint file."""
    if not path.exists():
        raise SnapshotError(f"{path}: no checkpoint to resume from")
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("kind") != "tisph checkpoint":
                raise SnapshotError(f"{path}: not a tisph checkpoint")
            solver_state = json.loads(f.attrs["solver"])
            solver_state["particles"] = {k: f["particles"][k][()] for k in f["particles"]}
            return solver_state, json.loads(f.attrs["run"]), json.loads(f.attrs["settings"])
    except (OSError, KeyError, json.JSONDecodeError) as e:
        raise SnapshotError(f"{path}: cannot read the checkpoint ({e.__class__.__name__}: {e})") from None


def describe(path: Path) -> str:
    """What a snapshot file holds, for `tisph inspect`."""
    data = read_snapshots(path)
    a = data["attrs"]
    snaps = data["snapshots"]
    lines = [f"{path}: tisph {a.get('version')} snapshots, scene {a.get('scene_name', '?')!s}",
             f"  particles: {a.get('n_particles')} ({a.get('n_boundary')} boundary), dp = {a.get('dp')} m, "
             f"precision {a.get('precision')}",
             f"  snapshots: {len(snaps)}"]
    if snaps:
        ts = [s[0]["t"] for s in snaps]
        lines.append(f"  times: {ts[0]:.4g} .. {ts[-1]:.4g} s")
        fields = ", ".join(f"{k} {v.dtype}{list(v.shape)}" for k, v in snaps[0][1].items())
        lines.append(f"  fields: {fields}")
    return "\n".join(lines)
