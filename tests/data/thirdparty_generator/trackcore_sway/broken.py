"""A plugin whose import fails (test data): the host must list it with its error and keep working."""

raise ImportError("the sway device SDK is not installed")
