"""Brain areas (thesis ch. 4-5, figs 4.1, 5.1), built on the neurocausal core. Knows no pymunk."""
