"""Orthogonal cutting of a bonded specimen by a rigid tool."""
