"""Driver layer: scene -> prepared simulation -> chunked lax.scan run with guards and output."""
