"""Package data: the built-in humanoid and the default settings, read with importlib.resources."""
