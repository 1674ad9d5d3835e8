"""Built-in motion generators, registered as trackcore plugins."""
