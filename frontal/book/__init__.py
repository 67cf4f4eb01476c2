"""The book layer: studies behind the chapters, the claims ledger, result caches
under ``data/``, the recompute driver, plots and regressions.

The only layer that knows about ``data/`` and chapters.
"""
