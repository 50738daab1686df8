"""slipcast: DEM of brittle-regime machining of porous ceramics, driven by YADE."""
__version__ = "0.1.0"
