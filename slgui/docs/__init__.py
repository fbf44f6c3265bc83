"""Generated documentation: the CLI reference (from the argument parser) and the methods
page (thesis equation -> implementing function, from the docstrings)."""
