"""Composition layer: the effect registry and the step builder."""
