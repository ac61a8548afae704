# What is wrong: the section "grid" is misspelt "gird".
name: Unknown key
gird: {cols: 20, rows: 15, cell: 0.2}  # <- problem
