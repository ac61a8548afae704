# What is wrong: 100000 x 100000 cells would exhaust memory (above MAX_CELLS).
name: Huge grid
grid:  # <- problem
  cols: 100000
  rows: 100000
  cell: 0.01
