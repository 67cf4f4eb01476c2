"""The analysis layer: periodic orbits, margins, continuation and named edges,
the minimum stride frequency, simulation, sweeps, stability maps, the paper's
predictors, the design tool and the linear theory.

Imports only from :mod:`frontal.dynamics`; no matplotlib or notebook stack at import.
"""
