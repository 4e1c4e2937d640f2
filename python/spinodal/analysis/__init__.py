"""Analysis: in-situ diagnostics, van der Waals theory, growth fits and the study dataset."""
