"""Realisations of a circuit: `rate` (numpy mean-field) and `spiking` (brian2)."""
