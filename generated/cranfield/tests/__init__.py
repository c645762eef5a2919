"""Model-validation tests of the generated robot program cranfield."""
# Generated from cranfield.tasks.xmi by highlap-mde 0.1.0 (target validation_tests).
# Do not edit outside user-code regions; regenerate with `highlap generate`.
