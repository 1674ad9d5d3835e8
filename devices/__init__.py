"""Built-in input device plugins and the device daemon."""
