# What is wrong: a cell side of a nanometre (1.0e-9 m); a cell is at least 1 mm.
name: Nanometre cells
grid:
  cols: 20
  rows: 15
  cell: 1.0e-9  # <- problem
robot:
  scans: [{start: [4, 4], heading: 0}]
