"""Physics layer: pure functions of arrays.  Nothing here knows about scenes or run loops."""
