# What is wrong: the top level is a list, not a mapping of sections.
- name: A list  # <- problem
- grid: {cols: 20, rows: 15, cell: 0.2}
