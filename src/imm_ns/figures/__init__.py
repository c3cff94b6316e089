"""Figures and tables: config (YAML) -> scene -> columns (models, DSMC) -> CSV -> PNG."""
