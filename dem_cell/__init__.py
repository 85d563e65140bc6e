"""pymunk discrete-element scene of the annular slow-drag cell."""
