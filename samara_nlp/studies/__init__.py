"""Studies built on solving: sweeps, design optimisation, sensitivities, uncertainty, fits.

Every study reaches its equilibria from the case's own by branch-true steps
(:func:`samara_nlp.solve.follow.follow`), labels them with their branch and
stability, and samples with one Latin-hypercube design (:mod:`.sampling`).
"""
