"""Studies built on the models, the DSMC and the figures: claims ledger, accuracy, errata impact, golden check."""
