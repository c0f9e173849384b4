"""XDMF index of an HDF5 run so ParaView (Xdmf3 reader) opens it as a particle time series.

A coupled run's frames hold two point sets, the SPH particles and the discs: each time is
then a spatial collection of two grids, "particles" and "discs", which ParaView shows as two
blocks of one dataset."""
from __future__ import annotations

from pathlib import Path

_UNIFORM = """{pad}<Grid Name="{name}" GridType="Uniform">
{time}{pad}  <Topology TopologyType="Polyvertex" NumberOfElements="{n}"/>
{pad}  <Geometry GeometryType="XY">
{pad}    <DataItem Dimensions="{n} 2" NumberType="Float" Precision="{prec}" Format="HDF">{h5}:/frames/{i:06d}/{r}</DataItem>
{pad}  </Geometry>
{attrs}{pad}</Grid>
"""
_ATTR = """{pad}  <Attribute Name="{name}" AttributeType="{kind}" Center="Node">
{pad}    <DataItem Dimensions="{dims}" NumberType="{nt}" Precision="{prec}" Format="HDF">{src}</DataItem>
{pad}  </Attribute>
"""


_NAMES = {"v": "velocity", "rho": "density", "p": "pressure"}
_KINDS = {(): "Scalar", (2,): "Vector", (3,): "Vector", (4,): "Tensor", (2, 2): "Tensor"}


def _grid(pad, name, time, i, t, n, prec, h5, fields, r, prefix, statics):
    attrs = "".join(
        _ATTR.format(pad=pad, name=_NAMES.get(k[len(prefix):], k[len(prefix):]),
                     kind=_KINDS.get(tuple(shape), "Matrix"),
                     dims=" ".join(map(str, (n, *shape))), nt="Float", prec=prec,
                     src=f"{h5}:/frames/{i:06d}/{k}")
        for k, shape in fields.items())
    attrs += "".join(_ATTR.format(pad=pad, name=label, kind="Scalar", dims=n, nt=nt,
                                  prec=p, src=f"{h5}:/particles/{ds}")
                     for label, ds, nt, p in statics)
    return _UNIFORM.format(pad=pad, name=name, time=time, i=i, n=n, prec=prec, h5=h5, r=r,
                           attrs=attrs)


def write_xdmf(h5_path, frames: list, n: int, prec: int, fields: dict,
               discs: tuple = None) -> Path:
    """``frames``: list of (index, time); ``fields``: per-particle frame datasets (name ->
    trailing shape); ``discs``: ``(number of discs, their frame datasets 'disc_*' -> trailing
    shape)`` of a coupled run, or None.  Writes ``<run>.xdmf`` next to ``h5_path``."""
    h5_path = Path(h5_path)
    h5 = h5_path.name
    kind = [("kind", "kind", "Int", 4)]
    grids = []
    for i, t in frames:
        time = f'{{pad}}  <Time Value="{t:.9g}"/>\n'
        if discs is None:
            pad = " " * 6
            grids.append(_grid(pad, f"frame_{i:06d}", time.format(pad=pad), i, t, n, prec, h5,
                               fields, "r", "", kind))
            continue
        pad = " " * 8
        n_d, d_fields = discs
        parts = (_grid(pad, "particles", "", i, t, n, prec, h5, fields, "r", "", kind)
                 + _grid(pad, "discs", "", i, t, n_d, prec, h5, d_fields, "disc_r", "disc_",
                         [("kind", "disc_kind", "Int", 4),
                          ("radius", "disc_radius", "Float", prec)]))
        grids.append(f'      <Grid Name="frame_{i:06d}" GridType="Collection" '
                     f'CollectionType="Spatial">\n{time.format(pad=" " * 6)}{parts}'
                     "      </Grid>\n")
    text = ('<?xml version="1.0" ?>\n<Xdmf Version="3.0">\n  <Domain>\n'
            '    <Grid Name="run" GridType="Collection" CollectionType="Temporal">\n'
            + "".join(grids) + "    </Grid>\n  </Domain>\n</Xdmf>\n")
    out = h5_path.with_suffix(".xdmf")
    out.write_text(text)
    return out
