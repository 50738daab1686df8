"""Numerical laboratory tests of the synthetic material and the calibrator."""
