"""One module per `track` verb (see trackcore.cli)."""
