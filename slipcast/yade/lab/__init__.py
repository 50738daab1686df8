"""The laboratory tests inside YADE: one module per test (boundaries, loading, what is
measured) and :mod:`.common` for what they share.  Their specs are calibration's."""
