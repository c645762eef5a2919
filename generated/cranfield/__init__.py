"""The generated robot program cranfield (9 robot tasks); see ``controller.py``."""
# Generated from cranfield.tasks.xmi by highlap-mde 0.1.0 (target python_controller).
# Do not edit outside user-code regions; regenerate with `highlap generate`.
