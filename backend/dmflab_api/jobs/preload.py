"""Imported once by the analysis pool's fork server: the compiled kernels are loaded there, so every
worker forked from it starts warm in milliseconds (a replacement for a killed worker included)."""

import dmflab

import dmflab_api.operations  # noqa: F401  (the analyses' imports, done once)

dmflab.warmup()
