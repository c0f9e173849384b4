"""Ground layer: state and parameter pytrees, periodic geometry, neighbour lists, precision."""
