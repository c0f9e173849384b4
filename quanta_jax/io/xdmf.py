"""XDMF index of an HDF5 run so ParaView (Xdmf3 reader) opens it as a particle time series."""
from __future__ import annotations

from pathlib import Path

_FRAME = """      <Grid Name="frame_{i:06d}" GridType="Uniform">
        <Time Value="{t:.9g}"/>
        <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>
        <Geometry GeometryType="XY">
          <DataItem Dimensions="{n} 2" NumberType="Float" Precision="{prec}" Format="HDF">{h5}:/frames/{i:06d}/r</DataItem>
        </Geometry>
{attrs}      </Grid>
"""
_ATTR = """        <Attribute Name="{name}" AttributeType="{kind}" Center="Node">
          <DataItem Dimensions="{dims}" NumberType="{nt}" Precision="{prec}" Format="HDF">{src}</DataItem>
        </Attribute>
"""


_NAMES = {"v": "velocity", "rho": "density", "p": "pressure"}
_KINDS = {(): "Scalar", (2,): "Vector", (3,): "Vector", (4,): "Tensor", (2, 2): "Tensor"}


def write_xdmf(h5_path, frames: list, n: int, prec: int, fields: dict) -> Path:
    """``frames``: list of (index, time); ``fields``: per-particle frame datasets (name ->
    trailing shape).  Writes ``<run>.xdmf`` next to ``h5_path``."""
    h5_path = Path(h5_path)
    name = h5_path.name
    grids = []
    for i, t in frames:
        attrs = "".join(
            _ATTR.format(name=_NAMES.get(k, k), kind=_KINDS.get(tuple(shape), "Matrix"),
                         dims=" ".join(map(str, (n, *shape))), nt="Float", prec=prec,
                         src=f"{name}:/frames/{i:06d}/{k}")
            for k, shape in fields.items())
        attrs += _ATTR.format(name="kind", kind="Scalar", dims=n, nt="Int", prec=4,
                              src=f"{name}:/particles/kind")
        grids.append(_FRAME.format(i=i, t=t, n=n, prec=prec, h5=name, attrs=attrs))
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="run" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "    </Grid>\n  </Domain>\n</Xdmf>\n")
    out = h5_path.with_suffix(".xdmf")
    out.write_text(text)
    return out
