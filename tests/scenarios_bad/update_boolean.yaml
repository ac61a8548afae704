# What is wrong: "update: off" - YAML reads off as a boolean, and the update rule is
# one of paper, logodds.
name: Boolean update
grid: {cols: 20, rows: 15, cell: 0.2}
model:
  update: off  # <- problem
