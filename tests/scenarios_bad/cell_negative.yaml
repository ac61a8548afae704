# What is wrong: the cell side is negative.
name: Negative cell
grid:
  cols: 20
  rows: 15
  cell: -0.2  # <- problem
