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


def write_xdmf(h5_path, frames: list, n: int, prec: int) -> Path:
    """``frames``: list of (index, time).  Writes ``<run>.xdmf`` next to ``h5_path``."""
    h5_path = Path(h5_path)
    name = h5_path.name
    grids = []
    for i, t in frames:
        attrs = "".join([
            _ATTR.format(name="velocity", kind="Vector", dims=f"{n} 2", nt="Float", prec=prec,
                         src=f"{name}:/frames/{i:06d}/v"),
            _ATTR.format(name="density", kind="Scalar", dims=n, nt="Float", prec=prec,
                         src=f"{name}:/frames/{i:06d}/rho"),
            _ATTR.format(name="pressure", kind="Scalar", dims=n, nt="Float", prec=prec,
                         src=f"{name}:/frames/{i:06d}/p"),
            _ATTR.format(name="kind", kind="Scalar", dims=n, nt="Int", prec=4,
                         src=f"{name}:/particles/kind"),
        ])
        grids.append(_FRAME.format(i=i, t=t, n=n, prec=prec, h5=name, attrs=attrs))
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="run" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "    </Grid>\n  </Domain>\n</Xdmf>\n")
    out = h5_path.with_suffix(".xdmf")
    out.write_text(text)
    return out
