"""The solve methods a case or a command may name (no imports: the command line reads it
before parsing anything else)."""
METHODS = ("auto", "newton", "homotopy", "inner_outer", "ipopt")
