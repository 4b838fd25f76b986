"""Measured-data import for the API: CSV (explicit delimiter, decimal mark, optional unit row) and ASAM
MDF4 (optional `mdf` extra). To move into dmflab.measurements once the core has its readers."""
