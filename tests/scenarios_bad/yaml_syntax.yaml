# What is wrong: a YAML syntax error (a second colon on one line).
name: Syntax error
grid:
  cols: 20: 15  # <- problem
  rows: 15
