"""The dragcell command line."""
