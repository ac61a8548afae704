# What is wrong: the confidence k must be strictly between 0 and 1.
name: Certain sensor
grid: {cols: 20, rows: 15, cell: 0.2}
model:
  k: 1.0  # <- problem
