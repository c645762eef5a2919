"""Model-to-text generation with jinja2 templates from ``generators/`` (one folder per target)."""

from highlap_mde.codegen.templates import environment, render

__all__ = ["environment", "render"]
