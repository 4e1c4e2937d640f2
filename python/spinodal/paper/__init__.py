"""The paper's tables and figures from a study, and the paper's own reference values."""
