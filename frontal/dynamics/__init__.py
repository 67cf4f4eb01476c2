"""The model layer: parameters, the neutral-length clock, the models with their
sympy derivations, the hybrid integrator and its variational equations.

Imports nothing from :mod:`frontal.analysis` or :mod:`frontal.book`.
"""
