# What is wrong: grid.cols must be a whole number of cells.
name: Fractional cells
grid:
  cols: 20.5  # <- problem
  rows: 15
  cell: 0.2
