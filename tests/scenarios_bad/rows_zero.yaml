# What is wrong: a grid of zero rows.
name: Zero rows
grid:
  cols: 20
  rows: 0  # <- problem
  cell: 0.2
