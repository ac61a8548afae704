# What is wrong: two YAML documents in one file.
name: First
grid: {cols: 20, rows: 15, cell: 0.2}
---  # <- problem
name: Second
