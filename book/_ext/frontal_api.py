"""Sphinx hook for the book's API page: signatures as a caller writes them.

Arguments whose name starts with an underscore are the package's internal channels
and are left out; a dataclass field with a default factory shows the value the
factory makes (``[]``, ``{}``) instead of ``<factory>``. A dataclass lists its fields
once: a result class whose docstring has an ``Attributes`` section (the caller reads
it, never builds it) shows them there, without a constructor signature; and no
dataclass repeats its fields as separate attribute entries.
"""
from __future__ import annotations

import dataclasses
import inspect
import re

_FIELDS: set = set()
"""The fields of the dataclass whose members autodoc is documenting now."""

_PRIVATE = re.compile(r",?\s*\b_\w+\s*(?::[^,=)]*)?(?:=[^,)]*)?")


def _factory_defaults(obj) -> dict:
    if not (isinstance(obj, type) and dataclasses.is_dataclass(obj)):
        return {}
    return {f.name: repr(f.default_factory()) for f in dataclasses.fields(obj)
            if f.default_factory is not dataclasses.MISSING}


def clean_signature(signature: str, obj=None) -> str:
    """``signature`` without private arguments and with default factories' values."""
    inner = signature[1:-1] if signature.startswith("(") and signature.endswith(")") else signature
    inner = _PRIVATE.sub("", inner).lstrip(", ")
    for name, value in _factory_defaults(obj).items():
        inner = re.sub(rf"\b({name}\s*(?::[^=,]*)?=\s*)<factory>", rf"\g<1>{value}", inner)
    return f"({inner})"


def _documents_fields(obj) -> bool:
    return "\nAttributes\n" in "\n" + (inspect.getdoc(obj) or "") + "\n"


def _process(app, what, name, obj, options, signature, return_annotation):
    if what == "class":
        _FIELDS.clear()
        if isinstance(obj, type) and dataclasses.is_dataclass(obj):
            _FIELDS.update(f.name for f in dataclasses.fields(obj))
            if _documents_fields(obj):
                return "", return_annotation
    if signature:
        return clean_signature(signature, obj), return_annotation
    return None


def _skip(app, what, name, obj, skip, options):
    if what == "class" and name in _FIELDS:
        return True
    return None


def setup(app):
    app.connect("autodoc-process-signature", _process)
    app.connect("autodoc-skip-member", _skip)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
