# What is wrong: grid.cols is a quoted string, not a number.
name: Quoted number
grid:
  cols: "20"  # <- problem
  rows: 15
  cell: 0.2
