# What is wrong: the range noise is not a number (.nan).
name: NaN noise
grid: {cols: 20, rows: 15, cell: 0.2}
sensor:
  noise: .nan  # <- problem
